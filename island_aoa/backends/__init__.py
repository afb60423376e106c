"""Where islands run: in this process, in OS processes, or on a cluster."""

from .base import Backend, RunSpec
from .pickling import ObjectiveNotPicklable
from .processes import IslandPool, PoolStartError, WorkerDied, WorkerError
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
