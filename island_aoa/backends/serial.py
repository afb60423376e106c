"""Run every island in the calling process, as one stacked array."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..island import IslandReport, IslandStack, Migrants, Strategy, advance_stack, init_stack, island_reports
from ..problem import Problem
from .base import Backend

__all__ = ["SerialBackend"]


class SerialBackend(Backend):
    """All islands in one :class:`~island_aoa.island.IslandStack` in this process.

    One numpy call advances every island at once, each still drawing from its
    own generator, so the results are bit-identical to one process per island.
    """

    def __init__(self) -> None:
        self.stack: IslandStack | None = None

    def start(
        self,
        problem: Problem,
        strategy: Strategy,
        seeds: Sequence[np.random.SeedSequence],
        island_size: int,
        maxiter: int,
        migrants: int,
    ) -> list[IslandReport]:
        self.problem, self.strategy, self.migrants = problem, strategy, migrants
        self.stack = init_stack(problem, strategy, range(len(seeds)), seeds, island_size, maxiter)
        return island_reports(self.stack, np.empty((len(seeds), 0)), migrants)

    def advance(self, iterations: int, immigrants: dict[int, list[Migrants]]) -> list[IslandReport]:
        if self.stack is None:
            raise RuntimeError("advance() called before start()")
        return advance_stack(self.stack, self.problem, self.strategy, iterations, immigrants, self.migrants)
