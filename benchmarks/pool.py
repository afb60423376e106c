"""Independent calls fanned out over local worker processes: the one pool of the experiments.

The reproduction (:mod:`~benchmarks.parallel`), the path-planning
tables (:mod:`~benchmarks.paths`) and :func:`~benchmarks.fanout.run_many`
all run many independent seeded runs at once; they share :class:`WorkerPool`
and :func:`map_in_processes`.

A worker is a ``multiprocess`` process started with the explicit ``spawn``
method.  It ignores SIGINT (the parent decides when children stop), leads a
process group of its own (so that whatever it starts, a mealpy runner say,
ends with it), and is given one item at a time, so the parent always knows
what each worker holds: a worker that dies loses nothing, a new one takes
its place and the item is sent again, up to ``retries`` times.  Items are
pickled with dill in the parent before anything is sent, so an unpicklable
item fails at once with its index.  An exception raised by the function
comes back as a value, with the worker's traceback.

>>> from benchmarks.pool import map_in_processes
>>> map_in_processes(abs, [-3, 2, -1], processes=2)
[3, 2, 1]
"""

from __future__ import annotations

import numbers
import os
import queue
import signal
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from island_aoa.backends.processes import WorkerDied

__all__ = ["THREAD_VARIABLES", "Outcome", "WorkerPool", "map_in_processes"]

#: Set to 1 in every worker: two processes on two cores must not each start a BLAS thread pool.
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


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


def _call(func: Callable[[Any], Any], index: int, item: Any) -> Outcome:
    try:
        return Outcome(index, func(item))
    except Exception as exc:  # sent back as a value
        return Outcome(index, error=exc, traceback=traceback.format_exc())


def _worker_main(func: Callable[[Any], Any], inbox: Any, outbox: Any, slot: int) -> None:
    """A worker: call ``func`` on the items sent to it until it gets ``None``."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when children stop
    try:
        os.setpgid(0, 0)
    except OSError:  # not allowed here: the worker is still ended by its own id
        pass
    while True:
        message = inbox.get()
        if message is None:
            break
        index, item = message
        outcome = _call(func, index, item)
        try:
            outbox.put((slot, outcome))
        except Exception as exc:  # the value or the error would not pickle: say so instead
            outbox.put(
                (
                    slot,
                    Outcome(
                        index,
                        error=TypeError(
                            f"the outcome of item {index} cannot be pickled to send it back: {exc}"
                        ),
                    ),
                )
            )


def _check_processes(processes: Any) -> int:
    if isinstance(processes, bool) or not isinstance(processes, numbers.Integral) or processes < 1:
        raise ValueError(f"processes must be an integer >= 1; got {processes!r}")
    return int(processes)


def _check_picklable(items: Sequence[Any]) -> None:
    import dill  # comes with multiprocess, whose queues use it: lambdas and closures pickle too

    for i, item in enumerate(items):
        try:
            dill.dumps(item)
        except Exception as exc:
            raise TypeError(f"item {i} cannot be pickled to send it to a worker process: {exc}") from exc


class WorkerPool:
    """``processes`` workers calling ``func``, each given one item at a time.

    Parameters
    ----------
    func : callable
        Called as ``func(item)`` in a worker; pickled (dill) to start each worker.
    processes : int
        Number of workers.
    retries : int
        How many times the item of a worker that died is sent again before
        it is reported as failed (with :class:`~island_aoa.WorkerDied`).
    poll_seconds : float
        How often the parent looks for dead workers while it waits.

    Used as a context manager: on leaving, every worker is stopped and joined
    with a timeout, and any that remains (or all, on an exception) is killed
    with its process group.
    """

    def __init__(
        self, func: Callable[[Any], Any], processes: int, retries: int = 2, poll_seconds: float = 1.0
    ):
        import multiprocess

        _check_processes(processes)
        self.func = func
        self.ctx = multiprocess.get_context("spawn")
        self.processes = processes
        self.retries = retries
        self.poll_seconds = poll_seconds
        self.outbox: Any = None
        self.workers: dict[int, Any] = {}
        self.inboxes: dict[int, Any] = {}
        self.restarts = 0

    def __enter__(self) -> WorkerPool:
        _check_picklable([self.func])
        for var in THREAD_VARIABLES:
            os.environ[var] = "1"  # inherited by the spawned children
        self.outbox = self.ctx.Queue()
        try:
            for slot in range(self.processes):
                self._start(slot)
        except BaseException:
            self.__exit__(*sys.exc_info())
            raise
        return self

    def _start(self, slot: int) -> None:
        inbox = self.ctx.Queue()
        proc = self.ctx.Process(
            target=_worker_main,
            args=(self.func, inbox, self.outbox, slot),
            daemon=True,
            name=f"island_aoa-pool-{slot}",
        )
        proc.start()
        self.workers[slot], self.inboxes[slot] = proc, inbox

    def _end(self, slot: int) -> None:
        proc = self.workers[slot]
        for kill in (lambda: os.killpg(proc.pid, signal.SIGKILL), proc.kill):
            try:
                kill()
            except (OSError, ProcessLookupError, AttributeError):
                pass
        proc.join(timeout=5)

    def map_unordered(self, items: Sequence[Any], lanes: Sequence[int] | None = None) -> Iterator[Outcome]:
        """Yield an :class:`Outcome` for every item, in the order they finish.

        Items are handed out in the order given.  ``lanes`` (one integer per
        item) splits them into queues: worker ``k`` takes from lane ``k``
        modulo the number of lanes while it has items, then helps the others,
        so that two kinds of work both make progress from the start.
        """
        _check_picklable(items)
        lanes = [0] * len(items) if lanes is None else list(lanes)
        if len(lanes) != len(items):
            raise ValueError(f"lanes has {len(lanes)} entries for {len(items)} items")
        order = sorted(set(lanes))
        pending = {lane: [i for i in range(len(items)) if lanes[i] == lane][::-1] for lane in order}
        attempts = [0] * len(items)
        holding: dict[int, int] = {}  # slot -> item index
        left = len(items)
        while left:
            for slot in self.workers:
                if slot in holding:
                    continue
                for lane in order[slot % len(order) :] + order[: slot % len(order)]:
                    if pending[lane]:
                        index = pending[lane].pop()
                        attempts[index] += 1
                        holding[slot] = index
                        self.inboxes[slot].put((index, items[index]))
                        break
            try:
                slot, outcome = self.outbox.get(timeout=self.poll_seconds)
            except queue.Empty:
                pass
            else:
                if holding.get(slot) == outcome.index:
                    del holding[slot]
                    left -= 1
                    yield outcome
            for slot, proc in list(self.workers.items()):
                if proc.is_alive():
                    continue
                exitcode, pid = proc.exitcode, proc.pid
                self._end(slot)
                self.restarts += 1
                self._start(slot)
                lost = holding.pop(slot, None)
                if lost is None:
                    continue
                if attempts[lost] <= self.retries:
                    pending[lanes[lost]].append(lost)
                else:
                    left -= 1
                    yield Outcome(
                        lost,
                        error=WorkerDied(
                            f"a worker process died {attempts[lost]} times (last exit code {exitcode}) "
                            f"running item {lost}",
                            exitcode=exitcode,
                            pid=pid,
                        ),
                    )

    def __exit__(self, *exc: Any) -> None:
        for inbox in self.inboxes.values():
            try:
                inbox.put(None)
            except (OSError, ValueError):
                pass
        deadline = time.monotonic() + 10
        for proc in self.workers.values():
            proc.join(timeout=max(0.1, deadline - time.monotonic()))
        for slot, proc in self.workers.items():
            if proc.is_alive() or exc[0] is not None:
                self._end(slot)
        for q in [q for q in [self.outbox, *self.inboxes.values()] if q is not None]:
            q.close()
            q.cancel_join_thread()  # nothing useful is left in them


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
    dying).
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
    with WorkerPool(func, min(processes, len(items)), retries=retries) as pool:
        for outcome in pool.map_unordered(items):
            outcomes[outcome.index] = outcome
            if outcome.ok and on_result is not None:
                on_result(outcome.value)
    return [o.result() for o in outcomes]  # type: ignore[union-attr]
