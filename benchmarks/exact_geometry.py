"""Time and memory of the exact shortest path (tangent visibility graph) on random disc fields.

Each size runs in a fresh child process, so its peak resident memory
(``resource.getrusage``) is that of one solve: the interpreter and the
imports (``baseline_mb``) plus the graph.  ``scripts/bench_exact.py`` prints
the figures.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import numpy as np

from island_aoa.pathplanning import Scene

__all__ = ["measure", "random_disc_scene", "run_child"]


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
    """One measurement, in this process: best time of ``repeats`` solves and the peak RSS."""
    import resource

    from island_aoa.pathplanning import NoPathError, shortest_path

    baseline = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    scene = random_disc_scene(n, seed)
    times = []
    length: float | None = None
    for _ in range(repeats):
        start = time.perf_counter()
        try:
            length = shortest_path(scene).length
        except NoPathError:
            length = None
        times.append(time.perf_counter() - start)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {
        "n": n,
        "discs": len(scene.radii),
        "seed": seed,
        "seconds": min(times),
        "peak_mb": peak,
        "baseline_mb": baseline,
        "length": length,
    }


def measure(n: int, seed: int = 0, repeats: int = 1, timeout: float = 600.0) -> dict:
    """:func:`run_child` in a fresh interpreter (so the peak memory is this solve's)."""
    code = (
        "import json, sys; from benchmarks.exact_geometry import run_child; "
        f"print(json.dumps(run_child({int(n)}, {int(seed)}, {int(repeats)})))"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        raise RuntimeError(f"the measurement of {n} discs failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])
