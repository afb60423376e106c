"""Reproduce the paper's Tables 4-8 (and the ablation and centre-bias checks) in one command.

    python -m reproduction.reproduce_tables --mealpy-env .cache/mealpy-env --create-mealpy-env
                                      # everything; writes docs/results.md and docs/figures/
    python -m reproduction.reproduce_tables --quick
                                      # a few functions, few runs, 50 iterations (a smoke test)

Every finished run is stored in the cache (--cache, one small JSON file per
run), so an interrupted reproduction resumes where it stopped and a rerun
only rewrites the documents.  Runs are spread over --processes worker
processes (one run each at a time); --scheduler ADDRESS sends them to a Dask
scheduler instead (needs reproduction.fanout, the Dask extra).
mealpy runs in a virtual environment of its own (it pins numpy < 1.27);
without --mealpy-env the paper's peers are left out, and the page says so.
"""

from __future__ import annotations

import os

# Before numpy is imported: one BLAS thread per process (two processes share two cores).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402 (after the BLAS settings above)
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

from reproduction.tables import FULL, QUICK, reproduce  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help="a few functions, few runs and 50 iterations; writes results-quick.md",
    )
    parser.add_argument(
        "--out",
        default=None,
        help="where results.md and the figures go (default docs/; with --quick "
        "CACHE/quick-docs, so a smoke test never overwrites the committed results)",
    )
    parser.add_argument("--cache", default=".cache/tables", help="the run cache (default .cache/tables)")
    parser.add_argument("--processes", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument(
        "--mealpy-env",
        default=os.environ.get("ISLAND_AOA_MEALPY_ENV"),
        help="the mealpy virtual environment (default $ISLAND_AOA_MEALPY_ENV)",
    )
    parser.add_argument("--create-mealpy-env", action="store_true", help="create it if missing (needs PyPI)")
    parser.add_argument("--scheduler", metavar="ADDRESS", help="a Dask scheduler to run on (Dask extra)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)

    settings = QUICK if args.quick else FULL
    out = args.out or (os.path.join(args.cache, "quick-docs") if args.quick else "docs")
    command = "python -m reproduction.reproduce_tables" + (" --quick" if args.quick else "")
    if args.mealpy_env:
        command += " --mealpy-env PATH --create-mealpy-env"
    try:
        reproduce(
            settings,
            out,
            args.cache,
            processes=args.processes,
            mealpy_env=args.mealpy_env,
            create_mealpy_env=args.create_mealpy_env,
            scheduler=args.scheduler,
            progress=not args.no_progress,
            command=command,
            # the full run into docs/ also rewrites the README's summary of it
            readme=str(Path(__file__).resolve().parents[1] / "README.md")
            if not args.quick and os.path.abspath(out) == str(Path(__file__).resolve().parents[1] / "docs")
            else None,
        )
    except (RuntimeError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
