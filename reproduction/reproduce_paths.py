"""The paper's Tables 9-10 on our scenes: APAOA, AOA, PSO, GA and ACO, with random and homotopy seeding.

    python -m reproduction.reproduce_paths                 # 30 seeded runs each, writes docs/
    python -m reproduction.reproduce_paths --quick --out /tmp/paths   # 2 runs, 100 iterations

Random seeding is the paper's experiment (pop 40, 500 iterations, 3 waypoints);
homotopy seeding is plan()'s default.  Lengths are given with their ratio to the
exact shortest path.  A curvature table gives what a curvature limit (2, 1, 0.5)
costs in length with the default planner.  Writes docs/results-pathplanning-tables.json
and the figures, then re-renders docs/results-pathplanning.md (atomically) in --out.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from island_aoa.atomic import write_json
from island_aoa.pathplanning import SCENES, shortest_path
from island_aoa.pathplanning.cost import MARGIN_FRACTION
from island_aoa.pathplanning.planner import REFINE_MAXITER
from island_aoa.pathplanning.plot import draw_scene, save_figure
from reproduction.paths import PATH_METHODS, run_path_study, summarise
from reproduction.paths_page import TABLES_JSON, write_page

COLOURS = {"apaoa": "tab:blue", "aoa": "tab:orange", "pso": "tab:red", "ga": "tab:purple", "aco": "tab:brown"}
SEEDINGS = ("random", "homotopy")
CURVATURE_LIMITS = (None, 2.0, 1.0, 0.5)


def _figure(results, scene_name, methods):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scene = SCENES[scene_name]
    fig, (ax, conv) = plt.subplots(1, 2, figsize=(12, 5))
    draw_scene(ax, scene)
    ax.plot(*shortest_path(scene).points.T, "k--", lw=1.2, label="exact optimum")
    for m in methods:
        for seeding, style in (("random", ":"), ("homotopy", "-")):
            runs = [
                r
                for r in results
                if r["scene"] == scene_name and r["method"] == m and r["seeding"] == seeding
            ]
            if not runs:
                continue
            best = min(runs, key=lambda r: r["length"])
            ax.plot(
                *best["points"].T,
                color=COLOURS.get(m),
                lw=1.4,
                ls=style,
                label=f"{m}, {seeding} ({best['length']:.3f})",
            )
            if seeding == "random":
                H = np.array([r["history"] for r in runs])
                it = np.arange(1, H.shape[1] + 1)
                q1, med, q3 = np.percentile(H, [25, 50, 75], axis=0)
                conv.plot(it, med, color=COLOURS.get(m), label=m)
                conv.fill_between(it, q1, q3, color=COLOURS.get(m), alpha=0.2)
    conv.axhline(shortest_path(scene).length, color="k", ls="--", lw=1, label="exact optimum")
    (xmin, xmax), (ymin, ymax) = scene.bounds
    ax.set_xlim(max(xmin, -0.5), min(xmax, 6.5))
    ax.set_ylim(max(ymin, -0.5), min(ymax, 6.5))
    ax.set_aspect("equal")
    ax.legend(fontsize=6, loc="lower right")
    ax.set_title(f"{scene_name}: best path of each method and seeding")
    conv.set_yscale("log")
    conv.set_xlabel("iteration")
    conv.set_ylabel("best cost (median, IQR band)")
    conv.legend(fontsize=8)
    conv.set_title("random seeding: convergence over runs")
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="2 runs per cell, 100 iterations")
    parser.add_argument("--seeds", type=int, default=30)
    parser.add_argument(
        "--scenes", nargs="+", default=["paper4", "paper7", "yarpiz3"], choices=sorted(SCENES)
    )
    parser.add_argument("--methods", nargs="+", default=list(PATH_METHODS), choices=list(PATH_METHODS))
    parser.add_argument(
        "--curvature-seeds", type=int, default=5, help="seeds per curvature limit (default 5)"
    )
    parser.add_argument("--processes", type=int, default=2, help="runs in parallel (default 2)")
    parser.add_argument("--out", type=Path, default=Path("docs"))
    args = parser.parse_args(argv)
    seeds = range(2) if args.quick else range(args.seeds)
    random_budget = {"maxiter": 100} if args.quick else {"maxiter": 500}
    homotopy_budget = {"maxiter": 10} if args.quick else {}
    start = time.perf_counter()
    done = [0]

    def progress(_):
        done[0] += 1
        if done[0] % 50 == 0:
            print(f"  {done[0]} runs ({time.perf_counter() - start:.0f} s)", flush=True)

    results = run_path_study(
        args.scenes,
        args.methods,
        seeds,
        processes=args.processes,
        progress=progress,
        seeding="random",
        pop_size=40,
        **random_budget,
    )
    results += run_path_study(
        args.scenes,
        args.methods,
        seeds,
        processes=args.processes,
        progress=progress,
        seeding="homotopy",
        **homotopy_budget,
    )
    curvature_seeds = range(1) if args.quick else range(args.curvature_seeds)
    curvature = []
    for limit in CURVATURE_LIMITS:
        for refine in (True, False):
            runs = run_path_study(
                args.scenes,
                ["apaoa"],
                curvature_seeds if refine else curvature_seeds[:1],
                processes=args.processes,
                progress=progress,
                max_curvature=limit,
                refine=refine,
                **homotopy_budget,
            )
            for scene in args.scenes:
                mine = [r for r in runs if r["scene"] == scene]
                curvature.append(
                    {
                        "scene": scene,
                        "limit": limit,
                        "refine": refine,
                        "runs": len(mine),
                        "length_mean": float(np.mean([r["length"] for r in mine])),
                        "ratio_mean": float(np.mean([r["ratio"] for r in mine])),
                        "max_curvature": float(max(r["max_curvature"] for r in mine)),
                        "success": int(sum(r["success"] for r in mine)),
                        "seconds": float(np.mean([r["seconds"] for r in mine])),
                    }
                )
    wall = time.perf_counter() - start
    summary = summarise(results)
    args.out.mkdir(parents=True, exist_ok=True)
    import matplotlib.pyplot as plt

    cmd = "python -m reproduction.reproduce_paths" + (" --quick" if args.quick else f" --seeds {args.seeds}")
    scenes = {}
    for scene in args.scenes:
        fig = _figure(results, scene, args.methods)
        name = f"results-pathplanning-{scene}.png"
        save_figure(fig, args.out / name, dpi=110)
        plt.close(fig)
        sc = SCENES[scene]
        rows = []
        for m in args.methods:
            for seeding in SEEDINGS:
                s = summary.get((scene, m, seeding))
                if s is not None:
                    rows.append({"method": m, "seeding": seeding, **{k: float(v) for k, v in s.items()}})
        for row in rows:
            row["runs"], row["collision_free"], row["nfev"] = (
                int(row["runs"]),
                int(row["collision_free"]),
                int(row["nfev"]),
            )
        scenes[scene] = {
            "obstacles": len(sc.obstacles) + len(sc.polygons),
            "optimum": float(shortest_path(sc).length),
            "straight": sc.straight_length,
            "rows": rows,
            "figure": name,
        }
    payload = {
        "command": cmd,
        # plan() proves its paths over the whole spline (collision_free, cusp_free) since this field
        "certified": True,
        "wall_seconds": wall,
        "machine": f"{os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}",
        "processes": args.processes,
        "settings": (
            f"Random seeding: pop 40, {random_budget['maxiter']} iterations "
            f"({40 * (random_budget['maxiter'] + 1)} evaluations per run), 3 waypoints; homotopy seeding: "
            "plan()'s defaults (up to 4 classes, k in (5, 7, 9), one island of 10 per class, "
            f"{homotopy_budget.get('maxiter', REFINE_MAXITER)} iterations, then the polish). 100 samples, "
            f"omega = 10, the default margin ({100 * MARGIN_FRACTION:g} % of the box), seeds 0..{len(seeds) - 1} for every method; each run in "
            "one process (`workers=1`). `collision-free` counts runs whose path passes the exact test and stays "
            "in the workspace; the optimum is the exact shortest collision-free path."
        ),
        "optima": {s: scenes[s]["optimum"] for s in scenes},
        "scenes": scenes,
        "curvature": curvature,
    }
    write_json(args.out / TABLES_JSON, payload)
    page = write_page(args.out)
    for c in curvature:
        print(
            f"{c['scene']:8s} limit {c['limit']!s:5s} refine {c['refine']!s:5s} length {c['length_mean']:.4f} ratio {c['ratio_mean']:.4f} "
            f"max curvature {c['max_curvature']:.3f} ok {c['success']}/{c['runs']}"
        )
    print(f"\nwrote {args.out / TABLES_JSON} and {page} ({wall:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
