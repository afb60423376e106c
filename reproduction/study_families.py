"""plan() beside OMPL's RRT*, Informed RRT* and BIT* on four seeded scene families.

    python -m reproduction.study_families                        # the full study: writes docs/results-pathplanning-families.json
    python -m reproduction.study_families --quick --out /tmp/fam     # a smoke test (one scene per family, seconds)

Families (``reproduction/scenes.py``): simple, mixed (overlapping discs and
polygons, slits), dense (15-40 obstacles), narrow (corridors 1.5-3 robot
diameters wide); robot radius 0 and 0.2.  Each OMPL planner gets plan()'s wall
time and five times it, with an exact motion validator.  Writes the JSON and
re-renders docs/results-pathplanning.md (atomically) in --out.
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
from reproduction.family_study import run_family_study, summarise, targets
from reproduction.ompl_planners import OMPL_PLANNERS, ompl_available
from reproduction.pages import load_average
from reproduction.paths_page import FAMILIES_JSON, write_page
from reproduction.scenes import FAMILIES, family_scenes

#: Seed of the scene families; nothing was tuned on them before the study was first run.
FAMILY_SEED = 11


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--quick", action="store_true", help="1 scene per family, 1 seed, radius 0.2, OMPL at 1x"
    )
    parser.add_argument("--scenes", type=int, default=10, help="scenes per family (default 10)")
    parser.add_argument("--seeds", type=int, default=3, help="seeds per scene (default 3)")
    parser.add_argument(
        "--scene-seed", type=int, default=FAMILY_SEED, help=f"scene seed (default {FAMILY_SEED})"
    )
    parser.add_argument("--families", nargs="+", default=list(FAMILIES), choices=FAMILIES)
    parser.add_argument("--robot-radii", nargs="+", type=float, default=[0.0, 0.2])
    parser.add_argument(
        "--factors", nargs="+", type=float, default=[1.0, 5.0], help="OMPL budgets, x plan()'s time"
    )
    parser.add_argument("--no-ompl", action="store_true", help="plan() alone")
    parser.add_argument("--processes", type=int, default=2, help="cells in parallel (default 2)")
    parser.add_argument("--out", type=Path, default=Path("docs"))
    args = parser.parse_args(argv)
    planners = () if args.no_ompl or not ompl_available() else OMPL_PLANNERS
    if not planners and not args.no_ompl:
        print("ompl is not installed (pip install 'island-aoa[experiments]'): plan() alone", flush=True)
    count, seeds = (1, [0]) if args.quick else (args.scenes, list(range(args.seeds)))
    radii = [0.2] if args.quick else args.robot_radii
    factors = [1.0] if args.quick else args.factors
    scenes = {f: s for f, s in family_scenes(args.scene_seed, count).items() if f in args.families}
    cmd = "python -m reproduction.study_families" + (" --quick" if args.quick else "")
    # --no-ompl is recorded in the JSON's "planners" (empty), not in the command of a quick run.
    if not args.quick:
        for key, default in (("scenes", 10), ("seeds", 3), ("scene_seed", FAMILY_SEED), ("processes", 2)):
            if getattr(args, key) != default:
                cmd += f" --{key.replace('_', '-')} {getattr(args, key)}"
        if list(args.families) != list(FAMILIES):
            cmd += " --families " + " ".join(args.families)
        if args.robot_radii != [0.0, 0.2]:
            cmd += " --robot-radii " + " ".join(f"{r:g}" for r in args.robot_radii)
        if args.factors != [1.0, 5.0]:
            cmd += " --factors " + " ".join(f"{f:g}" for f in args.factors)
        if args.no_ompl:
            cmd += " --no-ompl"
    print(f"{sum(len(s) for s in scenes.values())} scenes, seeds {seeds}, radii {radii}", flush=True)
    load_before = load_average()
    start = time.perf_counter()
    finished: list[dict] = []

    def save(results: list[dict], partial: bool) -> Path:
        payload = {
            "command": cmd,
            "partial": partial,
            "completed": len(results),
            "wall_seconds": time.perf_counter() - start,
            "machine": f"{os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}",
            "ompl": _ompl_version() if planners else None,
            "load_average": [load_before, load_average()],
            "processes": args.processes,
            "scene_seed": args.scene_seed,
            "seeds": seeds,
            "robot_radii": radii,
            "factors": factors,
            "planners": list(planners),
            "scenes": {f: [s.name for s in v] for f, v in scenes.items()},
            "summary": summarise(results),
            "targets": targets(results),
            "runs": results,
        }
        args.out.mkdir(parents=True, exist_ok=True)
        write_json(args.out / FAMILIES_JSON, payload)
        return write_page(args.out)

    def progress(result: dict) -> None:
        finished.append(result)
        if len(finished) % 10 == 0:
            print(f"  {len(finished)} cells ({time.perf_counter() - start:.0f} s)", flush=True)
            if not args.quick:
                save(finished, partial=True)

    results = run_family_study(
        scenes, seeds, radii, planners=planners, factors=factors, processes=args.processes, progress=progress
    )
    page = save(results, partial=False)
    print("\n".join(targets(results)))
    print(f"\nwrote {args.out / FAMILIES_JSON} and {page}")
    return 0


def _ompl_version() -> str:
    from importlib.metadata import version

    return version("ompl")


if __name__ == "__main__":
    sys.exit(main())
