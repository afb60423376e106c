"""The paper's baseline optimisers on the same interface as AOA.

:class:`PSO` (Kennedy & Eberhart 1995; inertia weight Shi & Eberhart 1998),
:class:`GA` (a real-coded genetic algorithm) and :class:`ACOR` (ACO for
continuous domains, Socha & Dorigo 2008) are :class:`~island_aoa.island.Strategy`
objects, so they run through the same ``minimize``, budgets, seeds and
migration as AOA; each module's docstring gives its sources and
``docs/baselines.md`` its equations and parameter choices.

>>> import island_aoa
>>> res = island_aoa.minimize(lambda X: (X ** 2).sum(axis=1), [(-5, 5)] * 3, method="pso",
...                           maxiter=50, vectorized="rows", seed=0)
>>> res.nfev
2040
"""

from .aco import ACOR
from .ga import GA
from .pso import PSO

__all__ = ["ACOR", "GA", "PSO"]
