"""What the process backend's design choices cost: the reply encoding, the exception rebuild, the cold start.

python scripts/process_costs.py                 # writes docs/process-costs.json and a block of docs/processes.md
python scripts/process_costs.py --quick --out-dir /tmp/costs
"""

from __future__ import annotations

import sys as _sys
from pathlib import Path as _Path

# The harness (benchmarks/) sits beside the package and is not installed.
_sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import argparse
from pathlib import Path

from benchmarks.process_costs import page_section, run_all, save


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--repeats", type=int, default=7, help="fresh interpreters per cold-start figure")
    parser.add_argument("--out-dir", type=Path, default=Path(__file__).resolve().parent.parent / "docs")
    parser.add_argument("--quick", action="store_true", help="2 cold starts each, 100 epochs")
    args = parser.parse_args(argv)
    costs = run_all(repeats=2 if args.quick else args.repeats, epochs=100 if args.quick else 1000)
    print(page_section(costs))
    for path in save(costs, args.out_dir):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
