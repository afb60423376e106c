"""Test-wide settings: subprocesses started by the tests import this checkout.

The tests import ``island_aoa`` and the (not installed) ``benchmarks`` harness from the
repository root (``pythonpath`` in pyproject.toml); scripts and children run through
``sys.executable`` get the same root on their ``PYTHONPATH``, so they see the same code.
"""

import os
from pathlib import Path

ROOT = str(Path(__file__).resolve().parent.parent)
os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (ROOT, os.environ.get("PYTHONPATH")) if p)
