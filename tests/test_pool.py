"""The experiments' process pool: order, errors, dead workers and no child left behind."""

import os
import signal
import socket

import multiprocess
import pytest

from benchmarks.pool import WorkerPool, map_in_processes
from island_aoa import WorkerDied


class Boom(Exception):
    pass


def square(x):
    return x * x


def fail_on_odd(x):
    if x % 2:
        raise Boom(f"odd {x}")
    return x


def die_on_one(x):
    if x == 1:
        os.kill(os.getpid(), signal.SIGKILL)
    return x


def test_results_come_in_item_order_whatever_finishes_first():
    seen = []
    assert map_in_processes(square, range(7), processes=2, on_result=seen.append) == [x * x for x in range(7)]
    assert sorted(seen) == [x * x for x in range(7)]
    assert map_in_processes(square, range(7), processes=1) == [x * x for x in range(7)]
    assert not multiprocess.active_children()


def test_the_first_failing_item_raises_its_own_exception_after_every_item_ran():
    seen = []
    with pytest.raises(Boom, match="odd 1") as info:
        map_in_processes(fail_on_odd, [0, 1, 2, 3, 4], processes=2, on_result=seen.append)
    assert sorted(seen) == [0, 2, 4]
    assert any("in item 1, in a worker process" in note for note in info.value.__notes__)
    assert not multiprocess.active_children()


def test_an_item_whose_worker_keeps_dying_raises_worker_died_and_the_others_finish():
    with WorkerPool(die_on_one, 2, retries=1, poll_seconds=0.05) as pool:
        outcomes = {o.index: o for o in pool.map_unordered([0, 1, 2, 3])}
        assert pool.restarts == 2  # the first attempt and one retry
    assert [outcomes[i].value for i in (0, 2, 3)] == [0, 2, 3]
    assert isinstance(outcomes[1].error, WorkerDied) and outcomes[1].error.exitcode == -signal.SIGKILL
    with pytest.raises(WorkerDied, match=r"died 1 times .* running item 1"):
        map_in_processes(die_on_one, [0, 1], processes=2, retries=0)
    assert not multiprocess.active_children()


def test_an_unpicklable_item_is_refused_before_it_is_sent():
    with socket.socket() as sock:
        with pytest.raises(TypeError, match="item 1 cannot be pickled"):
            map_in_processes(square, [1, sock], processes=2)
    assert not multiprocess.active_children()


def test_a_worker_takes_from_its_own_lane_first_then_helps():
    # one worker (slot 0) starts on lane 0, then takes lane 1 in the order given
    with WorkerPool(square, 1, poll_seconds=0.05) as pool:
        assert [o.index for o in pool.map_unordered([1, 2, 3], lanes=[1, 1, 0])] == [2, 0, 1]
        assert [o.index for o in pool.map_unordered([1, 2, 3])] == [0, 1, 2]
        with pytest.raises(ValueError, match="lanes has 1 entries for 2 items"):
            list(pool.map_unordered([1, 2], lanes=[0]))


@pytest.mark.parametrize("processes", [0, -1, 1.5, True, "2"])
def test_bad_process_counts_are_refused(processes):
    with pytest.raises(ValueError, match="processes must be an integer >= 1"):
        map_in_processes(square, [1, 2], processes=processes)
