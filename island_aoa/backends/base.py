"""The interface every backend offers the coordinator.

A backend decides only *where* islands run.  It hosts the islands, advances
them in synchronous epochs, and returns per island only what migration needs
(an :class:`~island_aoa.island.IslandReport`), never whole populations.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..island import IslandReport, IslandStack, Strategy
from ..migration import Immigrants
from ..problem import Problem

__all__ = ["Backend", "PoolStartError", "RunSpec", "WorkerDied", "WorkerError"]


class WorkerDied(RuntimeError):
    """A worker process ended while it hosted islands (os._exit, a crash, a signal).

    ``islands`` are the islands it hosted (``island`` the first), ``exitcode``
    its exit code (negative: the signal) and ``pid`` its process id.
    """

    def __init__(
        self, message: str, islands: Iterable[int] = (), exitcode: int | None = None, pid: int | None = None
    ) -> None:
        super().__init__(message)
        self.islands = tuple(islands)
        self.island = self.islands[0] if self.islands else None
        self.exitcode, self.pid = exitcode, pid


class PoolStartError(WorkerDied):
    """The worker processes could not be started (the fork server died, or a worker failed to start)."""


class WorkerError(RuntimeError):
    """An exception from a worker that could not be re-raised here as its own class.

    ``exc_type`` is its qualified name, ``island`` the island that raised it
    (or None) and ``remote_traceback`` the worker's traceback.
    """

    def __init__(
        self, message: str, exc_type: str = "", island: int | None = None, remote_traceback: str = ""
    ) -> None:
        super().__init__(message)
        self.exc_type, self.island, self.remote_traceback = exc_type, island, remote_traceback


@dataclass(frozen=True)
class RunSpec:
    """Everything a backend needs to host the islands of one run.

    Attributes
    ----------
    problem, strategy
        What is minimised, and the step that every island takes.
    seeds : tuple of SeedSequence
        One per island: island ``i`` draws every random number from ``seeds[i]``.
    island_size : int
        Members per island.
    maxiter : int
        The run's iteration budget, which the strategies' schedules (MOA, MOP) need.
    report_size : int
        How many of its best members each island reports after an epoch (the
        number of migrants a local exchange moves).
    initial : ndarray of shape (islands, island_size, d), optional
        Members to start from: a row of finite numbers replaces that member's
        random draw; a row of NaN keeps it.  Every island draws its random
        population either way, so its stream does not depend on ``initial``.
    state : tuple of IslandStack, optional
        Islands to resume instead of creating them (``seeds`` and ``initial``
        are then ignored): one single-island stack per island, in island
        order, as :meth:`Backend.snapshot` returns them.  A backend that
        cannot resume raises :class:`NotImplementedError` from
        :meth:`Backend.start`.
    """

    problem: Problem
    strategy: Strategy
    seeds: tuple[np.random.SeedSequence, ...]
    island_size: int
    maxiter: int
    report_size: int = 1
    initial: np.ndarray | None = None
    state: tuple[IslandStack, ...] | None = None

    @property
    def islands(self) -> int:
        """Number of islands."""
        return len(self.seeds)

    def initial_of(self, ids: tuple[int, ...] | list[int] | range) -> np.ndarray | None:
        """The ``initial`` rows of islands ``ids`` (``None`` when the run has none)."""
        return None if self.initial is None else self.initial[list(ids)]


class Backend(ABC):
    """Hosts islands and advances them; a context manager that always cleans up."""

    @abstractmethod
    def start(self, spec: RunSpec) -> list[IslandReport]:
        """Create island ``i`` from ``spec.seeds[i]`` and evaluate its initial population.

        Returns the islands' reports (with an empty history), in island order.
        """

    @abstractmethod
    def advance(self, iterations: int, immigrants: dict[int, list[Immigrants]]) -> list[IslandReport]:
        """Apply ``immigrants``, run every island ``iterations`` iterations; reports in island order."""

    def snapshot(self) -> list[IslandStack]:
        """Copies of every island's state, one single-island stack each, in island order (what ``RunSpec.state`` resumes).

        Called between epochs only.  Backends that cannot return their islands
        raise NotImplementedError, and checkpointing is refused before a run.
        """
        raise NotImplementedError(
            f"{type(self).__name__} cannot return its islands' state (Backend.snapshot), so a run on it "
            "cannot be checkpointed or resumed; use workers=1 or a map-like workers callable"
        )

    @classmethod
    def can_snapshot(cls) -> bool:
        """Whether this backend implements :meth:`snapshot` and resuming from ``RunSpec.state``."""
        return cls.snapshot is not Backend.snapshot

    def close(self) -> None:  # noqa: B027 (optional hook: most backends hold nothing)
        """Release whatever the backend holds (processes, connections)."""

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()
