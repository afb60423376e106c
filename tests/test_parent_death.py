"""A script killed with SIGKILL or SIGTERM leaves no process behind (within 2 s).

Each script runs in a session of its own; once its worker processes exist it
is killed (it alone, as ``kill PID`` would), and every process of the
session, the workers, the pool's reaper and the resource tracker included,
must be gone within two seconds.  The helpers are in ``tests/proctree.py``.
"""

import signal
import sys
import time
from pathlib import Path

import pytest
from proctree import kill_and_watch, start_in_session, stop_session, wait_for_members

ROOT = Path(__file__).resolve().parent.parent
GRACE = 2.0

SCRIPTS = {
    "reproduce_tables": ["-m", "reproduction.reproduce_tables", "--quick", "--no-progress", "--cache"],
    "reproduce_paths": ["-m", "reproduction.reproduce_paths", "--quick", "--out"],
}


def killed_after_start(args, sig, settle):
    """Start ``args`` in its own session, wait for its two workers, ``settle`` s more, kill it."""
    proc = start_in_session([sys.executable, *args], cwd=ROOT)  # PYTHONPATH: see conftest.py
    try:
        # the script, the pool's reaper, the resource tracker and two workers
        wait_for_members(proc.pid, at_least=5, timeout=120)
        time.sleep(settle)
        return kill_and_watch(proc, sig, grace=GRACE)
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
