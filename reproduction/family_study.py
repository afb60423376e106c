"""``plan`` beside OMPL's optimal planners on four seeded scene families, at equal time and five times it.

For every (family, scene, robot radius, seed): ``plan`` with its defaults,
timed in-process; its returned spline rebuilt at ``DENSE_SAMPLES`` points and
checked exactly against the obstacles (independently of the certificate it
carries); then every OMPL planner of
:data:`~reproduction.ompl_planners.OMPL_PLANNERS` with an exact motion
validator, for ``plan``'s wall time times each of ``factors``, its path
simplified and smoothed and judged by the same exact clearance test.
Lengths are over the exact optimum among the obstacles grown by the robot
radius.  :func:`summarise` gives the rows of the page.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from island_aoa.pathplanning import Scene, plan, scene_clearance
from reproduction.ompl_planners import OMPL_PLANNERS, run_ompl
from reproduction.pool import map_in_processes

__all__ = ["DENSE_SAMPLES", "dense_spline", "run_family_study", "summarise", "targets"]

#: Points the returned spline is rebuilt at for the independent exact check.
DENSE_SAMPLES = 20_001


def dense_spline(pieces: np.ndarray, samples: int = DENSE_SAMPLES) -> np.ndarray:
    """The spline of Bezier ``pieces`` ``(n, 4, 2)`` at ``samples`` equally spaced parameters.

    Examples
    --------
    >>> line = np.array([[[0, 0], [1, 0], [2, 0], [3, 0]]], dtype=float)
    >>> np.round(dense_spline(line, 4)[:, 0], 12).tolist()
    [0.0, 1.0, 2.0, 3.0]
    """
    P = np.asarray(pieces, dtype=float)
    n = len(P)
    t = np.linspace(0.0, n, samples)
    i = np.minimum(t.astype(int), n - 1)
    u = (t - i)[:, None]
    Q = P[i]
    return (
        (1 - u) ** 3 * Q[:, 0]
        + 3 * (1 - u) ** 2 * u * Q[:, 1]
        + 3 * (1 - u) * u**2 * Q[:, 2]
        + u**3 * Q[:, 3]
    )


def _one(cell: tuple) -> dict[str, Any]:
    family, scene, radius, seed, planners, factors, options = cell
    start, cpu = time.perf_counter(), time.process_time()
    res = plan(scene, seed=seed, robot_radius=radius, workers=1, **options)
    seconds, cpu_seconds = time.perf_counter() - start, time.process_time() - cpu
    dense = dense_spline(res.pieces)
    dense_clearance = float(scene_clearance(dense, scene))
    optimum = float(res.optimum)
    ours = {
        "ratio": float(res.ratio),
        "success": bool(res.success),
        "collision_free": bool(res.collision_free),
        "cusp_free": bool(res.cusp_free),
        "inside_workspace": bool(res.inside_workspace),
        "min_clearance": float(res.min_clearance),
        "dense_clearance": dense_clearance,
        "dense_free": bool(dense_clearance >= radius),
        "min_speed_ratio": float(res.min_speed_ratio),
        "max_curvature": float(res.max_curvature),
        "n_waypoints": int(res.n_waypoints),
        "seconds": seconds,
        "cpu_seconds": cpu_seconds,
    }
    ompl = []
    for planner in planners:
        for factor in factors:
            out = run_ompl(scene, planner, factor * seconds, radius, seed)
            out["factor"] = factor
            for variant in ("simplified", "smoothed"):
                if variant in out:
                    out[variant]["ratio"] = out[variant]["length"] / optimum
            out["total_seconds"] = out["solve_seconds"] + out.get("simplify_seconds", 0.0)
            ompl.append(out)
    return {
        "family": family,
        "scene": scene.name,
        "obstacles": len(scene.obstacles) + len(scene.polygons),
        "robot_radius": radius,
        "seed": seed,
        "optimum": optimum,
        "ours": ours,
        "ompl": ompl,
    }


def run_family_study(
    scenes: dict[str, Sequence[Scene]],
    seeds: Sequence[int],
    robot_radii: Sequence[float] = (0.0, 0.2),
    planners: Sequence[str] = OMPL_PLANNERS,
    factors: Sequence[float] = (1.0, 5.0),
    processes: int = 2,
    progress: Callable[[dict], None] | None = None,
    **options: Any,
) -> list[dict[str, Any]]:
    """Every (family, scene, radius, seed) cell, in order; ``options`` go to every ``plan`` call."""
    cells = [
        (family, scene, float(radius), int(seed), tuple(planners), tuple(factors), options)
        for family, family_scenes in scenes.items()
        for scene in family_scenes
        for radius in robot_radii
        for seed in seeds
    ]
    return map_in_processes(_one, cells, processes, on_result=progress)


def _stats(values: Sequence[float]) -> dict[str, float]:
    a = np.asarray(values, dtype=float)
    if not a.size:
        return {"mean": float("nan"), "worst": float("nan"), "median": float("nan")}
    return {"mean": float(a.mean()), "worst": float(a.max()), "median": float(np.median(a))}


def summarise(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Per family (both radii together, then each radius): ours and every OMPL planner, variant and factor."""
    groups: dict[tuple, list[dict]] = {}
    for r in results:
        groups.setdefault((r["family"], "all"), []).append(r)
        groups.setdefault((r["family"], r["robot_radius"]), []).append(r)
    rows = []
    for (family, radius), runs in groups.items():
        ours = [r["ours"] for r in runs]
        row: dict[str, Any] = {
            "family": family,
            "robot_radius": radius,
            "runs": len(runs),
            "scenes": len({r["scene"] for r in runs}),
            "obstacles": [min(r["obstacles"] for r in runs), max(r["obstacles"] for r in runs)],
            "ours": {
                "ratio": _stats([o["ratio"] for o in ours]),
                "certified": sum(o["collision_free"] and o["inside_workspace"] for o in ours),
                "dense_free": sum(o["dense_free"] for o in ours),
                "cusp_free": sum(o["cusp_free"] for o in ours),
                "success": sum(o["success"] for o in ours),
                "seconds": _stats([o["seconds"] for o in ours]),
                "cpu_seconds": _stats([o["cpu_seconds"] for o in ours]),
                "curvature": _stats([o["max_curvature"] for o in ours]),
                "min_speed_ratio": float(min(o["min_speed_ratio"] for o in ours)),
            },
            "ompl": [],
        }
        keys = sorted({(o["planner"], o["factor"]) for r in runs for o in r["ompl"]})
        for planner, factor in keys:
            pairs = [
                (r["ours"], o)
                for r in runs
                for o in r["ompl"]
                if o["planner"] == planner and o["factor"] == factor
            ]
            solved = [(mine, o) for mine, o in pairs if o["solved"]]
            entry: dict[str, Any] = {
                "planner": planner,
                "factor": factor,
                "runs": len(pairs),
                "solved": len(solved),
            }
            for variant in ("simplified", "smoothed"):
                free = [(mine, o[variant]) for mine, o in solved if o[variant]["collision_free"]]
                entry[variant] = {
                    "collision_free": len(free),
                    "ratio": _stats([v["ratio"] for _, v in free]),
                    "curvature": _stats([v["max_curvature"] for _, v in free]),
                    "ours_shorter": sum(mine["ratio"] < v["ratio"] for mine, v in free),
                }
            entry["seconds"] = _stats([o["total_seconds"] for _, o in solved])
            row["ompl"].append(entry)
        rows.append(row)
    return {"rows": rows}


def targets(results: list[dict[str, Any]]) -> list[str]:
    """Each target of the planner, measured on these results, met or not, one line each."""
    lines = []
    families = list(dict.fromkeys(r["family"] for r in results))
    for family in families:
        ours = [r["ours"] for r in results if r["family"] == family]
        ratios = np.array([o["ratio"] for o in ours])
        checks = [
            ("mean length / optimum", f"{ratios.mean():.4f}", ratios.mean() <= 1.002, "<= 1.002"),
            ("worst", f"{ratios.max():.4f}", ratios.max() <= 1.01, "<= 1.01"),
            (
                "certified collision-free",
                f"{sum(o['collision_free'] and o['inside_workspace'] for o in ours)}/{len(ours)}",
                all(o["collision_free"] and o["inside_workspace"] for o in ours),
                "all",
            ),
            (
                "cusp-free",
                f"{sum(o['cusp_free'] for o in ours)}/{len(ours)}",
                all(o["cusp_free"] for o in ours),
                "all",
            ),
        ]
        text = "; ".join(
            f"{name} {value} ({'met' if ok else 'NOT met'}, target {goal})"
            for name, value, ok, goal in checks
        )
        lines.append(f"* `{family}`: {text}.")
    for low, high, goal in ((0, 10, 0.3), (11, 40, 1.0)):
        chosen = [r["ours"] for r in results if low <= r["obstacles"] <= high]
        if chosen:
            median = float(np.median([o["seconds"] for o in chosen]))
            cpu = float(np.median([o["cpu_seconds"] for o in chosen]))
            lines.append(
                f"* median plan time at {low}-{high} obstacles: {median:.2f} s wall, {cpu:.2f} s CPU, over "
                f"{len(chosen)} plans (wall {'met' if median <= goal else 'NOT met'}, CPU "
                f"{'met' if cpu <= goal else 'NOT met'}, target <= {goal:g} s)."
            )
    for family in families:
        runs = [r for r in results if r["family"] == family]
        mine = np.array([r["ours"]["ratio"] for r in runs])
        for planner in sorted({o["planner"] for r in runs for o in r["ompl"]}):
            theirs = [
                o["smoothed"]["ratio"]
                for r in runs
                for o in r["ompl"]
                if o["planner"] == planner
                and o["factor"] == 1.0
                and o["solved"]
                and o["smoothed"]["collision_free"]
            ]
            if not theirs:
                lines.append(f"* `{family}` against {planner} at equal time: it solved none.")
                continue
            ok = mine.mean() < np.mean(theirs) and mine.max() < np.max(theirs)
            lines.append(
                f"* `{family}` against {planner} smoothed at equal time: ours mean {mine.mean():.4f} / worst "
                f"{mine.max():.4f}, theirs {np.mean(theirs):.4f} / {np.max(theirs):.4f} over the "
                f"{len(theirs)} of {len(runs)} runs it solved collision-free "
                f"({'shorter on both: met' if ok else 'NOT met'})."
            )
    return lines
