"""The Dask backend's pieces that need no cluster: its task functions, and Dask as an optional extra."""

import pickle
import subprocess
import sys

import numpy as np
import pytest

from island_aoa import METHODS, get_benchmark, minimize
from island_aoa.backends import dask_backend
from island_aoa.backends.dask_backend import Rebuild, is_dask_target, island_task
from island_aoa.backends.pickling import dumps_run
from island_aoa.island import Immigrants, advance_stack, init_stack, split_stack

BOUNDS = [(-5.0, 5.0)] * 3


def sphere(x):
    return float(np.sum(x**2))


@pytest.mark.parametrize("workers", ["tcp://127.0.0.1:8786", "localhost:8786"])
def test_a_scheduler_address_without_dask_names_the_extra(monkeypatch, workers):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if it were not installed
    with pytest.raises(ImportError, match=r'optional extra: pip install "island_aoa\[dask\]"'):
        minimize(sphere, BOUNDS, maxiter=2, workers=workers)


def test_what_names_a_dask_scheduler():
    for workers in ("tcp://10.0.0.5:8786", "tls://sched.example.org:8786", "localhost:8786", "10.0.0.5:8786"):
        assert is_dask_target(workers)
    for workers in (1, 4, None, 2.5, object(), "2", "processes", "", "host:", "a b:1"):
        assert not is_dask_target(workers)


def test_a_string_that_is_no_address_is_refused_as_before():
    with pytest.raises(TypeError, match="workers must be an integer"):
        minimize(sphere, BOUNDS, maxiter=2, workers="2")


@pytest.mark.slow
def test_the_package_never_imports_dask_unless_asked():
    code = (
        "import sys\n"
        "sys.modules['dask'] = sys.modules['distributed'] = None\n"
        "import island_aoa, island_aoa.backends.dask_backend, reproduction.fanout\n"
        "res = island_aoa.minimize(island_aoa.get_benchmark('F1', dim=3), maxiter=5, seed=0)\n"
        "print(res.nfev)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["240"]


def test_the_task_keeps_the_state_and_a_rebuild_replays_it_exactly():
    problem = get_benchmark("F7", dim=4)  # noisy: it draws from the island's generator too
    strategy = METHODS["apaoa"].strategy
    seeds = np.random.SeedSequence(0).spawn(3)
    payload = dumps_run(problem, strategy)
    immigrants = {1: [Immigrants(np.zeros((2, 4)), np.zeros(2))]}
    steps = ((7, immigrants), (3, None))
    start = Rebuild(payload, seeds[1], 10, 50, None, None, ())
    try:
        report, _ = island_task("run-a", 1, 0, None, 2, False, start)
        assert report.island == 1 and report.history.shape == (0,)
        for epoch, step in enumerate(steps, start=1):  # the state stays in this process's store
            report, _ = island_task("run-a", 1, epoch, step, 2, False)
        # a state not held here (a lost worker) is reported, never invented
        assert island_task("run-b", 1, 2, (3, None), 2, False) == (None, "")
        # rebuilt from the seed and the steps, it is the same island
        rebuilt, _ = island_task(
            "run-b", 1, 2, steps[1], 2, False, Rebuild(payload, seeds[1], 10, 50, None, None, steps[:1])
        )
        np.testing.assert_array_equal(rebuilt.best_x, report.best_x)
        np.testing.assert_array_equal(rebuilt.history, report.history)
        state_a, _ = island_task("run-a", 1, 2, None, 2, False, want_state=True)
        state_b, _ = island_task("run-b", 1, 2, None, 2, False, want_state=True)
        assert pickle.dumps(state_a) == pickle.dumps(state_b)
        assert state_a is not dask_backend._STATES["run-a", 1][1]  # a copy, not the stored state
    finally:
        dask_backend._forget("run-a")
        dask_backend._forget("run-b")
    assert dask_backend._STATES == {}
    # and the same as that island advanced inside a stack of all the islands
    stack = init_stack(problem, strategy, [0, 1, 2], seeds, 10, 50)
    advance_stack(stack, problem, strategy, 7, immigrants, 2)
    reports = advance_stack(stack, problem, strategy, 3, None, 2)
    np.testing.assert_array_equal(report.history, reports[1].history)
    alone = split_stack(stack)[1]
    np.testing.assert_array_equal(state_a.population, alone.population)
    assert state_a.rngs[0].bit_generator.state == alone.rngs[0].bit_generator.state
    assert state_a.iteration == 10 and int(state_a.nfev[0]) == 10 * 11


def test_a_raising_step_with_keep_copy_leaves_the_state_before_it():
    calls = []

    def flaky(X):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("transient")
        return (X**2).sum(axis=1)

    from island_aoa.problem import as_problem

    problem = as_problem(flaky, BOUNDS, vectorized="rows")
    payload = dumps_run(problem, METHODS["aoa"].strategy)
    seed = np.random.SeedSequence(1)
    try:
        island_task("run-c", 0, 0, None, 1, True, Rebuild(payload, seed, 4, 10, None, None, ()))
        with pytest.raises(RuntimeError, match="transient"):
            island_task("run-c", 0, 1, (3, None), 1, True)
        assert dask_backend._STATES["run-c", 0][0] == 0  # kept at epoch 0, as before the step
        again, _ = island_task("run-c", 0, 1, (3, None), 1, True)
    finally:
        dask_backend._forget("run-c")
    clean = as_problem(lambda X: (X**2).sum(axis=1), BOUNDS, vectorized="rows")
    stack = init_stack(clean, METHODS["aoa"].strategy, [0], [seed], 4, 10)
    (expected,) = advance_stack(stack, clean, METHODS["aoa"].strategy, 3, None, 1)
    np.testing.assert_array_equal(again.history, expected.history)
