"""Run islands on a Dask cluster: one task per island and epoch, the state kept on the worker.

Each island's state (a one-island :class:`~island_aoa.island.IslandStack`,
generator included) lives in a store of the worker process that advanced it
last, keyed by run and island.  An epoch's task for an island is sent to
that worker and carries only the epoch's length and the island's
immigrants; it advances the stored state in place and returns the island's
report.  Nothing is shipped or copied per epoch but the report.

A worker that is lost takes its islands' states with it.  The next task of
such an island runs elsewhere, finds no state and says so
(the task returns no report); the backend then sends a *rebuild*: the run's
pickled problem and strategy, the island's base state (its seed, or the
last checkpoint) and the steps (lengths and immigrants) taken since, which
the worker replays before the epoch.  Every step is deterministic, so the
run ends bit-identical to an uninterrupted one.  Every
``checkpoint_seconds`` the states are fetched here once, which bounds the
replay.  Dask itself is imported only when a :class:`DaskBackend` is made.
"""

from __future__ import annotations

import contextlib
import copy
import importlib
import re
import socket
import struct
import sys
import time
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import dill
import numpy as np

from ..island import IslandReport, IslandStack, advance_stack, init_stack, island_reports
from ..migration import Immigrants
from .base import Backend, RunSpec, WorkerDied
from .pickling import dumps_run, loads_run

__all__ = [
    "DEFAULT_CHECKPOINT_SECONDS",
    "DEFAULT_TIMEOUT",
    "INSTALL_HINT",
    "DaskBackend",
    "Rebuild",
    "connect",
    "gather_in_order",
    "import_distributed",
    "is_dask_target",
    "island_task",
    "wait_for_a_worker",
]

#: How long to try to reach a scheduler before giving up, in seconds
DEFAULT_TIMEOUT = 10.0
#: Run time after which the states are fetched once, bounding what a lost worker costs to replay
DEFAULT_CHECKPOINT_SECONDS = 60.0
INSTALL_HINT = 'pip install "island_aoa[dask]"'
#: a Dask message announces its length first; anything longer than this is not a scheduler's greeting
_MAX_GREETING = 1 << 20


def import_distributed() -> Any:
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
    other strings (``"2"``) are not.  Never imports Dask.

    >>> is_dask_target("tcp://10.0.0.5:8786"), is_dask_target("2")
    (True, False)
    """
    if isinstance(workers, str):
        return _ADDRESS.fullmatch(workers.strip()) is not None
    distributed = sys.modules.get("distributed")
    if distributed is None:
        return False
    return isinstance(workers, (distributed.Client, distributed.deploy.Cluster))


def connect(target: Any, timeout: float = DEFAULT_TIMEOUT) -> Any:
    """A new ``distributed.Client`` of ``target``: a ``tcp://`` scheduler address, ``host:port``, or a cluster.

    Every step of the connection runs under one deadline, ``timeout``
    seconds from the call: for an address, a plain-socket check (nothing
    listening, an endpoint that stays silent, one that is not a Dask
    scheduler, such as an HTTP port), then the Client's whole start
    (connection, handshake, registration).  Any failure or overrun raises
    ConnectionError naming the address; the half-made Client is closed and
    its IO-loop thread stopped, so nothing is left to hold up the exit.
    """
    distributed = import_distributed()
    deadline = time.monotonic() + timeout
    shown = target
    if isinstance(target, str):
        address = target.strip()
        scheme, _, rest = address.rpartition("://")
        if scheme not in ("", "tcp"):
            raise ValueError(
                f"{address!r}: only tcp:// scheduler addresses (or host:port) can be given as a string; for "
                f"{scheme}://, create the distributed.Client yourself (tls:// needs its security settings) "
                f"and pass it as workers="
            )
        host, _, port = rest.rpartition(":")
        # ASCII digits only ("8²" passes str.isdigit), and a port a socket can have
        if not host or not (port.isascii() and port.isdigit() and 0 < int(port) < 65536):
            raise ValueError(
                f"{address!r} is not a Dask scheduler address such as 'tcp://10.0.0.5:8786' (a host, then a "
                f"port from 1 to 65535)"
            )
        _probe(address, host.strip("[]"), int(port), timeout, deadline)
        target, shown = f"tcp://{rest}", address
    return _start_client(distributed, target, timeout, deadline, f"{shown!r}")


def _start_client(distributed: Any, target: Any, timeout: float, deadline: float, shown: str) -> Any:
    """``distributed.Client(target)`` started on an IO loop of its own, the whole start bounded by ``deadline``.

    ``Client(...)`` in its synchronous form gives ``timeout`` to each step of
    its start separately and has no bound on the whole: an endpoint that sends
    half a frame holds it for minutes.  So the Client is made in its
    asynchronous form inside a loop thread of ours and awaited under
    ``wait_for``.  Used from this thread it then works synchronously (as a
    Client made inside a worker task does); its loop runner shares our loop
    (``LoopRunner`` counts its users), so ``client.close()`` stops the thread.
    """
    from distributed.utils import LoopRunner, sync

    runner = LoopRunner(asynchronous=False)
    runner.start()
    made: list[Any] = []

    async def start() -> Any:
        client = distributed.Client(target, asynchronous=True, timeout=timeout, set_as_default=False)
        made.append(client)
        return await client

    try:
        client = sync(runner.loop, start, callback_timeout=max(0.001, deadline - time.monotonic()))
    except BaseException as exc:
        for half_made in made:
            _abandon(half_made)
        with contextlib.suppress(Exception):
            runner.stop(timeout=1)
        if not isinstance(exc, Exception):
            raise
        kind = (
            type(exc).__name__
            if type(exc).__module__ == "builtins"
            else f"{type(exc).__module__}.{type(exc).__name__}"
        )
        why = "no complete answer in time" if isinstance(exc, TimeoutError) else f"{kind.lstrip('_')}: {exc}"
        raise ConnectionError(
            f"could not connect to the Dask scheduler at {shown} within {timeout:g} s ({why}); is it a "
            f"Dask scheduler, of a compatible version?"
        ) from None
    runner.stop()  # hands the loop to the client's own runner: client.close() stops it
    return client


def _abandon(client: Any) -> None:
    """Close a Client whose start failed, briefly; never let its ``__del__`` try again at exit."""
    try:
        client.close(timeout=0.25)  # from this thread: closes on the loop, then releases its hold on it
    except Exception:
        client.status = "closed"  # a close that did not finish: __del__ would wait for it again
        with contextlib.suppress(Exception):
            client._loop_runner.stop(timeout=0.5)  # its hold on the loop, which close() did not reach


def _probe(address: str, host: str, port: int, timeout: float, deadline: float) -> None:
    """Check that a Dask scheduler answers at ``host:port``: it greets first, with its message's length."""
    failed = f"could not reach the Dask scheduler at {address!r} within {timeout:g} s"
    try:
        sock = socket.create_connection((host, port), timeout=max(0.001, deadline - time.monotonic()))
    except OSError as exc:
        raise ConnectionError(f"{failed}: {exc}") from exc
    greeting = b""
    with sock:
        try:
            while len(greeting) < 8:
                sock.settimeout(max(0.001, deadline - time.monotonic()))
                chunk = sock.recv(8 - len(greeting))
                if not chunk:
                    raise ConnectionError(f"{failed}: it closed the connection without a word")
                greeting += chunk
        except TimeoutError as exc:
            raise ConnectionError(
                f"{failed}: it accepted the connection but sent nothing (a scheduler greets at once; an HTTP "
                f"port, such as the dashboard's, stays silent like this)"
            ) from exc
        except OSError as exc:
            raise ConnectionError(f"{failed}: {exc}") from exc
    (length,) = struct.unpack("<Q", greeting)
    if greeting.startswith(b"HTTP") or not 0 < length <= _MAX_GREETING:
        raise ConnectionError(
            f"{address!r} answered, but not as a Dask scheduler does (it sent {greeting!r})"
        )


def wait_for_a_worker(client: Any, timeout: float) -> None:
    """Wait up to ``timeout`` s for the cluster of ``client`` to have a worker; ConnectionError if none comes.

    Tasks sent to a scheduler without workers wait for ever, silently.
    """
    if client.scheduler_info().get("workers"):
        return
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (TimeoutError, OSError) as exc:
        address = getattr(client.scheduler, "address", "?")
        raise ConnectionError(
            f"the Dask scheduler at {address!r} has no workers: none joined within {timeout:g} s "
            f"(start some with: dask worker {address})"
        ) from exc


# ---- on the workers: the store and the task -----------------------------------------

#: this worker process's islands: (run, island) -> (epoch, state); and (run) -> (problem, strategy)
_STATES: dict[tuple[str, int], tuple[int, IslandStack]] = {}
_RUNS: dict[str, tuple[Any, Any]] = {}


class _Raised(Exception):
    """A BaseException (KeyboardInterrupt, SystemExit) from a task, carried back as a value.

    Raised as itself it would take the worker down and come back, much later,
    as the scheduler's KilledWorker.
    """


@dataclass(frozen=True)
class Rebuild:
    """What a worker needs to recreate an island at ``epoch``: the run, a base state and the steps since."""

    payload: bytes  # the pickled (problem, strategy)
    seed: np.random.SeedSequence
    island_size: int
    maxiter: int
    initial: np.ndarray | None  # the island's initial rows (None: all drawn)
    base: IslandStack | None  # a checkpoint, or the state the run started from; None: drawn from the seed
    steps: tuple[tuple[int, dict | None], ...]  # (iterations, immigrants) of every epoch after the base


def island_task(
    run: str,
    island: int,
    epoch: int,
    step: tuple[int, dict | None] | None,
    report_size: int,
    keep_copy: bool,
    rebuild: Rebuild | None = None,
    want_state: bool = False,
) -> tuple[IslandReport | IslandStack | None, str]:
    """Take island ``island`` of ``run`` to ``epoch`` on this worker; return (its report, the worker's address).

    The report is None when the island's state is not on this worker and no
    ``rebuild`` came with the task.

    ``step`` is the epoch's ``(iterations, immigrants)``, or None when the
    island is already at ``epoch`` (the start, or a snapshot).  With
    ``want_state`` a copy of the state is returned instead of the report.
    ``keep_copy`` keeps the state from before the step, so that a retry of
    a step that raised starts from it.
    """
    from distributed import get_worker

    try:
        here = get_worker().address
    except ValueError:  # called outside a worker
        here = ""
    try:
        if rebuild is not None:
            _RUNS[run] = loads_run(rebuild.payload)
            problem, strategy = _RUNS[run]
            if rebuild.base is not None:
                state = copy.deepcopy(rebuild.base)
            else:
                state = init_stack(
                    problem,
                    strategy,
                    [island],
                    [rebuild.seed],
                    rebuild.island_size,
                    rebuild.maxiter,
                    rebuild.initial,
                )
            for iterations, immigrants in rebuild.steps:
                advance_stack(state, problem, strategy, iterations, immigrants, report_size)
            _STATES[run, island] = (epoch - 1 if step else epoch, state)
        held = _STATES.get((run, island))
        if run not in _RUNS or held is None or held[0] != (epoch - 1 if step else epoch):
            return None, here  # not here: lost with its worker, or the task was moved (work stealing)
        state = held[1]
        if step is None:
            if want_state:
                return copy.deepcopy(state), here  # a copy: an in-process worker would share it otherwise
            return island_reports(state, np.empty((1, 0)), report_size)[0], here
        problem, strategy = _RUNS[run]
        before = copy.deepcopy(state) if keep_copy else None
        try:
            (report,) = advance_stack(state, problem, strategy, step[0], step[1], report_size)
        except BaseException:
            if before is None:
                _STATES.pop((run, island), None)  # half advanced: of no use
            else:
                _STATES[run, island] = (epoch - 1, before)
            raise
        _STATES[run, island] = (epoch, state)
        return report, here
    except Exception:
        raise
    except BaseException as exc:
        raise _Raised(dill.dumps(exc)) from None


def _forget(run: str) -> None:
    """Drop ``run``'s islands from this worker's store."""
    _RUNS.pop(run, None)
    for key in [k for k in _STATES if k[0] == run]:
        _STATES.pop(key, None)


# ---- the backend ---------------------------------------------------------------------


class DaskBackend(Backend):
    """Islands on a Dask cluster, each kept on a worker between epochs.

    Parameters
    ----------
    client_or_address : distributed.Client, Cluster or str
        A Client is used as given and left open.  A ``tcp://`` scheduler
        address (or ``host:port``) or a cluster object gets a Client of its
        own, which :meth:`close` closes; the cluster itself is never closed.
    timeout : float
        Seconds to reach the scheduler before raising ConnectionError.
    retries : int
        Times the scheduler re-runs a task whose objective *raised* (a
        transient failure); the state before the epoch is then kept as a copy.
        Lost workers never need it.
    checkpoint_seconds : float or None
        At the first epoch end this long after the start or the last
        checkpoint, fetch the states here: a lost island is then replayed
        from there, not from the start.  None: never.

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
        if not (isinstance(timeout, (int, float)) and timeout > 0):
            raise ValueError(f"timeout must be a positive number of seconds; got {timeout!r}")
        self.retries, self.timeout, self.checkpoint_seconds = retries, float(timeout), checkpoint_seconds
        if isinstance(client_or_address, distributed.Client):
            self.client, self._owns_client = client_or_address, False
        else:
            self.client, self._owns_client = connect(client_or_address, self.timeout), True
        self._run = ""
        self._epoch = 0
        self._where: list[str | None] = []
        try:
            wait_for_a_worker(self.client, self.timeout)
        except BaseException:
            if self._owns_client:
                self.client.close()
            raise

    # -- Backend interface -------------------------------------------------------------

    def start(self, spec: RunSpec) -> list[IslandReport]:
        """Create every island of ``spec`` on the cluster (one task per island); their reports, in island order."""
        payload = dumps_run(spec.problem, spec.strategy, "the Dask workers")  # before any task
        self._release()
        self._run, self._epoch, self._spec, self._payload = f"island-aoa-{uuid.uuid4().hex}", 0, spec, payload
        n = spec.islands
        self._base: Sequence[IslandStack | None] = [
            None if spec.state is None else spec.state[i] for i in range(n)
        ]
        self._steps: list[list[tuple[int, dict | None]]] = [[] for _ in range(n)]
        self._where = [None] * n
        self._base_epoch, self._last_checkpoint = 0, time.monotonic()
        return self._round([None] * n, rebuild=True)

    def advance(self, iterations: int, immigrants: dict[int, list[Immigrants]]) -> list[IslandReport]:
        """Run every island ``iterations`` iterations where its state lives; ``immigrants`` by global island id."""
        if not self._run:
            raise RuntimeError("advance() called before start()")
        self._epoch += 1
        steps = [
            (iterations, {i: list(immigrants[i])} if i in immigrants else None)
            for i in range(len(self._where))
        ]
        reports = self._round(steps)
        for mine, step in zip(self._steps, steps, strict=True):
            mine.append(step)
        if (
            self.checkpoint_seconds is not None
            and time.monotonic() - self._last_checkpoint >= self.checkpoint_seconds
        ):
            self.checkpoint()
        return reports

    def snapshot(self) -> list[IslandStack]:
        """The islands' current states, fetched from the workers, in island order."""
        if not self._run:
            raise RuntimeError("snapshot() called before start()")
        return self._round([None] * len(self._where), what="state")

    def checkpoint(self) -> None:
        """Fetch the states here: a lost island is rebuilt from them rather than from the start."""
        self._base, self._base_epoch = self.snapshot(), self._epoch
        self._steps = [[] for _ in self._base]
        self._last_checkpoint = time.monotonic()

    def close(self) -> None:
        """Release the run's states on the workers, and the Client if this backend opened it."""
        self._release()
        if self._owns_client:
            self.client.close()

    # -- internals -----------------------------------------------------------------------

    def _rebuild(self, island: int) -> Rebuild:
        spec = self._spec
        initial = spec.initial_of([island])
        return Rebuild(
            self._payload,
            spec.seeds[island],
            spec.island_size,
            spec.maxiter,
            initial,
            self._base[island],
            tuple(self._steps[island]),
        )

    def _round(self, steps: list, rebuild: bool = False, what: str = "epoch") -> list:
        """One task per island (a rebuild where a state was lost); results in island order."""
        todo = {i: rebuild for i in range(len(steps))}
        results: list = [None] * len(steps)
        for attempt in range(4):
            # one client.map per destination worker: one message to the scheduler for each, not per island
            groups: dict[tuple, list[int]] = {}
            for i, again in todo.items():
                groups.setdefault((again, None if again else self._where[i]), []).append(i)
            futures: dict[int, Any] = {}
            for (again, where), ids in groups.items():
                placed = {} if where is None else {"workers": [where], "allow_other_workers": True}
                mapped = self.client.map(
                    island_task,
                    [self._run] * len(ids),
                    ids,
                    [self._epoch] * len(ids),
                    [steps[i] for i in ids],
                    [self._spec.report_size] * len(ids),
                    [self.retries > 0] * len(ids),
                    [self._rebuild(i) if again else None for i in ids],
                    [what == "state"] * len(ids),
                    key=[self._key(what, i, again, attempt) for i in ids],
                    retries=self.retries,
                    pure=False,
                    **placed,
                )
                futures.update(zip(ids, mapped, strict=True))
            futures = dict(sorted(futures.items()))
            done = dict(zip(futures, gather_in_order(self.client, list(futures.values())), strict=True))
            for f in futures.values():
                f.release()
            missing = [i for i, (out, _) in done.items() if out is None]
            for i, (out, here) in done.items():
                if out is not None:
                    results[i], self._where[i] = out, here
            if not missing:
                return results
            # a task moved off a live worker (work stealing) goes back there once; else, a rebuild
            alive = set(self.client.scheduler_info()["workers"]) if attempt == 0 else set()
            todo = {i: todo[i] or self._where[i] not in alive for i in missing}
        raise RuntimeError(f"islands {sorted(todo)} could not be rebuilt on the cluster after 4 attempts")

    def _key(self, what: str, island: int, rebuild: bool, attempt: int) -> str:
        """``<run>-<what>[-rebuild<base epoch>]-<island>-<epoch>-<attempt>``, as the dashboard shows it."""
        kind = f"{what}-rebuild{self._base_epoch}" if rebuild else what
        return f"{self._run}-{kind}-{island}-{self._epoch}-{attempt}"

    def _release(self) -> None:
        if self._run and self.client.status == "running":
            try:
                self.client.run(_forget, self._run)
            except Exception:  # workers gone: their stores went with them
                pass
        self._run = ""


def gather_in_order(client: Any, futures: list) -> list:
    """The futures' results; the first failure in list order re-raised as the caller's error.

    Waits for all of them first, so which is raised does not depend on
    timing.  A
    BaseException from a task comes back as its own type; a task that kept
    killing its workers raises :class:`~island_aoa.backends.WorkerDied`.
    """
    distributed = import_distributed()
    gathered = client.gather(futures, errors="skip")  # waits for all, finished or failed
    if len(gathered) == len(futures):
        return gathered
    values = iter(gathered)
    results = []
    for f in futures:
        if f.status == "finished":
            results.append(next(values))
            continue
        exc = f.exception()
        island = _island_of(f.key)
        if isinstance(exc, _Raised):
            original = dill.loads(exc.args[0])
            original.island = island
            if hasattr(original, "add_note"):
                original.add_note(f"raised by island {island} in a Dask task")
            raise original from None
        if isinstance(exc, distributed.KilledWorker):
            raise WorkerDied(
                f"island {island}'s task ended every Dask worker that ran it (os._exit, a crash, a signal or "
                f"running out of memory) until the scheduler gave up (distributed.scheduler.allowed-failures): {exc}",
                islands=() if island is None else (island,),
            ) from exc
        f.result()  # the task's own exception, with its traceback
    return results


def _island_of(key: Any) -> int | None:
    """The island a task key names (``...-<island>-<epoch>-<attempt>``), or None for another key."""
    parts = str(key).split("-")
    return int(parts[-3]) if str(key).startswith("island-aoa-") and parts[-3].isdigit() else None
