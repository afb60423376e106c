"""``minimize``: the package's entry point, in scipy.optimize's conventions."""

from __future__ import annotations

import numbers
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import OptimizeResult

from .backends import Backend, IslandPool, SerialBackend
from .backends.dask_backend import DaskBackend, is_dask_target
from .backends.processes import resolve_workers
from .coordinator import run_islands
from .island import Strategy
from .methods import METHODS
from .migration import MigrationPolicy
from .problem import as_problem

__all__ = ["DEFAULT_MIGRATION_INTERVAL", "minimize"]

#: T, the local-exchange period; chosen by the study in docs/algorithm.md
DEFAULT_MIGRATION_INTERVAL = 5


def _check_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer >= {minimum}; got {value!r} ({type(value).__name__})")
    if value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}; got {value!r}")
    return int(value)


def seed_sequence(seed: Any) -> np.random.SeedSequence:
    """``seed`` as a SeedSequence: None (fresh entropy), an int, a SeedSequence or a Generator."""
    if seed is None or (isinstance(seed, numbers.Integral) and not isinstance(seed, bool)):
        if seed is not None and seed < 0:
            raise ValueError(
                f"seed must be a non-negative integer, a SeedSequence, a Generator or None; got {seed!r}"
            )
        return np.random.SeedSequence(seed)
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, np.random.Generator):
        return np.random.SeedSequence(seed.integers(0, 2**63, size=4).tolist())
    raise TypeError(
        f"seed must be a non-negative integer, a numpy SeedSequence, a Generator or None; got {type(seed).__name__}"
    )


def resolve_method(method: str | Strategy) -> tuple[Strategy, int]:
    """The step and the default island count of ``method`` (a name or a Strategy)."""
    if isinstance(method, Strategy):
        return method, 1
    if not isinstance(method, str) or method.lower() not in METHODS:
        raise ValueError(f"unknown method {method!r}; known methods: {', '.join(sorted(METHODS))}")
    spec = METHODS[method.lower()]
    return spec.strategy, spec.islands


def minimize(
    fun: Callable[..., Any],
    bounds: Any = None,
    *,
    args: tuple = (),
    method: str | Strategy = "apaoa",
    islands: int | None = None,
    pop_size: int = 40,
    maxiter: int = 500,
    migration_interval: int = DEFAULT_MIGRATION_INTERVAL,
    migrants: int = 1,
    workers: Any = 1,
    seed: Any = None,
    vectorized: bool = False,
    callback: Callable[[OptimizeResult], Any] | None = None,
    init: Any = None,
) -> OptimizeResult:
    """Minimise ``fun`` over box ``bounds`` with (adaptive parallel) AOA.

    Parameters
    ----------
    fun : callable or Problem
        ``fun(x, *args) -> float`` for a 1-D ``x``; with ``vectorized=True``,
        ``fun(X, *args) -> (n,)`` for ``X`` of shape ``(n, d)`` (one point per
        row, as ``Problem.evaluate``; note that scipy's ``vectorized`` passes
        the transpose); or a :class:`~island_aoa.Problem` such as
        ``get_benchmark("F9")``, whose bounds are then the default.
    bounds : sequence of (low, high) pairs, or scipy.optimize.Bounds
        One pair per dimension, finite, low < high.
    args : tuple
        Extra arguments passed to ``fun``.
    method : str or Strategy
        A name from ``METHODS`` ("apaoa", "aoa", ...) or a strategy object.
    islands : int, optional
        Number of islands (groups); default 4 for "apaoa", 1 otherwise.
    pop_size : int
        Total population, split evenly across the islands (it must be a
        multiple of ``islands``, with at least two individuals per island), so
        every method spends ``pop_size * (maxiter + 1)`` evaluations.
    maxiter : int
        Number of iterations.
    migration_interval : int
        T: a local exchange every T iterations, a global one every 2T.
    migrants : int
        Individuals moved by a local exchange (fewer than an island holds).
    workers : int, IslandPool or Backend
        Where the islands run.  1 (the default): all in this process.
        ``N > 1``: in N worker processes started for this run and shut down
        after it, each hosting a contiguous block of islands (as evenly as
        possible; N may not exceed ``islands``).  -1: one worker per island,
        at most ``os.cpu_count()`` (in this process if that is one).  An
        :class:`~island_aoa.IslandPool` reuses its running workers and is
        left open.  ``fun`` must then be picklable with dill (lambdas and
        closures are); it is checked before any process starts.  Every
        choice gives bit-identical results.  An exception raised by ``fun``
        in a worker is re-raised here as its own type with ``island`` and
        ``remote_traceback`` attributes; a worker that dies raises
        :class:`~island_aoa.WorkerDied`.  See ``docs/processes.md``.
    seed : int, SeedSequence, Generator or None
        The same seed gives bit-identical results.
    vectorized : bool
        ``fun`` takes an ``(n, d)`` array.
    callback : callable, optional
        ``callback(intermediate_result)`` after every epoch (every
        ``migration_interval`` iterations) with ``x``, ``fun``, ``nfev``,
        ``nit`` and ``history``; returning True (or raising StopIteration)
        stops the run.
    init : array_like of shape (pop_size, d), optional
        The initial population: island ``i`` starts from rows
        ``i * n .. (i + 1) * n - 1`` (``n = pop_size / islands``), which are
        evaluated instead of random members.  Every point must lie within the
        bounds.  Each island still draws its random population, so the random
        stream after initialisation does not depend on ``init``.

    Returns
    -------
    OptimizeResult
        ``x``, ``fun``, ``nfev``, ``nit``, ``success``, ``message`` and
        ``history`` (the best-so-far value after each iteration, length ``nit``).

    Notes
    -----
    On a Dask cluster (the ``dask`` extra): ``workers`` may also be a
    ``dask.distributed.Client`` (used and left open), a Dask cluster object
    such as ``LocalCluster`` or ``dask_jobqueue.SLURMCluster``, or a
    scheduler address, ``"tcp://10.0.0.5:8786"`` or ``"host:8786"`` (a
    Client is opened for the run and closed after it; an unreachable
    scheduler raises ConnectionError after 10 s).  A :class:`~island_aoa.backends.dask_backend.DaskBackend`
    sets the timeout and is reused across runs.  The result is bit-identical
    to the in-process one, also when workers are lost mid-run; an exception
    raised by ``fun`` reaches the caller as its own type with ``island``
    set.  See ``docs/cluster.md``.

    Examples
    --------
    >>> import island_aoa
    >>> res = island_aoa.minimize(island_aoa.get_benchmark("F1", dim=10), maxiter=200, seed=1)
    >>> res.nfev, res.nit, res.fun < 1e-3
    (8040, 200, True)
    """
    strategy, default_islands = resolve_method(method)
    islands = default_islands if islands is None else _check_int("islands", islands, 1)
    pop_size = _check_int("pop_size", pop_size, 2)
    maxiter = _check_int("maxiter", maxiter, 1)
    migration_interval = _check_int("migration_interval", migration_interval, 1)
    migrants = _check_int("migrants", migrants, 1)
    if pop_size < 2 * islands or pop_size % islands:
        lo = max(2, pop_size // islands) * islands
        raise ValueError(
            f"pop_size must be a multiple of islands with at least 2 individuals per island; "
            f"got pop_size={pop_size} for islands={islands} (try pop_size={lo} or {lo + islands})"
        )
    island_size = pop_size // islands
    if islands > 1 and migrants >= island_size:
        raise ValueError(
            f"migrants must be smaller than the island size ({island_size} = pop_size / islands); got {migrants}"
        )
    if callback is not None and not callable(callback):
        raise TypeError(f"callback must be callable or None; got {type(callback).__name__}")
    if not isinstance(args, tuple):
        args = (args,)
    problem = as_problem(fun, bounds, vectorized=vectorized, args=args)
    initial = None if init is None else _initial_population(init, problem, islands, island_size)
    seed_seq = seed_sequence(seed)
    backend, owned = (DaskBackend(workers), True) if is_dask_target(workers) else _backend(workers, islands)
    try:
        return run_islands(
            problem,
            strategy,
            backend,
            islands=islands,
            island_size=island_size,
            maxiter=maxiter,
            policy=MigrationPolicy(migration_interval, migrants),
            seed=seed_seq,
            callback=callback,
            initial=initial,
        )
    finally:
        if owned:
            backend.close()


def _initial_population(init: Any, problem: Any, islands: int, island_size: int) -> np.ndarray:
    """``init`` checked against the population's shape and the bounds, as ``(islands, n, d)``."""
    shape = (islands * island_size, problem.dim)
    try:
        points = np.array(init, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"init must be an array of numbers of shape {shape}; got {type(init).__name__}"
        ) from exc
    if points.shape != shape:
        raise ValueError(f"init must have shape (pop_size, d) = {shape}; got shape {points.shape}")
    lower, upper = problem.bounds
    outside = ~(
        np.isfinite(points).all(axis=1) & (points >= lower).all(axis=1) & (points <= upper).all(axis=1)
    )
    if outside.any():
        row = int(np.flatnonzero(outside)[0])
        raise ValueError(
            f"init row {row} is not a finite point within the bounds "
            f"({int(outside.sum())} of {shape[0]} rows are not): {points[row].tolist()}"
        )
    return points.reshape(islands, island_size, problem.dim)


def _backend(workers: Any, islands: int) -> tuple[Backend, bool]:
    """The backend for ``workers`` and whether ``minimize`` owns (and closes) it.

    A Backend (an :class:`~island_aoa.IslandPool` among them) is used as
    given and left open; an integer asks for a backend owned by this run.
    """
    if isinstance(workers, Backend):
        return workers, False
    n = resolve_workers(workers, islands)
    if n == 1:
        return SerialBackend(), True
    return IslandPool(n), True
