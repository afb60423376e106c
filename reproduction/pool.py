"""Independent calls fanned out over local worker processes: the one pool of the harness.

The reproduction (:mod:`~reproduction.parallel`), the path-planning tables
(:mod:`~reproduction.paths`) and :func:`~reproduction.fanout.run_many` all run
many independent seeded calls at once; they share :func:`map_in_processes`
(values in item order) and :func:`imap_outcomes` (an :class:`Outcome` per
item, as each finishes).

Underneath is the standard library's
:class:`concurrent.futures.ProcessPoolExecutor` with the explicit ``spawn``
start method; what it does not do is added around it:

* **Pickling in the parent, with dill.**  The function and every item are
  pickled here before anything is sent (so lambdas and closures work, and an
  unpicklable item fails at once with its index); the worker pickles its
  outcome the same way, so an unpicklable value comes back as an error.
* **Errors as values.**  An exception raised by the function comes back as an
  :class:`Outcome` with the worker's traceback.
* **One item per worker at a time**, chosen here: at most ``processes``
  items are in flight, so ``lanes`` can keep two kinds of work moving at once.
* **A dead worker's item is sent again**, then reported as
  :class:`~island_aoa.WorkerDied`.  A death breaks the executor (every call
  in flight fails with ``BrokenProcessPool``, and which of them died cannot be
  told), so a new executor is started and the items that were in flight run
  again one at a time.  An item is given up on once its worker has died more
  than ``retries`` times, the last time running alone: it is sent at most
  ``retries + 1`` times (once more if its first death was beside other items),
  and an item is never reported dead for a death it only shared.
* **No child left behind.**  Workers ignore SIGINT (the parent decides when
  they stop) and lead a process group of their own, so that whatever a
  worker starts (the mealpy runner, say) ends with it.  On leaving, in any
  way, the workers are stopped and joined with a timeout, and killed with
  their groups if they do not go.  If the parent dies without cleaning up
  (SIGKILL, or SIGTERM's default action), a small reaper process started with
  the pool sees its input close and kills every worker with its group (it
  finds them by a tag in their environment, so a worker spawned an instant
  before the death, and whatever a worker started, are found too); a
  worker that has started also checks every :data:`PARENT_POLL_SECONDS` that
  its parent lives, and kills its own group if not.  The standard library's
  resource tracker then ends by itself, once no process holds its pipe.

>>> from reproduction.pool import map_in_processes
>>> map_in_processes(abs, [-3, 2, -1], processes=2)
[3, 2, 1]
"""

from __future__ import annotations

import contextlib
import multiprocessing
import numbers
import os
import signal
import subprocess
import sys
import threading
import time
import traceback
import uuid
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import dill

__all__ = [
    "PARENT_POLL_SECONDS",
    "START_METHOD",
    "THREAD_VARIABLES",
    "Outcome",
    "imap_outcomes",
    "map_in_processes",
]

#: Set to 1 in every worker: two processes on two cores must not each start a BLAS thread pool.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
#: The workers' start method: a fresh interpreter, nothing inherited by accident.
START_METHOD = "spawn"
#: How often a worker checks that its parent is still alive.
PARENT_POLL_SECONDS = 0.1
#: How long leaving the pool waits for idle workers to exit before killing them.
JOIN_SECONDS = 10.0


@dataclass(frozen=True)
class Outcome:
    """What became of one item: ``value``, or the ``error`` it raised (or its worker's death)."""

    index: int
    value: Any = None
    error: BaseException | None = None
    traceback: str = ""

    @property
    def ok(self) -> bool:
        return self.error is None

    def result(self) -> Any:
        """The value, or the error raised here (with the worker's traceback as a note)."""
        if self.error is None:
            return self.value
        if self.traceback and hasattr(self.error, "add_note"):
            self.error.add_note(f"in item {self.index}, in a worker process:\n{self.traceback}")
        raise self.error


# --------------------------------------------------------------------------- in the worker

_FUNC: Callable[[Any], Any] | None = None


def _watch_parent(parent: int) -> None:
    """End this worker (and its process group, if it leads one) once ``parent`` is gone."""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_SECONDS)
    if os.getpgid(0) == os.getpid():
        os.killpg(os.getpid(), signal.SIGKILL)  # this worker and whatever it started
    os._exit(1)


def _init_worker(func_bytes: bytes, parent: int) -> None:
    global _FUNC
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when children stop
    try:
        os.setpgid(0, 0)
    except OSError:  # not allowed here: the worker is still ended by its own id
        pass
    threading.Thread(target=_watch_parent, args=(parent,), name="watch-parent", daemon=True).start()
    _FUNC = dill.loads(func_bytes)


def _run_item(index: int, item_bytes: bytes) -> bytes:
    """Call the function on one item; the :class:`Outcome`, pickled with dill."""
    try:
        assert _FUNC is not None
        outcome = Outcome(index, _FUNC(dill.loads(item_bytes)))
    except Exception as exc:  # sent back as a value
        outcome = Outcome(index, error=exc, traceback=traceback.format_exc())
    try:
        return dill.dumps(outcome)
    except Exception as exc:  # the value or the error would not pickle: say so instead
        what = "value" if outcome.ok else f"error ({outcome.error!r})"
        return dill.dumps(
            Outcome(
                index,
                error=TypeError(f"the {what} of item {index} cannot be pickled to send it back: {exc}"),
                traceback=outcome.traceback,
            )
        )


# --------------------------------------------------------------------------- in the parent


def _check_processes(processes: Any) -> int:
    if isinstance(processes, bool) or not isinstance(processes, numbers.Integral) or processes < 1:
        raise ValueError(f"processes must be an integer >= 1; got {processes!r}")
    return int(processes)


def _dumps(obj: Any, what: str) -> bytes:
    try:
        return dill.dumps(obj)
    except Exception as exc:
        raise TypeError(f"{what} cannot be pickled to send it to a worker process: {exc}") from exc


#: Set, in the environment a worker is spawned with, to the pool's tag: the reaper finds the
#: pool's processes by it (those it was not told of yet included) once the parent is gone.
POOL_VARIABLE = "ISLAND_AOA_POOL"

#: The reaper: a small process that kills the workers if the parent dies without stopping them.
#: Its arguments are POOL_VARIABLE and the pool's tag; it reads ``pid start-time`` lines, and ``stop`` (the parent
#: stopped its workers) ends it quietly.  The end of its input without ``stop`` (the parent died)
#: makes it kill, with their process groups, every worker it was told of whose start time still
#: matches (a pid may have been reused; without /proc the start time is ``?`` and the pid is
#: trusted), and every process whose environment carries the tag: a worker spawned a moment
#: before the parent died, before it could be told of, and whatever a worker started.
_REAPER = """
import os, signal, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)
tag = (sys.argv[1] + "=" + sys.argv[2]).encode() + b"\\0"
told = []
for line in sys.stdin:
    if line.strip() == "stop":
        sys.exit(0)
    pid, start = line.split()
    told.append((int(pid), start))

def stat(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            text = fh.read()
    except OSError:
        return None
    return text[text.rindex(")") + 2 :].split()

def kill(pid):
    fields = stat(pid)
    if fields is not None and fields[2] == str(pid):  # it leads its group: the group goes too
        try:
            os.killpg(pid, signal.SIGKILL)
        except OSError:
            pass
    try:
        os.kill(pid, signal.SIGKILL)
    except OSError:
        pass

for pid, start in told:
    fields = stat(pid)
    if start == "?" or (fields is not None and fields[19] == start):
        kill(pid)
for _ in range(3):  # again, for what a dying worker may have started meanwhile
    for entry in os.listdir("/proc") if os.path.isdir("/proc") else ():
        if entry.isdigit() and int(entry) != os.getpid():
            try:
                with open(f"/proc/{entry}/environ", "rb") as fh:
                    tagged = tag in b"\\0" + fh.read()
            except OSError:
                continue
            if tagged:
                kill(int(entry))
    time.sleep(0.05)
"""


def _start_time(pid: int) -> str:
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return "?"
    return text[text.rindex(")") + 2 :].split()[19]


class _Reaper:
    """Kills the pool's workers if this process dies without calling :meth:`close`.

    A worker watches its parent too, but only once it has started (a spawned
    worker first spends a second or more importing); the reaper covers the
    whole life of the pool, and a worker busy in code that holds the GIL.
    """

    def __init__(self) -> None:
        self.tag = f"{os.getpid()}-{uuid.uuid4().hex}"
        env = {k: v for k, v in os.environ.items() if k != POOL_VARIABLE}
        # -I -S: starts in milliseconds and imports nothing of this environment
        self.proc = subprocess.Popen(
            [sys.executable, "-I", "-S", "-c", _REAPER, POOL_VARIABLE, self.tag],
            stdin=subprocess.PIPE,
            text=True,
            env=env,
        )
        self.told: set[int] = set()

    @contextlib.contextmanager
    def tagging(self) -> Iterator[None]:
        """Processes spawned in this block carry the tag in their environment."""
        before = os.environ.get(POOL_VARIABLE)
        os.environ[POOL_VARIABLE] = self.tag
        try:
            yield
        finally:
            if before is None:
                del os.environ[POOL_VARIABLE]
            else:
                os.environ[POOL_VARIABLE] = before

    def watch(self, pids: set[int]) -> None:
        new = pids - self.told
        if new and self.proc.stdin is not None:
            self.proc.stdin.write("".join(f"{pid} {_start_time(pid)}\n" for pid in sorted(new)))
            self.proc.stdin.flush()
            self.told |= new

    def close(self) -> None:
        try:
            if self.proc.stdin is not None:
                self.proc.stdin.write("stop\n")
                self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def _worker_pids(executor: ProcessPoolExecutor) -> set[int]:
    # ProcessPoolExecutor names its processes only privately (Python 3.14 adds kill_workers)
    return set(getattr(executor, "_processes", None) or {})


def _kill_groups(pids: set[int]) -> None:
    """SIGKILL the process group of each worker: the worker and whatever it started."""
    for pid in pids:
        # A worker leads the group named by its pid, and a pid is not given to a new process
        # while a group of that number has members, so this never reaches a stranger.
        try:
            os.killpg(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def _stop(executor: ProcessPoolExecutor, pids: set[int], kill: bool) -> None:
    """Stop ``executor``'s workers: ask them to exit (or kill them), wait with a timeout, kill leftovers.

    The executor's own thread joins (reaps) the workers; waiting on them here as well
    would race it, so this waits for that thread instead.
    """
    manager = getattr(executor, "_executor_manager_thread", None)
    if kill:
        _kill_groups(pids)
    executor.shutdown(wait=False, cancel_futures=True)
    if manager is not None:
        manager.join(JOIN_SECONDS)
        if manager.is_alive():  # a worker does not exit: it is not reaped, so its group is its own
            _kill_groups(pids)
            manager.join(JOIN_SECONDS)
    if kill:
        _kill_groups(pids)  # what a worker started and left behind as it died


class _Lanes:
    """Items waiting, by lane; the next item comes from the lane with the fewest in flight."""

    def __init__(self, lanes: Sequence[int]):
        self.order = sorted(set(lanes))
        self.lane = list(lanes)
        self.waiting = {lane: deque(i for i, ln in enumerate(lanes) if ln == lane) for lane in self.order}
        self.running = dict.fromkeys(self.order, 0)

    def __bool__(self) -> bool:
        return any(self.waiting.values())

    def take(self) -> int:
        lane = min((ln for ln in self.order if self.waiting[ln]), key=lambda ln: self.running[ln])
        self.running[lane] += 1
        return self.waiting[lane].popleft()

    def finished(self, index: int) -> None:
        self.running[self.lane[index]] -= 1


def imap_outcomes(
    func: Callable[[Any], Any],
    items: Sequence[Any],
    processes: int,
    *,
    lanes: Sequence[int] | None = None,
    retries: int = 2,
) -> Iterator[Outcome]:
    """Yield an :class:`Outcome` for every item of ``items``, in the order they finish.

    Parameters
    ----------
    func : callable
        Called as ``func(item)`` in a worker; pickled (dill) once per worker.
    items : sequence
        Pickled (dill) here, all of them, before any worker starts.
    processes : int
        Number of workers (at most one item each at a time).
    lanes : sequence of int, optional
        One integer per item: the next item sent is the first waiting one of
        the lane with the fewest items running (ties: the lowest lane), so
        that two kinds of work both make progress from the start.  Default:
        one lane, items in the order given.
    retries : int
        How many times the item of a worker that died is sent again before
        it is reported as failed, with :class:`~island_aoa.WorkerDied` (see
        the module docstring for a death beside other items).

    The workers are stopped when the iterator is exhausted, closed or left by
    an exception; none outlives it.

    Examples
    --------
    >>> from reproduction.pool import imap_outcomes
    >>> sorted((o.index, o.value) for o in imap_outcomes(abs, [-3, 2], processes=2))
    [(0, 3), (1, 2)]
    """
    processes = _check_processes(processes)
    if isinstance(retries, bool) or not isinstance(retries, numbers.Integral) or retries < 0:
        raise ValueError(f"retries must be an integer >= 0; got {retries!r}")
    lanes = [0] * len(items) if lanes is None else list(lanes)
    if len(lanes) != len(items):
        raise ValueError(f"lanes has {len(lanes)} entries for {len(items)} items")
    func_bytes = _dumps(func, "the function")
    payloads = [_dumps(item, f"item {i}") for i, item in enumerate(items)]
    for var in THREAD_VARIABLES:
        os.environ[var] = "1"  # inherited by the spawned children
    return _outcomes(func_bytes, payloads, processes, _Lanes(lanes), retries)


def _outcomes(
    func_bytes: bytes, payloads: list[bytes], processes: int, queue: _Lanes, retries: int
) -> Iterator[Outcome]:
    context = multiprocessing.get_context(START_METHOD)
    deaths = [0] * len(payloads)
    alone: deque[int] = deque()  # in flight when a worker died: each is run again on its own
    running: dict[Future, int] = {}
    executor: ProcessPoolExecutor | None = None
    pids: set[int] = set()
    left = len(payloads)
    clean = False
    reaper = _Reaper()
    try:
        while left:
            if executor is None:
                executor = ProcessPoolExecutor(
                    processes,
                    mp_context=context,
                    initializer=_init_worker,
                    initargs=(func_bytes, os.getpid()),
                )
                pids = set()
            with reaper.tagging():  # submit spawns the workers
                if alone:
                    if not running:
                        index = alone.popleft()
                        running[executor.submit(_run_item, index, payloads[index])] = index
                else:
                    while queue and len(running) < processes:
                        index = queue.take()
                        running[executor.submit(_run_item, index, payloads[index])] = index
            pids |= _worker_pids(executor)
            reaper.watch(pids)
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            broken: list[tuple[int, BaseException]] = []
            if any(isinstance(f.exception(), BrokenProcessPool) for f in done):
                done, _ = wait(running)  # the executor is unusable: every call in flight ends now
            for future in sorted(done, key=running.__getitem__):
                index = running.pop(future)
                error = future.exception()
                if isinstance(error, BrokenProcessPool):
                    broken.append((index, error))  # still running, as far as its lane is concerned
                    continue
                queue.finished(index)
                if error is not None:  # from the executor itself, not from func
                    outcome = Outcome(
                        index, error=error, traceback="".join(traceback.format_exception(error))
                    )
                else:
                    outcome = dill.loads(future.result())
                left -= 1
                yield outcome
            if not broken:
                continue
            _stop(executor, pids, kill=True)
            executor = None
            alone_when_it_died = len(broken) == 1
            for index, error in broken:
                deaths[index] += 1
                # Beside others, the death may not be this item's: it is only given up on after
                # it has died running alone, and until then it runs alone.
                if deaths[index] > retries and alone_when_it_died:
                    # imported here: a worker needs nothing of the package to start
                    from island_aoa import WorkerDied

                    queue.finished(index)
                    left -= 1
                    cause = error.__cause__ or error
                    yield Outcome(
                        index,
                        error=WorkerDied(
                            f"a worker process died {deaths[index]} times running item {index} "
                            f"(killed by a signal, out of memory, or exited without returning): "
                            f"{str(cause).strip()}"
                        ),
                    )
                else:
                    alone.append(index)
        clean = True
    finally:
        try:
            if executor is not None:
                _stop(executor, pids, kill=not clean)
        finally:
            reaper.close()


def map_in_processes(
    func: Callable[[Any], Any],
    items: Sequence[Any],
    processes: int,
    *,
    on_result: Callable[[Any], None] | None = None,
    retries: int = 2,
) -> list[Any]:
    """``[func(item) for item in items]``, computed in ``processes`` worker processes.

    ``processes`` = 1 (or a single item) calls ``func`` here, in order.
    ``on_result`` is called with each value as it arrives (in the order the
    items finish).  If calls raise, every item is still run and then the
    error of the first failing item, in item order, is raised as its own
    type (:class:`~island_aoa.WorkerDied` for an item whose worker kept
    dying), with the worker's traceback as a note.

    Examples
    --------
    >>> from reproduction.pool import map_in_processes
    >>> map_in_processes(len, ["abc", "", "de"], processes=2)
    [3, 0, 2]
    """
    items = list(items)
    processes = _check_processes(processes)
    if processes == 1 or len(items) <= 1:
        values = []
        for item in items:
            values.append(func(item))
            if on_result is not None:
                on_result(values[-1])
        return values
    outcomes: list[Outcome | None] = [None] * len(items)
    for outcome in imap_outcomes(func, items, min(processes, len(items)), retries=retries):
        outcomes[outcome.index] = outcome
        if outcome.ok and on_result is not None:
            on_result(outcome.value)
    return [o.result() for o in outcomes if o is not None]
