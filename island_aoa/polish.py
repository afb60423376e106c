"""The optional polish after a run: L-BFGS-B from the best point, inside the bounds, within the budget.

As ``scipy.optimize.differential_evolution(polish=True)`` does, the best point
is refined by ``scipy.optimize.minimize(method="L-BFGS-B")`` with the run's
bounds (an equal pair holds its coordinate fixed there too).  Every evaluation
it makes is counted; with ``maxfev`` it stops at the budget, which is never
exceeded.  The result takes the best point the polish evaluated when it is
better than the run's, so ``fun`` is always the value at ``x``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .problem import Problem

__all__ = ["Polished", "polish"]


class _OutOfBudget(Exception):
    """Raised inside the polish's objective when the evaluation budget is spent."""


@dataclass(frozen=True)
class Polished:
    """What the polish found: the point and value it ends with, and its evaluations."""

    x: np.ndarray
    fun: float
    nfev: int
    improved: bool
    note: str


def polish(problem: Problem, x0: np.ndarray, f0: float, budget: int | None = None) -> Polished:
    """L-BFGS-B from ``x0`` (value ``f0``) within ``problem``'s bounds, at most ``budget`` evaluations.

    Examples
    --------
    >>> from island_aoa import get_benchmark
    >>> p = polish(get_benchmark("F1", dim=2), np.array([0.5, -0.25]), 0.3125)
    >>> bool(p.improved), p.fun < 1e-12
    (True, True)
    """
    from scipy.optimize import Bounds, minimize  # scipy.optimize costs ~0.7 s to import

    if budget is not None and budget <= 0:
        return Polished(x0, f0, 0, False, "Not polished: no evaluation was left within maxfev.")
    lower, upper = problem.bounds
    best = _Best(np.array(x0, dtype=float), float(f0))

    def value(x: np.ndarray) -> float:
        if budget is not None and best.nfev >= budget:
            raise _OutOfBudget
        point = np.clip(np.asarray(x, dtype=float), lower, upper)  # L-BFGS-B's finite steps stay inside
        f = float(problem.evaluate(point[None, :])[0])
        best.nfev += 1
        if f < best.f:
            best.x, best.f = point, f
        return f if f == f else np.inf  # NaN ranks worst, as everywhere else

    options = {} if budget is None else {"maxfun": budget}
    try:
        minimize(value, best.x.copy(), method="L-BFGS-B", bounds=Bounds(lower, upper), options=options)
        stopped = ""
    except _OutOfBudget:
        stopped = ", stopped by maxfev"
    improved = best.f < f0
    change = f"f {f0:.6g} -> {best.f:.6g}" if improved else f"no better point than f = {f0:.6g}"
    note = f"Polished with L-BFGS-B ({best.nfev} evaluations{stopped}): {change}."
    return Polished(best.x, best.f, best.nfev, improved, note)


@dataclass
class _Best:
    """The best point the polish has evaluated, and how many it has."""

    x: np.ndarray
    f: float
    nfev: int = 0
