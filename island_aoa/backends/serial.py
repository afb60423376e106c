"""Run every island in the calling process, as one stacked array.

The islands' objective values come from the problem itself or, with a
map-like ``workers`` callable, from ``workers(fun, points)``; the islands'
arithmetic always stays here, so both give bit-identical results.  The same
object offers the ask/tell primitives that :class:`~island_aoa.IslandOptimizer`
exposes.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..island import (
    IslandReport,
    IslandStack,
    Migrants,
    Strategy,
    advance_stack,
    apply_migrants,
    draw_stack,
    evaluate_islands,
    island_reports,
    split_stack,
    stack_islands,
    start_stack,
    tell_stack,
)
from ..problem import Problem, _ScalarAdapter, real_values, scalar_value
from .base import Backend, RunSpec

__all__ = ["MapEvaluator", "SerialBackend", "join_state"]


def join_state(state: tuple[IslandStack, ...] | list[IslandStack], islands: int) -> IslandStack:
    """One stack (a copy) from ``state``, checked to hold islands ``0 .. islands - 1`` in order."""
    stack = copy.deepcopy(stack_islands(list(state)))
    if stack.ids != tuple(range(islands)):
        raise ValueError(
            f"the state to resume holds islands {stack.ids}; expected 0 .. {islands - 1} in order"
        )
    return stack


class _RawPoint:
    """A scalar objective at one point, its value returned unchecked (checked by the caller)."""

    def __init__(self, adapter: _ScalarAdapter):
        self.fun, self.args = adapter.fun, adapter.args

    def __call__(self, x: np.ndarray) -> Any:
        return self.fun(x, *self.args)


class MapEvaluator:
    """Evaluate the islands' points through a map-like callable, ``workers(fun, iterable)``.

    A scalar objective is mapped point by point over every island's points at
    once (island-major), so the parallelism is not bounded by the island
    count; a vectorised objective or a :class:`~island_aoa.Problem` is mapped
    island block by island block, each block evaluated exactly as in this
    process.  A noisy problem draws its noise from each island's generator,
    which lives here: it is evaluated in this process, not through
    ``workers``.  Values are checked here, so a bad one names its island.
    """

    def __init__(self, workers: Callable[..., Any], problem: Problem):
        self.workers = workers
        self.problem = problem

    def __call__(self, X: np.ndarray, stack: IslandStack) -> np.ndarray:
        """Values ``(I, m)`` of the islands' points ``X`` ``(I, m, d)`` (NaN as +inf), counted in ``stack.nfev``."""
        problem = self.problem
        if problem.noisy:
            return evaluate_islands(problem, X, stack)
        islands, m, d = X.shape
        out = np.empty((islands, m))
        if isinstance(problem.function, _ScalarAdapter):
            values = list(self.workers(_RawPoint(problem.function), list(X.reshape(-1, d))))
            if len(values) != islands * m:
                raise RuntimeError(f"workers returned {len(values)} values for {islands * m} points")
            for k, value in enumerate(values):
                try:
                    out.flat[k] = scalar_value(value, problem.name)
                except TypeError as exc:
                    island, row = divmod(k, m)
                    raise TypeError(f"{exc} (island {stack.ids[island]}, point {row})") from None
        else:
            blocks = list(self.workers(problem.function, list(X)))
            for i, value in enumerate(blocks):
                try:
                    f = real_values(value, f"the objective {problem.name!r}")
                except TypeError as exc:
                    raise TypeError(f"{exc} (island {stack.ids[i]})") from None
                if f.shape != (m,):
                    raise ValueError(
                        f"the objective {problem.name!r} returned shape {f.shape} for {m} points "
                        f"(island {stack.ids[i]}); expected ({m},)"
                    )
                out[i] = f
        stack.nfev += m
        return np.where(np.isnan(out), np.inf, out)


class SerialBackend(Backend):
    """All islands in one :class:`~island_aoa.island.IslandStack` in this process.

    One numpy call advances every island at once, each still drawing from its
    own generator, so the results are bit-identical to one process per island.

    Parameters
    ----------
    evaluate : MapEvaluator, optional
        Where objective values come from; by default the problem is called
        here, island by island.
    """

    def __init__(self, evaluate: MapEvaluator | None = None) -> None:
        self.stack: IslandStack | None = None
        self.evaluate = evaluate
        self._initial = False  # the drawn initial population awaits its values (ask/tell)

    # -- the Backend interface -------------------------------------------------

    def start(self, spec: RunSpec) -> list[IslandReport]:
        """Create (or resume) every island of ``spec`` in this process and evaluate the initial population."""
        self.prepare(spec)
        if self._initial:
            return self.tell(self._evaluate(self.ask()))
        return self.reports()

    def advance(self, iterations: int, immigrants: dict[int, list[Migrants]]) -> list[IslandReport]:
        """Apply ``immigrants``, then run every island ``iterations`` iterations; reports in island order."""
        if self.stack is None or self._initial:
            raise RuntimeError("advance() called before start()")
        incoming: dict[int, Sequence[Migrants]] = dict(immigrants)
        return advance_stack(
            self.stack, self.problem, self.strategy, iterations, incoming, self.migrants, self.evaluate
        )

    def snapshot(self) -> list[IslandStack]:
        """Copies of the islands' states, one single-island stack each, in island order."""
        if self.stack is None or self._initial:
            raise RuntimeError("snapshot() called before the initial population was evaluated")
        return split_stack(copy.deepcopy(self.stack))

    # -- ask/tell primitives ---------------------------------------------------

    def _set_spec(self, spec: RunSpec) -> None:
        self.problem: Problem = spec.problem
        self.strategy: Strategy = spec.strategy
        self.migrants = spec.report_size

    def prepare(self, spec: RunSpec) -> None:
        """Host the islands of ``spec`` without evaluating anything: resumed, or drawn and awaiting values."""
        self._set_spec(spec)
        if spec.state is not None:
            self.stack = join_state(spec.state, spec.islands)
            self._initial = False
            return
        self.stack = draw_stack(
            spec.problem, range(spec.islands), spec.seeds, spec.island_size, spec.maxiter, spec.initial
        )
        self._initial = True

    @property
    def awaiting_initial(self) -> bool:
        """Whether the next :meth:`ask` returns the initial population."""
        return self._initial

    def receive(self, immigrants: dict[int, list[Migrants]]) -> None:
        """Apply incoming migrants (each island's in order), as ``advance`` does first."""
        if immigrants:
            assert self.stack is not None
            incoming: dict[int, Sequence[Migrants]] = dict(immigrants)
            apply_migrants(self.stack, self.strategy, incoming)

    def ask(self) -> np.ndarray:
        """The points to evaluate next, ``(islands, m, d)``: the initial population, then candidates."""
        if self.stack is None:
            raise RuntimeError("ask() called before the islands exist")
        if self._initial:
            return self.stack.population.copy()
        return self.strategy.ask(self.stack, self.stack.iteration + 1)

    def _evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        assert self.stack is not None
        if self.evaluate is None:
            return X, evaluate_islands(self.problem, X, self.stack)
        return X, self.evaluate(X, self.stack)

    def tell(self, evaluated: tuple[np.ndarray, np.ndarray]) -> list[IslandReport]:
        """Take the values ``(X, f)`` of what :meth:`ask` returned (``f`` counted, NaN as +inf).

        Returns the islands' reports (history of length 1 after an
        iteration, 0 after the initial population).
        """
        was_initial = self._initial
        self._tell(evaluated)
        assert self.stack is not None
        history = (
            np.empty((len(self.stack.ids), 0)) if was_initial else self.stack.best_ever_f[:, None].copy()
        )
        return island_reports(self.stack, history, self.migrants)

    def _tell(self, evaluated: tuple[np.ndarray, np.ndarray]) -> None:
        stack = self.stack
        assert stack is not None
        X, f = evaluated
        if self._initial:
            start_stack(stack, self.strategy, f)
            self._initial = False
            return
        tell_stack(stack, self.strategy, X, f)

    def reports(self) -> list[IslandReport]:
        """The islands' reports as of now (empty histories)."""
        assert self.stack is not None
        return island_reports(self.stack, np.empty((len(self.stack.ids), 0)), self.migrants)
