"""Drive synchronous epochs of islands over a backend, and migrate between them.

The coordinator is plain code: it sees islands only through the backend
interface and their :class:`~island_aoa.island.IslandReport`, so the same
loop runs islands in this process, in OS processes or on a cluster.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.optimize import OptimizeResult

from .backends.base import Backend, RunSpec
from .island import IslandReport, Strategy
from .migration import MigrationPolicy
from .problem import Problem

__all__ = ["epoch_lengths", "run_islands"]

MESSAGE_MAXITER = "Maximum number of iterations has been reached."
MESSAGE_CALLBACK = "The callback requested a stop."
MESSAGE_NO_FINITE = "No finite objective value was found."


def epoch_lengths(maxiter: int, interval: int) -> list[int]:
    """Iterations in each epoch: ``interval`` each, the last one shorter if need be."""
    full, rest = divmod(maxiter, interval)
    return [interval] * full + ([rest] if rest else [])


def _result(reports: list[IslandReport], history: list[np.ndarray], nit: int) -> OptimizeResult:
    home = int(np.argmin([r.best_f[0] for r in reports]))
    best = reports[home]
    hist = (
        np.minimum.reduce([np.concatenate(h) if h else np.empty(0) for h in history]) if nit else np.empty(0)
    )
    return OptimizeResult(
        x=best.best_x[0].copy(),
        fun=float(best.best_f[0]),
        nfev=int(sum(r.nfev for r in reports)),
        nit=nit,
        history=hist,
    )


def run_islands(
    problem: Problem,
    strategy: Strategy,
    backend: Backend,
    *,
    islands: int,
    island_size: int,
    maxiter: int,
    policy: MigrationPolicy,
    seed: np.random.SeedSequence,
    callback: Callable[[OptimizeResult], object] | None = None,
    initial: np.ndarray | None = None,
) -> OptimizeResult:
    """Run ``islands`` islands for ``maxiter`` iterations with migration every epoch.

    ``seed`` is split into one stream for the coordinator (migration draws)
    and one per island, so the result depends only on the seed and the
    settings, never on where the islands ran.
    """
    coordinator_seed, *island_seeds = seed.spawn(islands + 1)
    rng = np.random.default_rng(coordinator_seed)
    reports = backend.start(
        RunSpec(problem, strategy, tuple(island_seeds), island_size, maxiter, policy.migrants, initial)
    )
    history: list[list[np.ndarray]] = [[] for _ in range(islands)]
    immigrants: dict = {}
    nit = 0
    stopped = False
    for length in epoch_lengths(maxiter, policy.interval):
        reports = backend.advance(length, immigrants)
        nit += length
        for r in reports:
            history[r.island].append(r.history)
        if callback is not None:
            try:
                stopped = bool(callback(_result(reports, history, nit)))
            except StopIteration:
                stopped = True
            if stopped:
                break
        immigrants = policy.plan(nit, reports, rng) if nit < maxiter else {}
    result = _result(reports, history, nit)
    finite = result.fun < np.inf  # +inf means every value was NaN or +inf
    result.success = bool(finite)
    if not finite:
        result.message = MESSAGE_NO_FINITE
    else:
        result.message = MESSAGE_CALLBACK if stopped else MESSAGE_MAXITER
    return result
