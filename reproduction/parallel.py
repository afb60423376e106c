"""Fanning independent seeded cells out over processes, with the cache in front.

:func:`run_cells` computes the cells that the cache does not hold yet and
stores each result as soon as it arrives, so an interrupted reproduction loses
only the cells that were running.  Work is split into *tasks*: one cell of
ours (every run uses ``workers=1`` inside), or a batch of mealpy cells that one
call of the mealpy runner computes in its own environment.  Tasks go, longest
first, to the harness's process pool (:func:`~reproduction.pool.imap_outcomes`:
spawned workers that ignore SIGINT, one task each at a time, the task of a
worker that died sent again, none left behind), or to a Dask scheduler.
A task that fails comes back as a value with its cells and traceback; the
others are still stored.
"""

from __future__ import annotations

import importlib.util
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from reproduction.cache import Cell, CellCache
from reproduction.cells import run_cell, run_mealpy_batch
from reproduction.pool import imap_outcomes

__all__ = [
    "RunReport",
    "Task",
    "check_scheduler",
    "estimated_seconds",
    "plan_tasks",
    "progress_bar",
    "run_cells",
    "run_task",
]

#: Rough seconds of one run at 100D, pop 40, 500 iterations, on one free core (for ordering
#: tasks and sizing mealpy batches only; nothing else depends on them).
_COST_100D = {"island_aoa": 0.5, "scipy_de": 1.5, "cma": 5.5, "pygmo": 0.5}
_MEALPY_COST_100D = {
    "ALO": 70.0,
    "SCA": 20.0,
    "MVO": 16.0,
    "AOA": 6.0,
    "DA": 8.0,
    "IMODE": 1.5,
    "MFO": 1.0,
    "SSA": 0.7,
}
#: A mealpy batch is sized to about this many seconds: long enough to amortise
#: the runner's start-up (importing mealpy takes seconds), short enough that an
#: interruption loses little.
MEALPY_BATCH_SECONDS = 60.0
#: and to at most this many runs, whatever the estimate says.
MEALPY_BATCH_CELLS = 10


def estimated_seconds(cell: Cell) -> float:
    """A rough cost of ``cell`` in seconds (used to order tasks and size batches)."""
    scale = (cell.maxiter / 500) * max(cell.dim, 10) ** 0.5 / 10
    if cell.runner == "mealpy":
        return _MEALPY_COST_100D.get(str(cell.option.get("algorithm")), 30.0) * scale
    base = _COST_100D.get(cell.runner, 1.0) * scale * (cell.pop_size / 40)
    if cell.option.get("method") == "aco":
        base *= 3
    return base


@dataclass(frozen=True)
class Task:
    """Cells computed together: one cell of ours, or a batch of mealpy cells.

    ``lane`` 0 holds the slow mealpy peers, lane 1 everything else; with two
    workers, one works through each lane (and helps with the other when its
    own is empty), so that both make progress from the start.
    """

    cells: tuple[Cell, ...]
    mealpy_env: str | None = None
    lane: int = 1

    @property
    def seconds(self) -> float:
        return sum(estimated_seconds(c) for c in self.cells)


@dataclass
class RunReport:
    """What :func:`run_cells` did."""

    requested: int = 0
    from_cache: int = 0
    computed: int = 0
    failed: list[dict[str, Any]] = field(default_factory=list)
    wall_seconds: float = 0.0


#: mealpy peers whose single runs take minutes at 100D: they get a lane (and one-run batches) of their own.
SLOW_MEALPY = ("ALO", "SCA", "MVO")


def plan_tasks(
    cells: Sequence[Cell],
    mealpy_env: str | None = None,
    batch_seconds: float = MEALPY_BATCH_SECONDS,
    min_batches: int = 2,
) -> list[Task]:
    """Group ``cells`` into tasks, longest first.

    Cells of ours are one task each.  mealpy cells are grouped by algorithm
    into batches of about ``batch_seconds`` and at most
    :data:`MEALPY_BATCH_CELLS` cells (and into at least ``min_batches``
    batches when there are that many cells, so that two run at once); the
    slow peers (:data:`SLOW_MEALPY`) run one cell per batch, in lane 0.
    """
    tasks = [Task((c,)) for c in cells if c.runner != "mealpy"]
    mealpy = [c for c in cells if c.runner == "mealpy"]
    if mealpy and mealpy_env is None:
        raise ValueError("mealpy cells need mealpy_env (the path of the mealpy environment)")
    total = sum(estimated_seconds(c) for c in mealpy)
    target = min(batch_seconds, total / min_batches) if total else batch_seconds
    by_algorithm: dict[str, list[Cell]] = {}
    for c in mealpy:
        by_algorithm.setdefault(c.option["algorithm"], []).append(c)
    for algorithm, group in by_algorithm.items():
        slow = algorithm in SLOW_MEALPY
        batch: list[Cell] = []
        for c in group:
            if batch and (
                slow
                or len(batch) >= MEALPY_BATCH_CELLS
                or sum(estimated_seconds(b) for b in batch) + estimated_seconds(c) > target
            ):
                tasks.append(Task(tuple(batch), mealpy_env, lane=0 if slow else 1))
                batch = []
            batch.append(c)
        if batch:
            tasks.append(Task(tuple(batch), mealpy_env, lane=0 if slow else 1))
    return sorted(tasks, key=lambda t: -t.seconds)


def run_task(task: Task) -> tuple[Task, list[dict[str, Any]] | None, str | None]:
    """Compute a task: ``(task, results, None)``, or ``(task, None, traceback)`` if it failed."""
    try:
        if task.mealpy_env is not None:
            return task, run_mealpy_batch(list(task.cells), task.mealpy_env), None
        return task, [run_cell(c) for c in task.cells], None
    except Exception:
        return task, None, traceback.format_exc()


class _NoBar:
    def __init__(self, total: int = 0, **_: Any):
        self.total = total

    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, s: str) -> None:
        pass

    def close(self) -> None:
        pass


def progress_bar(total: int, desc: str, enabled: bool = True) -> Any:
    """A ``tqdm`` bar, or a silent stand-in when tqdm is missing or ``enabled`` is False."""
    if enabled:
        try:
            from tqdm import tqdm

            return tqdm(total=total, desc=desc, unit="cell", smoothing=0.05)
        except ImportError:
            pass
    return _NoBar(total)


def _pool_results(tasks: list[Task], processes: int) -> Iterable[tuple[Task, Any, Any]]:
    for outcome in imap_outcomes(run_task, tasks, processes, lanes=[t.lane for t in tasks]):
        # run_task returns its own failures; what is left is a worker that kept dying
        yield outcome.value if outcome.ok else (tasks[outcome.index], None, str(outcome.error))


def check_scheduler() -> None:
    """Raise ``RuntimeError`` unless Dask's ``distributed`` (the ``dask`` extra) can be imported."""
    if importlib.util.find_spec("distributed") is None:
        raise RuntimeError(
            '--scheduler needs the Dask extra: pip install "island_aoa[dask]"; '
            "run without --scheduler to use local processes"
        )


def _dask_results(tasks: list[Task], scheduler: str) -> Iterable[tuple[Task, Any, Any]]:
    """Run the tasks on the Dask scheduler at ``scheduler``, yielding them as they finish."""
    check_scheduler()
    import uuid

    from distributed import as_completed  # part of the Dask extra

    from reproduction.fanout import open_client

    with open_client(scheduler) as client:
        token = uuid.uuid4().hex  # keys unique to this call: Dask never merges two calls' tasks
        futures = client.map(
            run_task, tasks, key=[f"island-aoa-cells-{token}-{i}" for i in range(len(tasks))]
        )
        for future in as_completed(futures, loop=client.loop):
            yield future.result()


def run_cells(
    cells: Sequence[Cell],
    cache: CellCache,
    *,
    processes: int = 2,
    mealpy_env: str | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    desc: str = "cells",
    on_result: Callable[[Cell, dict], None] | None = None,
) -> RunReport:
    """Compute every cell of ``cells`` that ``cache`` lacks and store it there.

    Parameters
    ----------
    cells : sequence of Cell
        May repeat; each distinct cell is computed at most once.
    cache : CellCache
    processes : int
        Size of the process pool; 1 computes in this process (no pool).
    mealpy_env : str, optional
        The mealpy environment, needed if there are mealpy cells.
    scheduler : str, optional
        Address of a Dask scheduler: fan the tasks out with
        ``reproduction.fanout.run_many`` instead of the pool.
    progress : bool
        Show a tqdm bar (if tqdm is installed).

    Returns
    -------
    RunReport
    """
    start = time.perf_counter()
    unique = list(dict.fromkeys(cells))
    todo = cache.missing(unique)
    report = RunReport(requested=len(unique), from_cache=len(unique) - len(todo))
    tasks = plan_tasks(todo, mealpy_env)
    if not tasks:
        report.wall_seconds = time.perf_counter() - start
        return report
    if scheduler is not None:
        results: Iterable = _dask_results(tasks, scheduler)
    elif processes > 1 and len(tasks) > 1:
        results = _pool_results(tasks, processes)
    else:
        results = map(run_task, tasks)
    bar = progress_bar(len(todo), desc, progress)
    try:
        for task, outs, error in results:
            if error is not None:
                report.failed.append({"cells": [c.as_dict() for c in task.cells], "traceback": error})
            else:
                for cell, out in zip(task.cells, outs, strict=True):
                    cache.put(cell, out)
                    report.computed += 1
                    if on_result is not None:
                        on_result(cell, out)
            bar.update(len(task.cells))
    finally:
        bar.close()
    report.wall_seconds = time.perf_counter() - start
    return report
