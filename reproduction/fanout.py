"""Many independent seeded runs at once: in this process, in a process pool, or on Dask.

A run is described by a plain dict, a *task*::

    {"method": "apaoa", "problem": "F9", "dim": 30, "seed": 3, "options": {"maxiter": 500}}

``problem`` is a benchmark name (with an optional ``dim``) or a
:class:`~island_aoa.Problem`; ``options`` are further keyword arguments of
:func:`~island_aoa.minimize`.  :func:`run_one` is a module-level function of
the task alone, so :func:`run_many` gives the same results, bit for bit and
in the same order, whether it runs the tasks one after another, in local
worker processes or as tasks on a Dask cluster.  Each run itself is
in-process (``workers=1``): here the parallelism is across runs.

>>> from reproduction.fanout import make_tasks, run_many
>>> tasks = make_tasks(["apaoa"], ["F1"], seeds=[0, 1], dim=5, maxiter=20)
>>> [r.nfev for r in run_many(tasks)]
[840, 840]
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import numbers
import uuid
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

import numpy as np
from scipy.optimize import OptimizeResult

from island_aoa.backends.dask_backend import DEFAULT_TIMEOUT, connect, gather_in_order
from island_aoa.benchmarks import get_benchmark
from island_aoa.optimize import minimize
from island_aoa.problem import Problem
from reproduction.pool import map_in_processes

__all__ = ["add_parallel_arguments", "check_task", "make_tasks", "open_client", "run_many", "run_one"]

TASK_KEYS = frozenset({"method", "problem", "dim", "seed", "options"})
#: minimize arguments a task may not set in ``options``: each run is in-process and seeded by the task
RESERVED_OPTIONS = frozenset({"workers", "seed", "method", "callback"})


def check_task(task: Any) -> dict:
    """Validate a task (in the calling process, before anything is sent anywhere)."""
    if not isinstance(task, dict):
        raise TypeError(f"a task must be a dict; got {type(task).__name__}")
    unknown = set(task) - TASK_KEYS
    if unknown:
        raise ValueError(f"unknown task keys {sorted(unknown)}; a task has {sorted(TASK_KEYS)}")
    if "problem" not in task or "seed" not in task:
        raise ValueError(f"a task needs 'problem' and 'seed'; got keys {sorted(task)}")
    seed = task["seed"]
    if not (
        isinstance(seed, np.random.SeedSequence)
        or (isinstance(seed, numbers.Integral) and not isinstance(seed, bool) and int(seed) >= 0)
    ):
        raise ValueError(
            f"a task's seed must be a non-negative integer or a SeedSequence (runs must be "
            f"reproducible wherever they run); got {seed!r}"
        )
    problem = task["problem"]
    if not isinstance(problem, (str, Problem)) and not callable(problem):
        raise TypeError(
            f"a task's problem must be a benchmark name, a Problem or a function; "
            f"got {type(problem).__name__}"
        )
    if task.get("dim") is not None and not isinstance(problem, str):
        raise ValueError("'dim' applies only to a benchmark given by name")
    options = task.get("options", {})
    if not isinstance(options, dict):
        raise TypeError(f"a task's options must be a dict; got {type(options).__name__}")
    reserved = RESERVED_OPTIONS & set(options)
    if reserved:
        raise ValueError(
            f"options may not set {sorted(reserved)}: a task runs in one process, "
            f"seeded and with the method given by the task itself"
        )
    return task


def run_one(task: dict) -> OptimizeResult:
    """One seeded ``minimize`` run described by ``task`` (in this process)."""
    check_task(task)
    problem = task["problem"]
    if isinstance(problem, str):
        problem = get_benchmark(problem, task.get("dim"))
    return minimize(problem, method=task.get("method", "apaoa"), seed=task["seed"], **task.get("options", {}))


def make_tasks(
    methods: Iterable[str],
    problems: Iterable[str | Problem],
    seeds: Iterable[int],
    dim: int | None = None,
    **options: Any,
) -> list[dict]:
    """Every (method, problem, seed) combination, in that nesting order, with the same ``options``."""
    seeds = list(seeds)
    problems = list(problems)
    return [
        check_task(
            {
                "method": m,
                "problem": p,
                "dim": dim if isinstance(p, str) else None,
                "seed": s,
                "options": dict(options),
            }
        )
        for m, p, s in itertools.product(methods, problems, seeds)
    ]


def run_many(tasks: Sequence[dict], client: Any = None, processes: int | None = None) -> list[OptimizeResult]:
    """Run every task; the results, in task order, do not depend on where they ran.

    Parameters
    ----------
    tasks : sequence of dict
        See the module docstring; every task is checked here first.
    client : distributed.Client, optional
        Run each task as a Dask task on this client's cluster.
    processes : int, optional
        Without a client: run in this many local worker processes
        (:func:`~reproduction.pool.map_in_processes`: spawned, one
        run each at a time, all shut down before returning).  None or 1: one after another
        in this process.

    Returns
    -------
    list of OptimizeResult
        One per task.  If runs raise, the exception of the first failing task
        (in task order) is raised, as its own type; a task whose worker
        process kept dying raises :class:`~island_aoa.WorkerDied`.
    """
    tasks = [check_task(t) for t in tasks]
    if client is not None:
        return _run_on_dask(tasks, client)
    if processes is None:
        return [run_one(t) for t in tasks]
    return map_in_processes(run_one, tasks, processes)  # checks processes; 1 runs here


def _run_on_dask(tasks: list[dict], client: Any) -> list[OptimizeResult]:
    token = uuid.uuid4().hex
    # Keys unique to this call: the same task submitted twice is run twice, never merged.
    futures = client.map(run_one, tasks, key=[f"island-aoa-run-{token}-{i}" for i in range(len(tasks))])
    try:
        return gather_in_order(client, futures)
    finally:
        for f in futures:
            f.release()


@contextlib.contextmanager
def open_client(scheduler: str | None, timeout: float = DEFAULT_TIMEOUT) -> Iterator[Any]:
    """A Dask Client of the scheduler at ``scheduler`` (closed on exit), or None if it is None."""
    if scheduler is None:
        yield None
        return
    client = connect(scheduler, timeout)
    try:
        yield client
    finally:
        client.close()


def add_parallel_arguments(parser: argparse.ArgumentParser) -> None:
    """``--scheduler ADDRESS`` and ``--processes N``, for scripts built on :func:`run_many`."""
    group = parser.add_argument_group("where the runs go")
    group.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run on the Dask scheduler at ADDRESS, e.g. tcp://10.0.0.5:8786 "
        '(needs: pip install "island_aoa[dask]")',
    )
    group.add_argument(
        "--processes",
        metavar="N",
        type=int,
        default=None,
        help="without --scheduler: run in N local worker processes",
    )
