"""Cost of one APAOA iteration (pop 40 x 30D, F1) and of a full paper-budget run.

    python scripts/bench_step.py                          # our timings only
    python scripts/bench_step.py --mealpy-env .cache/mealpy-env --create-mealpy-env
                                                          # beside mealpy 3.0.3 OriginalAOA
    python scripts/bench_step.py --quick                  # a few repeats, 50 iterations

mealpy pins numpy < 1.27, so it runs in a virtual environment of its own that
this script creates on request (--create-mealpy-env); it is never a dependency.
"""

from __future__ import annotations

import sys as _sys
from pathlib import Path as _Path

# The harness (benchmarks/) sits beside the package and is not installed.
_sys.path.insert(0, str(_Path(__file__).resolve().parents[1]))

import argparse
import platform

import numpy as np

from benchmarks.bench import compare_with_mealpy, time_full_run, time_step


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="few repeats and 50 iterations (for tests)")
    parser.add_argument("--mealpy-env", help="path of the mealpy virtual environment")
    parser.add_argument("--create-mealpy-env", action="store_true", help="create it if missing (needs PyPI)")
    parser.add_argument("--seeds", type=int, default=5, help="full runs per method")
    args = parser.parse_args(argv)
    iterations = 50 if args.quick else 500
    repeats = 2 if args.quick else args.seeds

    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    print(f"F1, 30D, pop 40, {iterations} iterations\n")
    for method in ("apaoa", "aoa"):
        t = time_step(method, iterations=iterations, repeats=repeats)
        print(f"one {method:5s} iteration: best {t.best * 1e6:7.1f} us, median {t.median * 1e6:7.1f} us")
    for method in ("apaoa", "aoa"):
        t = time_full_run(method, maxiter=iterations, seeds=range(repeats))
        print(f"full {method:5s} run     : best {t.best * 1e3:7.1f} ms, median {t.median * 1e3:7.1f} ms")

    if args.mealpy_env:
        if args.create_mealpy_env:
            from benchmarks.mealpy_bridge import ensure_mealpy_env

            ensure_mealpy_env(args.mealpy_env)
        cmp = compare_with_mealpy(args.mealpy_env, maxiter=iterations, seeds=range(max(2, repeats // 2 + 1)))
        v = cmp["versions"]
        print(
            f"\nbeside mealpy {v.get('mealpy')} OriginalAOA (numpy {v.get('numpy')}), same budget "
            f"({cmp['nfev_ours']} evaluations ours, {cmp['nfev_mealpy']} counted in mealpy), runs interleaved:"
        )
        m = cmp["mealpy"]
        print(f"  mealpy OriginalAOA solve(): median {m.median:.3f} s, best {m.best:.3f} s")
        for name, t in cmp["ours"].items():
            print(
                f"  island_aoa {name:5s}       : median {t.median * 1e3:.1f} ms  ->  "
                f"{m.median / t.median:.1f}x faster (median/median), {m.best / t.best:.1f}x (best/best)"
            )
        for name, finals in cmp["finals"].items():
            print(f"  final F1 values {name:6s}: " + ", ".join(f"{f:.3g}" for f in finals))


if __name__ == "__main__":
    main()
