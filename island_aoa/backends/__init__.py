"""Where islands run: in this process, in OS processes, or on a cluster."""

from .base import Backend, PoolStartError, RunSpec, WorkerDied, WorkerError
from .pickling import ObjectiveNotPicklable
from .processes import IslandPool
from .serial import SerialBackend

__all__ = [
    "Backend",
    "IslandPool",
    "ObjectiveNotPicklable",
    "PoolStartError",
    "RunSpec",
    "SerialBackend",
    "WorkerDied",
    "WorkerError",
]
