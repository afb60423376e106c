"""Run islands on a Dask cluster: one task per island and epoch.

Each island is a chain of tasks on the cluster.  A task's inputs are the
island's whole state (a one-island :class:`~island_aoa.island.IslandStack`,
generator included), the problem, the strategy, the epoch length and the
island's immigrants, and it returns the new state and the island's report::

    init_island(problem, strategy, island, seed, ...)      -> (state_0, report_0)
    advance_island(state_k, problem, strategy, ...)        -> (state_k+1, report_k+1)

Only the reports come back to this process; the states stay on the workers
as futures from one epoch to the next.  Every task is a pure function of its
inputs and every input is either a literal held in the scheduler's task
specification or the output of another such task (the problem and the
strategy included: they are sent once per run, as the specification of a
task that unpickles them, rather than scattered, because scattered data has
no lineage and would be lost for good with the worker holding it).  So
when a worker dies, the scheduler recomputes whatever it held, back along
the island's chain as far as needed, and the run ends bit-identical to an
uninterrupted one.  How far back is bounded by checkpoints: every
``checkpoint_seconds`` the current states are fetched once and sent back as
literals in the next epoch's tasks, which starts the chains afresh.

Dask itself is imported only when a :class:`DaskBackend` is made; without it
the error names the optional extra to install.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import copy
import importlib
import operator
import re
import sys
import time
import uuid
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..island import IslandReport, IslandStack, Migrants, Strategy, advance_stack, init_stack, island_reports
from ..problem import Problem
from .base import Backend, RunSpec

__all__ = [
    "DEFAULT_CHECKPOINT_SECONDS",
    "DEFAULT_TIMEOUT",
    "INSTALL_HINT",
    "DaskBackend",
    "advance_island",
    "connect",
    "import_distributed",
    "init_island",
    "is_dask_target",
]

#: How long to try to reach a scheduler before giving up, in seconds
DEFAULT_TIMEOUT = 10.0
#: Run time after which the states are fetched once, so a lost worker costs about this much island work at most
DEFAULT_CHECKPOINT_SECONDS = 60.0
INSTALL_HINT = 'pip install "island_aoa[dask]"'


def import_distributed():
    """The ``distributed`` module, or an ImportError that names the extra to install."""
    try:
        return importlib.import_module("distributed")
    except ImportError as exc:
        raise ImportError(
            f"running islands on a Dask cluster needs dask.distributed, an optional extra: {INSTALL_HINT}"
        ) from exc


_ADDRESS = re.compile(r"[A-Za-z0-9+.-]+://\S+|[^\s:/]+:\d+")


def is_dask_target(workers: Any) -> bool:
    """Whether ``workers`` names a Dask cluster: a scheduler address, a Client or a Cluster.

    An address is ``scheme://...`` (``tcp://10.0.0.5:8786``) or ``host:port``;
    other strings (``"2"``) are not.  Never imports Dask: a Client or a
    Cluster exists only if it is imported already.
    """
    if isinstance(workers, str):
        return _ADDRESS.fullmatch(workers.strip()) is not None
    distributed = sys.modules.get("distributed")
    if distributed is None:
        return False
    return isinstance(workers, (distributed.Client, distributed.deploy.Cluster))


def connect(target: Any, timeout: float = DEFAULT_TIMEOUT):
    """A new ``distributed.Client`` of ``target`` (a scheduler address or a cluster object).

    Raises ConnectionError if the scheduler cannot be reached within ``timeout`` seconds.
    """
    distributed = import_distributed()
    try:
        if isinstance(target, str) and (target.startswith("tcp://") or "://" not in target):
            # A Client that fails to connect still tries to close itself when
            # collected, for another 2 x timeout; a bare connection first avoids
            # that (tls:// and other schemes need the Client's security settings).
            _probe(distributed, target, timeout)
        return distributed.Client(target, timeout=timeout, set_as_default=False)
    except OSError as exc:  # TimeoutError and connection errors
        raise ConnectionError(
            f"could not reach the Dask scheduler at {target!r} within {timeout:g} s: {exc}"
        ) from exc
    except ValueError as exc:
        raise ValueError(
            f"{target!r} is not a Dask scheduler address such as 'tcp://10.0.0.5:8786': {exc}"
        ) from exc


def _probe(distributed: Any, address: str, timeout: float) -> None:
    """Open and drop one connection to ``address`` (raising OSError within ``timeout``)."""

    async def connect_once() -> None:
        comm = await distributed.comm.connect(address, timeout=timeout)
        comm.abort()

    # in a thread of its own, so that it works under a running event loop (Jupyter) too
    with concurrent.futures.ThreadPoolExecutor(1) as pool:
        pool.submit(asyncio.run, connect_once()).result()


# ---- the tasks: module-level pure functions of their inputs -----------------------


def _loads(payload: bytes) -> Any:
    """Unpickle what the coordinator pickled (on a worker)."""
    import cloudpickle

    try:
        return cloudpickle.loads(payload)
    except Exception as exc:
        if hasattr(exc, "add_note"):
            exc.add_note(
                "while loading the problem or strategy on a Dask worker: the objective's "
                "module and island_aoa must be importable on every worker"
            )
        raise


def init_island(
    problem: Problem,
    strategy: Strategy,
    island: int,
    seed: np.random.SeedSequence,
    island_size: int,
    maxiter: int,
    migrants: int,
    initial: np.ndarray | None = None,
) -> tuple[IslandStack, IslandReport]:
    """Create island ``island`` from its seed and evaluate its initial population."""
    state = init_stack(problem, strategy, [island], [seed], island_size, maxiter, initial)
    return state, island_reports(state, np.empty((1, 0)), migrants)[0]


def advance_island(
    island_state: IslandStack,
    problem: Problem,
    strategy: Strategy,
    iterations: int,
    immigrants: dict[int, Sequence[Migrants]] | None,
    migrants: int,
) -> tuple[IslandStack, IslandReport]:
    """One epoch of one island: a new state and the island's report.

    The input state is copied, never changed: the scheduler may hold on to
    it and run this task again (after a worker loss), and the rerun must
    start from the same state and generator position.
    """
    state = copy.deepcopy(island_state)
    (report,) = advance_stack(state, problem, strategy, iterations, immigrants, migrants)
    return state, report


# ---- the backend ---------------------------------------------------------------------


class DaskBackend(Backend):
    """Islands as chains of tasks on a Dask cluster.

    Parameters
    ----------
    client_or_address : distributed.Client, Cluster or str
        A Client is used as given and left open.  A scheduler address
        (``"tcp://host:8786"``) or a cluster object (``LocalCluster``,
        ``dask_jobqueue.SLURMCluster``, ...) gets a Client of its own, which
        :meth:`close` closes; the cluster itself is never closed here.
    timeout : float
        Seconds to try to reach the scheduler before raising ConnectionError.
    retries : int
        Times the scheduler re-runs a task whose objective *raised*.  A
        deterministic objective raises again, so the default is 0; lost
        workers never need it (the scheduler reschedules and recomputes on
        its own, up to ``distributed.scheduler.allowed-failures`` deaths per
        task).  Raise it only for objectives that fail transiently.
    checkpoint_seconds : float or None
        At the first epoch end after this many seconds since the start or the
        last checkpoint, :meth:`checkpoint`: fetch the states here and send
        them back with the next epoch's tasks.  A lost worker then costs at
        most the islands' work since the last checkpoint, and the scheduler
        forgets the tasks before it.  None: never (a loss replays the lost
        islands from the start of the run).

    Notes
    -----
    Between checkpoints the coordinator receives only the islands'
    reports; the states stay on the workers.  One backend may run many
    ``minimize`` calls one after another; each run's tasks have keys unique
    to the run, so nothing is shared or deduplicated between runs.  Use it
    as a context manager so the last run's states are released from the
    cluster.

    Examples
    --------
    >>> from dask.distributed import Client, LocalCluster          # doctest: +SKIP
    >>> import island_aoa                                            # doctest: +SKIP
    >>> with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
    ...     res = island_aoa.minimize(island_aoa.get_benchmark("F9", dim=5), maxiter=100, seed=0,
    ...                               workers=client)               # doctest: +SKIP
    >>> res.nfev                                                     # doctest: +SKIP
    4040
    """

    def __init__(
        self,
        client_or_address: Any,
        *,
        timeout: float = DEFAULT_TIMEOUT,
        retries: int = 0,
        checkpoint_seconds: float | None = DEFAULT_CHECKPOINT_SECONDS,
    ) -> None:
        distributed = import_distributed()
        if isinstance(retries, bool) or not isinstance(retries, int) or retries < 0:
            raise ValueError(f"retries must be an integer >= 0; got {retries!r}")
        if checkpoint_seconds is not None and not checkpoint_seconds >= 0:
            raise ValueError(f"checkpoint_seconds must be >= 0 or None; got {checkpoint_seconds!r}")
        self.retries = retries
        self.timeout = float(timeout)
        self.checkpoint_seconds = checkpoint_seconds
        self._last_checkpoint = 0.0
        if isinstance(client_or_address, distributed.Client):
            self.client, self._owns_client = client_or_address, False
        else:
            self.client, self._owns_client = connect(client_or_address, self.timeout), True
        self._prefix = ""
        self._epoch = 0
        self._setup: list = []  # the problem and strategy futures of the current run
        # One state per island, in island order: a future, or after a checkpoint the state itself
        self._states: list = []

    @property
    def states(self) -> tuple:
        """The islands' current states, in island order: futures, or the states right after a checkpoint."""
        return tuple(self._states)

    def checkpoint(self) -> None:
        """Fetch the islands' current states into this process, to send with the next epoch's tasks.

        Their values then sit in the scheduler's task specifications, which
        survive any worker: a later loss is recomputed from here, not from
        the start, and the tasks before are forgotten.
        """
        distributed = import_distributed()
        futures = [s for s in self._states if isinstance(s, distributed.Future)]
        if futures:
            values = gather_in_order(self.client, futures)
            for f in futures:
                f.release()
            self._states = values
        self._last_checkpoint = time.monotonic()

    def keys(self, what: str, epoch: int) -> list[str]:
        """The keys of this run's tasks of kind ``what`` at ``epoch`` (0: the start).

        Kinds: "init" (epoch 0) and "advance" (the step tasks), "state",
        "report".
        """
        return [f"{self._prefix}-{what}-{i}-{epoch}" for i in range(len(self._states))]

    # -- Backend interface -------------------------------------------------------------

    def start(self, spec: RunSpec) -> list[IslandReport]:
        problem, strategy, seeds, migrants = spec.problem, spec.strategy, spec.seeds, spec.report_size
        self._release()
        self._prefix = f"island-aoa-{uuid.uuid4().hex}"
        self._epoch = 0
        self._last_checkpoint = time.monotonic()
        self.migrants = migrants
        submit = self.client.submit
        self._setup = [
            submit(_loads, _dumps(obj, what), key=f"{self._prefix}-{what}")
            for obj, what in ((problem, "problem"), (strategy, "strategy"))
        ]
        n = len(seeds)
        steps = self.client.map(
            init_island,
            *_each(n, *self._setup),
            range(n),
            seeds,
            *_each(n, spec.island_size, spec.maxiter, migrants),
            [spec.initial_of([i]) for i in range(n)],
            key=self._keys("init", n),
            retries=self.retries,
        )
        return self._split(steps)

    def advance(self, iterations: int, immigrants: dict[int, list[Migrants]]) -> list[IslandReport]:
        if not self._states:
            raise RuntimeError("advance() called before start()")
        self._epoch += 1
        n = len(self._states)
        mine = [{i: list(immigrants[i])} if i in immigrants else None for i in range(n)]
        steps = self.client.map(
            advance_island,
            self._states,
            *_each(n, *self._setup),
            [iterations] * n,
            mine,
            [self.migrants] * n,
            key=self._keys("advance", n),
            retries=self.retries,
        )
        return self._split(steps)

    def close(self) -> None:
        self._release()
        if self._owns_client:
            self.client.close()

    # -- internals -----------------------------------------------------------------------

    def _keys(self, what: str, n: int) -> list[str]:
        # unique to the run (a random prefix), the kind of task, the island and the epoch
        return [f"{self._prefix}-{what}-{i}-{self._epoch}" for i in range(n)]

    def _split(self, steps: list) -> list[IslandReport]:
        """Keep each step's state on the cluster; fetch the reports (raising the first failure)."""
        n = len(steps)
        states = self.client.map(operator.getitem, steps, [0] * n, key=self._keys("state", n))
        reports = self.client.map(operator.getitem, steps, [1] * n, key=self._keys("report", n))
        # The previous states are dropped only now: their tasks stay in the
        # scheduler's graph as the lineage of the new ones.
        self._states = states
        results = gather_in_order(self.client, reports)
        if (
            self.checkpoint_seconds is not None
            and time.monotonic() - self._last_checkpoint >= self.checkpoint_seconds
        ):
            self.checkpoint()
        return results

    def _release(self) -> None:
        for f in self._states + self._setup:
            if hasattr(f, "release"):  # a state held here after a checkpoint is not a future
                f.release()
        self._states, self._setup = [], []


def gather_in_order(client: Any, futures: list) -> list:
    """The futures' results; if any failed, the exception of the first one in list order.

    Waits for all of them first, so which one is raised does not depend on
    which failed first in time.
    """
    results = client.gather(futures, errors="skip")
    if len(results) < len(futures):
        for f in futures:
            if f.status != "finished":
                f.result()  # re-raises the task's own exception, with its traceback
    return results


def _each(n: int, *values: Any) -> list[list]:
    """Each value repeated ``n`` times, one list per value (the columns of ``client.map``)."""
    return [[v] * n for v in values]


def _dumps(obj: Any, what: str) -> bytes:
    """Pickle ``obj`` here, so that an unpicklable objective fails at once and clearly."""
    import cloudpickle

    try:
        return cloudpickle.dumps(obj)
    except Exception as exc:
        raise TypeError(f"the {what} cannot be pickled to send it to Dask workers: {exc}") from exc
