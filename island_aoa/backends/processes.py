"""Host the islands in persistent OS worker processes (``multiprocess`` + pipes).

Each worker holds a contiguous block of islands as ONE
:class:`~island_aoa.island.IslandStack` for the whole run; an epoch sends
"advance T iterations, taking these immigrants" and gets back the islands'
reports, bit-identical to :class:`~island_aoa.backends.SerialBackend`.
Faults are values; the caller waits on the pipes and the processes'
sentinels; workers ignore SIGINT and exit when the caller is gone; every
join is bounded.  Design and measured costs: ``docs/processes.md``.
"""

from __future__ import annotations

import contextlib
import itertools
import numbers
import os
import pickle
import signal
import sys
import threading
import time
import traceback
import weakref
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import dill
import multiprocess
import numpy as np
from multiprocess.connection import wait

from .. import island as isl
from ..evaluation import EvaluatedIslands, LocalValues, island_values
from ..island import IslandReport, IslandStack
from ..migration import Immigrants
from ..problem import Problem, ScalarObjective
from ..threads import blas_threads_limited, cores_per_worker
from .base import Backend, PoolStartError, RunSpec, WorkerDied, WorkerError
from .pickling import dumps_run, exception_classes, loads_run

__all__ = [
    "IslandPool",
    "PoolStartError",
    "PoolValues",
    "WorkerDied",
    "WorkerError",
    "rebuild_exception",
    "resolve_workers",
    "split_islands",
    "worker_count",
]

DEFAULT_START_METHOD = "forkserver" if "forkserver" in multiprocess.get_all_start_methods() else "spawn"
#: longest single wait on the pipes and sentinels: bounds how late a timeout is noticed
POLL_INTERVAL = 0.25
#: how long new workers may take to report ready
START_TIMEOUT = 60.0
#: how long stopped workers may take to exit before they are terminated, then killed
JOIN_TIMEOUT, KILL_TIMEOUT = 2.0, 1.0
_PROTOCOL = pickle.HIGHEST_PROTOCOL


def _send(conn: Any, obj: Any) -> None:
    conn.send_bytes(pickle.dumps(obj, protocol=_PROTOCOL))  # the C pickler, not multiprocess's dill


# ---- what runs in a worker ------------------------------------------------------


def _exit_with_parent() -> None:
    """Exit as soon as the parent is gone (SIGKILL, SIGTERM), so a killed caller leaves no orphan."""
    parent = multiprocess.parent_process()
    if parent is not None and parent.sentinel is not None:
        watch = lambda: (wait([parent.sentinel]), os._exit(70))  # noqa: E731
        threading.Thread(target=watch, name="island-aoa-parent-watch", daemon=True).start()


def _describe(exc: BaseException, iteration: int) -> dict:
    """What the caller needs to re-raise ``exc``; the exception itself only if it pickles."""
    pickled, error = None, None
    try:  # dill: a class that came by value (from __main__, or a function) goes back by value
        pickled = dill.dumps(exc, recurse=True)
    except Exception as err:
        error = f"{type(err).__name__}: {err}"
    trace = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    return dict(
        type=(type(exc).__module__, type(exc).__qualname__),
        message=str(exc),
        traceback=trace,
        island=getattr(exc, "island", None),
        iteration=iteration,
        pid=os.getpid(),
        exception=pickled,
        pickle_error=error,
    )


def _worker_main(conn: Any, blas_threads: int = 1) -> None:
    """A worker: hold one stack of islands and answer the caller's requests until told to stop.

    Its BLAS libraries use at most ``blas_threads`` threads (the cores shared
    out over the workers), so that workers do not oversubscribe the cores.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the caller decides when workers stop
    _exit_with_parent()
    _send(conn, ("ready", os.getpid()))
    stack: IslandStack | None = None
    problem: Any = None
    strategy: Any = None
    bound: Problem | None = None  # the problem whose points "evaluate" asks for (the islands stay there)
    evaluating = 0  # the iteration whose points "evaluate" holds
    k = 1
    while True:
        try:
            kind, *args = pickle.loads(conn.recv_bytes())
        except (EOFError, OSError):  # the caller closed the pipe or is gone
            return
        if kind == "stop":
            return
        reply: Any = None
        message: tuple[str, Any]
        try:
            if kind == "bind":
                stack, bound = None, loads_run(args[0])[0]
                blas_threads_limited(blas_threads)
                reply = []
            elif kind == "evaluate":
                chunks, evaluating = args
                if bound is None:
                    raise RuntimeError("evaluate requested before a problem was bound")
                reply = [island_values(bound, rows, island) for island, rows in chunks]
            elif kind == "start":
                stack = None
                payload, ids, seeds, island_size, maxiter, k, initial, state = args
                problem, strategy = loads_run(payload)
                # After the run is loaded, so that the libraries it loaded are limited too.
                blas_threads_limited(blas_threads)
                if state is not None:
                    stack = isl.stack_islands(state)
                else:
                    stack = isl.init_stack(problem, strategy, ids, seeds, island_size, maxiter, initial)
                reply = isl.island_reports(stack, np.empty((len(ids), 0)), k)
            elif stack is None:
                raise RuntimeError(f"{kind} requested before a successful start")
            elif kind == "advance":
                reply = isl.advance_stack(stack, problem, strategy, args[0], args[1], k)
            else:  # "snapshot"
                reply = isl.split_stack(stack)
            message = ("ok", reply)
        except BaseException as exc:
            # the iteration that failed (0: the start, whose stack is None until it is built)
            iteration = evaluating if kind == "evaluate" else 0 if stack is None else stack.iteration + 1
            stack = None
            message = ("error", _describe(exc, iteration))
        try:
            _send(conn, message)
        except (EOFError, OSError):
            return


# ---- what the caller uses -------------------------------------------------------


def split_islands(islands: int, workers: int) -> list[range]:
    """Contiguous blocks of island ids, one per worker, sizes differing by at most one.

    >>> split_islands(4, 3)
    [range(0, 2), range(2, 3), range(3, 4)]
    """
    size, extra = divmod(islands, workers)
    starts = [w * size + min(w, extra) for w in range(workers + 1)]
    return [range(a, b) for a, b in itertools.pairwise(starts)]


def resolve_workers(workers: Any, islands: int | None = None) -> int:
    """The number of worker processes ``workers`` asks for: N >= 1, or -1 for one per island up to the CPUs.

    >>> resolve_workers(2, islands=4)
    2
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
        allowed = "1, an integer" if islands is None else f"1 to {islands} (the number of islands)"
        raise ValueError(
            f"workers must be {allowed}, or -1 for one per island up to the {cpus} CPUs; got {workers}"
        )
    if islands is not None and workers > islands:
        raise ValueError(
            f"workers={workers} is more than islands={islands}: each worker process hosts at least one "
            f"island; use workers <= {islands}, or workers=-1 for one per island up to the {cpus} CPUs"
        )
    return workers


def _ids(ids: Iterable[int]) -> str:
    return ", ".join(map(str, ids))


def _exit_text(exitcode: int | None) -> str:
    if exitcode is None:
        return "an unknown exit status"
    if exitcode < 0:
        name = signal.Signals(-exitcode).name if -exitcode in signal.valid_signals() else str(-exitcode)
        return f"signal {name} (exit code {exitcode})"
    return f"exit code {exitcode}"


def _forkserver_death(patience: float) -> tuple[int, str] | None:
    """(pid, how it ended) if multiprocess's fork server has died (waiting up to ``patience`` s), else None."""
    server = sys.modules["multiprocess.forkserver"]._forkserver
    pid, deadline = server._forkserver_pid, time.monotonic() + patience
    while pid is not None and hasattr(os, "waitid"):
        try:  # WNOWAIT: read its status without reaping it
            info = os.waitid(os.P_PID, pid, os.WEXITED | os.WNOHANG | os.WNOWAIT)
        except ChildProcessError:
            return None
        if info is not None:
            server._stop()  # reaps it; the next pool starts a new server
            return pid, _exit_text(info.si_status if info.si_code == os.CLD_EXITED else -info.si_status)
        if time.monotonic() > deadline:
            return None
        time.sleep(0.01)  # its pipes close just before it becomes waitable
    return None


def rebuild_exception(info: dict, where: str, classes: list[type]) -> BaseException:
    """The worker's exception as one of this process's classes, annotated with where it came from."""
    module, qualname = info["type"]
    name = qualname if module == "builtins" else f"{module}.{qualname}"
    exc, reason = None, info["pickle_error"]
    try:
        exc = None if info["exception"] is None else dill.loads(info["exception"])
    except Exception as err:
        reason = f"{type(err).__name__}: {err}"
    # a class that travelled by value comes back as a copy: find the caller's own
    mine = [c for c in classes if (c.__module__, c.__qualname__) == (module, qualname)]
    if exc is not None and mine and type(exc) is not mine[0]:
        try:
            rebuilt = mine[0].__new__(mine[0], *exc.args)
            rebuilt.args = exc.args
            rebuilt.__dict__.update(vars(exc))
            exc = rebuilt
        except Exception:
            pass
    if exc is None:
        message = f"{name} raised in {where}: {info['message']} (it could not be re-raised here: {reason})"
        exc = WorkerError(message, name, info["island"], info["traceback"])
    for attr, key in (("island", "island"), ("remote_traceback", "traceback"), ("worker_pid", "pid")):
        try:
            setattr(exc, attr, info[key])
        except AttributeError:  # some built-in exceptions take no attributes
            pass
    if hasattr(exc, "add_note"):
        when = f"at iteration {info['iteration']}" if info["iteration"] else "while starting the run"
        exc.add_note(
            f"{where} raised {when} in worker pid {info['pid']}; its traceback:\n{info['traceback']}"
        )
    return exc


@dataclass(eq=False)
class _Worker:
    index: int
    process: Any
    conn: Any
    ids: tuple[int, ...] = ()


def _alive(process: Any) -> bool:
    try:
        return process.is_alive()
    except ValueError:  # closed, hence reaped
        return False


def _shutdown(workers: list[_Worker], graceful: bool) -> None:
    """Stop every worker, every wait bounded: ask (if ``graceful``), then terminate, then kill.

    A worker leaves ``workers`` only once reaped and its pipe closed, so a
    call cut short (a second Ctrl-C) can be made again, as the finaliser does.
    """
    if graceful:
        for w in workers:
            with contextlib.suppress(OSError, ValueError):  # dead already, or the pipe is closed
                _send(w.conn, ("stop",))
        deadline = time.monotonic() + JOIN_TIMEOUT
        for w in workers:
            if _alive(w.process):
                w.process.join(max(0.0, deadline - time.monotonic()))
    for how in ("terminate", "kill"):
        alive = [w for w in workers if _alive(w.process)]
        for w in alive:
            getattr(w.process, how)()
        deadline = time.monotonic() + KILL_TIMEOUT
        for w in alive:
            w.process.join(max(0.0, deadline - time.monotonic()))
    while workers:
        w = workers[-1]
        w.conn.close()
        with contextlib.suppress(ValueError):
            w.process.join(0)  # reaps it
            w.process.close()  # releases its sentinel
        workers.pop()


class IslandPool(Backend):
    """Persistent worker processes that host islands: a backend for :func:`~island_aoa.minimize`.

    Pass it as ``workers=``; it stays open between runs.  After an exception
    raised by the objective it stays usable; after a worker's death, a
    timeout or an interrupt it is closed.  ``minimize`` never closes a pool
    it was given; a forgotten pool is shut down when collected or at exit.

    Parameters
    ----------
    workers : int
        Number of worker processes, or -1 for ``os.cpu_count()``.
    start_method : {"forkserver", "spawn"}, optional
        Default :data:`DEFAULT_START_METHOD`.
    timeout : float, optional
        Longest wait, in seconds, for one epoch (or a run's start); past it
        the pool is closed and TimeoutError raised.  None: as long as the
        workers are alive.

    Examples
    --------
    >>> import numpy as np, island_aoa
    >>> with island_aoa.IslandPool(2) as pool:
    ...     runs = [island_aoa.minimize(lambda x: float(np.sum(x**2)), [(-5, 5)] * 3, islands=4,
    ...                                 maxiter=20, seed=s, workers=pool) for s in range(2)]
    >>> [r.nfev for r in runs]
    [840, 840]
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
        self.start_method, self.timeout = method, None if timeout is None else float(timeout)
        self._context = multiprocess.get_context(method)
        self._workers: list[_Worker] = []
        self._active: list[_Worker] = []
        self._finalizer: weakref.finalize | None = None
        self._closed_because: str | None = None
        self._classes: list[type] = []

    @property
    def closed(self) -> bool:
        """True once the pool has been closed (by ``close``, a worker's death, an interrupt)."""
        return self._closed_because is not None

    @property
    def pids(self) -> list[int]:
        """Process ids of the running workers (empty before they start)."""
        return [w.process.pid for w in self._workers]

    def __enter__(self) -> IslandPool:
        self._start_workers()
        return self

    def _check_open(self) -> None:
        if self._closed_because is not None:
            raise RuntimeError(f"this IslandPool is closed ({self._closed_because}); create a new one")

    def _start_workers(self) -> None:
        self._check_open()
        if self._workers:
            return
        forkserver = self.start_method == "forkserver"
        if forkserver:  # acts only if the server is not running yet
            self._context.set_forkserver_preload([__name__])
        workers: list[_Worker] = []
        self._finalizer = weakref.finalize(self, _shutdown, workers, True)
        try:
            for index in range(self.size):
                parent_end, child_end = self._context.Pipe(duplex=True)
                process = self._context.Process(
                    target=_worker_main,
                    args=(child_end, cores_per_worker(self.size)),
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
            self._collect(workers, START_TIMEOUT, starting=True)  # every worker's "ready"
        except BaseException as exc:
            self._closed_because = "its worker processes failed to start"
            # the server's death shows as EOF here, or as workers "ended with exit code 255"
            server_gone = isinstance(exc, (OSError, EOFError)) or getattr(exc, "exitcode", None) == 255
            death = _forkserver_death(1.0 if server_gone else 0.0) if forkserver else None
            for w in workers if death else ():  # forked, then orphaned: not reaped by anyone we can ask
                with contextlib.suppress(OSError):
                    os.kill(w.process.pid, signal.SIGKILL)
            self._finalizer()
            if death is not None:
                raise PoolStartError(
                    f"the fork server that starts the worker processes (pid {death[0]}) ended with "
                    f"{death[1]} while the pool was starting (killed from outside, or by the OOM killer?); "
                    f"no worker was left running and the pool is closed",
                    pid=death[0],
                ) from exc
            raise
        self._workers = workers

    def close(self) -> None:
        """Stop the workers (bounded waits, then terminate and kill); idempotent."""
        self._closed_because = self._closed_because or "it was closed"
        self._stop(graceful=True)

    def _stop(self, graceful: bool) -> None:
        _shutdown(self._workers, graceful)
        if self._finalizer is not None:
            self._finalizer.detach()
        self._workers, self._active = [], []

    # -- the Backend interface ---------------------------------------------------

    def start(self, spec: RunSpec) -> list[IslandReport]:
        """Pickle the run here, then create each worker's block of islands there; the reports, in island order."""
        self._check_open()
        payload = dumps_run(spec.problem, spec.strategy, "the worker processes")  # before any process exists
        self._start_workers()
        self._classes = exception_classes((spec.problem, spec.strategy))
        self._active = []
        requests = {}
        for w, block in zip(
            self._workers, split_islands(spec.islands, min(self.size, spec.islands)), strict=False
        ):
            w.ids = tuple(block)
            self._active.append(w)
            seeds = [spec.seeds[i] for i in block]
            state = None if spec.state is None else [spec.state[i] for i in block]
            start = (spec.island_size, spec.maxiter, spec.report_size, spec.initial_of(block), state)
            requests[w] = ("start", payload, w.ids, seeds, *start)
        return self._exchange(requests)

    def advance(self, iterations: int, immigrants: dict[int, list[Immigrants]]) -> list[IslandReport]:
        """Run every island ``iterations`` iterations; ``immigrants`` by global island id."""
        return self._exchange(
            {
                w: ("advance", iterations, {i: immigrants[i] for i in w.ids if i in immigrants})
                for w in self._live()
            }
        )

    def snapshot(self) -> list[IslandStack]:
        """The islands' full states, one single-island stack each, in island order."""
        return self._exchange({w: ("snapshot",) for w in self._live()})

    # -- evaluating points for islands that live in the caller -------------------------

    def bind(self, problem: Problem) -> None:
        """Give every worker ``problem`` (pickled here first), for :meth:`evaluate_chunks`."""
        self._check_open()
        payload = dumps_run(problem, None, "the worker processes")  # before any process exists
        self._start_workers()
        self._classes = exception_classes(problem)
        self._active = []
        self._exchange({w: ("bind", payload) for w in self._workers})

    def evaluate_chunks(self, chunks: list[tuple[int, np.ndarray]], iteration: int) -> list[np.ndarray]:
        """The values of each ``(island, rows)`` chunk, the chunks shared out in contiguous runs over the workers."""
        self._check_open()
        runs = split_islands(len(chunks), min(self.size, len(chunks)))
        requests = {
            w: ("evaluate", [chunks[c] for c in run], iteration)
            for w, run in zip(self._workers, runs, strict=False)
        }
        values = self._exchange(requests)
        if len(values) != len(chunks):
            raise RuntimeError(
                f"the workers returned {len(values)} blocks of values for {len(chunks)} chunks"
            )
        return values

    def _live(self) -> list[_Worker]:
        self._check_open()
        if not self._active:
            raise RuntimeError("advance() called before a successful start()")
        return self._active

    # -- talking to the workers --------------------------------------------------

    def _exchange(self, requests: dict[_Worker, tuple]) -> list:
        """Send each worker its request, gather the replies in island order; re-raise a worker's fault here."""
        try:
            for w, request in requests.items():
                try:
                    _send(w.conn, request)
                except OSError:  # it died: _collect sees it through its sentinel
                    pass
            replies = self._collect(list(requests), self.timeout)
        except BaseException as exc:  # a death, a timeout, Ctrl-C: stop everything
            self._closed_because = f"{type(exc).__name__} while the workers were running"
            self._stop(graceful=False)
            raise
        errors = [(r[1], w) for w, r in zip(requests, replies, strict=True) if r[0] == "error"]
        if errors:
            self._active = []
            # the fault the serial backend would raise first: earliest iteration, then lowest island
            info, w = min(
                errors, key=lambda e: (e[0]["iteration"], -1 if e[0]["island"] is None else e[0]["island"])
            )
            island = info["island"]
            where = f"worker {w.index} (islands {_ids(w.ids)})" if island is None else f"island {island}"
            raise rebuild_exception(info, where, self._classes)
        return [item for _, items in replies for item in items]

    def _collect(self, workers: list[_Worker], timeout: float | None, starting: bool = False) -> list[tuple]:
        """One reply from each of ``workers``, in their order, watching that they stay alive."""
        pending = {w.conn: w for w in workers}
        replies: dict[int, tuple] = {}
        deadline = None if timeout is None else time.monotonic() + timeout
        while pending:
            sentinels = {w.process.sentinel: w for w in pending.values()}
            ready = wait([*pending, *sentinels], timeout=POLL_INTERVAL)
            dead = []
            for obj in ready:
                w = pending.pop(obj, None)
                if w is not None:
                    try:
                        replies[w.index] = pickle.loads(w.conn.recv_bytes())
                    except (EOFError, OSError):
                        dead.append(w)
            for w in pending.values():  # a ready sentinel: it exited (checked again when nothing was ready)
                if (w.process.sentinel in ready or not (ready or w.process.is_alive())) and not w.conn.poll(
                    0
                ):
                    dead.append(w)
            if dead:
                raise self._died(dead, starting)
            if deadline is not None and pending and time.monotonic() > deadline:
                late = list(pending.values())
                raise TimeoutError(
                    f"worker process(es) {_ids(w.index for w in late)} (islands "
                    f"{_ids(i for w in late for i in w.ids)}) did not "
                    f"{'start' if starting else 'finish the epoch'} within {timeout:g} s; the pool was shut down"
                )
        return [replies[w.index] for w in workers]

    def _died(self, dead: list[_Worker], starting: bool) -> WorkerDied:
        for w in dead:
            w.process.join(KILL_TIMEOUT)  # it has exited or is exiting: learn its exit code
        hosting = lambda w: f", hosting islands {_ids(w.ids)}," if w.ids else ""  # noqa: E731
        parts = [
            f"worker process {w.index} (pid {w.process.pid}){hosting(w)} ended with "
            f"{_exit_text(w.process.exitcode)}"
            for w in dead
        ]
        what = "a worker process died"
        if starting:
            what = (
                "a worker process failed to start (its traceback, if any, is on stderr; a script that starts "
                'workers must keep its top-level code under `if __name__ == "__main__":`, since every worker '
                "imports the main module)"
            )
        return (PoolStartError if starting else WorkerDied)(
            f"{'; '.join(parts)}: {what}; the other workers were shut down and the pool is closed",
            islands=[i for w in dead for i in w.ids],
            exitcode=dead[0].process.exitcode,
            pid=dead[0].process.pid,
        )

    def __repr__(self) -> str:
        state = "closed" if self.closed else ("running" if self._workers else "not started")
        return f"IslandPool({self.size}, start_method={self.start_method!r}, {state})"


def worker_count(workers: Any) -> int:
    """The number of worker processes an integer ``workers`` asks for: N >= 1, or -1 for every CPU.

    Any N works whatever the island count: up to the number of islands they
    are the islands' processes, beyond it they share out each iteration's
    points (:class:`PoolValues`).

    >>> worker_count(3), worker_count(-1) == (os.cpu_count() or 1)
    (3, True)
    """
    cpus = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, numbers.Integral):
        raise TypeError(
            f"workers must be an integer (1 for this process, N > 1 for N worker processes, -1 for one per "
            f"CPU, {cpus} here) or an IslandPool; got {workers!r} ({type(workers).__name__})"
        )
    if int(workers) == -1:
        return cpus
    if workers < 1:
        raise ValueError(
            f"workers must be an integer >= 1, or -1 for one process per CPU ({cpus}); got {workers}"
        )
    return int(workers)


class PoolValues:
    """Each iteration's points evaluated by the workers of an :class:`IslandPool`; the islands stay here.

    The source :func:`~island_aoa.minimize` uses when ``workers`` asks for
    more processes than there are islands.  A scalar objective, or a
    :attr:`~island_aoa.problem.Problem.rowwise` one, has each island's block
    split into row chunks (its values do not depend on which rows share a
    call); any other vectorised objective is sent island block by island
    block, so its parallelism is the island count.  A noisy problem is
    evaluated here (its noise comes from the islands' generators).  Values
    are the same, bit for bit, as in this process; an exception names the
    island that raised it.
    """

    def __init__(self, pool: IslandPool, problem: Problem) -> None:
        self.pool = pool
        self.problem = problem
        self.iteration = 0
        self._splits = isinstance(problem.function, ScalarObjective) or problem.rowwise
        if not problem.noisy:
            pool.bind(problem)

    def __call__(self, X: np.ndarray, islands: EvaluatedIslands) -> np.ndarray:
        """The ``(I, m)`` values of ``X``."""
        if self.problem.noisy:
            return LocalValues(self.problem)(X, islands)
        count, m = X.shape[:2]
        parts = max(1, -(-self.pool.size // count)) if self._splits else 1  # chunks per island
        bounds = [m * j // parts for j in range(parts + 1)]
        chunks = [
            (island, X[i, a:b])
            for i, island in enumerate(islands.ids)
            for a, b in itertools.pairwise(bounds)
            if b > a
        ]
        values = self.pool.evaluate_chunks(chunks, self.iteration)
        self.iteration += 1
        return np.concatenate(values).reshape(count, m).astype(float, copy=False)

    def close(self) -> None:
        """Shut the pool down."""
        self.pool.close()
