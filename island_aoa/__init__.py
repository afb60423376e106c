"""island_aoa: the Adaptive Parallel Arithmetic Optimization Algorithm (APAOA).

An island-model optimiser whose groups run as separate OS processes, with
local and global exchanges of best and worst individuals, plus the robot
path-planning application of the same paper.

>>> import island_aoa
>>> res = island_aoa.minimize(island_aoa.get_benchmark("F9", dim=5), maxiter=100, seed=0)
>>> res.nfev
4040

``import island_aoa`` loads only numpy and the light modules (the equations,
the strategies, the benchmarks); what only some runs need (scipy's
``OptimizeResult``, the process and cluster backends, path planning) is
imported on first use of a name that needs it.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .aoa import AOAParams
from .benchmarks import BENCHMARKS, get_benchmark
from .island import Strategy
from .methods import METHODS, Method
from .problem import Problem
from .strategies import ACOR, AOA, GA, PSO

if TYPE_CHECKING:
    from . import backends, pathplanning  # noqa: F401 (imported on first access)
    from .backends import Backend, IslandPool, PoolStartError, WorkerDied, WorkerError
    from .migration import MigrationPolicy
    from .optimize import DEFAULT_MIGRATION_INTERVAL, minimize
    from .optimizer import CheckpointError, IslandOptimizer
    from .settings import RunSettings

#: public names imported on first access (PEP 562), and the module each comes from;
#: a new public name from a heavy module goes here (and in ``__all__``), a light one
#: is imported above
_LAZY = {
    "DEFAULT_MIGRATION_INTERVAL": ".optimize",
    "minimize": ".optimize",
    "IslandOptimizer": ".optimizer",
    "CheckpointError": ".optimizer",
    "RunSettings": ".settings",
    "MigrationPolicy": ".migration",
    "Backend": ".backends.base",
    "IslandPool": ".backends",
    "PoolStartError": ".backends.base",
    "WorkerDied": ".backends.base",
    "WorkerError": ".backends.base",
}
#: subpackages imported on first access as ``island_aoa.<name>``
_LAZY_MODULES = ("backends", "pathplanning")

__all__ = [
    "ACOR",
    "AOA",
    "BENCHMARKS",
    "DEFAULT_MIGRATION_INTERVAL",
    "GA",
    "METHODS",
    "PSO",
    "AOAParams",
    "Backend",
    "CheckpointError",
    "IslandOptimizer",
    "IslandPool",
    "Method",
    "MigrationPolicy",
    "PoolStartError",
    "Problem",
    "RunSettings",
    "Strategy",
    "WorkerDied",
    "WorkerError",
    "get_benchmark",
    "minimize",
]
__version__ = "0.1.0"


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
    elif name in _LAZY_MODULES:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__) | set(_LAZY_MODULES))
