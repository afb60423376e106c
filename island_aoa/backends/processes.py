"""Host the islands in persistent OS worker processes (``multiprocess`` + pipes).

Each worker process holds a contiguous block of islands as ONE
:class:`~island_aoa.island.IslandStack`, so the stacked numpy speed is kept
inside a worker, and every island still draws only from its own generator:
the results are bit-identical to :class:`~island_aoa.backends.SerialBackend`
for any number of workers.

The design, the message protocol and the measured costs are in
``docs/processes.md``.  In short:

* **Start method.**  "forkserver" where the platform has it ("spawn"
  elsewhere): a worker forked from the server, which has already imported
  numpy and this package, starts in a few milliseconds instead of the
  ~0.3 s of a fresh interpreter, and unlike "fork" it inherits no threads or
  locks from the caller.
* **Pickling in the parent, once per run.**  ``start`` pickles the problem
  and the strategy with dill (``recurse=True``: lambdas, closures and
  functions of ``__main__`` or a notebook travel by value, with only the
  globals they use) before anything is sent, so an unpicklable objective
  fails at once with :class:`pickle.PicklingError` naming the culprit.  The
  same bytes go to every worker.
* **One request and one reply per worker per epoch** over a private
  ``Pipe``: "advance your islands T iterations, taking these immigrants"
  (pickled with the C pickler), and back only its islands'
  ``IslandReport`` fields as one raw float64 buffer, never a population.
* **Faults are values.**  A worker catches what its islands raise and
  sends it back; the caller re-raises it as its own type with ``island``,
  ``remote_traceback`` and a note.  The caller waits on the pipes *and* the
  processes' sentinels, so a worker that dies is seen at once and reported
  as :class:`WorkerDied`.  Workers ignore SIGINT; the caller shuts them
  down, every join bounded, terminate then kill.
"""

from __future__ import annotations

import functools
import importlib
import numbers
import os
import pickle
import signal
import struct
import sys
import threading
import time
import traceback
import types
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import dill
import multiprocess
import numpy as np
from multiprocess.connection import wait

from ..island import (
    IslandReport,
    IslandStack,
    Migrants,
    Strategy,
    advance_stack,
    init_stack,
    island_reports,
)
from ..problem import Problem
from .base import Backend, RunSpec

__all__ = [
    "DEFAULT_START_METHOD",
    "IslandPool",
    "WorkerDied",
    "WorkerError",
    "resolve_workers",
    "split_islands",
]

#: the start method used unless one is asked for (see the module docstring)
DEFAULT_START_METHOD = "forkserver" if "forkserver" in multiprocess.get_all_start_methods() else "spawn"

#: longest wait in one call to ``connection.wait``: bounds how late a timeout,
#: or a death that somehow raised no sentinel, is noticed
POLL_INTERVAL = 0.25
#: how long new workers may take to report ready (a fresh interpreter importing numpy)
START_TIMEOUT = 60.0
#: how long a worker asked to stop may take to exit before it is terminated, then killed
JOIN_TIMEOUT = 2.0
KILL_TIMEOUT = 1.0

_PROTOCOL = pickle.HIGHEST_PROTOCOL
#: how many items of a container the search for an unpicklable part looks at
_MAX_PARTS = 100
#: what the fork server imports once for every worker it forks: this module, hence numpy, scipy and
#: the package.  "__main__" is multiprocess's own default, kept; multiprocess 0.70.19 (as CPython
#: 3.11) never passes the main path to the server, so each worker still imports the main module.
_PRELOAD = ["__main__", __name__]


class WorkerDied(RuntimeError):
    """A worker process ended while it hosted islands (os._exit, a crash, a signal).

    Attributes
    ----------
    islands : tuple of int
        The islands the dead worker(s) hosted.
    exitcode : int or None
        The first dead worker's exit code (negative: killed by that signal).
    pid : int or None
        The first dead worker's process id.
    """

    def __init__(
        self, message: str, islands: Sequence[int] = (), exitcode: int | None = None, pid: int | None = None
    ):
        super().__init__(message)
        self.islands = tuple(islands)
        self.island = self.islands[0] if self.islands else None
        self.exitcode = exitcode
        self.pid = pid


class WorkerError(RuntimeError):
    """An exception raised in a worker that could not be re-raised here as its own type.

    ``exc_type`` is the original type's qualified name, ``island`` the island
    (or None when the failure was not inside one island's evaluation) and
    ``remote_traceback`` the worker's formatted traceback.
    """

    def __init__(
        self, message: str, exc_type: str = "", island: int | None = None, remote_traceback: str = ""
    ):
        super().__init__(message)
        self.exc_type = exc_type
        self.island = island
        self.remote_traceback = remote_traceback


# ---- what runs in a worker ------------------------------------------------------


def _watch_parent() -> None:
    """Exit as soon as the parent process is gone (so a killed caller leaves no orphan)."""
    parent = multiprocess.parent_process()
    if parent is None or parent.sentinel is None:
        return

    def watch() -> None:
        wait([parent.sentinel])
        os._exit(70)

    threading.Thread(target=watch, name="island-aoa-parent-watch", daemon=True).start()


@dataclass
class _Run:
    problem: Problem
    strategy: Strategy
    stack: IslandStack
    migrants: int


#: the first bytes of a reply that carries reports (a pickle starts with b"\\x80")
_REPORTS_TAG = b"REPORTS\0"
_HEADER = struct.Struct("<4q")  # islands, k best, dimension, iterations


def _encode_reports(reports: Sequence[IslandReport]) -> bytes:
    """One worker's reports as raw bytes: a header, one float64 block, the int64 nfev.

    Raw buffers instead of pickled arrays: this is the only message of every
    epoch, and decoding it is a few views into the received bytes.
    """
    k, d = reports[0].best_x.shape
    floats = np.concatenate(
        [r.best_x.ravel() for r in reports] + [r.best_f for r in reports] + [r.history for r in reports]
    )
    nfev = np.array([r.nfev for r in reports], dtype=np.int64)
    return b"".join(
        (
            _REPORTS_TAG,
            _HEADER.pack(len(reports), k, d, len(reports[0].history)),
            floats.tobytes(),
            nfev.tobytes(),
        )
    )


def _decode_reports(data: bytes, ids: Sequence[int]) -> list[IslandReport]:
    """The reports of :func:`_encode_reports`, for islands ``ids`` (views of ``data``, read-only)."""
    offset = len(_REPORTS_TAG)
    n, k, d, t = _HEADER.unpack_from(data, offset)
    if n != len(ids):
        raise RuntimeError(f"a worker sent {n} reports for {len(ids)} islands")
    offset += _HEADER.size
    count = n * (k * d + k + t)
    floats = np.frombuffer(data, dtype=np.float64, count=count, offset=offset)
    nfev = np.frombuffer(data, dtype=np.int64, count=n, offset=offset + 8 * count)
    best_x = floats[: n * k * d].reshape(n, k, d)
    best_f = floats[n * k * d : n * (k * d + k)].reshape(n, k)
    history = floats[n * (k * d + k) :].reshape(n, t)
    return [
        IslandReport(island=island, best_x=best_x[i], best_f=best_f[i], history=history[i], nfev=int(nfev[i]))
        for i, island in enumerate(ids)
    ]


def _describe_error(exc: BaseException, stage: str, iteration: int) -> dict:
    """Everything the caller needs to re-raise ``exc``; the exception itself only if it pickles."""
    info = {
        "type_module": type(exc).__module__,
        "type_qualname": type(exc).__qualname__,
        "message": str(exc),
        "traceback": "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)),
        "island": getattr(exc, "island", None),
        "stage": stage,
        "iteration": iteration,
        "pid": os.getpid(),
        "exception": None,
        "pickle_error": None,
    }
    try:
        # dill pickles a class the worker got by value (one defined in
        # __main__ or in a function) by value again; the caller maps it back
        info["exception"] = dill.dumps(exc, recurse=True)
    except Exception as err:
        info["pickle_error"] = f"{type(err).__name__}: {err}"
    return info


def _worker_main(conn: Any, index: int) -> None:
    """Entry point of a worker process: answer the caller's requests until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the caller decides when workers stop
    _watch_parent()
    conn.send_bytes(pickle.dumps(("ready", os.getpid()), protocol=_PROTOCOL))
    run: _Run | None = None
    while True:
        try:
            request = pickle.loads(conn.recv_bytes())
        except (EOFError, OSError):  # the caller closed the pipe or is gone
            return
        kind = request[0]
        if kind == "stop":
            return
        stage, iteration = kind, 0
        try:
            if kind == "start":
                run = None
                _, payload, ids, seeds, island_size, maxiter, migrants, initial = request
                stage = "load"
                problem, strategy = dill.loads(payload)
                stage = "start"
                stack = init_stack(problem, strategy, ids, seeds, island_size, maxiter, initial)
                run = _Run(problem, strategy, stack, migrants)
                reports = island_reports(stack, np.empty((len(ids), 0)), migrants)
            elif kind == "advance":
                if run is None:
                    raise RuntimeError("advance requested before a successful start")
                _, iterations, immigrants = request
                iteration = run.stack.iteration + 1
                try:
                    reports = advance_stack(
                        run.stack, run.problem, run.strategy, iterations, immigrants, run.migrants
                    )
                finally:
                    iteration = run.stack.iteration + 1  # the iteration that failed, if one did
            else:
                raise RuntimeError(f"unknown request {kind!r}")
            reply = _encode_reports(reports)
        except BaseException as exc:
            run = None
            reply = pickle.dumps(("error", _describe_error(exc, stage, iteration)), protocol=_PROTOCOL)
        try:
            conn.send_bytes(reply)
        except (EOFError, OSError):
            return


# ---- what the caller uses -------------------------------------------------------


def split_islands(islands: int, workers: int) -> list[range]:
    """Contiguous blocks of island ids, one per worker, sizes differing by at most one.

    >>> split_islands(4, 3)
    [range(0, 2), range(2, 3), range(3, 4)]
    """
    size, extra = divmod(islands, workers)
    blocks, start = [], 0
    for w in range(workers):
        stop = start + size + (w < extra)
        blocks.append(range(start, stop))
        start = stop
    return blocks


def resolve_workers(workers: Any, islands: int | None = None) -> int:
    """The number of worker processes that ``workers`` asks for.

    ``workers`` is a positive integer or -1 (one per island, at most
    ``os.cpu_count()``; with ``islands=None``, ``os.cpu_count()``).  With
    ``islands`` given, more workers than islands is an error.
    """
    cpus = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, numbers.Integral):
        raise TypeError(
            f"workers must be an integer (1 for this process, N > 1 for N worker processes, -1 for one per "
            f"island up to the {cpus} CPUs) or an IslandPool; got {workers!r} ({type(workers).__name__})"
        )
    workers = int(workers)
    if workers == -1:
        return cpus if islands is None else max(1, min(islands, cpus))
    if workers < 1:
        allowed = (
            "1, an integer up to the number of islands"
            if islands is None
            else f"1 to {islands} (the number of islands)"
        )
        raise ValueError(
            f"workers must be {allowed}, or -1 for one per island up to the {cpus} CPUs; got {workers}"
        )
    if islands is not None and workers > islands:
        raise ValueError(
            f"workers={workers} is more than islands={islands}: each worker process hosts at least one "
            f"island; use workers <= {islands}, or workers=-1 for one per island up to the {cpus} CPUs"
        )
    return workers


def _children(obj: Any) -> list[tuple[str, Any]]:
    """(label, part) pairs of what pickling ``obj`` by value pickles."""
    if isinstance(obj, types.MethodType):
        return [(".__self__", obj.__self__), (".__func__", obj.__func__)]
    if isinstance(obj, functools.partial):
        return [(".func", obj.func), (".args", obj.args), (".keywords", obj.keywords)]
    if isinstance(obj, types.FunctionType):
        parts: list[tuple[str, Any]] = []
        for name, cell in zip(obj.__code__.co_freevars, obj.__closure__ or ()):
            try:
                parts.append((f" (closure variable {name!r})", cell.cell_contents))
            except ValueError:  # an empty cell
                pass
        try:
            used = dill.detect.globalvars(obj, recurse=False)
        except Exception:
            used = {}
        parts += [(f" (global {name!r})", value) for name, value in used.items()]
        parts += [(f" (default {i})", value) for i, value in enumerate(obj.__defaults__ or ())]
        return parts
    if isinstance(obj, (tuple, list)):
        return [(f"[{i}]", v) for i, v in zip(range(_MAX_PARTS), obj)]
    if isinstance(obj, dict):
        return [(f"[{k!r}]", v) for k, v in list(obj.items())[:_MAX_PARTS]]
    state = getattr(obj, "__dict__", None)
    if isinstance(state, dict) and not isinstance(obj, (type, types.ModuleType)):
        return [(f".{k}", v) for k, v in state.items()]
    return []


def _find_unpicklable(obj: Any, label: str, depth: int = 8) -> tuple[str, Any, BaseException] | None:
    """The innermost part of ``obj`` that dill cannot pickle: (label, part, error), or None."""
    try:
        dill.dumps(obj, recurse=True)
        return None
    except Exception as exc:
        error = exc
    if depth > 0:
        for sub, part in _children(obj):
            if part is obj:
                continue
            found = _find_unpicklable(part, label + sub, depth - 1)
            if found is not None:
                return found
    return label, obj, error


def _describe_type(obj: Any) -> str:
    t = type(obj)
    return t.__qualname__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__qualname__}"


def pickle_run(problem: Problem, strategy: Strategy) -> bytes:
    """The problem and strategy as the bytes sent to every worker; a clear error if they do not pickle."""
    try:
        return dill.dumps((problem, strategy), recurse=True)
    except Exception as exc:
        for root, name in ((problem, "problem"), (strategy, "strategy")):
            found = _find_unpicklable(root, name)
            if found is not None:
                label, part, error = found
                break
        else:
            label, part, error = "the problem and strategy", (problem, strategy), exc
        function = getattr(problem, "function", None)
        user_fun = getattr(function, "fun", function)
        label = label.replace(
            "problem.function.fun", f"fun ({getattr(user_fun, '__qualname__', 'the objective')})"
        )
        raise pickle.PicklingError(
            f"cannot send the run to the worker processes: {label} is a {_describe_type(part)}, which "
            f"cannot be pickled ({type(error).__name__}: {error}). Objectives run in worker processes must "
            f"be picklable with dill; create such a resource inside the objective, or use workers=1 to run "
            f"in this process."
        ) from exc


def _classes_reachable(obj: Any, depth: int = 6, seen: set | None = None) -> list[type]:
    """Exception classes referenced by the objective (closure, globals, attributes)."""
    seen = set() if seen is None else seen
    if id(obj) in seen or depth < 0:
        return []
    seen.add(id(obj))
    if isinstance(obj, type):
        return [obj] if issubclass(obj, BaseException) else []
    if isinstance(obj, types.ModuleType):
        return []
    found = []
    for _, part in _children(obj):
        found += _classes_reachable(part, depth - 1, seen)
    return found


def _resolve_class(module: str, qualname: str, search: Any) -> type | None:
    """This process's class named ``module.qualname``: importable, or referenced by ``search``."""
    if "<locals>" not in qualname:
        try:
            obj: Any = sys.modules.get(module) or importlib.import_module(module)
            for part in qualname.split("."):
                obj = getattr(obj, part)
            if isinstance(obj, type):
                return obj
        except Exception:
            pass
    for cls in _classes_reachable(search):
        if cls.__module__ == module and cls.__qualname__ == qualname:
            return cls
    return None


def _rebuild_error(info: dict, worker: _Worker, search: Any) -> BaseException:
    """The worker's exception as an exception of this process, annotated with where it came from."""
    qualname = f"{info['type_module']}.{info['type_qualname']}".removeprefix("builtins.")
    island = info["island"]
    where = (
        f"island {island}"
        if island is not None
        else f"worker process {worker.index} (islands {_ids(worker.ids)})"
    )
    remote, reason = None, info["pickle_error"]
    if info["exception"] is not None:
        try:
            remote = dill.loads(info["exception"])
        except Exception as err:
            reason = f"{type(err).__name__}: {err}"
    if remote is not None:
        cls = _resolve_class(info["type_module"], info["type_qualname"], search)
        if cls is not None and type(remote) is not cls:
            try:  # the class travelled by value: rebuild the instance as this process's class
                rebuilt = cls.__new__(cls, *remote.args)
                rebuilt.args = remote.args
                rebuilt.__dict__.update(vars(remote))
                remote = rebuilt
            except Exception:
                pass
    if remote is None:
        remote = WorkerError(
            f"{qualname} raised in {where}: {info['message']} (it could not be re-raised here as "
            f"{qualname}: {reason})",
            exc_type=qualname,
            island=island,
            remote_traceback=info["traceback"],
        )
    for name, value in (
        ("island", island),
        ("remote_traceback", info["traceback"]),
        ("worker_pid", info["pid"]),
    ):
        try:
            setattr(remote, name, value)
        except AttributeError:  # some built-in exceptions take no attributes
            pass
    if hasattr(remote, "add_note"):
        stage = {
            "load": " while loading the problem",
            "start": " while evaluating the initial population",
        }.get(info["stage"], f" at iteration {info['iteration']}")
        remote.add_note(
            f"{where} ran in worker process {worker.index} (pid {info['pid']}); it raised{stage}. "
            f"The worker's traceback:\n{info['traceback'].rstrip()}"
        )
    return remote


def _ids(ids: Sequence[int]) -> str:
    return ", ".join(str(i) for i in ids)


def _exit_description(exitcode: int | None) -> str:
    if exitcode is None:
        return "an unknown exit status"
    if exitcode < 0:
        try:
            return f"signal {signal.Signals(-exitcode).name} (exit code {exitcode})"
        except ValueError:
            return f"signal {-exitcode} (exit code {exitcode})"
    return f"exit code {exitcode}"


@dataclass(eq=False)
class _Worker:
    index: int
    process: Any
    conn: Any
    pid: int | None = None
    ids: tuple[int, ...] = ()


def _alive(process: Any) -> bool:
    try:
        return process.is_alive()
    except ValueError:  # already closed, hence reaped
        return False


def _shutdown_workers(workers: list[_Worker], graceful: bool) -> None:
    """Stop every worker; no process is left behind and every wait is bounded.

    ``graceful``: ask each (idle) worker to stop and give them ``JOIN_TIMEOUT``
    in all; otherwise (a fault, an interrupt) terminate at once.  Whatever
    is still alive is terminated, then killed.  A worker leaves ``workers``
    only once it has been reaped and its pipe closed, so a call cut short
    (a second Ctrl-C) can simply be made again, as the finaliser does.
    """
    if graceful:
        for w in workers:
            try:
                w.conn.send_bytes(pickle.dumps(("stop",), protocol=_PROTOCOL))
            except (OSError, ValueError):  # dead already, or the pipe is closed
                pass
        deadline = time.monotonic() + JOIN_TIMEOUT
        for w in workers:
            if _alive(w.process):
                w.process.join(max(0.0, deadline - time.monotonic()))
    for signal_them in ("terminate", "kill"):
        alive = [w for w in workers if _alive(w.process)]
        for w in alive:
            getattr(w.process, signal_them)()
        deadline = time.monotonic() + KILL_TIMEOUT
        for w in alive:
            w.process.join(max(0.0, deadline - time.monotonic()))
    while workers:
        w = workers[-1]
        try:
            w.conn.close()
        except OSError:
            pass
        try:
            w.process.join(0)  # reaps it, so no zombie stays
            w.process.close()  # releases its sentinel
        except ValueError:  # closed already, or (killed yet unreaped, which should not happen) still running
            pass
        workers.pop()


class IslandPool(Backend):
    """Persistent worker processes that host islands: a backend for :func:`~island_aoa.minimize`.

    Pass it as ``workers=`` to run islands in these processes; it stays open
    between runs, so many runs pay process start-up once.  Each run sends
    its problem and strategy once, at its start.  The islands of a run are
    spread over the workers in contiguous blocks, as evenly as possible (a
    run with fewer islands than workers leaves the extra workers idle).

    After an exception raised by the objective the pool stays usable (every
    worker has answered; the failed run is dropped).  After a worker dies,
    a timeout or an interrupt (Ctrl-C) the pool is **closed**: every worker
    is shut down and using the pool again raises RuntimeError.  ``minimize``
    never closes a pool it was given; a pool never closed is shut down when
    it is garbage-collected or at interpreter exit.

    Parameters
    ----------
    workers : int
        Number of worker processes, or -1 for ``os.cpu_count()``.
    start_method : {"forkserver", "spawn"}, optional
        Default :data:`DEFAULT_START_METHOD` ("forkserver" where available).
    timeout : float, optional
        Longest wait, in seconds, for one epoch (or a run's start); past it
        the pool is closed and TimeoutError raised.  None waits as long as
        the workers are alive.

    Examples
    --------
    >>> import island_aoa
    >>> with island_aoa.IslandPool(2) as pool:                      # doctest: +SKIP
    ...     runs = [island_aoa.minimize(lambda x: (x ** 2).sum(), [(-5, 5)] * 3,
    ...                                 maxiter=50, seed=s, workers=pool) for s in range(3)]
    """

    def __init__(self, workers: int = -1, *, start_method: str | None = None, timeout: float | None = None):
        self.size = resolve_workers(workers)
        method = DEFAULT_START_METHOD if start_method is None else start_method
        if method not in ("forkserver", "spawn"):
            raise ValueError(f"start_method must be 'forkserver' or 'spawn'; got {start_method!r}")
        if method not in multiprocess.get_all_start_methods():
            raise ValueError(f"start_method {method!r} is not available on this platform")
        if timeout is not None and not (isinstance(timeout, numbers.Real) and timeout > 0):
            raise ValueError(f"timeout must be a positive number of seconds or None; got {timeout!r}")
        self.start_method = method
        self.timeout = None if timeout is None else float(timeout)
        self._context = multiprocess.get_context(method)
        self._workers: list[_Worker] = []
        self._active: list[_Worker] = []
        self._finalizer: weakref.finalize | None = None
        self._closed_because: str | None = None
        self._payload: bytes | None = None
        self._search: Any = None

    # -- lifecycle -------------------------------------------------------------

    @property
    def closed(self) -> bool:
        """True once the pool has been closed (by ``close``, a worker's death, an interrupt)."""
        return self._closed_because is not None

    @property
    def pids(self) -> list[int]:
        """Process ids of the running workers (empty before they start)."""
        return [w.pid for w in self._workers]

    def __enter__(self) -> IslandPool:
        self._ensure_workers()
        return self

    def _check_open(self) -> None:
        if self._closed_because is not None:
            raise RuntimeError(f"this IslandPool is closed ({self._closed_because}); create a new one")

    def _ensure_workers(self) -> None:
        self._check_open()
        if self._workers:
            return
        if self.start_method == "forkserver":
            # a no-op once the server runs; it then only saves each worker the imports
            self._context.set_forkserver_preload(_PRELOAD)
        workers: list[_Worker] = []
        self._finalizer = weakref.finalize(self, _shutdown_workers, workers, True)
        try:
            for index in range(self.size):
                parent_end, child_end = self._context.Pipe(duplex=True)
                process = self._context.Process(
                    target=_worker_main,
                    args=(child_end, index),
                    name=f"island-aoa-worker-{index}",
                    daemon=True,
                )
                try:
                    process.start()
                except BaseException:
                    parent_end.close()
                    raise
                finally:
                    child_end.close()  # the worker holds its own end now
                workers.append(_Worker(index, process, parent_end))
            replies = self._collect(workers, START_TIMEOUT, starting=True)
            for w in workers:
                w.pid = replies[w.index][1]
        except BaseException:
            self._closed_because = "its worker processes failed to start"
            self._finalizer()
            raise
        self._workers = workers

    def close(self) -> None:
        """Stop the workers (bounded waits, then terminate and kill); idempotent."""
        if self._closed_because is None:
            self._closed_because = "it was closed"
        _shutdown_workers(self._workers, graceful=True)
        if self._finalizer is not None:
            self._finalizer.detach()
        self._workers, self._active = [], []

    def _abort(self, reason: str) -> None:
        """Shut every worker down at once (a fault or an interrupt) and mark the pool closed."""
        self._closed_because = reason
        _shutdown_workers(self._workers, graceful=False)
        if self._finalizer is not None:
            self._finalizer.detach()
        self._workers, self._active = [], []

    # -- the Backend interface ---------------------------------------------------

    def start(self, spec: RunSpec) -> list[IslandReport]:
        self._check_open()
        payload = pickle_run(spec.problem, spec.strategy)  # before any process exists or is told anything
        self._ensure_workers()
        self._search = (spec.problem, spec.strategy)
        self._active = []
        blocks = split_islands(spec.islands, min(self.size, spec.islands))
        requests = {}
        for w, block in zip(self._workers, blocks):
            w.ids = tuple(block)
            self._active.append(w)
            seeds = [spec.seeds[i] for i in block]
            requests[w] = (
                "start",
                payload,
                w.ids,
                seeds,
                spec.island_size,
                spec.maxiter,
                spec.report_size,
                spec.initial_of(w.ids),
            )
        return self._exchange(requests)

    def advance(self, iterations: int, immigrants: dict[int, list[Migrants]]) -> list[IslandReport]:
        self._check_open()
        if not self._active:
            raise RuntimeError("advance() called before a successful start()")
        requests = {
            w: ("advance", iterations, {i: immigrants[i] for i in w.ids if i in immigrants})
            for w in self._active
        }
        return self._exchange(requests)

    # -- talking to the workers --------------------------------------------------

    def _exchange(self, requests: dict[_Worker, tuple]) -> list[IslandReport]:
        """Send each worker its request, gather every reply; re-raise a worker's fault here."""
        try:
            for w, request in requests.items():
                try:
                    w.conn.send_bytes(pickle.dumps(request, protocol=_PROTOCOL))
                except OSError:  # it died: _collect reports it through its sentinel
                    pass
            replies = self._collect(list(requests), self.timeout)
        except WorkerDied as exc:
            self._abort(f"worker process(es) died: {exc}")
            raise
        except BaseException as exc:  # KeyboardInterrupt, timeout, a broken pipe: stop everything
            self._abort(f"{type(exc).__name__} while the workers were running")
            raise
        errors = [(r[1], w) for w, r in ((w, replies[w.index]) for w in requests) if r[0] == "error"]
        if errors:
            self._active = []
            # the fault the serial backend would raise first: earliest iteration, then lowest island
            info, worker = min(
                errors,
                key=lambda e: (e[0]["iteration"], e[0]["island"] if e[0]["island"] is not None else -1),
            )
            raise _rebuild_error(info, worker, self._search)
        reports = []
        for w in requests:
            reports += replies[w.index][1]
        return reports

    def _collect(
        self, workers: list[_Worker], timeout: float | None, starting: bool = False
    ) -> dict[int, tuple]:
        """One reply from each of ``workers``, by worker index, watching that they stay alive."""
        pending = {w.conn: w for w in workers}
        replies: dict[int, tuple] = {}
        deadline = None if timeout is None else time.monotonic() + timeout
        while pending:
            sentinels = {w.process.sentinel: w for w in pending.values()}
            ready = wait([*pending, *sentinels], timeout=POLL_INTERVAL)
            dead = []
            for obj in ready:
                w = pending.pop(obj, None)
                if w is None:
                    continue
                try:
                    data = w.conn.recv_bytes()
                except (EOFError, OSError):
                    dead.append(w)
                    continue
                if data.startswith(_REPORTS_TAG):
                    replies[w.index] = ("reports", _decode_reports(data, w.ids))
                else:
                    replies[w.index] = pickle.loads(data)
            for w in pending.values():
                # a ready sentinel means it exited; is_alive() is the periodic check when nothing was ready
                if w.process.sentinel in ready or (not ready and not w.process.is_alive()):
                    if not w.conn.poll(0):  # no reply left in the pipe either
                        dead.append(w)
            if dead:
                self._raise_dead(dead, starting)
            if deadline is not None and time.monotonic() > deadline and pending:
                late = [w for w in pending.values()]
                what = "start" if starting else "finish the epoch"
                raise TimeoutError(
                    f"worker process(es) {_ids([w.index for w in late])} (islands "
                    f"{_ids([i for w in late for i in w.ids])}) did not {what} within {timeout:g} s; "
                    f"the pool was shut down"
                )
        return replies

    def _raise_dead(self, dead: list[_Worker], starting: bool) -> None:
        for w in dead:
            w.process.join(KILL_TIMEOUT)  # it has exited or is exiting: learn its exit code
        parts = []
        for w in dead:
            hosted = f", hosting islands {_ids(w.ids)}," if w.ids else ""
            parts.append(
                f"worker process {w.index} (pid {w.pid or w.process.pid}){hosted} ended with "
                f"{_exit_description(w.process.exitcode)}"
            )
        first = dead[0]
        if starting:
            what = (
                "a worker process failed to start (its traceback, if any, is on stderr; a script that starts "
                'workers must keep its top-level code under `if __name__ == "__main__":`, since every worker '
                "imports the main module, as with any spawn or forkserver start)"
            )
        else:
            what = "a worker process died"
        raise WorkerDied(
            f"{'; '.join(parts)}: {what}; the other workers were shut down and the pool is closed",
            islands=[i for w in dead for i in w.ids],
            exitcode=first.process.exitcode,
            pid=first.pid or first.process.pid,
        )

    def __repr__(self) -> str:
        state = "closed" if self.closed else ("running" if self._workers else "not started")
        return f"IslandPool({self.size}, start_method={self.start_method!r}, {state})"
