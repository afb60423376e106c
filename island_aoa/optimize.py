"""``minimize``: the package's entry point, in scipy.optimize's conventions."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from .optimizer import IslandOptimizer
from .problem import Problem
from .settings import (
    DEFAULT_MIGRATION_INTERVAL,
    RunSettings,
    resolve_method,
    seed_sequence,
    signature_with_settings,
)
from .typing import BoundsLike

if TYPE_CHECKING:
    from scipy.optimize import OptimizeResult

__all__ = ["DEFAULT_MIGRATION_INTERVAL", "minimize", "resolve_method", "seed_sequence"]


@signature_with_settings
def minimize(fun: Callable[..., Any] | Problem, bounds: BoundsLike = None, **options: Any) -> OptimizeResult:
    """Minimise ``fun`` over box ``bounds`` with (adaptive parallel) AOA or another method.

    A thin loop over :class:`~island_aoa.IslandOptimizer`, which takes the
    same arguments and offers ask/tell, iteration and checkpoints.  The
    options after ``bounds`` are keyword-only; they are the fields of
    :class:`~island_aoa.settings.RunSettings`, checked there once, and the
    signature that ``help(minimize)`` shows is made from them.

    Parameters
    ----------
    fun : callable or Problem
        ``fun(x, *args) -> float`` for a 1-D ``x`` of length ``d``; with
        ``vectorized=True``, ``fun(X, *args)`` for ``X`` of shape ``(d, S)``,
        one point per column (scipy's layout), returning ``S`` values; with
        ``vectorized="rows"``, ``X`` of shape ``(n, d)``, one point per row
        (the layout of ``Problem.evaluate``), returning ``n`` values; or a
        :class:`~island_aoa.Problem` such as ``get_benchmark("F9")``, whose
        bounds are then the default.  Values must be real numbers: None,
        strings and complex values are a TypeError at the first evaluation
        (with ``island`` set on the exception).  NaN ranks worst.
    bounds : sequence of (low, high) pairs, or scipy.optimize.Bounds
        One pair per dimension, finite, ``low <= high``, the width and the
        midpoint finite in float64.  ``low == high`` holds that coordinate
        at its value (scipy's way to fix a parameter): the method searches
        the others, and ``x``, ``population`` and every callback see the
        full vector.
    args : tuple
        Extra arguments passed to ``fun``.
    method : str or Strategy
        A name from ``METHODS`` ("apaoa", "aoa", "pso", "ga", "aco") or a
        strategy object.  AOA and APAOA are drawn to the centre of the box:
        see Notes before using them on a problem whose optimum is elsewhere.
    islands : int, optional
        Number of islands (groups); default 4 for "apaoa", 1 otherwise.
    pop_size : int
        Total population, split evenly across the islands (it must be a
        multiple of ``islands``, with at least two individuals per island);
        every iteration evaluates it whole, so a run of ``nit`` iterations
        spends ``pop_size * (nit + 1)`` evaluations.
    maxiter : int
        Number of iterations (an integral float such as ``1e3`` is taken);
        also the horizon of AOA's schedules (MOA, MOP), which the other
        stopping rules never change: they only cut the run.  0 evaluates
        the initial population and stops (``nit`` 0, status 1).
    migration_interval : int
        T: a local exchange every T iterations, a global one every 2T.
    migrants : int
        Individuals moved by a local exchange (fewer than an island holds).
    workers : int, map-like callable, IslandPool or Backend
        Where the work runs.  1 (the default): all in this process.  A
        map-like callable such as ``multiprocessing.Pool.map``,
        ``concurrent.futures.Executor.map`` or ``multiprocess.Pool.map``:
        the islands stay here and every iteration's points, all islands'
        at once, are evaluated as ``workers(f, points)`` (point by point for
        a scalar ``fun``, so the parallelism is not bounded by the island
        count; island block by block for a vectorised one; a noisy
        :class:`~island_aoa.Problem` such as F7 draws its noise from the
        islands' generators and is evaluated here); the pool is not closed.
        ``N > 1``: N worker processes started for this run and shut down
        after it; while ``N <= islands`` each hosts a contiguous block of
        islands, and with more processes than islands (a one-island method
        such as "pso", say) the islands stay here and every iteration's
        points are shared out over the processes (a scalar or rowwise
        objective in row chunks, another vectorised one island block by
        island block).  -1: one process per CPU (``os.cpu_count()``).  An :class:`~island_aoa.IslandPool` reuses its
        running workers and is left open.  ``fun`` must then be picklable
        with dill (lambdas and closures are); it is checked before any
        process starts.  An exception raised by ``fun`` in a worker is
        re-raised here as its own type with ``island`` and
        ``remote_traceback`` attributes; a worker that dies raises
        :class:`~island_aoa.WorkerDied`.  See ``docs/processes.md``.  Every
        choice gives bit-identical results.
    seed : int, SeedSequence, Generator, RandomState or None
        The same seed gives bit-identical results, whatever ``workers``.  A
        Generator or a legacy ``RandomState`` gives four 63-bit integers as
        the entropy (and is advanced by them).
    vectorized : {False, True, "rows"}
        How ``fun`` takes points: one at a time, scipy's ``(d, S)`` columns,
        or ``(n, d)`` rows.  When a block is square (``d`` equal to an
        island's size) its answer cannot tell the layouts apart, so the first
        square call is followed by one one-point call: a function of the
        other layout then fails instead of optimising something else.
    callback : callable, optional
        Dispatched by its signature as scipy's ``differential_evolution``
        does: a callback whose one parameter is named ``intermediate_result``
        (positional or keyword-only) gets the run so far as an
        ``OptimizeResult`` (``x``, ``fun``, ``nfev``, ``nit``, ``history``,
        ``population``, ``population_energies``, ``convergence``, ``message``
        "in progress", ``success`` True); any other is called
        ``callback(xk, convergence)`` with a copy of the best point and
        scipy's convergence value, ``tol / (std(f) / (|mean(f)| + eps) +
        eps)`` over the population (``tol`` 0.01 when the run has none; 0
        while a value is infinite).  A true return value or StopIteration
        stops the run (status 5, ``success`` False, scipy's message); a
        callback that fits neither form is a TypeError before the run.
    callback_every : {"epoch", "iteration"}
        Call ``callback`` after every epoch (every ``migration_interval``
        iterations, and after the last) or after every iteration.
    init : array_like of shape (pop_size, d), optional
        The initial population: island ``i`` starts from rows
        ``i * n .. (i + 1) * n - 1`` (``n = pop_size / islands``), which are
        evaluated instead of random members.  Every point must lie within the
        bounds.  Each island still draws its random population, so the random
        stream after initialisation does not depend on ``init``.
    x0 : array_like of shape (d,) or (m, d), optional
        Starting points placed into the initial population: point ``j``
        replaces member ``j // islands`` of island ``j % islands`` (spread
        across the islands; over ``init`` where both are given); the other
        members keep their random draw.  ``m <= pop_size``, within the bounds.
    maxfev : int, optional
        Evaluations at most (``nfev <= maxfev`` always, the initial
        population and the polish included, so ``maxfev >= pop_size``; an
        integral float is taken): the run stops after the last whole
        iteration that fits, ``maxfev // pop_size - 1``.
    maxtime : float, optional
        Seconds; checked after every iteration, so a run may overrun it by
        one iteration.  The only rule that is not reproducible.
    f_target : float, optional
        Stop once the best value is at or below ``f_target`` (checked after
        the initial population and every iteration).
    tol, atol : float, optional
        Stop once ``std(f) <= atol + tol * |mean(f)|`` over every member of
        every island (scipy's differential_evolution criterion; off unless
        one of them is given, the other then counting as 0).
    progress : bool
        Show a tqdm bar on stderr (iterations, best value, evaluations);
        needs the ``progress`` extra.
    checkpoint : str or path, optional
        Save the whole state to this file (atomically) after the initial
        population, after every epoch and at the end; if the file exists, the
        run resumes from it, and a finished run returns its result without
        evaluating anything.  A resumed run gives the result of an
        uninterrupted one.  A file of another run (other objective name,
        bounds, method, seed, population, budget, ...) is refused with a
        :class:`~island_aoa.CheckpointError`, as is a malformed one.  With
        ``seed=None`` the saved seed is used.  Every backend of the package
        can be checkpointed (``workers=1``, a map-like callable, worker
        processes, an ``IslandPool``, Dask), with the same result.  The
        objective is identified by its name and its fingerprint (its code,
        constants, defaults, closure values and ``args``; see
        :mod:`island_aoa.fingerprint`), so two lambdas do not share a file.
        A finished run's file is returned from, never written again.
    checkpoint_key : str, optional
        Names the objective for checkpoints, in place of its fingerprint:
        for an objective that cannot be fingerprinted (a warning says so),
        or to resume with an objective whose code changed but that you know
        to be the same function.
    polish : bool
        False (the default, the paper's algorithm): the result is the best
        member found.  True: then L-BFGS-B (``scipy.optimize.minimize``)
        from the best point, inside the bounds, within what is left of
        ``maxfev``; its evaluations are counted in ``nfev``, the message says
        what it did, and ``x``/``fun`` are the best point it evaluated when
        that is better (``nit``, ``status``, ``history`` and ``population``
        are the run's).

    Returns
    -------
    OptimizeResult
        ``x``, ``fun`` (the value at ``x``), ``nfev``, ``nit``, ``history``
        (the best-so-far value after each iteration, length ``nit``),
        ``population`` and ``population_energies`` (every member of every
        island, ``(pop_size, d)`` and ``(pop_size,)``, islands in order and
        each island's best first), ``status``, ``success`` and ``message``.
        ``success`` is True only when a stated criterion fired: status 0,
        the population's spread is within ``tol``/``atol`` before the
        schedule's end (at ``nit == maxiter`` the schedules shrink the step
        to nothing and the population collapses, so the spread test is not
        read there: that is status 1), or 4, ``f_target`` reached.  It is
        False for 1 ``maxiter``, 2 ``maxfev``, 3 ``maxtime``, 5 the callback
        stopped the run and 6 no finite value was found.

    Notes
    -----
    **Centre bias.** AOA's exploration multiplies the best point by a factor
    (eq. 3), and its step scale ``(upper - lower) * mu + lower`` is nearly 0
    on a box symmetric about the origin, so the candidates are drawn to the
    origin of the coordinates: AOA and APAOA excel when the optimum is at
    the centre of such a box and fail when it is not.  In the centre-bias
    check of docs/results.md (F1, F5, F9, F10 and F11 at 30D, the optimum
    moved off the centre, 15 runs a side), the shifted runs are
    significantly worse than the unshifted ones on all five functions for
    AOA and APAOA, on four for the package's PSO and on none for GA and
    ACO_R (tests/test_reproduce_tables.py checks these counts against
    docs/results.json).  On a 10-D sphere centred at 2.5 in [-5, 5], APAOA
    ends above f = 1 on each of seeds 0-4, ACO_R below 1e-6 on each, and
    PSO below 1e-6 on four of them (examples below).  For a problem whose
    optimum may be anywhere use ``method="aco"`` or ``"ga"``, or move the
    expected optimum to the origin.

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

    With ``f_target``, ``tol``/``atol``, ``maxtime``, ``progress`` or
    ``callback_every="iteration"`` the islands are advanced one iteration at
    a time (the coordinator decides from their reports after each one), so
    islands in other processes or on a cluster exchange one message per
    iteration instead of per epoch.

    Examples
    --------
    >>> import island_aoa
    >>> res = island_aoa.minimize(island_aoa.get_benchmark("F1", dim=10), maxiter=200, seed=1)
    >>> res.nfev, res.nit, res.fun < 1e-3, res.status
    (8040, 200, True, 1)
    >>> res = island_aoa.minimize(island_aoa.get_benchmark("F1", dim=10), f_target=1e-8, seed=1)
    >>> res.success, res.fun <= 1e-8, res.nfev == 40 * (res.nit + 1)
    (True, True, True)

    The centre bias: the optimum at 2.5 instead of the origin, seeds 0-4.

    >>> shifted = lambda X: ((X - 2.5) ** 2).sum(axis=0)  # scipy's layout, one point per column
    >>> def final(method, seed):
    ...     return island_aoa.minimize(shifted, [(-5, 5)] * 10, vectorized=True, method=method, seed=seed).fun
    >>> [bool(final("apaoa", s) > 1) for s in range(5)]
    [True, True, True, True, True]
    >>> [bool(final("aco", s) < 1e-6) for s in range(5)]
    [True, True, True, True, True]
    >>> [bool(final("pso", s) < 1e-6) for s in range(5)]
    [True, True, True, False, True]
    """
    settings = RunSettings.from_options(options, "minimize")
    with IslandOptimizer.from_settings(fun, bounds, settings) as optimizer:
        return optimizer.run()
