"""Cost of one APAOA iteration and of a full run, beside mealpy's OriginalAOA.

The figures are wall times on the machine at hand, so they are meant to be
read as ratios measured in one run: our runs and mealpy's are interleaved
(ours, mealpy's, ours, ...) so that a change of load hits both alike.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from island_aoa.benchmarks import get_benchmark
from island_aoa.island import advance_stack, init_stack
from island_aoa.methods import METHODS
from island_aoa.optimize import minimize

__all__ = ["StepTiming", "compare_with_mealpy", "time_full_run", "time_step"]

#: mealpy's OriginalAOA at the paper's settings, as near as mealpy allows
#: (it rejects moa_max = 1.0 and takes alpha as an integer).
MEALPY_AOA_PARAMS = {"alpha": 5, "miu": 0.499, "moa_min": 0.2, "moa_max": 0.999999}


@dataclass
class StepTiming:
    method: str
    seconds: list[float] = field(default_factory=list)

    @property
    def best(self) -> float:
        return min(self.seconds)

    @property
    def median(self) -> float:
        return statistics.median(self.seconds)


def time_step(
    method: str = "apaoa",
    function: str = "F1",
    dim: int = 30,
    pop_size: int = 40,
    iterations: int = 500,
    repeats: int = 5,
    seed: int = 0,
) -> StepTiming:
    """Seconds per iteration of ``method`` (islands as in ``METHODS``), stepped in-process."""
    problem = get_benchmark(function, dim)
    spec = METHODS[method]
    n = pop_size // spec.islands
    timing = StepTiming(method)
    for r in range(repeats):
        seeds = np.random.SeedSequence([seed, r]).spawn(spec.islands)
        stack = init_stack(problem, spec.strategy, range(spec.islands), seeds, n, iterations)
        start = time.perf_counter()
        advance_stack(stack, problem, spec.strategy, iterations)
        timing.seconds.append((time.perf_counter() - start) / iterations)
    return timing


def _one_run(method: str, problem, pop_size: int, maxiter: int, seed: int) -> tuple[float, float]:
    start = time.perf_counter()
    res = minimize(problem, method=method, pop_size=pop_size, maxiter=maxiter, seed=seed)
    return time.perf_counter() - start, res.fun


def time_full_run(
    method: str = "apaoa",
    function: str = "F1",
    dim: int = 30,
    pop_size: int = 40,
    maxiter: int = 500,
    seeds: Sequence[int] = range(5),
) -> StepTiming:
    """Wall seconds of whole ``minimize`` calls at the paper's budget."""
    problem = get_benchmark(function, dim)
    timing = StepTiming(method)
    for seed in seeds:
        timing.seconds.append(_one_run(method, problem, pop_size, maxiter, seed)[0])
    return timing


def compare_with_mealpy(
    env_path,
    function: str = "F1",
    dim: int = 30,
    pop_size: int = 40,
    maxiter: int = 500,
    seeds: Sequence[int] = range(3),
) -> dict:
    """Interleave our AOA/APAOA runs with mealpy OriginalAOA runs at the same budget.

    mealpy's time is that of its ``solve()`` (measured inside its own
    environment, so its interpreter start-up is not counted against it);
    ours is that of ``minimize``.
    """
    from benchmarks.mealpy_bridge import run_mealpy

    problem = get_benchmark(function, dim)
    ours = {m: StepTiming(m) for m in ("apaoa", "aoa")}
    mealpy = StepTiming("mealpy OriginalAOA")
    finals = {"apaoa": [], "aoa": [], "mealpy": []}
    for seed in seeds:
        for m in ours:
            seconds, fun = _one_run(m, problem, pop_size, maxiter, seed)
            ours[m].seconds.append(seconds)
            finals[m].append(fun)
        [res] = run_mealpy(
            [
                {
                    "algorithm": "AOA",
                    "function": function,
                    "dim": dim,
                    "pop_size": pop_size,
                    "epochs": maxiter,
                    "seed": int(seed),
                    "params": MEALPY_AOA_PARAMS,
                }
            ],
            env_path,
        )
        mealpy.seconds.append(res["solve_time"])
        finals["mealpy"].append(res["best_fitness"])
        versions = res["versions"]
    return {
        "ours": ours,
        "mealpy": mealpy,
        "finals": finals,
        "versions": versions,
        "nfev_mealpy": res["nfev"],
        "nfev_ours": pop_size * (maxiter + 1),
    }
