"""The Dask backend on a LocalCluster: same results as in-process, faults, errors, run_many."""

import os
import signal
import socket
import time
from collections import Counter

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")

from distributed import Client, LocalCluster  # noqa: E402
from test_minimize import same_result  # noqa: E402

from benchmarks.fanout import make_tasks, open_client, run_many  # noqa: E402
from island_aoa import get_benchmark, minimize  # noqa: E402
from island_aoa.backends.dask_backend import DaskBackend  # noqa: E402
from island_aoa.island import IslandStack  # noqa: E402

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


def times_computed(key, dask_scheduler):
    # a story also lists other keys' transitions that mention this one
    return sum(1 for t in dask_scheduler.story(key) if t[0] == key and t[1:3] == ("processing", "memory"))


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
        assert len(backend.states) == 4
    assert client.status == "running"  # a given client is left open
    # nothing of those runs is left on the cluster
    wait_until(lambda: client.run_on_scheduler(scheduler_tasks) == 0)


# ---- faults -------------------------------------------------------------------------


def kill_a_holder(client, backend):
    """SIGKILL a worker that holds some islands' current states; return those islands."""
    holders = client.who_has(list(backend.states))
    victim = next(iter(holders.values()))[0]
    islands = sorted(int(key.split("-")[-2]) for key, ws in holders.items() if victim in ws)
    pid = client.run(os.getpid, workers=[victim])[victim]
    os.kill(pid, signal.SIGKILL)
    wait_until(lambda: victim not in client.scheduler_info()["workers"])  # the loss is registered
    return islands


@pytest.mark.parametrize("checkpoint_at", [None, 10])
def test_worker_killed_between_epochs_is_recomputed(two_workers, checkpoint_at):
    client = two_workers
    kw = dict(maxiter=60, migration_interval=10, seed=4, vectorized="rows")
    expected = minimize(sphere_rows, BOUNDS, **kw)
    lost = []
    with DaskBackend(client, checkpoint_seconds=None) as backend:

        def callback(intermediate_result):
            if intermediate_result.nit == checkpoint_at:
                backend.checkpoint()
            if intermediate_result.nit == 30:
                lost.extend(kill_a_holder(client, backend))

        got = minimize(sphere_rows, BOUNDS, workers=backend, callback=callback, **kw)
        assert lost
        # the lost islands were replayed from the start of the run, or from the checkpoint
        replayed_from = 0 if checkpoint_at is None else checkpoint_at // 10 + 1
        for epoch in range(4):
            kind = "init" if epoch == 0 else "advance"
            for i in lost:
                computed = client.run_on_scheduler(times_computed, backend.keys(kind, epoch)[i])
                assert computed >= 2 if epoch >= replayed_from else computed <= 1, (epoch, i, computed)
    same_result(expected, got)


def test_checkpoints_bound_what_the_scheduler_keeps(client):
    kw = dict(maxiter=40, migration_interval=10, seed=6, vectorized="rows")
    expected = minimize(sphere_rows, BOUNDS, **kw)
    with DaskBackend(client, checkpoint_seconds=0) as backend:  # a checkpoint after every epoch
        same_result(expected, minimize(sphere_rows, BOUNDS, workers=backend, **kw))
        assert all(isinstance(s, IslandStack) for s in backend.states)  # held here, not on the cluster
        # only the problem and the strategy remain: every island chain was cut at its last epoch
        wait_until(lambda: client.run_on_scheduler(scheduler_tasks) == 2)
    with DaskBackend(client, checkpoint_seconds=None) as backend:
        minimize(sphere_rows, BOUNDS, workers=backend, **kw)
        assert client.run_on_scheduler(scheduler_tasks) > 4 * 4  # the whole lineage is kept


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


def test_unpicklable_objective_fails_at_once(client):
    import threading

    lock = threading.Lock()
    with pytest.raises(TypeError, match="cannot be pickled to send it to Dask workers"):
        minimize(lambda x: (lock, sphere(x))[1], BOUNDS, maxiter=5, seed=0, workers=client)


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
    assert time.monotonic() - start < 15


# ---- many runs ----------------------------------------------------------------------


def test_run_many_on_the_cluster_equals_serial(client):
    tasks = make_tasks(["apaoa", "aoa"], ["F1", "F9"], seeds=[0, 1], dim=5, maxiter=30)
    tasks.append({"problem": get_benchmark("F7", dim=3), "seed": 2, "options": {"maxiter": 10}})
    serial = run_many(tasks)
    on_dask = run_many(tasks, client=client)
    assert len(on_dask) == len(tasks)
    for a, b in zip(serial, on_dask):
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
            str(root / "scripts" / "cluster_scaling.py"),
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
    for suffix in ("json", "md", "png"):
        assert (tmp_path / f"cluster-scaling.{suffix}").stat().st_size > 0
    assert (tmp_path / "cluster-scaling.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically, nothing left behind
