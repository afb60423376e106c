"""The ``island-aoa`` command line: plan a robot path, or minimise a benchmark.

    island-aoa plan                                   # APAOA on paper7, homotopy seeding
    island-aoa plan --scene yarpiz3 --method pso --seed 3 --robot-radius 0.1
    island-aoa plan --scene-file my_scene.json --out results/
    island-aoa minimize F9 --dim 30 --method apaoa --maxiter 500

``plan`` prints the path length, the exact optimum, their ratio, the collision
status (with the clearance), the largest curvature and the time, and writes
``OUT/path-<scene>-<method>-seed<seed>.png`` and a JSON summary beside it
(atomically; the file names are a slug of the scene name, always inside
``--out``).  Exit status: 0 for a collision-free path, 1 when the best path
found is not, 2 for a bad argument or scene file (one line on stderr naming
it), 3 when the scene has no collision-free path at all.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path
from typing import Any, cast

import numpy as np

__all__ = ["EXIT_NO_PATH", "EXIT_USAGE", "main", "safe_stem"]

EXIT_USAGE = 2
EXIT_NO_PATH = 3
#: Longest slug of a scene name used in an output file name.
MAX_SLUG = 64


def safe_stem(name: str, max_length: int = MAX_SLUG) -> str:
    """A file-name-safe slug of ``name``: ``[A-Za-z0-9._-]`` only, never ``..``, never empty.

    Every other character (path separators, ``$``, ``^``, NUL, spaces,
    non-ASCII) becomes ``_``; runs of dots become one; a leading dot or dash
    becomes ``_`` (no hidden files, nothing read as an option); the result
    is cut to ``max_length`` characters.

    Examples
    --------
    >>> safe_stem("../x"), safe_stem("$x^$"), safe_stem(""), safe_stem("paper7")
    ('__x', '_x_', 'scene', 'paper7')
    """
    slug = re.sub(r"[^A-Za-z0-9._-]+", "_", str(name))
    slug = re.sub(r"\.{2,}", ".", slug)
    slug = re.sub(r"^[.-]", "_", slug)[:max_length]
    slug = re.sub(r"\.{2,}", ".", slug)
    return slug or "scene"


class _Parser(argparse.ArgumentParser):
    """argparse, but an error is one line on stderr and exit status 2."""

    def error(self, message: str):
        _fail(f"{self.prog}: error: {message}", EXIT_USAGE)


def _fail(message: str, status: int):
    print(" ".join(str(message).split()), file=sys.stderr)  # one line, whatever the message holds
    sys.exit(status)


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


def _plan_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from .pathplanning import SCENES, NoPathError, Scene, SceneError, plan

    if args.scene_file is not None:
        try:
            scene = Scene.load(args.scene_file)
        except SceneError as exc:
            _fail(f"{parser.prog}: error: {exc}", EXIT_USAGE)
        except Exception as exc:  # anything else a hostile file can provoke: still one line
            _fail(f"{parser.prog}: error: {args.scene_file}: cannot load the scene: {exc}", EXIT_USAGE)
    else:
        scene = SCENES[args.scene]
    options: dict[str, Any] = {}
    if args.pop_size is not None:
        options["pop_size"] = args.pop_size
    if args.maxiter is not None:
        options["maxiter"] = args.maxiter
    maxiter = args.maxiter or (500 if args.seeding == "random" else 60)
    if not args.quiet and (args.seeding == "random" or not args.no_refine):
        options["callback"] = _progress(maxiter, max(1, maxiter // 5))
    print(
        f"planning on {scene.name!r} ({len(scene.obstacles)} discs, {len(scene.polygons)} polygons) with "
        f"{args.method}, {args.seeding} seeding, seed {args.seed}, workers {args.workers}, "
        f"robot radius {args.robot_radius:g}",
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
            seeding=args.seeding,
            refine=not args.no_refine,
            robot_radius=args.robot_radius,
            max_curvature=args.max_curvature,
            **options,
        )
    except NoPathError as exc:
        _fail(f"{parser.prog}: no path: {exc}", EXIT_NO_PATH)
    except (ValueError, TypeError) as exc:
        _fail(f"{parser.prog}: error: {exc}", EXIT_USAGE)
    elapsed = time.perf_counter() - start
    print(f"length        {res.length:.5f}")
    print(f"exact optimum {res.optimum:.5f}")
    print(f"ratio         {res.ratio:.5f}")
    status = (
        f"none (clearance {res.min_clearance:.4f} >= robot radius {args.robot_radius:g})"
        if res.collision_free
        else f"COLLIDES (clearance {res.min_clearance:.4f} < robot radius {args.robot_radius:g})"
    )
    print(f"collision     {status}{'' if res.inside_workspace else ', leaves the workspace'}")
    print(f"curvature     {res.max_curvature:.3f} (largest, of the spline)")
    print(f"waypoints     {res.n_waypoints}")
    print(f"evaluations   {res.nfev}")
    print(f"time          {elapsed:.2f} s")
    if not args.no_plot:
        _write_outputs(args, scene, res, elapsed)
    return 0 if res.success else 1


def _write_outputs(args, scene, res, elapsed: float) -> None:
    from .atomic import write_json

    out = Path(args.out)
    stem = f"path-{safe_stem(scene.name)}-{safe_stem(args.method)}-seed{int(args.seed)}"
    figure, summary = out / f"{stem}.png", out / f"{stem}.json"
    for path in (figure, summary):  # the slug cannot leave --out; check anyway
        if path.resolve().parent != out.resolve():
            raise RuntimeError(f"refusing to write {path} outside {out}")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print(
            "matplotlib is not installed, so no figure is written; install it with "
            "pip install 'island_aoa[plot]'",
            file=sys.stderr,
        )
    else:
        import matplotlib.pyplot as plt

        from .pathplanning.plot import plot_plan, save_figure

        fig = plot_plan(res)
        written.append(save_figure(fig, figure, dpi=120))
        plt.close(fig)
    written.append(
        write_json(
            summary,
            {
                "scene": scene.to_dict(),
                "method": args.method,
                "seeding": args.seeding,
                "refine": not args.no_refine,
                "seed": args.seed,
                "workers": args.workers,
                "robot_radius": args.robot_radius,
                "max_curvature_limit": args.max_curvature,
                "length": res.length,
                "optimum": res.optimum,
                "ratio": res.ratio,
                "collision_free": bool(res.collision_free),
                "min_clearance": res.min_clearance,
                "max_curvature": res.max_curvature,
                "inside_workspace": bool(res.inside_workspace),
                "n_waypoints": int(res.n_waypoints),
                "nfev": int(res.nfev),
                "seconds": elapsed,
                "waypoints": np.asarray(res.waypoints).tolist(),
                "history": np.asarray(res.history).tolist(),
            },
        )
    )
    print("wrote " + " and ".join(str(p) for p in written))


def _minimize_command(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from .benchmarks import get_benchmark
    from .optimize import minimize

    try:
        problem = get_benchmark(args.function, args.dim)
        start = time.perf_counter()
        res = minimize(
            cast(Any, problem),
            method=args.method,
            maxiter=args.maxiter,
            pop_size=args.pop_size,
            workers=args.workers,
            seed=args.seed,
        )
    except (ValueError, TypeError) as exc:
        _fail(f"{parser.prog}: error: {exc}", EXIT_USAGE)
    elapsed = time.perf_counter() - start
    print(
        f"{args.method} on {problem.name} ({problem.dim}D), pop {args.pop_size}, "
        f"{args.maxiter} iterations, seed {args.seed}"
    )
    print(f"  fun   = {res.fun:.6g}   (known minimum {problem.f_min})")
    print(f"  nfev  = {res.nfev}, nit = {res.nit}, time = {elapsed:.3f} s")
    print(f"  {res.message}")
    return 0


def build_parser(prog: str = "island-aoa") -> argparse.ArgumentParser:
    """The argument parser of the ``island-aoa`` command (subcommands ``plan`` and ``minimize``)."""
    from .benchmarks import BENCHMARKS
    from .methods import METHODS
    from .pathplanning import SCENES
    from .pathplanning.planner import SEEDINGS

    parser = _Parser(prog=prog, description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("plan", help="plan a robot path and draw it")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scene", default="paper7", choices=sorted(SCENES), help="a built-in scene")
    where.add_argument("--scene-file", type=Path, help="a scene JSON file (see Scene.save)")
    p.add_argument("--method", default="apaoa", choices=sorted(METHODS))
    p.add_argument("--seeding", default="homotopy", choices=SEEDINGS)
    p.add_argument("--no-refine", action="store_true", help="homotopy seeding and polish only")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="1 (default) runs in this process; N > 1 islands in N worker processes; -1 one per island",
    )
    p.add_argument("--waypoints", type=int, nargs="+", default=None, help="waypoint counts to try")
    p.add_argument("--robot-radius", type=float, default=0.0, help="distance kept from every obstacle")
    p.add_argument("--max-curvature", type=float, default=None, help="a limit on the path's curvature")
    p.add_argument("--pop-size", type=int, default=None)
    p.add_argument("--maxiter", type=int, default=None)
    p.add_argument("--out", type=Path, default=Path("out"), help="output directory (default out/)")
    p.add_argument("--no-plot", action="store_true", help="print only, write nothing")
    p.add_argument("--quiet", action="store_true", help="no progress lines")

    m = sub.add_parser("minimize", help="minimise a benchmark function")
    m.add_argument("function", nargs="?", default="F9", choices=sorted(BENCHMARKS, key=lambda k: int(k[1:])))
    m.add_argument("--dim", type=int, default=None, help="dimension (F1-F13 only; default 30)")
    m.add_argument("--method", default="apaoa", choices=sorted(METHODS))
    m.add_argument("--maxiter", type=int, default=500)
    m.add_argument("--pop-size", type=int, default=40)
    m.add_argument("--workers", type=int, default=1)
    m.add_argument("--seed", type=int, default=0)
    return parser


def main(argv: list[str] | None = None, prog: str = "island-aoa") -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    if args.command == "plan":
        return _plan_command(args, parser)
    return _minimize_command(args, parser)


if __name__ == "__main__":
    sys.exit(main())
