"""``minimize``: the package's entry point, in scipy.optimize's conventions."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from .island import Strategy
from .optimizer import DEFAULT_MIGRATION_INTERVAL, IslandOptimizer, resolve_method, seed_sequence
from .problem import Problem

if TYPE_CHECKING:
    from scipy.optimize import OptimizeResult

__all__ = ["DEFAULT_MIGRATION_INTERVAL", "minimize", "resolve_method", "seed_sequence"]


def minimize(
    fun: Callable[..., Any] | Problem,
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
    vectorized: bool | str = False,
    callback: Callable[[OptimizeResult], Any] | None = None,
    callback_every: str = "epoch",
    init: Any = None,
    x0: Any = None,
    maxfev: int | None = None,
    maxtime: float | None = None,
    f_target: float | None = None,
    tol: float | None = None,
    atol: float | None = None,
    progress: bool = False,
    checkpoint: str | os.PathLike | None = None,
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
    with IslandOptimizer(
        fun,
        bounds,
        args=args,
        method=method,
        islands=islands,
        pop_size=pop_size,
        maxiter=maxiter,
        migration_interval=migration_interval,
        migrants=migrants,
        workers=workers,
        seed=seed,
        vectorized=vectorized,
        callback=callback,
        callback_every=callback_every,
        init=init,
        x0=x0,
        maxfev=maxfev,
        maxtime=maxtime,
        f_target=f_target,
        tol=tol,
        atol=atol,
        progress=progress,
        checkpoint=checkpoint,
    ) as optimizer:
        return optimizer.run()
