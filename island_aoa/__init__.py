"""island_aoa: the Adaptive Parallel Arithmetic Optimization Algorithm (APAOA).

An island-model optimiser whose groups run as separate OS processes, with
local and global exchanges of best and worst individuals, plus the robot
path-planning application of the same paper.

>>> import island_aoa
>>> res = island_aoa.minimize(island_aoa.get_benchmark("F9", dim=5), maxiter=100, seed=0)
>>> res.nfev
4040
"""

from .aoa import AOAParams
from .backends import IslandPool, WorkerDied, WorkerError
from .benchmarks import BENCHMARKS, get_benchmark
from .island import AOA, Strategy
from .methods import METHODS, Method
from .optimize import DEFAULT_MIGRATION_INTERVAL, minimize
from .optimizer import CheckpointError, IslandOptimizer
from .problem import Problem

__all__ = [
    "AOA",
    "BENCHMARKS",
    "DEFAULT_MIGRATION_INTERVAL",
    "METHODS",
    "AOAParams",
    "CheckpointError",
    "IslandOptimizer",
    "IslandPool",
    "Method",
    "Problem",
    "Strategy",
    "WorkerDied",
    "WorkerError",
    "get_benchmark",
    "minimize",
]
__version__ = "0.1.0"
