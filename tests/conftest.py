"""Test-wide settings: subprocesses started by the tests import this checkout; Ctrl-C is Python's.

The tests import ``island_aoa`` and the (not installed) ``benchmarks`` harness from the
repository root (``pythonpath`` in pyproject.toml); scripts and children run through
``sys.executable`` get the same root on their ``PYTHONPATH``, so they see the same code.

Some tests send SIGINT to their own process and expect ``KeyboardInterrupt``.  A shell
without job control starts its background commands with SIGINT ignored, and Python then
keeps it ignored; the session puts Python's own handler back for the duration.
"""

import os
import signal
from pathlib import Path

import pytest

ROOT = str(Path(__file__).resolve().parent.parent)
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (ROOT, os.environ.get("PYTHONPATH")) if p)


@pytest.fixture(autouse=True, scope="session")
def _python_handles_ctrl_c():
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)
