"""Run every island in the calling process, as one stacked array."""

from __future__ import annotations

import numpy as np

from ..island import IslandReport, IslandStack, Migrants, advance_stack, init_stack, island_reports
from .base import Backend, RunSpec

__all__ = ["SerialBackend"]


class SerialBackend(Backend):
    """All islands in one :class:`~island_aoa.island.IslandStack` in this process.

    One numpy call advances every island at once, each still drawing from its
    own generator, so the results are bit-identical to one process per island.
    """

    def __init__(self) -> None:
        self.stack: IslandStack | None = None

    def start(self, spec: RunSpec) -> list[IslandReport]:
        self.problem, self.strategy, self.migrants = spec.problem, spec.strategy, spec.report_size
        ids = range(spec.islands)
        self.stack = init_stack(
            spec.problem, spec.strategy, ids, spec.seeds, spec.island_size, spec.maxiter, spec.initial
        )
        return island_reports(self.stack, np.empty((spec.islands, 0)), spec.report_size)

    def advance(self, iterations: int, immigrants: dict[int, list[Migrants]]) -> list[IslandReport]:
        if self.stack is None:
            raise RuntimeError("advance() called before start()")
        return advance_stack(self.stack, self.problem, self.strategy, iterations, immigrants, self.migrants)
