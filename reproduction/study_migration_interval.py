"""Rank APAOA's final values on F1-F13 (30D) for several migration intervals T.

python -m reproduction.study_migration_interval            # 10 seeds per cell
python -m reproduction.study_migration_interval --quick    # 2 seeds, 3 functions
"""

from __future__ import annotations

import argparse

from reproduction.migration_study import format_study, migration_interval_study


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=10, help="runs per (function, T)")
    parser.add_argument("--intervals", type=int, nargs="+", default=[5, 10, 20, 50, 100, 1000])
    parser.add_argument("--quick", action="store_true", help="3 functions, 2 seeds, 100 iterations")
    args = parser.parse_args(argv)
    if args.quick:
        study = migration_interval_study(args.intervals, ["F1", "F9", "F10"], seeds=range(2), maxiter=100)
    else:
        study = migration_interval_study(args.intervals, seeds=range(args.seeds))
    print(
        f"APAOA, pop {study['pop_size']} on 4 islands, {study['maxiter']} iterations, "
        f"{study['dim']}D, seeds {study['seeds'][0]}..{study['seeds'][-1]}; median final value per cell\n"
    )
    print(format_study(study))
    print(f"\n({study['seconds']:.0f} s)")


if __name__ == "__main__":
    main()
