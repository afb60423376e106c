"""Migration between islands in three small parts, as pagmo splits it; plain code, no processes.

- a :class:`Topology` says who sends to whom at each exchange (a list of
  :class:`Route`);
- a :class:`SelectionPolicy` says which individuals leave the sending island;
- a :class:`ReplacementPolicy` says which members of the receiving island
  they replace (applied where the island lives, when the next step starts).

The paper's (section 3.2) are the defaults.  Every ``interval`` iterations a
**local exchange**: two distinct islands are drawn at random, and the
``migrants`` best of the first replace as many of the worst of the second.
Every ``2 * interval`` iterations a **global exchange** as well: the global
best replaces the worst member of every other island.  At a multiple of
``2 * interval`` (always also a multiple of ``interval``) both happen, the
local exchange first, so every island ends the step holding the global best.

"migrants" has one meaning throughout: how many individuals a local exchange
moves.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np

__all__ = [
    "BestSelection",
    "Immigrants",
    "MigrationPolicy",
    "PaperTopology",
    "ReplacementPolicy",
    "Reported",
    "Route",
    "SelectionPolicy",
    "Topology",
    "WorstReplacement",
    "distinct_pair",
]


class Reported(Protocol):
    """What migration sees of an island: its id and its best members, best first (an IslandReport)."""

    @property
    def island(self) -> int:
        """The island's id."""
        ...

    @property
    def best_x(self) -> np.ndarray:
        """Its best members ``(k, d)``, best first."""
        ...

    @property
    def best_f(self) -> np.ndarray:
        """Their values ``(k,)``."""
        ...


class Route(NamedTuple):
    """``size`` individuals go from the island at index ``source`` to the one at ``target`` (report order)."""

    source: int
    target: int
    size: int


class ReplacementPolicy:
    """Which members of an island incoming individuals replace."""

    def rows(self, fitness: np.ndarray, count: int) -> np.ndarray | slice:
        """The ``count`` rows of an island with values ``fitness`` ``(n,)`` to overwrite, in order.

        An index array, or a slice (one row is ``slice(r, r + 1)``: basic
        indexing writes it five times faster than an index array).
        """
        raise NotImplementedError


@dataclass(frozen=True)
class WorstReplacement(ReplacementPolicy):
    """The paper's: the incoming individuals replace the island's worst members.

    Of equal worst values, the last member goes first (a stable sort of the
    values, reversed).

    >>> WorstReplacement().rows(np.array([3.0, 9.0, 1.0, 9.0]), 2)
    array([3, 1])
    >>> WorstReplacement().rows(np.array([3.0, 9.0, 1.0, 9.0]), 1)
    slice(3, 4, None)
    """

    def rows(self, fitness: np.ndarray, count: int) -> np.ndarray | slice:
        """The ``count`` worst rows, worst first."""
        if count == 1:  # the last of the equal worst, as the reversed stable sort below puts first
            row = fitness.size - 1 - int(fitness[::-1].argmax())
            return slice(row, row + 1)
        return np.argsort(fitness, kind="stable")[::-1][:count]


#: the paper's replacement, shared by every batch that names no other
_WORST = WorstReplacement()


class Immigrants(NamedTuple):
    """Individuals sent to one island, and the rule that picks which of its members they replace.

    An immutable record (a named tuple: several are made at every exchange).
    """

    x: np.ndarray  # (k, d)
    f: np.ndarray  # (k,)
    replacement: ReplacementPolicy = _WORST


class SelectionPolicy:
    """Which individuals leave an island, chosen from its report."""

    def select(self, report: Reported, count: int) -> tuple[np.ndarray, np.ndarray]:
        """``(x, f)`` of the ``count`` individuals that leave the island of ``report``."""
        raise NotImplementedError


@dataclass(frozen=True)
class BestSelection(SelectionPolicy):
    """The paper's: the island's ``count`` best members leave (its report lists them best first)."""

    def select(self, report: Reported, count: int) -> tuple[np.ndarray, np.ndarray]:
        """The ``count`` best members of the island."""
        return report.best_x[:count], report.best_f[:count]


class Topology:
    """Who sends to whom after iteration ``t``."""

    def routes(
        self, t: int, interval: int, migrants: int, reports: Sequence[Reported], rng: np.random.Generator
    ) -> list[Route]:
        """The routes of the exchanges after iteration ``t``, in the order they are applied.

        ``rng`` is the coordinator's own generator; a topology draws from it
        only at exchange iterations.
        """
        raise NotImplementedError


def distinct_pair(rng: np.random.Generator, n: int) -> tuple[int, int]:
    """Two distinct indices of ``range(n)``, in random order: ``rng.choice(n, 2, replace=False)``, drawn faster.

    The same numbers, and the generator left in the same state, as numpy's
    ``Generator.choice(n, size=2, replace=False)``, which draws them by
    Floyd's algorithm (a bounded integer in ``[0, n - 2]``, then one in
    ``[0, n - 1]`` that becomes ``n - 1`` if it repeats the first) and then
    shuffles the two (one bounded integer in ``[0, 1]``); three
    ``Generator.integers`` calls cost half of ``choice``'s argument handling
    (``tests/test_migration.py`` checks the equality for every ``n`` up to 60).

    >>> rng = np.random.default_rng(3)
    >>> distinct_pair(rng, 4) == tuple(np.random.default_rng(3).choice(4, size=2, replace=False).tolist())
    True
    """
    first = int(rng.integers(0, n - 2, endpoint=True))
    second = int(rng.integers(0, n - 1, endpoint=True))
    if second == first:
        second = n - 1
    if int(rng.integers(0, 1, endpoint=True)) == 0:  # the shuffle swaps the two
        first, second = second, first
    return first, second


@dataclass(frozen=True)
class PaperTopology(Topology):
    """The paper's: a random ordered pair every ``interval``; from the best island to all others every ``2 * interval``.

    >>> from types import SimpleNamespace as R
    >>> reports = [R(island=i, best_f=np.array([v])) for i, v in enumerate([3.0, 1.0, 2.0])]
    >>> PaperTopology().routes(10, 5, 1, reports, np.random.default_rng(0))[1:]
    [Route(source=1, target=0, size=1), Route(source=1, target=2, size=1)]
    """

    def routes(
        self, t: int, interval: int, migrants: int, reports: Sequence[Reported], rng: np.random.Generator
    ) -> list[Route]:
        """The local route (``migrants`` individuals) and, every ``2 * interval``, the global ones (1 each)."""
        if len(reports) < 2 or t % interval:
            return []
        source, target = distinct_pair(rng, len(reports))
        routes = [Route(source, target, migrants)]
        if t % (2 * interval) == 0:
            bests = [r.best_f[0] for r in reports]
            home = min(range(len(bests)), key=bests.__getitem__)  # the first of equal bests, as argmin
            routes += [Route(home, i, 1) for i in range(len(reports)) if i != home]
        return routes


@dataclass(frozen=True)
class MigrationPolicy:
    """When and what migrates: the exchange period, the local exchange's size and the three parts.

    Parameters
    ----------
    interval : int
        T, the local-exchange period in iterations (the paper's topology adds
        a global exchange every ``2 * interval``).
    migrants : int
        How many individuals a local exchange moves.
    topology, selection, replacement
        The parts (see the module docstring); the paper's by default.
    """

    interval: int
    migrants: int = 1
    topology: Topology = PaperTopology()
    selection: SelectionPolicy = BestSelection()
    replacement: ReplacementPolicy = WorstReplacement()

    def due(self, t: int) -> bool:
        """Whether any exchange may happen after iteration ``t`` (a multiple of ``interval``)."""
        return t % self.interval == 0

    def plan(
        self, t: int, reports: Sequence[Reported], rng: np.random.Generator
    ) -> dict[int, list[Immigrants]]:
        """Immigrants for each island (by id) after iteration ``t``, in the order to apply them.

        ``reports`` holds every island's report at iteration ``t``, in island
        order; a report must list at least ``migrants`` best members.
        """
        immigrants: dict[int, list[Immigrants]] = {}
        if not self.due(t):
            return immigrants
        select, replacement = self.selection.select, self.replacement
        for source, target, size in self.topology.routes(t, self.interval, self.migrants, reports, rng):
            x, f = select(reports[source], size)
            immigrants.setdefault(reports[target].island, []).append(Immigrants(x, f, replacement))
        return immigrants
