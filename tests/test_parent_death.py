"""A script killed with SIGKILL or SIGTERM leaves no process behind (within 2 s).

Each script runs in a session of its own; once its whole process tree exists
(the script, the pool's reaper, the resource tracker and two workers: a
script between two phases replaces its pool, so the tree is waited for again
just before the kill) it is killed (it alone, as ``kill PID`` would), and
every process of the session must be gone within two seconds.  The
process-tree functions are in ``tests/proctree.py``.
"""

import signal
import sys
import time
from pathlib import Path

import pytest
from proctree import kill_and_watch, start_in_session, stop_session, wait_for_tree

from reproduction.pool import POOL_VARIABLE

ROOT = Path(__file__).resolve().parent.parent
GRACE = 2.0
#: the tree killed, by command line: two workers, the resource tracker and the pool's reaper
#: (the script itself is the session's leader, which wait_for_tree requires alive)
TREE = {"spawn_main": 2, "resource_tracker": 1, POOL_VARIABLE: 1}

SCRIPTS = {
    "reproduce_tables": ["-m", "reproduction.reproduce_tables", "--quick", "--no-progress", "--cache"],
    "reproduce_paths": ["-m", "reproduction.reproduce_paths", "--quick", "--out"],
}


def killed_after_start(args, sig, settle):
    """Start ``args`` in its own session, wait for its tree, ``settle`` s more, kill it once the tree is whole."""
    proc = start_in_session([sys.executable, *args], cwd=ROOT)  # PYTHONPATH: see conftest.py
    try:
        wait_for_tree(proc.pid, TREE, timeout=120)
        time.sleep(settle)
        return kill_and_watch(proc, sig, grace=GRACE, roles=TREE, timeout=120)
    finally:
        stop_session(proc.pid)
        if proc.poll() is None:
            proc.kill()
            proc.wait()


@pytest.mark.slow
@pytest.mark.parametrize("settle", [0.0, 3.0], ids=["starting", "running"])
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
@pytest.mark.parametrize("script", sorted(SCRIPTS))
def test_a_killed_script_leaves_no_process_behind(script, sig, settle, tmp_path):
    watched = killed_after_start([*SCRIPTS[script], str(tmp_path / "out")], sig, settle)
    assert len(watched.before) >= 5, watched.commands
    assert watched.remaining == [], watched.describe()
    assert watched.seconds is not None and watched.seconds < GRACE
    print(f"{script}, {signal.Signals(sig).name} after {settle} s: {watched.seconds:.2f} s to 0 processes")
