"""Time and memory of the exact shortest path (tangent visibility graph) on random disc fields.

Each size runs in a fresh child process, so its peak resident memory
(``resource.getrusage``) is that of one solve: the interpreter and the
imports (``baseline_mb``) plus the graph.  ``reproduction/bench_exact.py`` prints
the figures.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np

from island_aoa.pathplanning import Scene

__all__ = ["builtin_scene_times", "homotopy_times", "measure", "random_disc_scene", "run_child"]


def random_disc_scene(n: int, seed: int = 0, density: float = 0.2) -> Scene:
    """``n`` discs of radius U(0.5, 1.5), uniform in a square sized for a covered fraction ``density``.

    Discs may overlap; the start and goal are opposite corners of the
    square, and a disc that would contain either is dropped (so the scene
    may hold slightly fewer than ``n``).

    Examples
    --------
    >>> sc = random_disc_scene(50, seed=1)
    >>> len(sc.radii) <= 50, sc.start.tolist()
    (True, [0.0, 0.0])
    """
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.5, 1.5, n)
    side = float(np.sqrt(np.pi * np.sum(r**2) / density))
    c = rng.uniform(0.0, side, (n, 2))
    start, goal = np.zeros(2), np.full(2, side)
    ok = (np.hypot(*(c - start).T) > r) & (np.hypot(*(c - goal).T) > r)
    return Scene(
        start=start,
        goal=goal,
        obstacles=np.column_stack([c, r])[ok],
        bounds=((0.0, side), (0.0, side)),
        name=f"random{n}",
    )


def run_child(n: int, seed: int, repeats: int) -> dict:
    """One measurement, in this process: best wall and CPU time of ``repeats`` solves, peak RSS.

    The CPU time is the steadier figure on a shared machine: the wall time
    also counts the time other processes held the cores.
    """
    import resource

    from island_aoa.pathplanning import NoPathError, shortest_path

    baseline = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    scene = random_disc_scene(n, seed)
    times, cpu = [], []
    length: float | None = None
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        try:
            length = shortest_path(scene).length
        except NoPathError:
            length = None
        times.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {
        "n": n,
        "discs": len(scene.radii),
        "seed": seed,
        "seconds": min(times),
        "cpu_seconds": min(cpu),
        "peak_mb": peak,
        "baseline_mb": baseline,
        "length": length,
    }


def measure(n: int, seed: int = 0, repeats: int = 1, timeout: float = 600.0) -> dict:
    """:func:`run_child` in a fresh interpreter (so the peak memory is this solve's)."""
    code = (
        "import json, sys; from reproduction.exact_geometry import run_child; "
        f"print(json.dumps(run_child({int(n)}, {int(seed)}, {int(repeats)})))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"the measurement of {n} discs failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def builtin_scene_times(repeats: int = 5) -> list[dict]:
    """Best time of :func:`shortest_path` and of :func:`homotopy_paths` on each built-in scene.

    Examples
    --------
    >>> rows = builtin_scene_times(repeats=1)
    >>> [row["scene"] for row in rows]
    ['paper4', 'paper7', 'yarpiz3']
    """
    from island_aoa.pathplanning import SCENES, homotopy_paths, shortest_path

    rows = []
    for name, scene in SCENES.items():
        solve, classes, classes_cpu = [], [], []
        paths = []
        for _ in range(repeats):
            start = time.perf_counter()
            shortest_path(scene)
            solve.append(time.perf_counter() - start)
            start, start_cpu = time.perf_counter(), time.process_time()
            paths = homotopy_paths(scene)
            classes.append(time.perf_counter() - start)
            classes_cpu.append(time.process_time() - start_cpu)
        rows.append(
            {
                "scene": name,
                "shortest_path_s": min(solve),
                "homotopy_paths_s": min(classes),
                "homotopy_paths_cpu_s": min(classes_cpu),
                "class_lengths": [p.length for p in paths],
            }
        )
    return rows


def homotopy_times(n_obstacles: int = 10, seeds: range = range(5), repeats: int = 3) -> list[dict]:
    """Best time of :func:`homotopy_paths` on seeded random scenes of ``n_obstacles`` discs.

    The discs (radius U(0.3, 0.9)) lie in the square ``[0, 10]^2`` between start
    (0, 0) and goal (10, 10); a disc within 0.1 of either is dropped.

    Examples
    --------
    >>> [row["classes"] >= 1 for row in homotopy_times(seeds=range(1), repeats=1)]
    [True]
    """
    from island_aoa.pathplanning import homotopy_paths

    rows = []
    for seed in seeds:
        rng = np.random.default_rng(seed)
        c = rng.uniform(1, 9, (n_obstacles, 2))
        r = rng.uniform(0.3, 0.9, n_obstacles)
        ok = (np.hypot(*c.T) > r + 0.1) & (np.hypot(*(c - 10).T) > r + 0.1)
        scene = Scene(
            start=(0, 0), goal=(10, 10), obstacles=np.column_stack([c, r])[ok], bounds=((0, 10), (0, 10))
        )
        times, cpu, paths = [], [], []
        for _ in range(repeats):
            start, start_cpu = time.perf_counter(), time.process_time()
            paths = homotopy_paths(scene)
            times.append(time.perf_counter() - start)
            cpu.append(time.process_time() - start_cpu)
        rows.append(
            {
                "seed": seed,
                "obstacles": len(scene.radii),
                "seconds": min(times),
                "cpu_seconds": min(cpu),
                "classes": len(paths),
            }
        )
    return rows
