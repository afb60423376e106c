"""The registry of optimisation methods that ``minimize`` accepts by name."""

from __future__ import annotations

from dataclasses import dataclass

from .aoa import AOAParams
from .island import Strategy
from .strategies import ACOR, AOA, GA, PSO

__all__ = ["METHODS", "Method"]


@dataclass(frozen=True)
class Method:
    """A named method: its step and how many islands it uses by default."""

    strategy: Strategy
    islands: int
    description: str


METHODS: dict[str, Method] = {
    "apaoa": Method(
        AOA(AOAParams(adaptive_alpha=True)),
        islands=4,
        description="adaptive parallel AOA: adaptive alpha (eqs. 5-6) on 4 islands with migration",
    ),
    "aoa": Method(
        AOA(AOAParams(alpha=5.0)),
        islands=1,
        description="the original AOA (alpha = 5) on one population",
    ),
    "pso": Method(
        PSO(),
        islands=1,
        description="particle swarm optimisation (c1 = c2 = 1.5, w = 1 damped by 0.98 per iteration) on one swarm",
    ),
    "ga": Method(
        GA(),
        islands=1,
        description="real-coded GA (tournament, BLX-0.5, Gaussian mutation, pc = 0.8, pm = 0.2, elitist) on one population",
    ),
    "aco": Method(
        ACOR(),
        islands=1,
        description="ACO for continuous domains (ACO_R, q = 0.1, xi = 0.85) on one archive",
    ),
}
