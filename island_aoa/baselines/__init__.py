"""The paper's baseline optimisers (PSO, GA, ACO_R).

Kept as a name for :mod:`island_aoa.strategies`, where every strategy, AOA's
among them, lives.

>>> from island_aoa.baselines import PSO
>>> from island_aoa.strategies import PSO as SAME
>>> PSO is SAME
True
"""

from ..strategies import ACOR, GA, PSO

__all__ = ["ACOR", "GA", "PSO"]
