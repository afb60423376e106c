"""The planner's generalisation study: ``plan`` on scenes it was never tuned on.

Three scene sets: the built-in scenes, ``random`` (seed 101) and ``holdout``
(seed 202, kept apart: nothing was tuned on it).  Every configuration (a
method and a seeding, with or without the refinement) plans on every scene
for a robot radius of 0 and of 0.1, from ``seeds`` seeds; each run records
its length over the exact optimum (among the obstacles grown by the robot
radius), whether it keeps the robot radius from every obstacle, and its
time in-process.  ``summarise`` gives, per set, configuration and radius,
the mean and worst ratio, the share above 1.03, the collision-free count
and the median and largest time.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from island_aoa.pathplanning import SCENES, Scene, plan
from reproduction.pool import map_in_processes
from reproduction.scenes import random_scenes

__all__ = ["CONFIGS", "SETS", "Config", "run_study", "scene_set", "summarise"]

#: Seeds of the random sets; "holdout" was never looked at while the planner was built.
SET_SEEDS = {"random": 101, "holdout": 202}
SETS = ("builtin", "random", "holdout")


@dataclass(frozen=True)
class Config:
    """One way of planning: ``plan`` options and how many seeds it needs."""

    label: str
    options: dict = field(default_factory=dict)
    #: A deterministic configuration (no refinement: no random draw) needs one seed.
    deterministic: bool = False


CONFIGS: dict[str, Config] = {
    "homotopy": Config("apaoa, homotopy seeding (default)", {"method": "apaoa", "seeding": "homotopy"}),
    "homotopy-norefine": Config(
        "homotopy seeding + polish, no metaheuristic",
        {"method": "apaoa", "seeding": "homotopy", "refine": False},
        deterministic=True,
    ),
    "homotopy-pso": Config("pso, homotopy seeding", {"method": "pso", "seeding": "homotopy"}),
    "random": Config("apaoa, random seeding (paper)", {"method": "apaoa", "seeding": "random"}),
    "random-pso": Config("pso, random seeding (paper)", {"method": "pso", "seeding": "random"}),
}


def scene_set(name: str, count: int = 50, **options) -> list[Scene]:
    """The scenes of one set: ``"builtin"``, or ``count`` random scenes of ``"random"`` / ``"holdout"``.

    ``options`` go to :func:`~reproduction.scenes.random_scene`.
    """
    if name == "builtin":
        return list(SCENES.values())
    if name not in SET_SEEDS:
        raise ValueError(f"unknown scene set {name!r}; known: {', '.join(SETS)}")
    return random_scenes(SET_SEEDS[name], count, prefix=name, **options)


def _one(cell: tuple) -> dict:
    set_name, scene, key, options, seed, robot_radius = cell
    start, cpu = time.perf_counter(), time.process_time()
    res = plan(scene, seed=seed, robot_radius=robot_radius, workers=1, **options)
    seconds, cpu_seconds = time.perf_counter() - start, time.process_time() - cpu
    return {
        "set": set_name,
        "scene": scene.name,
        "config": key,
        "seed": seed,
        "robot_radius": robot_radius,
        "ratio": float(res.ratio),
        "length": float(res.length),
        "optimum": float(res.optimum),
        "collision_free": bool(res.collision_free),
        "cusp_free": bool(getattr(res, "cusp_free", True)),
        "inside_workspace": bool(res.inside_workspace),
        "min_clearance": float(res.min_clearance),
        "max_curvature": float(res.max_curvature),
        "n_waypoints": int(res.n_waypoints),
        "seconds": seconds,
        "cpu_seconds": cpu_seconds,
    }


def run_study(
    sets: dict[str, Sequence[Scene]],
    configs: Iterable[str],
    seeds: Sequence[int],
    robot_radii: Sequence[float] = (0.0, 0.1),
    processes: int = 2,
    progress: Callable[[dict], None] | None = None,
    random_seeds: Sequence[int] | None = None,
    random_scenes_per_set: int | None = None,
    **options,
) -> list[dict]:
    """Plan every (set, scene, configuration, seed, radius); results in cell order.

    ``random_seeds`` (default ``seeds``) are the seeds of the random-seeding
    configurations, whose runs take ten times longer, and
    ``random_scenes_per_set`` (default all) how many scenes of each set they
    plan on (the first ones); ``options`` go to
    every ``plan`` call.  Each plan runs in-process (``workers=1``) in one of
    ``processes`` worker processes; the results do not depend on it.
    """
    cells = []
    for key in configs:
        config = CONFIGS[key]
        chosen = seeds
        if config.deterministic:
            chosen = seeds[:1]
        elif config.options.get("seeding") == "random" and random_seeds is not None:
            chosen = random_seeds
        is_random = config.options.get("seeding") == "random"
        for set_name, scenes in sets.items():
            if is_random and random_scenes_per_set is not None:
                scenes = scenes[:random_scenes_per_set]
            for scene in scenes:
                for radius in robot_radii:
                    for seed in chosen:
                        cells.append((set_name, scene, key, {**config.options, **options}, int(seed), radius))
    return map_in_processes(_one, cells, processes, on_result=progress)


def summarise(results: list[dict]) -> list[dict]:
    """Per (set, configuration, robot radius): the ratio distribution, collision-freeness and time."""
    groups: dict[tuple, list[dict]] = {}
    for r in results:
        groups.setdefault((r["set"], r["config"], r["robot_radius"]), []).append(r)
    rows = []
    for (set_name, key, radius), runs in groups.items():
        ratios = np.array([r["ratio"] for r in runs])
        seconds = np.array([r["seconds"] for r in runs])
        cpu = np.array([r.get("cpu_seconds", np.nan) for r in runs])
        rows.append(
            {
                "set": set_name,
                "config": key,
                "label": CONFIGS[key].label if key in CONFIGS else key,
                "robot_radius": radius,
                "scenes": len({r["scene"] for r in runs}),
                "runs": len(runs),
                "ratio_mean": float(ratios.mean()),
                "ratio_median": float(np.median(ratios)),
                "ratio_worst": float(ratios.max()),
                "share_above_1_03": float(np.mean(ratios > 1.03)),
                "collision_free": int(sum(r["collision_free"] and r["inside_workspace"] for r in runs)),
                "min_clearance_over_radius": float(min(r["min_clearance"] - radius for r in runs)),
                "seconds_median": float(np.median(seconds)),
                "seconds_max": float(seconds.max()),
                "cpu_seconds_median": float(np.median(cpu)),
                "cpu_seconds_max": float(cpu.max()),
            }
        )
    return rows


def format_summary(rows: list[dict]) -> str:
    """The summary as a markdown table."""
    head = (
        "| set | configuration | robot radius | scenes | runs | mean length / optimum | worst | "
        "share > 1.03 | collision-free | least clearance - radius | median time (s) | max time (s) | "
        "median CPU (s) | max CPU (s) |"
    )
    lines = [head, "|" + " --- |" * 14]
    for r in rows:
        lines.append(
            f"| {r['set']} | {r['label']} | {r['robot_radius']:g} | {r['scenes']} | {r['runs']} | "
            f"{r['ratio_mean']:.4f} | {r['ratio_worst']:.4f} | {100 * r['share_above_1_03']:.1f} % | "
            f"{r['collision_free']}/{r['runs']} | {r['min_clearance_over_radius']:.4f} | "
            f"{r['seconds_median']:.3f} | {r['seconds_max']:.3f} | "
            f"{r.get('cpu_seconds_median', float('nan')):.3f} | {r.get('cpu_seconds_max', float('nan')):.3f} |"
        )
    return "\n".join(lines)
