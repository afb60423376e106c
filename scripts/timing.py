"""Wall time, speedup and coordination overhead of the process backend; fault-handling cost.

    python scripts/timing.py                      # the full measurement (a few minutes)
    python scripts/timing.py --out docs/performance.md
    python scripts/timing.py --quick              # tiny budgets, one repeat (a test, not a measurement)

The logic is benchmarks/timing.py.  With --out, the markdown
report goes there and the speedup plot beside it (<stem>-speedup.png), each
written atomically.  pygmo's mp_island is timed beside ours when pygmo can be
imported (it is never a dependency of the package).
"""

from __future__ import annotations

import sys as _sys
from pathlib import Path as _Path

# The harness (benchmarks/) sits beside the package and is not installed.
_sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import argparse
import json
import sys

from benchmarks.timing import COSTS, _jsonable, run_timing, summary, write_report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="tiny budgets and one repeat")
    parser.add_argument("--out", help="markdown report to write (the plot goes beside it)")
    parser.add_argument("--json", help="also write the raw figures as JSON here")
    parser.add_argument("--repeats", type=int, help="runs per figure (default 3, 1 with --quick)")
    parser.add_argument(
        "--costs", nargs="+", choices=sorted(COSTS), help="objective costs to time (default all)"
    )
    pygmo = parser.add_mutually_exclusive_group()
    pygmo.add_argument(
        "--pygmo", dest="pygmo", action="store_true", default=None, help="require the pygmo comparison"
    )
    pygmo.add_argument("--no-pygmo", dest="pygmo", action="store_false", help="skip the pygmo comparison")
    args = parser.parse_args(argv)
    if args.repeats is not None and args.repeats < 1:
        parser.error("--repeats must be at least 1")
    result = run_timing(
        quick=args.quick,
        repeats=args.repeats,
        pygmo=args.pygmo,
        costs=args.costs,
        progress=lambda message: print(f"... {message}", file=sys.stderr, flush=True),
    )
    print(summary(result))
    if args.out:
        md, png = write_report(result, args.out)
        print(f"wrote {md} and {png}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(_jsonable(result), f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
