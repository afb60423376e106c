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

Every option is checked before any work: numbers against the smallest (and
largest) value allowed, ``--out`` for being, or being creatable as, a
writable directory, and ``minimize``'s memory estimate against the memory
the machine has available.
"""

from __future__ import annotations

import argparse
import functools
import os
import re
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn, cast

import numpy as np

from .validation import check_int, check_real

__all__ = ["EXIT_NO_PATH", "EXIT_USAGE", "available_memory", "main", "memory_estimate", "safe_stem"]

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

    def error(self, message: str) -> NoReturn:
        _fail(f"{self.prog}: error: {message}", EXIT_USAGE)


def _fail(message: str, status: int) -> NoReturn:
    print(" ".join(str(message).split()), file=sys.stderr)  # one line, whatever the message holds
    sys.exit(status)


# ---- checks made before any work ---------------------------------------------------

#: bytes per point and dimension a run holds at once: population, candidates, the step's draws
#: and temporaries, the reports' copy of every island's members (measured: 8 to 12 float64 arrays of the
#: population's shape)
_ARRAYS_PER_POINT = 14
#: arrays of the island size's length per point, beyond those (ACO's pairwise distances, k x k x d)
_ARRAYS_PER_ISLAND_POINT = {"aco": 2}


def memory_estimate(method: str, pop_size: int, dim: int, islands: int) -> int:
    """Bytes a run of ``method`` with ``pop_size`` points in ``dim`` dimensions holds at its peak (an estimate).

    Fourteen float64 arrays of the population's shape, plus, for ACO, two of
    shape (island size, island size, dim) per island.

    >>> memory_estimate("apaoa", 40, 100_000_000, 4) / 2**30  # GiB
    417.2325134277344
    """
    island_size = pop_size // islands
    per_point = _ARRAYS_PER_POINT + _ARRAYS_PER_ISLAND_POINT.get(method, 0) * island_size
    return 8 * pop_size * dim * per_point


def available_memory() -> int | None:
    """Bytes of memory available to this process now, or None when it cannot be told.

    Linux's ``MemAvailable`` (``/proc/meminfo``), lowered to the room left
    under a cgroup v2 memory limit; elsewhere the free physical pages
    (``os.sysconf``).
    """
    available = None
    try:
        with open("/proc/meminfo", encoding="ascii") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    available = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError, IndexError):
        pass
    if available is None:
        try:
            available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (OSError, ValueError, AttributeError):
            return None
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
        used = int(Path("/sys/fs/cgroup/memory.current").read_text())
        if limit != "max":
            available = min(available, int(limit) - used)
    except (OSError, ValueError):
        pass
    return max(0, available)


def _gib(n: int) -> str:
    return f"{n / 2**30:.3g} GiB" if n >= 2**30 else f"{n / 2**20:.3g} MiB"


def _writable_directory_problem(out: Path) -> str | None:
    """Why ``out`` is not, and cannot be made, a writable directory; None if it is or can be."""
    existing = out
    while not (existing.exists() or existing.is_symlink()):
        if existing.parent == existing:
            break
        existing = existing.parent
    if not existing.is_dir():
        if existing == out:
            return f"{out} exists and is not a directory"
        return f"{out} cannot be created: {existing} is not a directory"
    try:
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        where = "" if existing == out else f" (it would be created in {existing})"
        return f"{out} is not writable{where}: {exc.strerror or exc}"
    return None


def _usage_error(prog: str, message: str) -> NoReturn:
    _fail(f"{prog}: error: {message}", EXIT_USAGE)


def _check(prog: str, check: Callable[[], Any], reason: str = "") -> Any:
    """``check()``'s value; its TypeError or ValueError (which names the option) as one line, exit status 2."""
    try:
        return check()
    except (TypeError, ValueError) as exc:
        _usage_error(prog, f"{exc}{reason}")


def _check_pop_size(prog: str, value: int | None, islands: int, what: str) -> None:
    """``--pop-size``: at least 2 points on each of ``islands`` islands, a multiple of ``islands``."""
    if value is None:
        return
    smallest = 2 * islands
    _check(prog, lambda: check_int("--pop-size", value, minimum=smallest), f" ({what})")
    if value % islands:
        lower = value // islands * islands
        _usage_error(
            prog,
            f"--pop-size must be a multiple of {islands} ({what}); got {value} "
            f"(try {max(lower, smallest)} or {lower + islands})",
        )


def _check_workers(prog: str, value: int, islands: int | None) -> None:
    if value == -1:
        return
    most = "" if islands is None else f" and <= {islands}, the number of islands"
    if value < 1 or (islands is not None and value > islands):
        _usage_error(
            prog, f"--workers must be -1 (one process per island) or an integer >= 1{most}; got {value}"
        )


def _check_plan_args(args: argparse.Namespace, prog: str) -> None:
    from .methods import METHODS
    from .pathplanning.planner import DEFAULT_CLASSES

    _check(prog, lambda: check_int("--seed", args.seed, minimum=0))
    _check_workers(prog, args.workers, None)
    for k in args.waypoints or ():
        _check(prog, functools.partial(check_int, "--waypoints", k, minimum=1))
    _check(prog, lambda: check_real("--robot-radius", args.robot_radius, minimum=0.0))
    if args.max_curvature is not None:
        _check(prog, lambda: check_real("--max-curvature", args.max_curvature, positive=True))
    if args.maxiter is not None:
        _check(prog, lambda: check_int("--maxiter", args.maxiter, minimum=1))
    if args.pop_size is not None:
        if args.seeding == "random":
            islands = METHODS[args.method].islands
            _check_pop_size(
                prog, args.pop_size, islands, f"2 points on each of {args.method}'s {islands} islands"
            )
        else:  # one island per homotopy class; how many the scene has is known only once it is seeded
            _check_pop_size(
                prog,
                args.pop_size if args.pop_size < 2 * DEFAULT_CLASSES else None,
                DEFAULT_CLASSES,
                f"2 points on each of up to {DEFAULT_CLASSES} homotopy-class islands",
            )
    if not args.no_plot:
        problem = _writable_directory_problem(Path(args.out))
        if problem is not None:
            _usage_error(prog, f"--out: {problem}")


def _check_minimize_args(args: argparse.Namespace, prog: str) -> None:
    from .methods import METHODS

    islands = METHODS[args.method].islands
    if args.dim is not None:
        _check(prog, lambda: check_int("--dim", args.dim, minimum=1))
    _check(prog, lambda: check_int("--maxiter", args.maxiter, minimum=1))
    _check_pop_size(prog, args.pop_size, islands, f"2 points on each of {args.method}'s {islands} islands")
    _check_workers(prog, args.workers, islands)
    _check(prog, lambda: check_int("--seed", args.seed, minimum=0))
    dim = 30 if args.dim is None else args.dim
    need, have = memory_estimate(args.method, args.pop_size, dim, islands), available_memory()
    if have is not None and need > have:
        _usage_error(
            prog,
            f"a run of {args.method} with --pop-size {args.pop_size} and --dim {dim} needs about "
            f"{_gib(need)} of memory; {_gib(have)} is available (lower --dim or --pop-size)",
        )


def _progress(maxiter: int, every: int) -> Callable[[Any], bool]:
    state = {"next": every, "start": time.perf_counter()}

    def callback(intermediate_result: Any) -> bool:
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

    _check_plan_args(args, parser.prog)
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
        try:
            _write_outputs(args, scene, res, elapsed)
        except OSError as exc:  # --out was checked before planning; it changed since
            _fail(f"{parser.prog}: error: --out: cannot write the results: {exc}", EXIT_USAGE)
    return 0 if res.success else 1


def _write_outputs(args: argparse.Namespace, scene: Any, res: Any, elapsed: float) -> None:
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

    _check_minimize_args(args, parser.prog)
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
