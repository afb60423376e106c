"""Run every island in the calling process, as one stacked array.

The islands' objective values come from the problem itself or, with a
map-like ``workers`` callable, from ``workers(fun, points)``; the islands'
arithmetic always stays here, so both give bit-identical results.  The same
object offers the ask/tell primitives that :class:`~island_aoa.IslandOptimizer`
exposes.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import numpy as np

from ..evaluation import LocalValues, MapValues, ValueSource, evaluate
from ..island import (
    IslandReport,
    IslandStack,
    Strategy,
    advance_stack,
    apply_immigrants,
    init_stack,
    island_reports,
    split_stack,
    stack_islands,
    start_stack,
    tell_stack,
)
from ..migration import Immigrants
from ..problem import Problem
from .base import Backend, RunSpec

__all__ = ["SerialBackend", "join_state"]


def join_state(state: tuple[IslandStack, ...] | list[IslandStack], islands: int) -> IslandStack:
    """One stack (a copy) from ``state``, checked to hold islands ``0 .. islands - 1`` in order."""
    stack = copy.deepcopy(stack_islands(list(state)))
    if stack.ids != tuple(range(islands)):
        raise ValueError(
            f"the state to resume holds islands {stack.ids}; expected 0 .. {islands - 1} in order"
        )
    return stack


class SerialBackend(Backend):
    """All islands in one :class:`~island_aoa.island.IslandStack` in this process.

    One numpy call advances every island at once, each still drawing from its
    own generator, so the results are bit-identical to one process per island.

    Parameters
    ----------
    source : ValueSource, optional
        Where objective values come from (see :mod:`island_aoa.evaluation`):
        by default the problem called here, island by island
        (:class:`~island_aoa.evaluation.LocalValues`); a
        :class:`~island_aoa.evaluation.MapValues` for a map-like ``workers``.
    """

    def __init__(self, source: ValueSource | None = None) -> None:
        self.stack: IslandStack | None = None
        self.source = source
        self._initial = False  # the drawn initial population awaits its values (ask/tell)

    # -- the Backend interface -------------------------------------------------

    def start(self, spec: RunSpec) -> list[IslandReport]:
        """Create (or resume) every island of ``spec`` in this process and evaluate the initial population."""
        self.prepare(spec)
        if self._initial:
            return self.tell(self.ask(), self._values)
        return self.reports()

    def advance(self, iterations: int, immigrants: dict[int, list[Immigrants]]) -> list[IslandReport]:
        """Apply ``immigrants``, then run every island ``iterations`` iterations; reports in island order."""
        if self.stack is None or self._initial:
            raise RuntimeError("advance() called before start()")
        incoming: dict[int, Sequence[Immigrants]] = dict(immigrants)
        return advance_stack(
            self.stack, self.problem, self.strategy, iterations, incoming, self.report_size, self._values
        )

    def snapshot(self) -> list[IslandStack]:
        """Copies of the islands' states, one single-island stack each, in island order."""
        if self.stack is None or self._initial:
            raise RuntimeError("snapshot() called before the initial population was evaluated")
        return split_stack(copy.deepcopy(self.stack))

    def close(self) -> None:
        """Close the source of values if it holds anything (the worker processes of a PoolValues)."""
        close = getattr(self.source, "close", None)
        if close is not None:
            close()

    # -- ask/tell primitives ---------------------------------------------------

    def _set_spec(self, spec: RunSpec) -> None:
        self.problem: Problem = spec.problem
        self.strategy: Strategy = spec.strategy
        self.report_size = spec.report_size
        self._values: ValueSource = LocalValues(spec.problem) if self.source is None else self.source

    def prepare(self, spec: RunSpec) -> None:
        """Host the islands of ``spec`` without evaluating anything: resumed, or drawn and awaiting values."""
        self._set_spec(spec)
        if spec.state is not None:
            self.stack = join_state(spec.state, spec.islands)
            self._initial = False
            return
        self.stack = init_stack(
            spec.problem,
            spec.strategy,
            range(spec.islands),
            spec.seeds,
            spec.island_size,
            spec.maxiter,
            spec.initial,
            evaluated=False,
        )
        self._initial = True

    @property
    def awaiting_initial(self) -> bool:
        """Whether the next :meth:`ask` returns the initial population."""
        return self._initial

    def receive(self, immigrants: dict[int, list[Immigrants]]) -> None:
        """Apply incoming migrants (each island's in order), as ``advance`` does first."""
        if immigrants:
            assert self.stack is not None
            incoming: dict[int, Sequence[Immigrants]] = dict(immigrants)
            apply_immigrants(self.stack, self.strategy, incoming)

    def ask(self) -> np.ndarray:
        """The points to evaluate next, ``(islands, m, d)``: the initial population, then candidates."""
        if self.stack is None:
            raise RuntimeError("ask() called before the islands exist")
        if self._initial:
            return self.stack.population.copy()
        return self.strategy.ask(self.stack, self.stack.iteration + 1)

    def tell(self, X: np.ndarray, source: ValueSource) -> list[IslandReport]:
        """Evaluate what :meth:`ask` returned, ``X``, with ``source`` and complete the step.

        The values go through :func:`~island_aoa.evaluation.evaluate`
        (counted, NaN as +inf); returns the islands' reports (history of
        length 1 after an iteration, 0 after the initial population).
        """
        stack = self.stack
        assert stack is not None
        fitness = evaluate(stack, X, source)
        if self._initial:
            start_stack(stack, self.strategy, fitness)
            self._initial = False
            return self.reports()
        tell_stack(stack, self.strategy, X, fitness)
        return island_reports(stack, stack.best_ever_f[:, None].copy(), self.report_size)

    def reports(self) -> list[IslandReport]:
        """The islands' reports as of now (empty histories)."""
        assert self.stack is not None
        return island_reports(self.stack, np.empty((len(self.stack.ids), 0)), self.report_size)


def __getattr__(name: str) -> object:
    if name == "MapEvaluator":  # its name until the evaluation contract got a module of its own
        import warnings

        warnings.warn(
            "island_aoa.backends.serial.MapEvaluator is island_aoa.evaluation.MapValues now",
            DeprecationWarning,
            stacklevel=2,
        )
        return MapValues
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
