"""The interface every backend offers the coordinator.

A backend decides only *where* islands run.  It hosts the islands, advances
them in synchronous epochs, and returns per island only what migration needs
(an :class:`~island_aoa.island.IslandReport`), never whole populations.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence

import numpy as np

from ..island import IslandReport, Migrants, Strategy
from ..problem import Problem

__all__ = ["Backend"]


class Backend(ABC):
    """Hosts islands and advances them; a context manager that always cleans up."""

    @abstractmethod
    def start(
        self,
        problem: Problem,
        strategy: Strategy,
        seeds: Sequence[np.random.SeedSequence],
        island_size: int,
        maxiter: int,
        migrants: int,
    ) -> list[IslandReport]:
        """Create island ``i`` from ``seeds[i]`` and evaluate its initial population.

        Returns the islands' reports (with an empty history), in island order.
        """

    @abstractmethod
    def advance(self, iterations: int, immigrants: dict[int, list[Migrants]]) -> list[IslandReport]:
        """Apply ``immigrants``, run every island ``iterations`` iterations; reports in island order."""

    def close(self) -> None:  # noqa: B027 (optional hook: most backends hold nothing)
        """Release whatever the backend holds (processes, connections)."""

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
