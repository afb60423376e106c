"""Per-epoch cost of the Dask backend (against a bare Dask round) and the objective cost above which it pays off.

Writes docs/cluster-scaling.{json,md,png} and the generated figures of docs/cluster.md.

    python scripts/cluster_scaling.py                      # a LocalCluster of 2 workers, writes docs/cluster-scaling.*
    python scripts/cluster_scaling.py --quick --out-dir /tmp/scaling
    python scripts/cluster_scaling.py --scheduler tcp://10.0.0.5:8786
    python scripts/cluster_scaling.py --refit docs/cluster-scaling.json  # fit and plot again, no measuring

Needs the dask extra: pip install "island_aoa[dask]".
"""

from __future__ import annotations

import sys as _sys
from pathlib import Path as _Path

# The harness (benchmarks/) sits beside the package and is not installed.
_sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import argparse
import contextlib
import json
from pathlib import Path

from benchmarks.cluster_scaling import format_report, refit, run_study, save_study
from benchmarks.fanout import open_client


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="measure on this Dask scheduler instead of a new LocalCluster",
    )
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers (without --scheduler)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out-dir", type=Path, default=Path(__file__).resolve().parent.parent / "docs")
    parser.add_argument("--quick", action="store_true", help="two costs, two island counts, one repeat")
    parser.add_argument(
        "--refit",
        metavar="JSON",
        type=Path,
        default=None,
        help="measure nothing: fit, report and plot again the measurements saved in JSON",
    )
    args = parser.parse_args(argv)
    if args.refit is not None:
        study = refit(json.loads(args.refit.read_text()))
        print(format_report(study))
        for path in save_study(study, args.out_dir):
            print(f"wrote {path}")
        return
    with contextlib.ExitStack() as stack:
        if args.scheduler is None:
            from distributed import LocalCluster

            cluster = stack.enter_context(
                LocalCluster(
                    n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None
                )
            )
            client = stack.enter_context(open_client(cluster.scheduler_address))
        else:
            client = stack.enter_context(open_client(args.scheduler))
        if args.quick:
            study = run_study(
                client,
                costs_ms=(0.0, 0.2),
                islands=(2, 4),
                repeats=1,
                eval_budget_s=0.1,
                max_iterations=20,
                min_iterations=10,
                epochs_per_repeat=10,
                log=print,
            )
        else:
            study = run_study(client, repeats=args.repeats, log=print)
    print()
    print(format_report(study))
    for path in save_study(study, args.out_dir):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
