"""Wall time, speedup and coordination overhead of the process backend; fault-handling cost.

    python scripts/timing.py                      # the full measurement (a few minutes)
    python scripts/timing.py --out docs/performance.md
    python scripts/timing.py --out docs/performance.md --costs "path (paper7)"
                                                  # add a measurement of one cost to the page
    python scripts/timing.py --out docs/performance.md --render
                                                  # rewrite the page from its data, no measuring
    python scripts/timing.py --quick              # tiny budgets, one repeat (a test, not a measurement)

The logic is benchmarks/timing.py.  With --out, the measurement is added to
the page data (--json, default <stem>.json beside the page) and the page and
its speedup plot (<stem>-speedup.png) are written from that data, each file
atomically: every figure on the page comes from the data file.  pygmo's
mp_island is timed beside ours when pygmo can be imported (it is never a
dependency of the package).
"""

from __future__ import annotations

import sys as _sys
from pathlib import Path as _Path

# The harness (benchmarks/) sits beside the package and is not installed.
_sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import argparse
import shlex
import sys

from benchmarks.timing import COSTS, run_timing, summary, write_report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="tiny budgets and one repeat")
    parser.add_argument("--out", help="markdown report to write (the plot goes beside it)")
    parser.add_argument("--json", help="the page data (default: <stem>.json beside --out)")
    parser.add_argument("--render", action="store_true", help="rewrite --out from its data; measure nothing")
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
    if (args.render or args.json) and not args.out:
        parser.error("--render and --json need --out (the page)")
    result = None  # --render: the page from its data alone
    if not args.render:
        result = run_timing(
            quick=args.quick,
            repeats=args.repeats,
            pygmo=args.pygmo,
            costs=args.costs,
            progress=lambda message: print(f"... {message}", file=sys.stderr, flush=True),
        )
        result["command"] = " ".join(["python scripts/timing.py", *map(shlex.quote, argv or sys.argv[1:])])
        print(summary(result))
    if args.out:
        try:
            md, png, data = write_report(result, args.out, args.json)
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        print(f"wrote {md} and {png} from {data}" if result is None else f"wrote {md}, {png} and {data}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
