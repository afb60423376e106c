"""Where islands run: in this process, in OS processes, or on a cluster."""

from .base import Backend, RunSpec
from .processes import IslandPool, WorkerDied, WorkerError
from .serial import SerialBackend

__all__ = ["Backend", "IslandPool", "RunSpec", "SerialBackend", "WorkerDied", "WorkerError"]
