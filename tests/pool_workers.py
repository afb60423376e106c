"""What the pool tests run in worker processes: module-level, and light to import.

A spawned worker imports the module of the function it runs; this one imports
nothing of the package, so that a pool starts in a fraction of a second.
"""

import os
import signal
import socket
import time
from pathlib import Path


class Boom(Exception):
    pass


def square(x):
    return x * x


def fail_on_odd(x):
    if x % 2:
        raise Boom(f"odd {x}")
    return x


def die_on(item):
    """``item = (x, folder)``: record an attempt in ``folder``; a worker given x == 1 dies."""
    x, folder = item
    with open(Path(folder) / f"attempt-{x}-{os.getpid()}", "w"):
        pass
    if x == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return x


def die_beside(item):
    """``item = (x, folder)``: x == 1 kills its worker once item 0 is running (and every time after);
    item 0 takes ten seconds the first time, so that it is still running then."""
    x, folder = item
    first = not list(Path(folder).glob(f"attempt-{x}-*"))
    with open(Path(folder) / f"attempt-{x}-{os.getpid()}", "w"):
        pass
    if x == 1:
        for _ in range(6000):  # up to a minute: starting a worker takes seconds on a loaded machine
            if list(Path(folder).glob("attempt-0-*")):
                break
            time.sleep(0.01)
        os.kill(os.getpid(), signal.SIGKILL)
    if x == 0 and first:
        time.sleep(10.0)  # usually ended early: the executor stops every worker when one dies
    return x


def adder(offset):
    """A closure (sent with dill; the standard pickle refuses it)."""
    return lambda x: x + offset


def die_once(item):
    """``item = (x, folder)``: the first worker given x == 1 dies, a later one returns x."""
    x, folder = item
    marker = Path(folder) / f"died-{x}"
    if x == 1 and not marker.exists():
        marker.touch()
        os._exit(3)
    return x


def attempts(folder, x):
    return len(list(Path(folder).glob(f"attempt-{x}-*")))


def open_socket(_):
    return socket.socket()


def pid_then_sleep(seconds):
    import time

    time.sleep(seconds)
    return os.getpid()
