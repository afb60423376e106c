"""Plan a robot path on a built-in scene or a scene file, print it and draw it.

    python scripts/plan_path.py                              # APAOA on paper7, one process per island
    python scripts/plan_path.py --scene yarpiz3 --method pso --seed 3 --workers 1
    python scripts/plan_path.py --scene-file my_scene.json --out results/

Prints the path length, its ratio to the exact shortest path, the exact collision
status and the time, and writes DIR/path-<scene>-<method>-seed<seed>.png (scene,
path, waypoints, exact optimal path and convergence curve, as the paper's
Figures 8-9) and a JSON summary beside it. Files are written atomically.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from island_aoa import METHODS
from island_aoa.atomic import write_json
from island_aoa.pathplanning import SCENES, Scene, SceneError, plan
from island_aoa.pathplanning.plot import plot_plan, save_figure


def _progress(maxiter: int, every: int):
    state = {"next": every, "start": time.perf_counter()}

    def callback(intermediate_result):
        if intermediate_result.nit >= state["next"] or intermediate_result.nit == maxiter:
            state["next"] += every
            elapsed = time.perf_counter() - state["start"]
            print(
                f"  iteration {intermediate_result.nit:5d}/{maxiter}  best cost {intermediate_result.fun:.5f}"
                f"  ({elapsed:.1f} s)",
                flush=True,
            )
        return False

    return callback


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--scene", default="paper7", choices=sorted(SCENES), help="a built-in scene")
    where.add_argument("--scene-file", type=Path, help="a scene JSON file (see Scene.save)")
    parser.add_argument("--method", default="apaoa", choices=sorted(METHODS))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--workers",
        type=int,
        default=-1,
        help="worker processes; -1 (default) is one per island (the paper's strategy), "
        "1 runs in this process",
    )
    parser.add_argument("--waypoints", type=int, default=3)
    parser.add_argument("--pop-size", type=int, default=40)
    parser.add_argument("--maxiter", type=int, default=500)
    parser.add_argument("--out", type=Path, default=Path("out"), help="output directory (default out/)")
    parser.add_argument("--no-plot", action="store_true", help="print only")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args(argv)

    try:
        scene = Scene.load(args.scene_file) if args.scene_file else SCENES[args.scene]
    except (SceneError, OSError) as exc:
        parser.error(str(exc))
    callback = None if args.quiet else _progress(args.maxiter, max(1, args.maxiter // 10))
    print(
        f"planning on {scene.name} ({len(scene.obstacles)} obstacles) with {args.method}, "
        f"seed {args.seed}, workers {args.workers}, pop {args.pop_size}, {args.maxiter} iterations",
        flush=True,
    )
    start = time.perf_counter()
    try:
        res = plan(
            scene,
            method=args.method,
            waypoints=args.waypoints,
            seed=args.seed,
            workers=args.workers,
            pop_size=args.pop_size,
            maxiter=args.maxiter,
            callback=callback,
        )
    except (ValueError, TypeError) as exc:
        parser.error(str(exc))
    elapsed = time.perf_counter() - start
    print(f"length        {res.length:.5f}")
    print(f"exact optimum {res.optimum:.5f}")
    print(f"ratio         {res.ratio:.5f}")
    print(
        f"collision     {'none (exact segment-disc test)' if res.collision_free else 'COLLIDES'}"
        f"{'' if res.inside_workspace else ', leaves the workspace'}"
    )
    print(f"evaluations   {res.nfev}")
    print(f"time          {elapsed:.2f} s")
    if not args.no_plot:
        args.out.mkdir(parents=True, exist_ok=True)
        stem = f"path-{scene.name}-{args.method}-seed{args.seed}"
        import matplotlib.pyplot as plt

        fig = plot_plan(res)
        figure = save_figure(fig, args.out / f"{stem}.png", dpi=120)
        plt.close(fig)
        write_json(
            args.out / f"{stem}.json",
            {
                "scene": scene.to_dict(),
                "method": args.method,
                "seed": args.seed,
                "workers": args.workers,
                "length": res.length,
                "optimum": res.optimum,
                "ratio": res.ratio,
                "collision_free": bool(res.collision_free),
                "inside_workspace": bool(res.inside_workspace),
                "nfev": int(res.nfev),
                "seconds": elapsed,
                "waypoints": np.asarray(res.waypoints).tolist(),
                "history": np.asarray(res.history).tolist(),
            },
        )
        print(f"wrote {figure} and {args.out / (stem + '.json')}")
    return 0 if res.success else 1


if __name__ == "__main__":
    sys.exit(main())
