"""The harness's process pool: order, errors, dead workers and no child left behind."""

import multiprocessing
import os
import signal
import socket
import sys
import threading

import pytest
from pool_workers import (
    Boom,
    adder,
    attempts,
    die_beside,
    die_on,
    die_once,
    fail_on_odd,
    open_socket,
    pid_then_sleep,
    square,
)
from proctree import alive, kill_and_watch, start_in_session, stop_session

from island_aoa import WorkerDied
from reproduction.pool import POOL_VARIABLE, imap_outcomes, map_in_processes


def no_children_left():
    return not multiprocessing.active_children()


def test_results_come_in_item_order_whatever_finishes_first():
    seen = []
    assert map_in_processes(square, range(7), processes=2, on_result=seen.append) == [x * x for x in range(7)]
    assert sorted(seen) == [x * x for x in range(7)]
    assert map_in_processes(square, range(7), processes=1) == [x * x for x in range(7)]
    assert no_children_left()


def test_lambdas_and_closures_are_sent_with_dill():
    assert map_in_processes(adder(10), [1, 2, 3], processes=2) == [11, 12, 13]
    assert map_in_processes(square, [adder(1)(2), adder(2)(2)], processes=2) == [9, 16]


def test_the_first_failing_item_raises_its_own_exception_after_every_item_ran():
    seen = []
    with pytest.raises(Boom, match="odd 1") as info:
        map_in_processes(fail_on_odd, [0, 1, 2, 3, 4], processes=2, on_result=seen.append)
    assert sorted(seen) == [0, 2, 4]
    assert any("in item 1, in a worker process" in note for note in info.value.__notes__)
    assert any("fail_on_odd" in note for note in info.value.__notes__)  # the worker's traceback
    assert no_children_left()


def test_errors_come_back_as_values_with_their_traceback():
    outcomes = sorted(imap_outcomes(fail_on_odd, [0, 1], processes=2), key=lambda o: o.index)
    assert outcomes[0].ok and outcomes[0].value == 0
    assert isinstance(outcomes[1].error, Boom) and "raise Boom" in outcomes[1].traceback


def test_an_item_whose_worker_keeps_dying_is_retried_then_raises_worker_died(tmp_path):
    # item 1 dies while item 0 runs: that first death is not held against it (it may not be
    # its own); it runs again alone, and dies alone once more than `retries` times
    items = [(x, str(tmp_path)) for x in range(4)]
    outcomes = {o.index: o for o in imap_outcomes(die_beside, items, processes=2, retries=1)}
    assert [outcomes[i].value for i in (0, 2, 3)] == [0, 2, 3]
    assert isinstance(outcomes[1].error, WorkerDied)
    assert "died 2 times running item 1" in str(outcomes[1].error)
    assert attempts(tmp_path, 1) == 2  # beside item 0, then once alone
    # item 0 shared the death: the executor stops its worker and it runs again, or (its manager
    # thread being slower than the run) it finishes first; either way its value is its own
    assert attempts(tmp_path, 0) in (1, 2)
    assert no_children_left()


def test_with_no_retries_an_item_that_dies_alone_is_given_up_at_once(tmp_path):
    alone = list(imap_outcomes(die_on, [(1, str(tmp_path))], processes=1, retries=0))
    assert isinstance(alone[0].error, WorkerDied)
    assert "died 1 times running item 0" in str(alone[0].error)
    assert attempts(tmp_path, 1) == 1
    with pytest.raises(WorkerDied, match=r"running item 1"):
        map_in_processes(die_on, [(0, str(tmp_path)), (1, str(tmp_path))], processes=2, retries=0)
    assert no_children_left()


def test_only_the_item_whose_worker_died_is_counted_against_its_retries(tmp_path):
    # Item 1 kills its worker every time; the items beside it when it does are run again,
    # alone, and must not be reported dead however often item 1 dies.
    items = [(x, str(tmp_path)) for x in (0, 1, 2, 3)]
    outcomes = {o.index: o for o in imap_outcomes(die_on, items, processes=2, retries=3)}
    assert attempts(tmp_path, 1) == 4
    assert {i: outcomes[i].value for i in (0, 2, 3)} == {0: 0, 2: 2, 3: 3}


def test_a_worker_that_died_once_is_replaced_and_its_item_sent_again(tmp_path):
    items = [(x, str(tmp_path)) for x in range(4)]
    assert map_in_processes(die_once, items, processes=2, retries=1) == [0, 1, 2, 3]
    assert (tmp_path / "died-1").exists()
    assert no_children_left()


def test_an_unpicklable_item_is_refused_before_anything_starts():
    with socket.socket() as sock:
        with pytest.raises(TypeError, match="item 1 cannot be pickled"):
            map_in_processes(square, [1, sock], processes=2)
    assert no_children_left()


def test_an_unpicklable_value_comes_back_as_an_error():
    with pytest.raises(TypeError, match="value of item 0 cannot be pickled to send it back"):
        map_in_processes(open_socket, [0, 1], processes=2)


def test_the_next_item_comes_from_the_lane_with_the_fewest_running():
    # one worker: lane 0 first (fewest running, lowest lane), then lane 1 in the order given
    assert [o.index for o in imap_outcomes(square, [1, 2, 3], 1, lanes=[1, 1, 0])] == [2, 0, 1]
    assert [o.index for o in imap_outcomes(square, [1, 2, 3], 1)] == [0, 1, 2]
    with pytest.raises(ValueError, match="lanes has 1 entries for 2 items"):
        imap_outcomes(square, [1, 2], 2, lanes=[0])


def test_leaving_the_iterator_early_stops_every_worker():
    outcomes = imap_outcomes(pid_then_sleep, [0.0, 30.0, 30.0], processes=2)
    first = next(outcomes)
    outcomes.close()  # the other two are still sleeping
    assert not alive(first.value)
    assert no_children_left()


def test_an_interrupted_parent_stops_its_workers():
    # SIGINT while the parent waits: KeyboardInterrupt here, the workers (which ignore it) killed
    timer = threading.Timer(1.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            map_in_processes(pid_then_sleep, [30.0, 30.0], processes=2)
    finally:
        timer.cancel()
    assert no_children_left()


@pytest.mark.parametrize("processes", [0, -1, 1.5, True, "2"])
def test_bad_process_counts_are_refused(processes):
    with pytest.raises(ValueError, match="processes must be an integer >= 1"):
        map_in_processes(square, [1, 2], processes=processes)


@pytest.mark.parametrize("retries", [-1, 0.5, None])
def test_bad_retry_counts_are_refused(retries):
    with pytest.raises(ValueError, match="retries must be an integer >= 0"):
        imap_outcomes(square, [1, 2], 2, retries=retries)


def test_the_reaper_kills_the_told_and_the_tagged_when_its_input_ends_without_stop():
    import subprocess

    from reproduction.pool import _Reaper

    reaper = _Reaper()
    with reaper.tagging():
        tagged = subprocess.Popen(["sleep", "30"])  # spawned, but not told of yet
    told, stranger = subprocess.Popen(["sleep", "30"]), subprocess.Popen(["sleep", "30"])
    try:
        reaper.watch({told.pid})
        reaper.proc.stdin.close()  # as when this process dies: no "stop"
        reaper.proc.wait(timeout=10)
        for proc in (tagged, told):
            assert proc.wait(timeout=5) == -signal.SIGKILL
        assert stranger.poll() is None  # neither told of nor tagged: left alone
    finally:
        for proc in (tagged, told, stranger):
            proc.kill()
            proc.wait()


def test_a_reaper_told_to_stop_kills_nothing():
    import subprocess

    from reproduction.pool import _Reaper

    reaper = _Reaper()
    with reaper.tagging():
        tagged = subprocess.Popen(["sleep", "30"])
    try:
        reaper.watch({tagged.pid})
        reaper.close()
        assert reaper.proc.returncode == 0 and tagged.poll() is None
    finally:
        tagged.kill()
        tagged.wait()


# A parent killed without cleaning up: its workers (and what they started) must notice and go.
PARENT = """
from reproduction.pool import map_in_processes

def start_and_wait(seconds):
    import subprocess

    subprocess.run(["sleep", str(seconds)])  # a grandchild, in the worker's process group

map_in_processes(start_and_wait, [60, 60], processes=2)
"""


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_workers_and_their_children_exit_when_the_parent_is_killed(sig):
    proc = start_in_session([sys.executable, "-c", PARENT])  # PYTHONPATH: see conftest.py
    try:
        # the parent, the pool's reaper, the resource tracker, two workers and their two `sleep`s
        tree = {POOL_VARIABLE: 1, "resource_tracker": 1, "spawn_main": 2, "sleep 60": 2}
        watched = kill_and_watch(proc, sig, grace=2.0, roles=tree, timeout=60)
    finally:
        stop_session(proc.pid)
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert len(watched.before) == 7, watched.commands
    assert watched.remaining == [], watched.describe()
    assert watched.seconds is not None and watched.seconds < 2.0


@pytest.mark.slow
def test_the_parent_death_test_helper_sees_what_is_left():
    # the helper must not pass vacuously: a child that ignores its parent's death is reported
    proc = start_in_session(
        [
            sys.executable,
            "-c",
            "import subprocess; subprocess.Popen(['sleep', '30']); import time; time.sleep(30)",
        ]
    )
    try:
        watched = kill_and_watch(proc, signal.SIGKILL, grace=0.5, roles={"sleep 30": 1}, timeout=30)
        assert len(watched.remaining) == 1 and "sleep 30" in watched.commands[watched.remaining[0]]
    finally:
        stop_session(proc.pid)
        proc.wait()
