"""Tables 9-10 of the paper, on our scenes: planners on the path-planning scenes.

Every method plans on every scene from the same seeds, with each seeding:
``"random"`` at the paper's budget (pop 40, 500 iterations: 20,040
evaluations), ``"homotopy"`` with plan's defaults; lengths are reported with
their ratio to the exact shortest path.  Runs are independent, so they are
fanned out over the experiments' worker processes.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence

import numpy as np

from island_aoa.pathplanning import SCENES, plan
from reproduction.pool import map_in_processes

__all__ = ["PAPER_TABLES", "PATH_METHODS", "format_table", "run_path_study", "summarise"]

PATH_METHODS = ("apaoa", "aoa", "pso", "ga", "aco")
#: The paper's Tables 9 (environment 1, 4 obstacles) and 10 (environment 2, 7 obstacles): (mean, best).
PAPER_TABLES = {
    "paper4": {
        "pso": (9.32, 9.08),
        "aco": (8.32, 8.10),
        "ga": (9.80, 9.53),
        "aoa": (9.49, 9.46),
        "apaoa": (7.55, 7.40),
    },
    "paper7": {
        "pso": (10.39, 9.79),
        "aco": (8.06, 7.65),
        "ga": (11.46, 9.51),
        "aoa": (11.11, 9.51),
        "apaoa": (7.64, 7.60),
    },
}


def _one(cell: tuple) -> dict:
    scene, method, seed, options = cell
    start = time.perf_counter()
    res = plan(scene, method=method, seed=seed, **options)
    return {
        "scene": scene,
        "method": method,
        "seeding": options.get("seeding", "homotopy"),
        "seed": seed,
        "max_curvature": float(res.max_curvature),
        "max_curvature_limit": options.get("max_curvature"),
        "success": bool(res.success),
        "length": float(res.length),
        "ratio": float(res.ratio),
        "optimum": float(res.optimum),
        "collision_free": bool(res.collision_free),
        "inside_workspace": bool(res.inside_workspace),
        "nfev": int(res.nfev),
        "seconds": time.perf_counter() - start,
        "history": np.asarray(res.history),
        "points": np.asarray(res.points),
    }


def run_path_study(
    scenes: Iterable[str] = ("paper4", "paper7"),
    methods: Iterable[str] = PATH_METHODS,
    seeds: Sequence[int] = tuple(range(30)),
    processes: int = 2,
    progress=None,
    **options,
) -> list[dict]:
    """Plan every (scene, method, seed); ``options`` go to :func:`~island_aoa.pathplanning.plan`.

    ``processes`` > 1 runs cells in that many worker processes
    (:func:`~reproduction.pool.map_in_processes`; each plan itself
    in-process); the results, in cell order, do not depend on it.
    ``progress`` is called with each finished cell, as it finishes.
    """
    cells = [(s, m, int(seed), dict(options)) for s in scenes for m in methods for seed in seeds]
    for s, *_ in cells:
        if s not in SCENES:
            raise ValueError(f"unknown scene {s!r}; built-in scenes: {', '.join(sorted(SCENES))}")
    return map_in_processes(_one, cells, processes, on_result=progress)


def summarise(results: list[dict]) -> dict[tuple[str, str], dict]:
    """Per (scene, method, seeding): best / mean / std / worst length and ratio, collision-free count, mean time."""
    table: dict[tuple, list] = {}
    for r in results:
        table.setdefault((r["scene"], r["method"], r.get("seeding", "random")), []).append(r)
    out = {}
    for key, runs in table.items():
        lengths = np.array([r["length"] for r in runs])
        ratios = np.array([r["ratio"] for r in runs])
        out[key] = {
            "runs": len(runs),
            "best": lengths.min(),
            "mean": lengths.mean(),
            "std": lengths.std(ddof=1) if len(runs) > 1 else 0.0,
            "worst": lengths.max(),
            "ratio_mean": ratios.mean(),
            "ratio_worst": ratios.max(),
            "collision_free": sum(r["collision_free"] and r["inside_workspace"] for r in runs),
            "seconds": float(np.mean([r["seconds"] for r in runs])),
            "optimum": runs[0]["optimum"],
            "nfev": runs[0]["nfev"],
            "max_curvature": float(np.mean([r["max_curvature"] for r in runs])),
        }
    return out


def format_table(summary: dict, scene: str, methods: Iterable[str] = PATH_METHODS) -> str:
    """One markdown table per scene, with the paper's figures beside ours where it has them."""
    paper = PAPER_TABLES.get(scene, {})
    head = (
        "| method | runs | best | mean | std | worst | mean / optimum | worst / optimum | "
        "collision-free | mean time (s) |" + (" paper mean | paper best |" if paper else "")
    )
    rule = "|" + " --- |" * (10 + (2 if paper else 0))
    rows = [head, rule]
    for m in methods:
        s = next((v for k, v in summary.items() if k[0] == scene and k[1] == m), None)
        if s is None:
            continue
        row = (
            f"| {m} | {s['runs']} | {s['best']:.4f} | {s['mean']:.4f} | {s['std']:.4f} | {s['worst']:.4f} | "
            f"{s['ratio_mean']:.4f} | {s['ratio_worst']:.4f} | {s['collision_free']}/{s['runs']} | "
            f"{s['seconds']:.2f} |"
        )
        if paper:
            pm, pb = paper.get(m, (float("nan"), float("nan")))
            row += f" {pm:.2f} | {pb:.2f} |"
        rows.append(row)
    return "\n".join(rows)
