"""Drive synchronous epochs of islands over a backend, migrate, and decide when to stop.

The coordinator is plain code: it sees islands only through their
:class:`~island_aoa.island.IslandReport`, so the same loop runs islands in
this process, in OS processes or on a cluster.  Every stopping rule is
decided from the reports alone, one iteration at a time when a rule needs
it, so the iteration at which a run stops, and its result, do not depend on
where the islands ran.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .island import IslandReport
from .migration import Immigrants, MigrationPolicy

if TYPE_CHECKING:
    from scipy.optimize import OptimizeResult

__all__ = ["MESSAGES", "STATUS", "Coordinator", "CoordinatorState", "StoppingRules", "epoch_lengths"]

#: ``result.status`` codes; ``success`` is True for 0, 4 and 5 only
STATUS = {
    "tol": 0,
    "maxiter": 1,
    "maxfev": 2,
    "maxtime": 3,
    "f_target": 4,
    "callback": 5,
    "no_finite": 6,
}
MESSAGES = {
    0: "The population's spread of objective values is within atol + tol * |mean| (converged).",
    1: "Maximum number of iterations has been reached.",
    2: "Maximum number of function evaluations has been reached.",
    3: "The time limit (maxtime) has been reached.",
    4: "The best value has reached f_target.",
    5: "callback function requested stop early",
    6: "No finite objective value was found.",
}
#: the statuses of a run whose stated criterion fired: the spread test (before the schedule's
#: end) or f_target; a budget running out, a callback's stop or no finite value is not a success
SUCCESS = frozenset({0, 4})
#: the ``tol`` of scipy's convergence value when the run has none (scipy's default)
SCIPY_TOL = 0.01
_EPS = float(np.finfo(float).eps)


def epoch_lengths(maxiter: int, interval: int) -> list[int]:
    """Iterations in each epoch: ``interval`` each, the last one shorter if need be."""
    full, rest = divmod(maxiter, interval)
    return [interval] * full + ([rest] if rest else [])


@dataclass(frozen=True)
class StoppingRules:
    """When a run stops (checked after every iteration, from the islands' reports).

    Attributes
    ----------
    maxiter : int
        Iterations at most; also the length of the strategies' schedules.
    maxfev : int, optional
        Evaluations at most, the initial population included.  Every
        iteration evaluates the whole population, so the run stops after the
        last whole iteration that fits: ``nfev <= maxfev`` always.
    maxtime : float, optional
        Seconds; checked after every iteration, so a run overruns it by at
        most one iteration (plus the initial population).
    f_target : float, optional
        Stop once the best value is at or below it.
    tol, atol : float, optional
        scipy's population-spread test over every member of every island:
        ``std(f) <= atol + tol * |mean(f)|`` (an absent one counts as 0).
    """

    maxiter: int
    maxfev: int | None = None
    maxtime: float | None = None
    f_target: float | None = None
    tol: float | None = None
    atol: float | None = None

    @property
    def spread(self) -> bool:
        """Whether the population-spread test is on (it needs every member's value)."""
        return self.tol is not None or self.atol is not None

    @property
    def per_iteration(self) -> bool:
        """Whether a rule must be checked after every iteration, not only at epoch ends."""
        return self.spread or self.f_target is not None or self.maxtime is not None

    def cap(self, pop_size: int) -> tuple[int, int]:
        """The last iteration the run may reach, and the status if it gets there."""
        if self.maxfev is not None:
            by_fev = self.maxfev // pop_size - 1
            if by_fev < self.maxiter:
                return by_fev, STATUS["maxfev"]
        return self.maxiter, STATUS["maxiter"]


@dataclass(frozen=True)
class CoordinatorState:
    """What a :class:`Coordinator` needs to continue a run: its iteration, status, history and generator."""

    nit: int
    status: int | None
    history: np.ndarray  # (nit,): the best-so-far value after each iteration
    rng: np.random.Generator


class Coordinator:
    """The run's own state: iteration count, history, migration draws and the stopping decision.

    The caller feeds it the islands' reports (:meth:`begin` after the initial
    population, :meth:`observe` after every step) and sends the immigrants it
    returns to the islands before their next step.

    Parameters
    ----------
    pop_size : int
        Members over all islands (evaluations per iteration).
    policy : MigrationPolicy
        When and what migrates.
    rules : StoppingRules
        When to stop.
    rng : numpy.random.Generator
        The coordinator's own stream (migration draws only).
    callback : callable, optional
        Called with the intermediate result (:meth:`intermediate`; wrap a
        user's callback with :func:`~island_aoa.settings.scipy_callback`);
        a true return value or StopIteration stops the run.
    callback_every : {"epoch", "iteration"}
        When the callback runs: after every epoch (and at the last
        iteration), or after every iteration.
    fine : bool
        Step one iteration at a time (a rule or the callback needs it).
    """

    def __init__(
        self,
        *,
        pop_size: int,
        policy: MigrationPolicy,
        rules: StoppingRules,
        rng: np.random.Generator,
        callback: Callable[[Any], object] | None = None,
        callback_every: str = "epoch",
        fine: bool = False,
    ) -> None:
        self.pop_size = pop_size
        self.policy = policy
        self.rules = rules
        self.rng = rng
        self.callback = callback
        self.callback_every = callback_every
        self.fine = fine or rules.per_iteration or callback_every == "iteration"
        self.cap, self.cap_status = rules.cap(pop_size)
        self.nit = 0
        self.history: list[np.ndarray] = []
        self.reports: list[IslandReport] = []
        self.status: int | None = None
        self.started = time.monotonic()

    @property
    def done(self) -> bool:
        """Whether a stopping rule (or the callback) has ended the run."""
        return self.status is not None

    def state(self) -> CoordinatorState:
        """The run's state as of now (the generator itself, not a copy: save it before drawing again)."""
        return CoordinatorState(self.nit, self.status, self._joined_history(), self.rng)

    def _joined_history(self) -> np.ndarray:
        """A copy of the history as one array.

        The pieces are joined once and kept joined, so a run that asks after
        every iteration (a callback, ``step``) copies its history instead of
        joining more and more pieces each time.
        """
        if not self.history:
            return np.empty(0)
        if len(self.history) > 1:
            self.history[:] = [np.concatenate(self.history)]
        return self.history[0].copy()

    def restore(self, state: CoordinatorState) -> None:
        """Continue from ``state``; ValueError (saying what) if it cannot belong to this run."""
        nit, status, history = state.nit, state.status, state.history
        if isinstance(nit, bool) or not isinstance(nit, int) or not 0 <= nit <= self.rules.maxiter:
            raise ValueError(
                f"the iteration count {nit!r} is not an integer from 0 to maxiter={self.rules.maxiter}"
            )
        if status is not None and status not in MESSAGES:
            raise ValueError(f"the status {status!r} is none of {sorted(MESSAGES)}")
        if history.shape != (nit,) or history.dtype.kind != "f":
            raise ValueError(
                f"the history should have {nit} values (one per iteration); it has shape {history.shape}"
            )
        self.nit, self.status, self.rng = nit, status, state.rng
        self.history = [history.astype(float)] if nit else []

    def begin(self, reports: list[IslandReport]) -> None:
        """Take the reports of the initial (or resumed) population; start the clock."""
        self.reports = reports
        self.started = time.monotonic()
        self._check_nfev()
        if self.status is None:
            self.status = self._decide(False)

    def next_length(self) -> int:
        """How many iterations the islands should run next."""
        if self.fine:
            return 1
        interval = self.policy.interval
        return min(interval - self.nit % interval, self.cap - self.nit)

    def observe(self, reports: list[IslandReport]) -> dict[int, list[Immigrants]]:
        """Take the reports after a step; decide whether to stop; return the immigrants to send."""
        length = len(reports[0].history)
        self.reports = reports
        if length:
            self.history.append(np.minimum.reduce([r.history for r in reports]))
        self.nit += length
        self._check_nfev()
        stopped_by_callback = False
        if self.callback is not None and (
            self.callback_every == "iteration" or self.nit % self.policy.interval == 0 or self.nit >= self.cap
        ):
            try:
                stopped_by_callback = bool(self.callback(self.intermediate()))
            except StopIteration:
                stopped_by_callback = True
        self.status = self._decide(stopped_by_callback)
        if self.status is not None or not self.policy.due(self.nit):
            return {}
        return self.policy.plan(self.nit, reports, self.rng)

    def _decide(self, stopped_by_callback: bool) -> int | None:
        rules, reports = self.rules, self.reports
        best = min(float(r.best_f[0]) for r in reports)
        if rules.f_target is not None and best <= rules.f_target:
            return STATUS["f_target"]
        # the spread test counts before the schedule's end only: at t = maxiter the schedules of AOA
        # (MOP = 0) and the other methods shrink the step to nothing, so the population collapses
        # there whether or not the run has converged
        if rules.spread and self.nit < rules.maxiter:
            f = np.concatenate([r.best_f for r in reports])
            with np.errstate(invalid="ignore", over="ignore"):
                spread, level = np.std(f), abs(np.mean(f))
            if spread <= (rules.atol or 0.0) + (rules.tol or 0.0) * level:
                return STATUS["tol"]
        if stopped_by_callback:
            return STATUS["callback"]
        if self.nit >= self.cap:
            return self.cap_status
        if rules.maxtime is not None and time.monotonic() - self.started >= rules.maxtime:
            return STATUS["maxtime"]
        return None

    def _check_nfev(self) -> None:
        nfev = sum(r.nfev for r in self.reports)
        if nfev != self.pop_size * (self.nit + 1):
            # every strategy of the package evaluates its whole population once per iteration;
            # maxfev and checkpoints rely on it
            raise RuntimeError(
                f"the islands report {nfev} evaluations after {self.nit} iterations; the coordinator "
                f"expects pop_size * (nit + 1) = {self.pop_size * (self.nit + 1)} (a strategy must ask "
                f"one candidate per member per iteration)"
            )
        if self.rules.maxfev is not None and nfev > self.rules.maxfev:  # cannot happen: cap() prevents it
            raise RuntimeError(f"nfev={nfev} exceeds maxfev={self.rules.maxfev}")

    def intermediate(self) -> OptimizeResult:
        """The run so far, as scipy's ``differential_evolution`` passes it to a callback.

        ``x``, ``fun`` (the best member), ``nfev``, ``nit``, ``history``,
        ``population`` and ``population_energies`` (every island's members,
        islands in order, each island's best first), ``convergence``
        (scipy's value: ``tol / (std(f) / (|mean(f)| + eps) + eps)`` over the
        population, 0 when a value is infinite, with scipy's ``tol = 0.01``
        when the run has none), ``message`` ("in progress") and ``success``
        (True).
        """
        from scipy.optimize import OptimizeResult  # scipy.optimize costs ~0.7 s to import

        reports = self.reports
        home = int(np.argmin([r.best_f[0] for r in reports]))
        best = reports[home]
        energies = np.concatenate([r.best_f for r in reports])
        return OptimizeResult(
            x=best.best_x[0].copy(),
            fun=float(best.best_f[0]),
            nfev=int(sum(r.nfev for r in reports)),
            nit=self.nit,
            history=self._joined_history(),
            population=np.concatenate([r.best_x for r in reports]),
            population_energies=energies,
            convergence=self._convergence(energies),
            message="in progress",
            success=True,
        )

    def _convergence(self, energies: np.ndarray) -> float:
        if not np.isfinite(energies).all():
            return 0.0
        tol = SCIPY_TOL if self.rules.tol is None else self.rules.tol
        ratio = float(np.std(energies)) / (abs(float(np.mean(energies))) + _EPS)
        return tol / (ratio + _EPS)

    def result(self) -> OptimizeResult:
        """The result as of now, with ``success``, ``status`` and ``message``."""
        result = self.intermediate()
        status = self.status if self.status is not None else self.cap_status
        if not result.fun < np.inf:  # +inf means every value was NaN or +inf
            status = STATUS["no_finite"]
        result.status = status
        result.success = status in SUCCESS
        result.message = MESSAGES[status]
        return result
