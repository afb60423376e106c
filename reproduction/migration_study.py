"""The small study behind the default ``migration_interval`` (T).

APAOA at the paper's settings (pop 40 on 4 islands, 500 iterations) on F1-F13
in 30 dimensions, for several T; per function the runs are ranked jointly
(rank 1 = lowest final value), and each T gets its mean rank over functions
and seeds.  The result is written as a markdown table.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence

import numpy as np
from scipy.stats import rankdata

from island_aoa.benchmarks import get_benchmark
from island_aoa.optimize import minimize

__all__ = ["format_study", "migration_interval_study"]

F1_F13 = tuple(f"F{i}" for i in range(1, 14))


def migration_interval_study(
    intervals: Sequence[int] = (5, 10, 20, 50, 100, 1000),
    functions: Iterable[str] = F1_F13,
    dim: int = 30,
    seeds: Sequence[int] = tuple(range(10)),
    maxiter: int = 500,
    pop_size: int = 40,
) -> dict:
    """Final values ``values[function][interval] -> (len(seeds),)`` and mean ranks per interval."""
    functions = list(functions)
    values: dict[str, dict[int, np.ndarray]] = {}
    start = time.perf_counter()
    for name in functions:
        problem = get_benchmark(name, dim)
        values[name] = {
            T: np.array(
                [
                    minimize(
                        problem,
                        method="apaoa",
                        pop_size=pop_size,
                        maxiter=maxiter,
                        migration_interval=T,
                        seed=seed,
                    ).fun
                    for seed in seeds
                ]
            )
            for T in intervals
        }
    ranks: dict[int, list[float]] = {T: [] for T in intervals}
    for name in functions:
        # rank every run of every T together, per seed, so each seed is one "block"
        for s in range(len(seeds)):
            r = rankdata([values[name][T][s] for T in intervals])
            for T, rank in zip(intervals, r, strict=True):
                ranks[T].append(rank)
    return {
        "intervals": list(intervals),
        "functions": functions,
        "seeds": list(seeds),
        "dim": dim,
        "maxiter": maxiter,
        "pop_size": pop_size,
        "values": values,
        "mean_rank": {T: float(np.mean(ranks[T])) for T in intervals},
        "seconds": time.perf_counter() - start,
    }


def format_study(study: dict) -> str:
    """The study as a markdown table: median final value per (function, T), then mean ranks."""
    intervals = study["intervals"]
    head = "| function | " + " | ".join(f"T = {T}" for T in intervals) + " |"
    rule = "| --- |" + " --- |" * len(intervals)
    rows = [head, rule]
    for name in study["functions"]:
        cells = [f"{np.median(study['values'][name][T]):.3g}" for T in intervals]
        rows.append(f"| {name} | " + " | ".join(cells) + " |")
    rows.append(
        "| **mean rank** | " + " | ".join(f"**{study['mean_rank'][T]:.2f}**" for T in intervals) + " |"
    )
    return "\n".join(rows)
