"""Islands in worker processes: serial == processes, objectives that travel, faults as values.

After every test no worker process of this test process may be left, alive
or zombie (multiprocess's resource tracker and fork server excepted).
"""

import copy
import gc
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import island_aoa
from island_aoa import IslandPool, WorkerDied, WorkerError, minimize
from island_aoa.backends import ObjectiveNotPicklable, PoolStartError, RunSpec, SerialBackend
from island_aoa.backends.processes import resolve_workers, split_islands
from island_aoa.island import split_stack
from island_aoa.methods import METHODS

BOUNDS = [(-5.0, 5.0)] * 4
RUN = dict(pop_size=16, islands=4, maxiter=40, migration_interval=5)
#: generous bound on any one epoch, so a fault in the backend fails a test instead of hanging it
EPOCH_TIMEOUT = 30.0


# Lambdas, so that dill sends them by value and a worker need not import this
# test module (and pytest with it); test_function_sent_by_reference covers a def.
sphere = lambda x: float(np.sum(x**2))  # noqa: E731
sphere_rows = lambda X: (X**2).sum(axis=1)  # noqa: E731


def rosenbrock_rows(X):
    return (100.0 * (X[:, 1:] - X[:, :-1] ** 2) ** 2 + (1 - X[:, :-1]) ** 2).sum(axis=1)


def same_result(a, b):
    np.testing.assert_array_equal(a.x, b.x)
    assert a.fun == b.fun and a.nfev == b.nfev and a.nit == b.nit
    np.testing.assert_array_equal(a.history, b.history)
    assert a.success == b.success and a.message == b.message


# ---- no process left behind -------------------------------------------------------


def _proc_table():
    """{pid: (ppid, state, cmdline)} of every process, read from /proc."""
    table = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                cmdline = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:  # it ended while we looked
            continue
        fields = stat.rsplit(")", 1)[1].split()
        table[int(entry)] = (int(fields[1]), fields[0], cmdline)
    return table


def _service_process(cmdline):
    return "resource_tracker" in cmdline or "forkserver" in cmdline


def leftover_processes():
    """Descendants of this process, alive or zombie, other than multiprocess's own service processes.

    Workers forked by the fork server are its children, so the search goes
    through the resource tracker and the fork server; only those two
    themselves (direct children) are excused.
    """
    table = _proc_table()
    me = os.getpid()
    found, frontier = [], [me]
    while frontier:
        parent = frontier.pop()
        for pid, (ppid, state, cmdline) in table.items():
            if ppid != parent:
                continue
            frontier.append(pid)
            if not (parent == me and state != "Z" and _service_process(cmdline)):
                found.append((pid, state, cmdline[:80]))
    return found


def assert_no_processes_left(timeout=2.0):
    deadline = time.monotonic() + timeout
    while leftover_processes() and time.monotonic() < deadline:
        time.sleep(0.02)
    assert leftover_processes() == []


@pytest.fixture(autouse=True)
def no_processes_left():
    yield
    assert_no_processes_left()


def alive(pid):
    table = _proc_table()
    return pid in table and table[pid][1] != "Z"


# ---- serial == processes ----------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("workers", [1, 2, 3, 4])
def test_processes_bit_identical_to_serial(seed, workers):
    serial = minimize(sphere_rows, BOUNDS, vectorized="rows", seed=seed, **RUN)
    # workers=1 is the serial backend itself; a one-process pool hosts all four islands in a worker
    backend = IslandPool(1, timeout=EPOCH_TIMEOUT) if workers == 1 else workers
    try:
        same_result(
            serial, minimize(sphere_rows, BOUNDS, vectorized="rows", seed=seed, workers=backend, **RUN)
        )
    finally:
        if workers == 1:
            backend.close()


@pytest.mark.parametrize("method", ["apaoa", "aoa"])
def test_scalar_objective_other_settings_and_minus_one(method):
    kw = dict(method=method, pop_size=24, islands=3, maxiter=33, migration_interval=4, migrants=2, seed=7)
    serial = minimize(sphere, BOUNDS, **kw)
    same_result(serial, minimize(sphere, BOUNDS, workers=3, **kw))
    same_result(serial, minimize(sphere, BOUNDS, workers=-1, **kw))


def test_spawn_start_method_gives_the_same_result():
    f = lambda X: np.square(X).sum(axis=1)  # noqa: E731 - a lambda using a module-level name, in a fresh interpreter
    serial = minimize(f, BOUNDS, vectorized="rows", seed=5, **RUN)
    with IslandPool(2, start_method="spawn", timeout=EPOCH_TIMEOUT) as pool:
        assert pool.start_method == "spawn"
        same_result(serial, minimize(f, BOUNDS, vectorized="rows", seed=5, workers=pool, **RUN))


def test_callback_and_early_stop_through_processes():
    seen = []

    def callback(intermediate_result):
        seen.append(intermediate_result.nit)
        return intermediate_result.nit >= 20

    kw = dict(vectorized="rows", seed=3, callback=callback, **RUN)
    serial = minimize(sphere_rows, BOUNDS, **kw)
    same_result(serial, minimize(sphere_rows, BOUNDS, workers=2, **kw))
    assert seen == [5, 10, 15, 20] * 2


# ---- objectives that travel by value ------------------------------------------------


def test_function_sent_by_reference():
    # a module-level def travels by reference: the worker imports its module
    kw = dict(vectorized="rows", seed=8, **RUN)
    same_result(minimize(rosenbrock_rows, BOUNDS, **kw), minimize(rosenbrock_rows, BOUNDS, workers=2, **kw))


def test_lambda_using_a_module_level_name():
    f = lambda x: float(np.sum(np.abs(x)) + np.prod(np.cos(x)))  # noqa: E731
    same_result(minimize(f, BOUNDS, seed=1, **RUN), minimize(f, BOUNDS, seed=1, workers=2, **RUN))


def test_closure_and_callable_instance():
    def shifted(c):
        def f(X):
            return ((X - c) ** 2).sum(axis=1)

        return f

    class Weighted:
        def __init__(self, w):
            self.w = np.asarray(w)

        def __call__(self, x):
            return float(np.sum(self.w * x**2))

    for fun, vectorized in (
        (shifted(np.array([1.0, -2.0, 0.5, 3.0])), "rows"),
        (Weighted([1, 2, 3, 4]), False),
    ):
        kw = dict(vectorized=vectorized, seed=2, **RUN)
        same_result(minimize(fun, BOUNDS, **kw), minimize(fun, BOUNDS, workers=2, **kw))


def test_objective_with_args():
    def f(x, c, scale):
        return float(scale * np.sum((x - c) ** 2))

    kw = dict(args=(1.5, 2.0), seed=4, **RUN)
    same_result(minimize(f, BOUNDS, **kw), minimize(f, BOUNDS, workers=4, **kw))


def test_unpicklable_objective_fails_at_once_naming_the_culprit():
    sock = socket.socket()
    try:
        f = lambda x: float(np.sum(x**2)) + 0 * sock.fileno()  # noqa: E731
        start = time.perf_counter()
        with pytest.raises(
            ObjectiveNotPicklable, match=r"closure variable 'sock'\) is a socket.socket"
        ) as info:
            minimize(f, BOUNDS, workers=2, **RUN)
        assert time.perf_counter() - start < 1.0
        assert "workers=1" in str(info.value) and isinstance(info.value, TypeError)
        assert (
            info.value.part.endswith("(closure variable 'sock')") and info.value.part_type == "socket.socket"
        )
        pool = IslandPool(2)
        with pytest.raises(ObjectiveNotPicklable, match="cannot send the run"):
            minimize(f, BOUNDS, workers=pool, **RUN)
        assert pool.pids == [] and not pool.closed  # nothing was started, and the pool is still usable
        pool.close()
    finally:
        sock.close()


def test_a_lock_captured_by_the_objective_is_copied_not_shared():
    # dill pickles a threading.Lock as a new, unlocked lock in each worker
    lock = threading.Lock()

    def f(X):
        with lock:
            return sphere_rows(X)

    kw = dict(vectorized="rows", seed=0, **RUN)
    same_result(minimize(f, BOUNDS, **kw), minimize(f, BOUNDS, workers=2, **kw))


# ---- an exception in the objective -------------------------------------------------------


def test_exception_comes_back_as_its_own_type_with_island_and_traceback():
    class Boom(Exception):
        pass

    def bad(x):
        if x[0] > 4.0:
            raise Boom(f"too far: {x[0]:.3f}")
        return sphere(x)

    kw = dict(seed=0, **{**RUN, "maxiter": 200})
    with pytest.raises(Boom) as serial:
        minimize(bad, BOUNDS, **kw)
    with IslandPool(2, timeout=EPOCH_TIMEOUT) as pool:
        with pytest.raises(Boom) as remote:
            minimize(bad, BOUNDS, workers=pool, **kw)
        exc = remote.value
        assert type(exc) is Boom  # the caller's own class, not a copy
        assert str(exc) == str(serial.value) and exc.island == serial.value.island
        assert "raise Boom" in exc.remote_traceback and "in bad" in exc.remote_traceback
        notes = "\n".join(getattr(exc, "__notes__", []))
        assert f"island {exc.island}" in notes and "raise Boom" in notes
        # the pool is still usable after a fault in the objective
        assert not pool.closed
        same_result(
            minimize(sphere, BOUNDS, seed=1, **RUN), minimize(sphere, BOUNDS, seed=1, workers=pool, **RUN)
        )


def test_exception_in_the_initial_population():
    def bad(X):
        raise ZeroDivisionError("at once")

    with pytest.raises(ZeroDivisionError, match="at once") as info:
        minimize(bad, BOUNDS, vectorized="rows", workers=2, **RUN)
    assert info.value.island == 0


def test_a_failed_start_on_a_pool_that_ran_before_is_reported_as_a_start():
    def bad(X):
        raise ZeroDivisionError("at once")

    kw = dict(vectorized="rows", seed=0, pop_size=16, maxiter=20, migration_interval=5)
    with pytest.raises(ZeroDivisionError) as serial:
        minimize(bad, BOUNDS, islands=4, **kw)
    with IslandPool(2, timeout=EPOCH_TIMEOUT) as pool:
        minimize(sphere, BOUNDS, workers=pool, islands=1, **{**kw, "vectorized": False})
        with pytest.raises(ZeroDivisionError) as remote:
            minimize(bad, BOUNDS, workers=pool, islands=4, **kw)
    assert remote.value.island == serial.value.island == 0
    notes = "\n".join(getattr(remote.value, "__notes__", []))
    assert "while starting the run" in notes and "at iteration" not in notes


def test_exception_that_cannot_be_rebuilt_becomes_worker_error():
    class Picky(Exception):
        def __init__(self, a, b):  # unpickling calls Picky(message) and fails
            super().__init__(f"{a}/{b}")

    def bad(X):
        if X[0, 0] > 0:
            raise Picky("left", "right")
        return sphere_rows(X)

    with pytest.raises(WorkerError, match=r"Picky raised in island \d: left/right") as info:
        minimize(bad, BOUNDS, vectorized="rows", workers=2, **RUN)
    assert isinstance(info.value, RuntimeError)
    assert info.value.exc_type.endswith("Picky") and info.value.island in range(4)
    assert "raise Picky" in info.value.remote_traceback


# ---- a worker that dies --------------------------------------------------------------


def test_os_exit_in_a_worker_raises_worker_died_and_closes_the_pool():
    parent = os.getpid()

    def exits(x):
        if os.getpid() != parent and x[0] > 4.0:
            os._exit(3)
        return sphere(x)

    pool = IslandPool(2, timeout=EPOCH_TIMEOUT)
    with pytest.raises(WorkerDied, match=r"islands \d, \d, ended with exit code 3") as info:
        minimize(exits, BOUNDS, seed=0, workers=pool, **{**RUN, "maxiter": 200})
    assert isinstance(info.value, RuntimeError) and info.value.exitcode == 3
    assert set(info.value.islands) in ({0, 1}, {2, 3}) and info.value.island in info.value.islands
    assert pool.closed
    with pytest.raises(RuntimeError, match="IslandPool is closed"):
        minimize(sphere, BOUNDS, workers=pool, **RUN)
    pool.close()  # closing again is harmless


def test_worker_killed_mid_run_is_reported_within_two_seconds():
    def slow(x):
        time.sleep(0.002)
        return sphere(x)

    with IslandPool(2, timeout=EPOCH_TIMEOUT) as pool:
        victim = pool.pids[1]
        killed = []

        def kill():
            time.sleep(0.4)
            killed.append(time.monotonic())
            os.kill(victim, signal.SIGKILL)

        killer = threading.Thread(target=kill)
        killer.start()
        try:
            with pytest.raises(WorkerDied, match=r"hosting islands 2, 3, ended with signal SIGKILL") as info:
                minimize(slow, BOUNDS, seed=0, workers=pool, **{**RUN, "maxiter": 10_000})
            delay = time.monotonic() - killed[0]
        finally:
            killer.join()
        assert delay < 2.0
        assert info.value.islands == (2, 3) and info.value.exitcode == -signal.SIGKILL
        assert pool.closed and not any(alive(pid) for pid in pool.pids + [victim])


def test_worker_killed_between_epochs():
    pools = []

    def callback(intermediate_result):
        if intermediate_result.nit == 10:
            os.kill(pools[0].pids[0], signal.SIGKILL)
            time.sleep(0.05)

    with IslandPool(2, timeout=EPOCH_TIMEOUT) as pool:
        pools.append(pool)
        with pytest.raises(WorkerDied, match=r"islands 0, 1") as info:
            minimize(sphere, BOUNDS, seed=0, workers=pool, callback=callback, **RUN)
        assert info.value.islands == (0, 1) and pool.closed


def test_ctrl_c_stops_everything_promptly():
    def slow(x):
        time.sleep(0.002)
        return sphere(x)

    with IslandPool(2, timeout=EPOCH_TIMEOUT) as pool:
        pids = pool.pids
        sent = []

        def interrupt():
            time.sleep(0.4)
            sent.append(time.monotonic())
            os.kill(os.getpid(), signal.SIGINT)

        thread = threading.Thread(target=interrupt)
        thread.start()
        try:
            with pytest.raises(KeyboardInterrupt):
                minimize(slow, BOUNDS, seed=0, workers=pool, **{**RUN, "maxiter": 10_000})
            delay = time.monotonic() - sent[0]
        finally:
            thread.join()
        assert delay < 2.0
        assert pool.closed and not any(alive(pid) for pid in pids)


def test_epoch_timeout_closes_the_pool():
    def stuck(X):
        time.sleep(60)

    with IslandPool(2, timeout=0.5) as pool:
        start = time.monotonic()
        with pytest.raises(TimeoutError, match=r"did not finish the epoch within 0.5 s"):
            minimize(stuck, BOUNDS, vectorized="rows", workers=pool, **{**RUN, "maxiter": 10})
        assert time.monotonic() - start < 3.0 and pool.closed


# ---- the pool ------------------------------------------------------------------------


def test_pool_reused_for_many_runs_gives_the_same_results_as_fresh_runs():
    with IslandPool(2, timeout=EPOCH_TIMEOUT) as pool:
        pids = pool.pids
        for seed in range(3):
            for fun, vectorized in ((sphere_rows, "rows"), (lambda x: float(np.sum(np.abs(x))), False)):
                kw = dict(vectorized=vectorized, seed=seed, **RUN)
                fresh = minimize(fun, BOUNDS, workers=2, **kw)
                same_result(fresh, minimize(fun, BOUNDS, workers=pool, **kw))
        # a run with fewer islands than workers uses as many workers as it has islands
        kw = dict(vectorized="rows", seed=0, pop_size=8, islands=1, maxiter=20, method="aoa")
        same_result(minimize(sphere_rows, BOUNDS, **kw), minimize(sphere_rows, BOUNDS, workers=pool, **kw))
        assert pool.pids == pids and not pool.closed  # the same processes served every run
    assert pool.closed and not any(alive(pid) for pid in pids)


def test_a_forgotten_pool_is_shut_down_when_collected():
    pool = IslandPool(2)
    minimize(sphere, BOUNDS, seed=0, workers=pool, **RUN)
    pids = pool.pids
    assert all(alive(pid) for pid in pids)
    del pool
    gc.collect()
    assert not any(alive(pid) for pid in pids)


def test_a_pool_left_open_is_shut_down_at_interpreter_exit(tmp_path):
    script = tmp_path / "forgets_to_close.py"
    script.write_text(
        "import numpy as np\n"
        "import island_aoa\n"
        "if __name__ == '__main__':\n"
        "    pool = island_aoa.IslandPool(2)\n"
        "    island_aoa.minimize(lambda x: float(np.sum(x ** 2)), [(-1, 1)] * 2, pop_size=8, maxiter=5,\n"
        "                        workers=pool, seed=0)\n"
        "    print(*pool.pids, flush=True)\n"
        "    _keep = [pool]  # still referenced at exit: only the exit hook can stop it\n"
    )
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env = {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    pids = [int(p) for p in proc.stdout.split()]
    assert len(pids) == 2 and not any(alive(pid) for pid in pids)


def test_a_running_pool_has_a_finaliser_that_also_runs_at_exit():
    with IslandPool(2) as pool:
        assert pool._finalizer.alive and pool._finalizer.atexit
    assert not pool._finalizer.alive  # closed: nothing left for it to do


def test_advance_before_start_and_repr():
    pool = IslandPool(2)
    assert "not started" in repr(pool)
    with pytest.raises(RuntimeError, match="before a successful start"):
        pool.advance(1, {})
    pool.close()
    assert "closed" in repr(pool)


# ---- bad arguments -------------------------------------------------------------------


@pytest.mark.parametrize(
    "workers, exc, match",
    [
        (0, ValueError, r"workers must be an integer >= 1, or -1 for one process per CPU \(\d+\); got 0"),
        (-2, ValueError, r"workers must be an integer >= 1, or -1 .*got -2"),
        (2.0, TypeError, r"workers must be an integer .*got 2.0 \(float\)"),
        ("2", TypeError, r"workers must be an integer .*\(str\)"),
        (True, TypeError, r"workers must be an integer .*got True \(bool\)"),
    ],
)
def test_bad_workers(workers, exc, match):
    with pytest.raises(exc, match=match):
        minimize(sphere, BOUNDS, workers=workers, **RUN)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(workers=0), ValueError, "workers must be 1"),
        (dict(workers=1.5), TypeError, "workers must be an integer"),
        (dict(workers=2, start_method="fork"), ValueError, "start_method must be 'forkserver' or 'spawn'"),
        (dict(workers=2, timeout=0), ValueError, "timeout must be a positive number"),
    ],
)
def test_bad_pool_arguments(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        IslandPool(**kwargs)


def test_split_and_resolve():
    assert split_islands(4, 2) == [range(0, 2), range(2, 4)]
    assert split_islands(5, 3) == [range(0, 2), range(2, 4), range(4, 5)]
    assert [len(b) for b in split_islands(7, 7)] == [1] * 7
    assert resolve_workers(-1, 4) == min(4, os.cpu_count())
    assert resolve_workers(-1, 1) == 1
    assert resolve_workers(3, 4) == 3


def test_public_api():
    for name in ("IslandPool", "WorkerDied", "WorkerError"):
        assert hasattr(island_aoa, name) and hasattr(island_aoa.backends, name)
    assert issubclass(WorkerDied, RuntimeError) and issubclass(WorkerError, RuntimeError)
    assert issubclass(PoolStartError, WorkerDied) and issubclass(ObjectiveNotPicklable, TypeError)


# ---- snapshots, and starting from given states ------------------------------------------


def _spec(**kw):
    problem = island_aoa.problem.as_problem(sphere_rows, BOUNDS, vectorized="rows")
    seeds = tuple(np.random.SeedSequence(11).spawn(4))
    return RunSpec(problem, METHODS["apaoa"].strategy, seeds, 4, 30, 1, **kw)


def assert_same_stacks(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert x.ids == y.ids and x.iteration == y.iteration
        np.testing.assert_array_equal(x.population, y.population)
        np.testing.assert_array_equal(x.fitness, y.fitness)
        np.testing.assert_array_equal(x.nfev, y.nfev)
        assert [r.bit_generator.state for r in x.rngs] == [r.bit_generator.state for r in y.rngs]


def test_snapshot_and_a_start_from_states_continue_as_if_uninterrupted():
    spec = _spec()
    immigrants = {2: [island_aoa.island.Immigrants(np.zeros((1, 4)), np.zeros(1))]}
    serial = SerialBackend()
    serial.start(spec)
    serial.advance(5, immigrants)
    expected_states = copy.deepcopy(split_stack(serial.stack))  # split_stack shares the generators
    expected_reports = serial.advance(7, {})
    with IslandPool(2, timeout=EPOCH_TIMEOUT) as pool:
        pool.start(spec)
        pool.advance(5, immigrants)
        states = pool.snapshot()
        assert_same_stacks(states, expected_states)
        # a new run from those states (here in the same pool) carries on exactly
        pool.start(_spec(state=tuple(states)))
        got = pool.advance(7, {})
    for a, b in zip(got, expected_reports, strict=True):
        assert a.island == b.island and a.nfev == b.nfev
        np.testing.assert_array_equal(a.best_x, b.best_x)
        np.testing.assert_array_equal(a.history, b.history)


# ---- the caller killed from outside, the fork server killed -------------------------------


def _session(sid):
    """Pids of the live processes in session ``sid``, from /proc.

    Zombies are not counted: they have ended, and once their parent is gone
    it is the system's init that reaps them, on its own schedule (here
    about 1.5 s after the caller was killed, against 0.2 s for the ends).
    """
    pids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[3]) == sid and fields[0] != "Z":
                pids.append(int(entry))
    return pids


def _run_in_session(tmp_path, code):
    script = tmp_path / "script.py"
    script.write_text(code)
    return subprocess.Popen(
        [sys.executable, str(script)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


LONG_RUN = (
    "import numpy as np, time\n"
    "import island_aoa\n"
    "def slow(x):\n"
    "    time.sleep(0.001)\n"
    "    return float(np.sum(x ** 2))\n"
    "def tell(intermediate_result):\n"
    "    print('running', flush=True)\n"
    "if __name__ == '__main__':\n"
    "    island_aoa.minimize(slow, [(-1, 1)] * 3, maxiter=100000, workers=2, callback=tell, seed=0)\n"
)


@pytest.mark.parametrize("how", [signal.SIGKILL, signal.SIGTERM])
def test_workers_exit_when_the_caller_is_killed(tmp_path, how):
    proc = _run_in_session(tmp_path, LONG_RUN)
    try:
        assert proc.stdout.readline().strip() == "running", proc.stderr.read()
        assert len(_session(proc.pid)) >= 4  # the caller, its 2 workers, the fork server (+ resource tracker)
        proc.send_signal(how)
        killed = time.monotonic()
        proc.wait(10)
        while _session(proc.pid) and time.monotonic() - killed < 5:
            time.sleep(0.02)
        gone_after = time.monotonic() - killed
    finally:
        proc.kill()
        proc.wait()
    assert _session(proc.pid) == [] and gone_after < 2.0


FORKSERVER_KILLER = (
    "import os, signal, sys, threading, time\n"
    "import island_aoa\n"
    "import multiprocess.forkserver as fs\n"
    "if __name__ == '__mp_main__':\n"
    "    time.sleep(float(os.environ['WORKER_IMPORT_DELAY']))  # a worker importing the main module\n"
    "def kill_the_server(after):\n"
    "    while fs._forkserver._forkserver_pid is None:\n"
    "        time.sleep(0.001)\n"
    "    time.sleep(after)\n"
    "    os.kill(fs._forkserver._forkserver_pid, signal.SIGKILL)\n"
    "if __name__ == '__main__':\n"
    "    threading.Thread(target=kill_the_server, args=(float(sys.argv[1]),), daemon=True).start()\n"
    "    pool = island_aoa.IslandPool(2)\n"
    "    try:\n"
    "        pool.__enter__()\n"
    "    except island_aoa.backends.PoolStartError as exc:\n"
    "        print(type(exc).__name__, exc, sep=': ', flush=True)\n"
    "    assert pool.closed and pool.pids == []\n"
    "    pool = island_aoa.IslandPool(2, timeout=30)  # a new pool gets a new fork server\n"
    "    res = island_aoa.minimize(lambda x: float((x ** 2).sum()), [(-1, 1)] * 2, maxiter=5, workers=pool)\n"
    "    pool.close()\n"
    "    print('second pool', res.nfev, flush=True)\n"
)


@pytest.mark.parametrize("moment", ["while it imports", "after forking the workers"])
def test_a_fork_server_killed_while_the_pool_starts(tmp_path, moment):
    script = tmp_path / "script.py"
    script.write_text(FORKSERVER_KILLER)
    # "after forking": the workers sleep 1.5 s importing the main module, the server dies 0.8 s in
    after, delay = (0.0, "0") if moment == "while it imports" else (0.8, "1.5")
    proc = subprocess.Popen(
        [sys.executable, str(script), str(after)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env={**os.environ, "WORKER_IMPORT_DELAY": delay},
    )
    try:
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    first, second = out.splitlines()
    assert first.startswith("PoolStartError: the fork server that starts the worker processes (pid ")
    assert "ended with signal SIGKILL (exit code -9) while the pool was starting" in first
    assert second == "second pool 240"
    deadline = time.monotonic() + 2
    while _session(proc.pid) and time.monotonic() < deadline:  # orphaned workers included
        time.sleep(0.02)
    assert _session(proc.pid) == []


def test_the_process_costs_script_quick(tmp_path):
    (tmp_path / "processes.md").write_text(
        "a\n<!-- process-costs:begin -->\nold\n<!-- process-costs:end -->\nb\n"
    )
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "reproduction.process_costs",
            "--quick",
            "--out-dir",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, proc.stderr
    assert "dropped: it saves" in proc.stdout and "target ≤ +0.5 s" in proc.stdout
    assert "`except` catches it: yes (without the mapping: no)" in proc.stdout
    page = (tmp_path / "processes.md").read_text()
    assert "old" not in page and "first `minimize(workers=2)`" in page
    assert (tmp_path / "process-costs.json").stat().st_size > 0


def blas_threads_rows(X):
    from threadpoolctl import threadpool_info

    threads = max(lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas")
    return np.full(len(X), float(threads))


def test_workers_share_the_cores_out_to_their_blas_libraries():
    from island_aoa.threads import cores_per_worker

    res = minimize(blas_threads_rows, BOUNDS, vectorized="rows", seed=0, workers=2, maxiter=2)
    assert res.fun == cores_per_worker(2)
