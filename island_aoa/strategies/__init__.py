"""Every optimiser step on the ask -> evaluate -> tell interface, in one place.

:class:`AOA` (the AOA of Abualigah et al. and, with adaptive alpha, APAOA)
and the paper's baselines :class:`PSO` (Kennedy & Eberhart 1995; inertia
weight Shi & Eberhart 1998), :class:`GA` (a real-coded genetic algorithm)
and :class:`ACOR` (ACO for continuous domains, Socha & Dorigo 2008) are
:class:`~island_aoa.island.Strategy` objects, so they run through the same
``minimize``, budgets, seeds and migration; each module's docstring gives
its sources and ``docs/baselines.md`` the baselines' equations and
parameter choices.

>>> import island_aoa
>>> res = island_aoa.minimize(lambda X: (X ** 2).sum(axis=1), [(-5, 5)] * 3, method=PSO(),
...                           maxiter=50, vectorized="rows", seed=0)
>>> res.nfev
2040
"""

from ..island import Strategy
from .aco import ACOR
from .aoa import AOA
from .ga import GA
from .pso import PSO

__all__ = ["ACOR", "AOA", "GA", "PSO", "Strategy"]
