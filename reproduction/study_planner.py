"""The planner's generalisation study: plan() on the built-in scenes and two seeded random sets.

    python -m reproduction.study_planner                     # the full study: writes docs/results-pathplanning-study.json
    python -m reproduction.study_planner --quick --out /tmp/study    # a smoke test (seconds)

Reports, per scene set, configuration (method and seeding) and robot radius, the
length over the exact optimum (mean, worst, share above 1.03), how many paths keep
the robot radius from every obstacle, and the time per plan (median, max); writes the
JSON and re-renders docs/results-pathplanning.md (atomically) in --out.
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
from reproduction.pages import load_average
from reproduction.paths_page import STUDY_JSON, write_page
from reproduction.planner_study import CONFIGS, SETS, format_summary, run_study, scene_set, summarise

DEFAULT_CONFIGS = ("homotopy", "homotopy-norefine", "random")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="2 scenes per set, 1 seed, small budgets")
    parser.add_argument("--seeds", type=int, default=10, help="seeds per (scene, configuration) (default 10)")
    parser.add_argument(
        "--random-seeds", type=int, default=3, help="seeds of the random-seeding configurations (default 3)"
    )
    parser.add_argument(
        "--set-seeds",
        type=int,
        default=None,
        help="seeds per scene on the random and holdout sets (default: --seeds)",
    )
    parser.add_argument("--scenes", type=int, default=50, help="scenes per random set (default 50)")
    parser.add_argument(
        "--random-scenes",
        type=int,
        default=None,
        help="scenes per set for the random-seeding configurations (default: all)",
    )
    parser.add_argument("--sets", nargs="+", default=list(SETS), choices=SETS)
    parser.add_argument("--configs", nargs="+", default=list(DEFAULT_CONFIGS), choices=sorted(CONFIGS))
    parser.add_argument("--robot-radii", nargs="+", type=float, default=[0.0, 0.1])
    parser.add_argument(
        "--polygons", type=float, default=0.25, help="share of polygon obstacles (default 0.25)"
    )
    parser.add_argument(
        "--disjoint", action="store_true", help="keep random obstacles apart (default: overlaps)"
    )
    parser.add_argument("--processes", type=int, default=2, help="plans in parallel (default 2)")
    parser.add_argument("--out", type=Path, default=Path("docs"))
    args = parser.parse_args(argv)
    count = 2 if args.quick else args.scenes
    seeds = [0] if args.quick else list(range(args.seeds))
    random_seeds = [0] if args.quick else list(range(args.random_seeds))
    scene_options = {"polygon_share": args.polygons, "overlaps": not args.disjoint}
    sets = {name: scene_set(name, count, **scene_options) for name in args.sets}
    if args.quick:
        sets = {name: scenes[:2] for name, scenes in sets.items()}
    options = {"maxiter": 10} if args.quick else {}
    total_scenes = sum(len(s) for s in sets.values())
    print(f"{total_scenes} scenes ({', '.join(f'{k}: {len(v)}' for k, v in sets.items())})", flush=True)
    load_before = load_average()
    start = time.perf_counter()
    finished: list[dict] = []

    def progress(result):
        finished.append(result)
        if len(finished) % 20 == 0:
            print(f"  {len(finished)} plans ({time.perf_counter() - start:.0f} s)", flush=True)
            if not args.quick:  # what has finished so far, in case the run is cut short
                save(finished, partial=True)

    set_seeds = seeds if args.quick or args.set_seeds is None else list(range(args.set_seeds))
    cmd = "python -m reproduction.study_planner" + (" --quick" if args.quick else "")
    if not args.quick:
        defaults = {
            "seeds": 10,
            "set_seeds": None,
            "random_seeds": 3,
            "random_scenes": None,
            "scenes": 50,
            "polygons": 0.25,
            "processes": 2,
        }
        for key, value in defaults.items():
            if getattr(args, key) != value:
                cmd += f" --{key.replace('_', '-')} {getattr(args, key)}"
        if args.disjoint:
            cmd += " --disjoint"
        if args.robot_radii != [0.0, 0.1]:
            cmd += " --robot-radii " + " ".join(f"{r:g}" for r in args.robot_radii)
        if list(args.configs) != list(DEFAULT_CONFIGS):
            cmd += " --configs " + " ".join(args.configs)

    def save(results: list[dict], partial: bool) -> tuple[list[dict], Path]:
        """Write the study's JSON and page; returns the summary rows and the page's path."""
        wall = time.perf_counter() - start
        rows = summarise(results)
        payload = {
            "command": cmd,
            # plan() proves its paths over the whole spline (collision_free, cusp_free) since this field
            "certified": True,
            "partial": partial,
            "completed": len(results),
            "wall_seconds": wall,
            "machine": f"{os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}",
            "load_average": [load_before, load_average()],
            "processes": args.processes,
            "seeds": seeds,
            "set_seeds": set_seeds,
            "random_seeds": random_seeds,
            "robot_radii": args.robot_radii,
            "scene_options": scene_options,
            "sets": {name: [s.name for s in scenes] for name, scenes in sets.items()},
            "summary": rows,
            "runs": results,
        }
        args.out.mkdir(parents=True, exist_ok=True)
        write_json(args.out / STUDY_JSON, payload)
        return rows, write_page(args.out)

    results = []
    for group, chosen in (({"builtin"}, seeds), ({"random", "holdout"}, set_seeds)):
        part = {name: scenes for name, scenes in sets.items() if name in group}
        if part:
            results += run_study(
                part,
                args.configs,
                chosen,
                robot_radii=args.robot_radii,
                processes=args.processes,
                progress=progress,
                random_seeds=random_seeds,
                random_scenes_per_set=args.random_scenes,
                **options,
            )
    rows, page = save(results, partial=False)
    print(format_summary(rows))
    print(f"\nwrote {args.out / STUDY_JSON} and {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
