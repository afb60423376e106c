"""The Dask backend's pieces that need no cluster: its task functions, and Dask as an optional extra."""

import pickle
import subprocess
import sys

import numpy as np
import pytest
from stacks import split_stack

from island_aoa import METHODS, get_benchmark, minimize
from island_aoa.backends.dask_backend import advance_island, init_island, is_dask_target
from island_aoa.island import Migrants, advance_stack, init_stack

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
        "import island_aoa, island_aoa.backends.dask_backend, benchmarks.fanout\n"
        "res = island_aoa.minimize(island_aoa.get_benchmark('F1', dim=3), maxiter=5, seed=0)\n"
        "print(res.nfev)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["240"]


def test_the_epoch_task_is_a_pure_function_of_its_inputs():
    problem = get_benchmark("F7", dim=4)  # noisy: it draws from the island's generator too
    strategy = METHODS["apaoa"].strategy
    seeds = np.random.SeedSequence(0).spawn(3)
    state, report = init_island(problem, strategy, 1, seeds[1], 10, 50, 2)
    assert state.ids == (1,) and report.island == 1 and report.history.shape == (0,)
    immigrants = {1: [Migrants(np.zeros((2, 4)), np.zeros(2))]}
    before = pickle.dumps(state)
    first = advance_island(state, problem, strategy, 7, immigrants, 2)
    again = advance_island(state, problem, strategy, 7, immigrants, 2)
    assert pickle.dumps(state) == before  # the input, generator included, is untouched
    assert pickle.dumps(first) == pickle.dumps(again)  # a rerun gives the same state and report
    # and the same as that island advanced inside a stack of all the islands
    stack = init_stack(problem, strategy, [0, 1, 2], seeds, 10, 50)
    reports = advance_stack(stack, problem, strategy, 7, immigrants, 2)
    new_state, new_report = first
    np.testing.assert_array_equal(new_report.best_x, reports[1].best_x)
    np.testing.assert_array_equal(new_report.history, reports[1].history)
    alone = split_stack(stack)[1]
    np.testing.assert_array_equal(new_state.population, alone.population)
    np.testing.assert_array_equal(new_state.fitness, alone.fitness)
    assert new_state.rngs[0].bit_generator.state == alone.rngs[0].bit_generator.state
    assert new_state.iteration == 7 and int(new_state.nfev[0]) == 10 * 8
