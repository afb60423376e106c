"""Time and peak memory of the exact shortest path on random disc fields.

    python -m reproduction.bench_exact            # 300 and 1000 discs (targets: 2 s and 20 s, < 1 GB)
    python -m reproduction.bench_exact --quick    # 30 and 100 discs, seconds
    python -m reproduction.bench_exact --sizes 100 300 1000 --seed 2

It then times shortest_path and homotopy_paths on the built-in scenes, and
homotopy_paths on random 10-disc scenes.

Each size runs in a fresh process; its peak resident memory includes the
interpreter and the imports (shown as "baseline").
"""

from __future__ import annotations

import argparse
import platform

from reproduction.exact_geometry import builtin_scene_times, homotopy_times, measure


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes (30 and 100 discs)")
    parser.add_argument("--sizes", type=int, nargs="+", help="numbers of discs (default 300 1000)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=1, help="solves per size; the best time is shown")
    args = parser.parse_args(argv)
    sizes = args.sizes or ([30, 100] if args.quick else [300, 1000])
    if any(n < 1 for n in sizes):
        parser.error("--sizes must be positive")
    print(f"exact shortest path, random disc fields (covered fraction 0.2), seed {args.seed}")
    print(f"python {platform.python_version()}, {platform.machine()}")
    print(f"{'discs':>6} {'seconds':>9} {'cpu s':>9} {'peak MB':>9} {'baseline MB':>12} {'length':>12}")
    for n in sizes:
        row = measure(n, args.seed, args.repeats)
        length = "no path" if row["length"] is None else f"{row['length']:.6f}"
        print(
            f"{row['discs']:>6} {row['seconds']:>9.3f} {row['cpu_seconds']:>9.3f} {row['peak_mb']:>9.1f} "
            f"{row['baseline_mb']:>12.1f} {length:>12}"
        )
    print()
    print(
        "built-in scenes (best of 5): shortest_path, homotopy_paths (max_classes=4; wall, CPU), class lengths"
    )
    for row in builtin_scene_times(repeats=5):
        lengths = ", ".join(f"{x:.4f}" for x in row["class_lengths"])
        print(
            f"{row['scene']:>8} {1e3 * row['shortest_path_s']:8.1f} ms {1e3 * row['homotopy_paths_s']:8.1f} ms "
            f"{1e3 * row['homotopy_paths_cpu_s']:8.1f} ms   {lengths}"
        )
    print()
    print("homotopy_paths on random 10-disc scenes (best of 3)")
    for row in homotopy_times():
        print(
            f"  seed {row['seed']}: {row['obstacles']} discs, {1e3 * row['seconds']:.1f} ms "
            f"(CPU {1e3 * row['cpu_seconds']:.1f} ms), {row['classes']} classes"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
