"""When and what migrates between islands (plain code: it knows nothing of processes).

Every ``interval`` iterations a **local exchange**: two distinct islands are
drawn at random, and the ``migrants`` best of the first replace as many of the
worst of the second.  Every ``2 * interval`` iterations a **global exchange**
as well: the global best replaces the worst member of every other island.  At
a multiple of ``2 * interval`` (always also a multiple of ``interval``) both
happen, the local exchange first, so every island ends the step holding the
global best.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .island import IslandReport, Migrants

__all__ = ["MigrationPolicy"]


@dataclass(frozen=True)
class MigrationPolicy:
    """The paper's two exchanges (section 3.2).

    Parameters
    ----------
    interval : int
        T, the local-exchange period in iterations; the global exchange runs
        every ``2 * interval``.
    migrants : int
        How many best individuals a local exchange moves.
    """

    interval: int
    migrants: int = 1

    def due(self, t: int) -> bool:
        """Whether any exchange happens after iteration ``t``."""
        return t % self.interval == 0

    def plan(
        self, t: int, reports: Sequence[IslandReport], rng: np.random.Generator
    ) -> dict[int, list[Migrants]]:
        """Immigrants for each island after iteration ``t``, in the order to apply them.

        ``reports`` holds every island's report at iteration ``t``, in island
        order; ``rng`` is the coordinator's own generator (it is drawn from
        only here, and only at exchange iterations).
        """
        immigrants: dict[int, list[Migrants]] = {}
        if len(reports) < 2 or not self.due(t):
            return immigrants
        source, target = rng.choice(len(reports), size=2, replace=False)
        src = reports[int(source)]
        # a report may hold more than the migrants (all members, for the population-spread test)
        k = self.migrants
        immigrants.setdefault(reports[int(target)].island, []).append(
            Migrants(src.best_x[:k], src.best_f[:k])
        )
        if t % (2 * self.interval) == 0:
            home = int(np.argmin([r.best_f[0] for r in reports]))
            best = Migrants(reports[home].best_x[:1], reports[home].best_f[:1])
            for i, r in enumerate(reports):
                if i != home:
                    immigrants.setdefault(r.island, []).append(best)
        return immigrants
