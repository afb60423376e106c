"""``python -m island_aoa``: the ``island-aoa`` command line (see :mod:`island_aoa.cli`)."""

from __future__ import annotations

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main(prog="python -m island_aoa"))
