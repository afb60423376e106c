"""The Dask backend on a LocalCluster: same results as in-process, faults, errors, run_many."""

import http.server
import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections import Counter

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from distributed import Client, LocalCluster  # noqa: E402
from test_minimize import same_result  # noqa: E402

from island_aoa import WorkerDied, get_benchmark, minimize  # noqa: E402
from island_aoa.backends import ObjectiveNotPicklable, RunSpec, SerialBackend  # noqa: E402
from island_aoa.backends.dask_backend import DaskBackend  # noqa: E402
from island_aoa.island import Immigrants, split_stack  # noqa: E402
from island_aoa.methods import METHODS  # noqa: E402
from reproduction.fanout import make_tasks, open_client, run_many  # noqa: E402

# every test here starts or uses a LocalCluster
pytestmark = pytest.mark.slow

BOUNDS = [(-5.0, 5.0)] * 4


def sphere(x):
    return float(np.sum(x**2))


def sphere_rows(X):
    return (X**2).sum(axis=1)


class Boom(Exception):
    pass


_CALLS = Counter()  # per worker process


class DiesOnce:
    """sphere_rows, except that the process making the ``after``-th call dies, once per marker file."""

    def __init__(self, marker, after):
        self.marker, self.after = str(marker), after

    def __call__(self, X):
        _CALLS[self.marker] += 1
        if _CALLS[self.marker] == self.after:
            try:
                os.close(os.open(self.marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
            except FileExistsError:
                pass
            else:
                os.kill(os.getpid(), signal.SIGKILL)
        return sphere_rows(X)


def scheduler_tasks(dask_scheduler):
    return len(dask_scheduler.tasks)


def rebuild_keys(dask_scheduler):
    """Keys of the rebuild tasks the scheduler has seen: ``...-epoch-rebuild<base epoch>-<island>-<epoch>-<n>``."""
    return sorted({t[0] for t in dask_scheduler.transition_log if "-rebuild" in str(t[0])})


def held_islands():
    """The (run, island) pairs whose state this worker process holds."""
    from island_aoa.backends import dask_backend

    return sorted(dask_backend._STATES)


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None) as c:
        yield c


@pytest.fixture(scope="module")
def client(cluster):
    with Client(cluster, set_as_default=False) as c:
        yield c


@pytest.fixture
def two_workers(client):
    """After a test that kills a worker, wait for its nanny to bring it back."""
    yield client
    client.wait_for_workers(2, timeout=60)


def wait_until(condition, timeout=20.0):
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, "timed out"
        time.sleep(0.05)


# ---- same seed, same result ---------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_same_result_as_in_process(client, seed):
    kw = dict(maxiter=30, migration_interval=5, migrants=2, seed=seed, vectorized="rows")
    same_result(minimize(sphere_rows, BOUNDS, **kw), minimize(sphere_rows, BOUNDS, workers=client, **kw))


@pytest.mark.parametrize("case", ["scalar lambda", "noisy F7", "aoa, one island"])
def test_same_result_other_forms(client, case):
    if case == "scalar lambda":
        args, kw = (lambda x: float(np.sum((x - 0.5) ** 2)), BOUNDS), dict(maxiter=20)
    elif case == "noisy F7":  # its noise comes from the island's own generator
        args, kw = (get_benchmark("F7", dim=5),), dict(maxiter=20, migration_interval=4)
    else:
        args, kw = (get_benchmark("F9", dim=5),), dict(method="aoa", maxiter=20)
    same_result(minimize(*args, seed=7, **kw), minimize(*args, seed=7, workers=client, **kw))


def test_every_spelling_of_workers(cluster, client):
    kw = dict(maxiter=20, seed=3, vectorized="rows")
    expected = minimize(sphere_rows, BOUNDS, **kw)
    for workers in (client, cluster.scheduler_address, cluster):
        same_result(expected, minimize(sphere_rows, BOUNDS, workers=workers, **kw))
    with DaskBackend(client) as backend:  # one backend, several runs
        for _ in range(2):
            same_result(expected, minimize(sphere_rows, BOUNDS, workers=backend, **kw))
        assert [s.ids for s in backend.snapshot()] == [(0,), (1,), (2,), (3,)]
        # between runs a worker holds the last run's islands only
        assert sum(len(v) for v in client.run(held_islands).values()) == 4
    assert client.status == "running"  # a given client is left open
    # nothing of those runs is left on the cluster: no task, no state
    wait_until(lambda: client.run_on_scheduler(scheduler_tasks) == 0)
    assert all(v == [] for v in client.run(held_islands).values())


# ---- faults -------------------------------------------------------------------------


def kill_a_holder(client):
    """SIGKILL a worker that holds some islands' states; return those islands."""
    held = {w: v for w, v in client.run(held_islands).items() if v}
    victim = sorted(held)[0]
    islands = sorted(island for _, island in held[victim])
    pid = client.run(os.getpid, workers=[victim])[victim]
    os.kill(pid, signal.SIGKILL)
    wait_until(lambda: victim not in client.scheduler_info()["workers"])  # the loss is registered
    return islands


@pytest.mark.parametrize("checkpoint_at", [None, 10])
def test_worker_killed_between_epochs_is_rebuilt_and_replayed(two_workers, checkpoint_at):
    client = two_workers
    kw = dict(maxiter=60, migration_interval=10, seed=4, vectorized="rows")
    expected = minimize(sphere_rows, BOUNDS, **kw)
    lost = []
    before = set(client.run_on_scheduler(rebuild_keys))
    with DaskBackend(client, checkpoint_seconds=None) as backend:

        def callback(intermediate_result):
            if intermediate_result.nit == checkpoint_at:
                backend.checkpoint()
            if intermediate_result.nit == 30:
                lost.extend(kill_a_holder(client))

        got = minimize(sphere_rows, BOUNDS, workers=backend, callback=callback, **kw)
    same_result(expected, got)
    assert lost
    # the lost islands were rebuilt at epoch 4 from the start of the run (epoch 0) or from the checkpoint
    base = 0 if checkpoint_at is None else checkpoint_at // 10
    # keys: <run>-epoch-rebuild<base epoch>-<island>-<epoch>-<attempt>
    rebuilt = [
        k.split("-") for k in set(client.run_on_scheduler(rebuild_keys)) - before if "-epoch-rebuild" in k
    ]
    assert sorted(int(k[-3]) for k in rebuilt if k[-2] == "4") == lost
    assert all(k[-4] == f"rebuild{base}" for k in rebuilt if k[-2] == "4")


def test_between_epochs_the_scheduler_holds_nothing(client):
    kw = dict(maxiter=40, migration_interval=10, seed=6, vectorized="rows")
    expected = minimize(sphere_rows, BOUNDS, **kw)
    seen = []
    with DaskBackend(client, checkpoint_seconds=0) as backend:  # a checkpoint after every epoch

        def callback(intermediate_result):
            wait_until(lambda: client.run_on_scheduler(scheduler_tasks) == 0)
            seen.append(intermediate_result.nit)

        same_result(expected, minimize(sphere_rows, BOUNDS, workers=backend, callback=callback, **kw))
    assert seen == [10, 20, 30, 40]


def test_snapshot_and_a_start_from_states(client):
    problem = island_aoa_problem()
    seeds = tuple(np.random.SeedSequence(3).spawn(4))
    spec = RunSpec(problem, METHODS["apaoa"].strategy, seeds, 5, 30, 1)
    immigrants = {1: [Immigrants(np.zeros((1, 4)), np.zeros(1))]}
    serial = SerialBackend()
    serial.start(spec)
    serial.advance(4, immigrants)
    expected_states = [s.population.copy() for s in split_stack(serial.stack)]
    expected = serial.advance(6, {})
    with DaskBackend(client) as backend:
        backend.start(spec)
        backend.advance(4, immigrants)
        states = backend.snapshot()
        for got, want in zip(states, expected_states, strict=True):
            np.testing.assert_array_equal(got.population, want)
        backend.start(RunSpec(problem, METHODS["apaoa"].strategy, seeds, 5, 30, 1, state=tuple(states)))
        reports = backend.advance(6, {})
    for a, b in zip(reports, expected, strict=True):
        np.testing.assert_array_equal(a.best_x, b.best_x)
        np.testing.assert_array_equal(a.history, b.history)
        assert a.nfev == b.nfev


def island_aoa_problem():
    from island_aoa.problem import as_problem

    return as_problem(sphere_rows, BOUNDS, vectorized="rows")


@pytest.mark.parametrize("checkpoint_seconds", [None, 0])
def test_worker_killed_mid_task(two_workers, tmp_path, checkpoint_seconds):
    marker = tmp_path / "killed"
    kw = dict(maxiter=60, migration_interval=10, seed=5, vectorized="rows")
    expected = minimize(sphere_rows, BOUNDS, **kw)
    # a worker with two islands makes ~20 calls per epoch: the 25th is in the second epoch
    with DaskBackend(two_workers, checkpoint_seconds=checkpoint_seconds) as backend:
        got = minimize(DiesOnce(marker, after=25), BOUNDS, workers=backend, **kw)
    assert marker.exists()  # a worker process really died in a task
    same_result(expected, got)


# ---- errors -------------------------------------------------------------------------


def test_objective_exception_keeps_its_type_and_island(client):
    def bad(x):
        if x[0] > 4.0:
            raise Boom("too far")
        return sphere(x)

    with pytest.raises(Boom, match="too far") as info:
        minimize(bad, BOUNDS, maxiter=200, seed=0, workers=client)
    assert info.value.island in range(4)


@pytest.mark.parametrize("retries", [0, 1])
def test_an_objective_that_raises_is_run_once_per_retry(client, tmp_path, retries):
    log = tmp_path / "calls"

    def always_raises(X):
        with open(log, "a") as f:
            f.write("x\n")
        raise Boom("always")

    with DaskBackend(client, retries=retries) as backend:
        with pytest.raises(Boom) as info:
            minimize(always_raises, BOUNDS, maxiter=5, seed=0, vectorized="rows", workers=backend)
    assert info.value.island == 0  # the lowest-numbered island that failed
    assert log.read_text().count("x") == 4 * (1 + retries)


def test_unpicklable_objective_fails_at_once_with_the_error_of_the_process_backend(client):
    sock = socket.socket()
    try:
        f = lambda x: sphere(x) + 0 * sock.fileno()  # noqa: E731
        with pytest.raises(ObjectiveNotPicklable, match=r"Dask workers: fun .*closure variable 'sock'"):
            minimize(f, BOUNDS, maxiter=5, seed=0, workers=client)
        with pytest.raises(ObjectiveNotPicklable, match=r"worker processes: fun .*closure variable 'sock'"):
            minimize(f, BOUNDS, maxiter=5, seed=0, workers=2)
    finally:
        sock.close()


@pytest.mark.parametrize("exc_type", [KeyboardInterrupt, SystemExit])
def test_a_base_exception_in_a_task_comes_back_as_itself_promptly(client, exc_type):
    def bad(X):
        if (X[:, 0] > 4.0).any():
            raise exc_type("stop here")
        return sphere_rows(X)

    start = time.monotonic()
    with pytest.raises(exc_type, match="stop here") as info:
        minimize(bad, BOUNDS, maxiter=200, seed=0, vectorized="rows", workers=client)
    assert time.monotonic() - start < 5.0
    assert info.value.island in range(4)
    assert len(client.scheduler_info()["workers"]) == 2  # no worker was lost


def test_os_exit_in_a_task_names_the_island():
    import dask

    def exits(X):
        if (X[:, 0] > 4.0).any():
            os._exit(3)
        return sphere_rows(X)

    # the scheduler gives up on a task after allowed-failures + 1 worker deaths
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(n_workers=1, processes=True, threads_per_worker=1, dashboard_address=None) as c:
            with Client(c, set_as_default=False) as cl:
                with pytest.raises(WorkerDied, match=r"island \d's task ended every Dask worker that ran it"):
                    minimize(exits, BOUNDS, maxiter=200, seed=0, vectorized="rows", workers=cl)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_scheduler_fails_in_bounded_time():
    address = f"tcp://127.0.0.1:{free_port()}"
    start = time.monotonic()
    with pytest.raises(ConnectionError, match=r"could not reach the Dask scheduler at .* within 1 s"):
        DaskBackend(address, timeout=1)
    with pytest.raises(ConnectionError, match="could not reach"):
        with open_client(address, timeout=1):
            pass
    assert time.monotonic() - start < 5


class SilentServer:
    """A TCP server that accepts connections and never says a word."""

    def __init__(self):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen()
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.accepted = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                self.accepted.append(self.sock.accept()[0])
            except OSError:
                return

    def close(self):
        self.sock.close()
        for conn in self.accepted:
            conn.close()


class Quiet(http.server.BaseHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.mark.parametrize("endpoint", ["silent", "http"])
def test_an_endpoint_that_is_no_scheduler_gives_a_connection_error_in_time(endpoint):
    if endpoint == "silent":
        server = SilentServer()
        address, close = server.address, server.close
    else:
        httpd = http.server.HTTPServer(("127.0.0.1", 0), Quiet)
        threading.Thread(target=httpd.serve_forever, daemon=True).start()
        address, close = (
            f"tcp://127.0.0.1:{httpd.server_port}",
            lambda: (httpd.shutdown(), httpd.server_close()),
        )
    try:
        start = time.monotonic()
        with pytest.raises(
            ConnectionError, match=rf"{address}.*within 1 s: it accepted the connection but sent"
        ):
            DaskBackend(address, timeout=1)
        assert time.monotonic() - start < 2.5
    finally:
        close()


@pytest.mark.parametrize(
    "address", ["tls://127.0.0.1:8786", "ucx://127.0.0.1:8786", "inproc://127.0.0.1/1/2"]
)
def test_other_schemes_are_refused_at_once(address):
    start = time.monotonic()
    with pytest.raises(
        ValueError, match=r"only tcp:// scheduler addresses .* create the distributed.Client yourself"
    ):
        minimize(sphere, BOUNDS, maxiter=5, workers=address)
    assert time.monotonic() - start < 1


def test_a_failed_connection_does_not_hold_up_the_exit():
    server = SilentServer()
    code = (
        "import time, island_aoa\n"
        "start = time.monotonic()\n"
        f"for workers in ({server.address!r}, 'tls://127.0.0.1:1', 'tcp://127.0.0.1:{free_port()}'):\n"
        "    try:\n"
        "        island_aoa.minimize(lambda x: float((x ** 2).sum()), [(-1, 1)] * 2, maxiter=2,\n"
        "                            workers=island_aoa.backends.dask_backend.DaskBackend(workers, timeout=1))\n"
        "    except (ConnectionError, ValueError) as exc:\n"
        "        print(type(exc).__name__)\n"
        "print(round(time.monotonic() - start, 1))\n"
        "print(time.monotonic())\n"  # the last thing the script does: what follows is the exit
    )
    try:
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
        exited = time.monotonic()  # CLOCK_MONOTONIC: one clock for every process of the machine
    finally:
        server.close()
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[:3] == ["ConnectionError", "ValueError", "ConnectionError"]
    assert "Traceback" not in proc.stderr
    # the exit alone, from the script's last statement: not held up by a Client left behind
    assert exited - float(proc.stdout.split()[4]) < 3.0


class FakeEndpoint:
    """A TCP server in a thread that answers every connection with ``reply(conn)`` and then holds it open."""

    def __init__(self, reply):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen()
        self.address = f"tcp://127.0.0.1:{self.sock.getsockname()[1]}"
        self.accepted, self.reply = [], reply
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self):
        while True:
            try:
                conn = self.sock.accept()[0]
            except OSError:
                return
            self.accepted.append(conn)
            threading.Thread(target=self._answer, args=(conn,), daemon=True).start()

    def _answer(self, conn):
        try:
            self.reply(conn)
        except OSError:
            pass

    def close(self):
        self.sock.close()
        for conn in self.accepted:
            conn.close()


def half_frame(conn):
    conn.sendall(struct.pack("<Q", 100))  # a plausible length, then nothing


def length_then_junk(conn):
    conn.sendall(struct.pack("<Q", 40) + b"\x07" * 40)


def slow_handshake(conn):
    for byte in struct.pack("<Q", 100) + b"\x00" * 100:  # one byte every 0.1 s: the whole takes 11 s
        conn.sendall(bytes([byte]))
        time.sleep(0.1)


ENDPOINTS = {"half frame": half_frame, "length then junk": length_then_junk, "slow handshake": slow_handshake}


def io_loop_threads():
    return [t for t in threading.enumerate() if t.name == "IO loop"]


@pytest.mark.parametrize("behaviour", sorted(ENDPOINTS))
def test_an_endpoint_that_breaks_the_handshake_fails_within_the_timeout(behaviour):
    server = FakeEndpoint(ENDPOINTS[behaviour])
    before = len(io_loop_threads())
    try:
        start = time.monotonic()
        with pytest.raises(ConnectionError, match=rf"{server.address}.* within 2 s"):
            DaskBackend(server.address, timeout=2)
        assert time.monotonic() - start < 2 + 1.5  # timeout + 1 s, and a margin for a loaded machine
    finally:
        server.close()
    wait_until(lambda: len(io_loop_threads()) <= before, timeout=5)  # no IO-loop thread left running


EXIT_AFTER_A_BROKEN_HANDSHAKE = """
import struct, sys, threading, time
sys.path.insert(0, sys.argv[1])
from test_dask import ENDPOINTS, FakeEndpoint
from island_aoa.backends.dask_backend import DaskBackend
server = FakeEndpoint(ENDPOINTS[sys.argv[2]])
start = time.monotonic()
try:
    DaskBackend(server.address, timeout=1)
except ConnectionError as exc:
    print("ConnectionError", round(time.monotonic() - start, 2))
print(*sorted(t.name for t in threading.enumerate() if t.name == "IO loop"))
print(time.monotonic())  # the last thing the script does: what follows is the exit
"""


@pytest.mark.parametrize("behaviour", sorted(ENDPOINTS))
def test_a_broken_handshake_does_not_hold_up_the_exit(behaviour):
    proc = subprocess.run(
        [sys.executable, "-c", EXIT_AFTER_A_BROKEN_HANDSHAKE, os.path.dirname(__file__), behaviour],
        capture_output=True,
        text=True,
        timeout=60,
    )
    exited = time.monotonic()  # CLOCK_MONOTONIC: one clock for every process of the machine
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    outcome, took = lines[0].split()
    assert outcome == "ConnectionError" and float(took) < 1 + 1.5
    assert lines[1] == "", "an IO-loop thread outlived the failed connection"
    assert "Exception ignored" not in proc.stderr and "Traceback" not in proc.stderr, proc.stderr
    assert exited - float(lines[2]) < 3.0  # the exit alone, from the script's last statement


def test_a_connected_client_works_from_this_thread_and_its_close_stops_its_loop_thread():
    from island_aoa.backends.dask_backend import connect

    with LocalCluster(
        n_workers=1, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=":0"
    ) as c:
        before = len(io_loop_threads())
        client = connect(c.scheduler_address, timeout=10)
        try:
            assert len(io_loop_threads()) == before + 1
            assert client.submit(sum, [1, 2]).result(timeout=30) == 3  # synchronous use from here
        finally:
            client.close()
        wait_until(lambda: len(io_loop_threads()) == before, timeout=5)


def test_a_scheduler_without_workers_is_an_error_that_says_so():
    with LocalCluster(
        n_workers=0, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=":0"
    ) as empty:
        start = time.monotonic()
        with pytest.raises(
            ConnectionError, match=r"has no workers: none joined within 1 s \(start some with: dask worker"
        ):
            DaskBackend(empty.scheduler_address, timeout=1)
        with (
            Client(empty, set_as_default=False) as given,
            pytest.raises(ConnectionError, match="has no workers"),
        ):
            DaskBackend(given, timeout=1)
        assert time.monotonic() - start < 10


def test_a_worker_that_joins_within_the_timeout_is_waited_for():
    with LocalCluster(
        n_workers=0, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=":0"
    ) as cluster:
        timer = threading.Timer(0.5, cluster.scale, args=(1,))
        timer.start()
        try:
            backend = DaskBackend(cluster.scheduler_address, timeout=30)
            try:
                assert minimize(sphere, BOUNDS, maxiter=3, seed=0, workers=backend).nit == 3
            finally:
                backend.close()
        finally:
            timer.join()


# ---- many runs ----------------------------------------------------------------------


def test_run_many_on_the_cluster_equals_serial(client):
    tasks = make_tasks(["apaoa", "aoa"], ["F1", "F9"], seeds=[0, 1], dim=5, maxiter=30)
    tasks.append({"problem": get_benchmark("F7", dim=3), "seed": 2, "options": {"maxiter": 10}})
    serial = run_many(tasks)
    on_dask = run_many(tasks, client=client)
    assert len(on_dask) == len(tasks)
    for a, b in zip(serial, on_dask, strict=True):
        same_result(a, b)


def test_run_many_raises_the_first_failing_task(client):
    def bad(x):
        raise Boom("in a run")

    tasks = [
        {"problem": "F1", "dim": 2, "seed": 0, "options": {"maxiter": 3}},
        {"problem": bad, "seed": 1, "options": {"bounds": BOUNDS, "maxiter": 3}},
    ]
    with pytest.raises(Boom, match="in a run"):
        run_many(tasks, client=client)


# ---- the scaling study's quick mode ---------------------------------------------------


def test_cluster_scaling_quick(cluster, tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]),
        "MPLBACKEND": "Agg",
    }
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "reproduction.cluster_scaling",
            "--quick",
            "--scheduler",
            cluster.scheduler_address,
            "--out-dir",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=180,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    assert "T_cluster = R * (" in proc.stdout and "break-even in-process cost per evaluation" in proc.stdout
    assert "per-epoch overhead, 4 islands" in proc.stdout
    assert "bare round of 4 trivial tasks" in proc.stdout and "target <= 1.5" in proc.stdout
    for suffix in ("json", "md", "png"):
        assert (tmp_path / f"cluster-scaling.{suffix}").stat().st_size > 0
    assert (tmp_path / "cluster-scaling.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically, nothing left behind


@pytest.mark.parametrize(
    "address", ["tcp://localhost:8²", "tcp://localhost:99999", "tcp://localhost:0", "tcp://:80"]
)
def test_an_address_whose_port_is_not_a_port_is_refused_naming_it(address):
    from island_aoa.backends.dask_backend import connect

    with pytest.raises(ValueError, match=r"is not a Dask scheduler address .* a port from 1 to 65535"):
        connect(address, timeout=1.0)
