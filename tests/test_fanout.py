"""run_many: independent seeded runs give the same results wherever they run."""

import numpy as np
import pytest
from test_minimize import same_result

from island_aoa import get_benchmark
from reproduction.fanout import check_task, make_tasks, run_many, run_one


class Boom(Exception):
    pass


def test_make_tasks_is_the_grid_in_order():
    tasks = make_tasks(["apaoa", "aoa"], ["F1", "F9"], seeds=[0, 1], dim=5, maxiter=30)
    assert len(tasks) == 8
    assert [(t["method"], t["problem"], t["seed"]) for t in tasks[:3]] == [
        ("apaoa", "F1", 0),
        ("apaoa", "F1", 1),
        ("apaoa", "F9", 0),
    ]
    assert all(t["dim"] == 5 and t["options"] == {"maxiter": 30} for t in tasks)


def test_run_one_is_minimize_of_the_task():
    task = {"method": "aoa", "problem": "F9", "dim": 4, "seed": 3, "options": {"maxiter": 15, "pop_size": 20}}
    res = run_one(task)
    assert res.nfev == 20 * 16 and res.nit == 15
    same_result(res, run_one(dict(task)))
    other = run_one({**task, "seed": 4})
    assert not np.array_equal(res.x, other.x)


@pytest.mark.slow
def test_serial_equals_processes():
    tasks = make_tasks(["apaoa", "aoa"], ["F1", "F10"], seeds=[0, 1], dim=5, maxiter=25)
    # a lambda needs dill, which the process pool uses
    tasks.append(
        {
            "problem": lambda x: float(np.sum(np.abs(x))),
            "seed": 9,
            "options": {"bounds": [(-2, 2)] * 3, "maxiter": 10},
        }
    )
    tasks.append({"problem": get_benchmark("F7", dim=3), "seed": 2, "options": {"maxiter": 10}})
    serial = run_many(tasks)
    pooled = run_many(tasks, processes=2)
    assert len(pooled) == len(tasks)
    for a, b in zip(serial, pooled, strict=True):
        same_result(a, b)


@pytest.mark.slow
def test_a_failing_run_in_a_process_raises_its_own_exception():
    def bad(x):
        raise Boom("in a run")

    tasks = [
        {"problem": "F1", "dim": 2, "seed": 0, "options": {"maxiter": 3}},
        {"problem": bad, "seed": 1, "options": {"bounds": [(-1, 1)] * 2, "maxiter": 3}},
    ]
    with pytest.raises(Boom, match="in a run") as info:
        run_many(tasks, processes=2)
    assert info.value.island == 0


@pytest.mark.parametrize(
    "task, exc, match",
    [
        ([], TypeError, "must be a dict"),
        ({"problem": "F1"}, ValueError, "needs 'problem' and 'seed'"),
        ({"problem": "F1", "seed": None}, ValueError, "reproducible"),
        ({"problem": "F1", "seed": -1}, ValueError, "non-negative"),
        ({"problem": "F1", "seed": 0, "bogus": 1}, ValueError, "unknown task keys"),
        ({"problem": 3, "seed": 0}, TypeError, "benchmark name, a Problem or a function"),
        ({"problem": get_benchmark("F1", dim=2), "dim": 2, "seed": 0}, ValueError, "'dim' applies only"),
        ({"problem": "F1", "seed": 0, "options": {"workers": 2}}, ValueError, "may not set"),
        ({"problem": "F1", "seed": 0, "options": {"seed": 2}}, ValueError, "may not set"),
        ({"problem": "F1", "seed": 0, "options": []}, TypeError, "options must be a dict"),
    ],
)
def test_bad_tasks_are_refused_before_anything_runs(task, exc, match):
    with pytest.raises(exc, match=match):
        check_task(task)
    with pytest.raises(exc, match=match):
        run_many([{"problem": "F1", "seed": 0}, task], processes=2)


def test_bad_process_count():
    with pytest.raises(ValueError, match="processes must be an integer >= 1"):
        run_many([{"problem": "F1", "dim": 2, "seed": 0}], processes=0)


def test_parallel_arguments_for_scripts():
    import argparse

    from reproduction.fanout import add_parallel_arguments, open_client

    parser = argparse.ArgumentParser()
    add_parallel_arguments(parser)
    args = parser.parse_args(["--scheduler", "tcp://10.0.0.5:8786"])
    assert args.scheduler == "tcp://10.0.0.5:8786" and args.processes is None
    args = parser.parse_args(["--processes", "3"])
    assert args.scheduler is None and args.processes == 3
    with open_client(None) as client:  # no scheduler: no client, nothing imported
        assert client is None
