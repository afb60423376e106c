"""Cost of one APAOA step, of a full run beside mealpy's OriginalAOA, and of ``import island_aoa``.

Everything is measured as ratios within one run, with the things compared
interleaved (A, B, A, B, ...) so that a change of load on the shared machine
hits both alike:

* the step: one iteration of APAOA (4 islands of 10) and of AOA (1 island of
  40) on F1, 30-D, split into the strategy's ``ask`` (draws, adaptive alpha,
  candidates) and the whole iteration (ask, evaluate, tell, best update);
* the limit: the step per coordinate against numpy's bound for the same
  arithmetic, the candidates formula alone on precomputed random numbers
  and MOP, and against one bare numpy pass over arrays of the same size;
* full ``minimize`` runs at the paper's budget beside mealpy's OriginalAOA
  (its ``solve()`` timed inside its own environment);
* ``import island_aoa`` against ``import numpy``, each in a fresh interpreter.

In-process step timings use the CPU time of this thread (``time.thread_time``),
which time spent waiting for a core does not inflate; the full runs and the
imports are wall times, as mealpy's ``solve_time`` is.
"""

from __future__ import annotations

import itertools
import os
import platform
import statistics
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from island_aoa.aoa import aoa_candidates, mop
from island_aoa.benchmarks import get_benchmark
from island_aoa.island import advance_stack, evaluate_islands, init_stack, tell_stack
from island_aoa.methods import METHODS
from reproduction.pages import checkout_env, load_average, microseconds, verdict_cell
from reproduction.stats import target_verdict

__all__ = [
    "StepTiming",
    "compare_with_mealpy",
    "render_markdown",
    "run_bench",
    "time_full_run",
    "time_imports",
    "time_limit",
    "time_parts",
    "time_steps",
]

ROOT = Path(__file__).resolve().parents[1]

#: mealpy's OriginalAOA at the paper's settings, as near as mealpy allows
#: (it rejects moa_max = 1.0 and takes alpha as an integer).
MEALPY_AOA_PARAMS = {"alpha": 5, "miu": 0.499, "moa_min": 0.2, "moa_max": 0.999999}

#: sets of random numbers the numpy bound cycles through (see :func:`time_limit`)
RANDOM_SETS = 64

#: the targets the figures are read against: (key, what, bound, direction); each is read twice, median
#: against median (``key``) and best against best (``key + "_best"``), and met only when both pass
#: (:func:`reproduction.stats.target_verdict`)
TARGETS = (
    ("mealpy_ratio", "serial APAOA beside mealpy OriginalAOA, same budget (wall time)", 40.0, ">="),
    ("step_ratio", "APAOA step / AOA step (ask, CPU time)", 1.3, "<="),
    ("iteration_ratio", "APAOA iteration / AOA iteration (with evaluation, CPU time)", 1.3, "<="),
    ("import_ratio", "import island_aoa / import numpy (fresh interpreters)", 2.5, "<="),
)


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

    def as_dict(self) -> dict:
        return {"best": self.best, "median": self.median, "runs": len(self.seconds)}


def _stack(method: str, function: str, dim: int, pop_size: int, maxiter: int, seed: int):
    problem = get_benchmark(function, dim)
    spec = METHODS[method]
    seeds = np.random.SeedSequence(seed).spawn(spec.islands)
    stack = init_stack(problem, spec.strategy, range(spec.islands), seeds, pop_size // spec.islands, maxiter)
    return problem, spec.strategy, stack


def _warm_stack(method: str, function: str, dim: int, pop_size: int, seed: int = 0):
    """``_stack`` advanced 50 iterations with a budget far beyond what is timed (schedules stay mid-run)."""
    problem, strategy, stack = _stack(method, function, dim, pop_size, 10**9, seed)
    advance_stack(stack, problem, strategy, 50)
    return problem, strategy, stack


def _interleaved(
    fns: dict[str, Callable[[], Any]], rounds: int, number: int, per_call: dict[str, int] | None = None
) -> dict[str, list[float]]:
    """CPU seconds per unit of each function: ``rounds`` rounds, each timing ``number`` calls of each in turn.

    A call counts ``per_call[name]`` units (1 by default).
    """
    per_call = per_call or {}
    out: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            start = time.thread_time()
            for _ in range(number):
                fn()
            out[name].append((time.thread_time() - start) / (number * per_call.get(name, 1)))
    return out


def time_steps(
    function: str = "F1",
    dim: int = 30,
    pop_size: int = 40,
    rounds: int = 30,
    number: int = 20,
    methods: Sequence[str] = ("apaoa", "aoa"),
) -> dict[str, dict]:
    """The ask and the whole iteration of each method, interleaved (CPU seconds per call).

    Each method's stack is first advanced 50 iterations (a population that
    has started to converge) with a budget far beyond what is timed, so the
    schedules stay mid-run.  An iteration is timed as a tenth of a
    10-iteration ``advance_stack`` (one epoch's report included).
    """
    fns: dict[str, Callable[[], Any]] = {}
    for method in methods:
        problem, strategy, stack = _warm_stack(method, function, dim, pop_size)
        fns[f"{method} ask"] = lambda s=strategy, st=stack: s.ask(st, 100)
        fns[f"{method} iteration"] = lambda s=strategy, st=stack, p=problem: advance_stack(st, p, s, 10)
    per_call = {f"{m} iteration": 10 for m in methods}
    times = _interleaved(fns, rounds, number, per_call)
    return {name: StepTiming(name, t).as_dict() for name, t in times.items()}


#: the parts of a step that :func:`time_parts` times, in the order of a step
STEP_PARTS = ("draws", "alpha and MOP", "candidates", "evaluation", "tell and best")


def time_parts(
    function: str = "F1",
    dim: int = 30,
    pop_size: int = 40,
    rounds: int = 30,
    number: int = 20,
    methods: Sequence[str] = ("apaoa", "aoa"),
    seed: int = 0,
) -> dict[str, dict[str, dict]]:
    """Each part of one step of each method, interleaved (CPU seconds per call).

    From a stack advanced 50 iterations as in :func:`time_steps`: the draws
    of ``ask`` (one generator call per island), MOP (with the adaptive
    alpha for APAOA), the candidates (cycling through ``RANDOM_SETS`` sets
    of numbers, as the limit does), the evaluation, and the greedy tell with
    the best-ever update.  The tell is given the same candidates every call,
    so after the first nothing is replaced: it times the comparison and the
    masked copies, and the best-ever check that most iterations end with.
    """
    fns: dict[str, Callable[[], Any]] = {}
    for method in methods:
        problem, strategy, stack = _warm_stack(method, function, dim, pop_size, seed)
        t = stack.iteration + 1
        numbers = np.empty((len(stack.ids), *strategy.uniforms(stack)))
        turn = itertools.cycle(np.random.default_rng(seed).random((RANDOM_SETS, *numbers.shape)))
        mop_value = strategy.mop_values(stack, t)
        candidates = strategy.candidates(stack, t, next(turn), mop_value)  # what the step would evaluate
        fitness = evaluate_islands(problem, candidates, stack)

        def draws(st=stack, out=numbers) -> None:
            for i, rng in enumerate(st.rngs):
                rng.random(out=out[i])

        def tell(st=stack, s=strategy, x=candidates, f=fitness) -> None:
            tell_stack(st, s, x, f)
            st.iteration -= 1  # the same iteration again: the schedules stay where they were

        fns[f"{method} draws"] = draws
        fns[f"{method} alpha and MOP"] = lambda s=strategy, st=stack, t=t: s.mop_values(st, t)
        fns[f"{method} candidates"] = lambda s=strategy, st=stack, t=t, m=mop_value, u=turn: s.candidates(
            st, t, next(u), m
        )
        fns[f"{method} evaluation"] = lambda p=problem, x=candidates, st=stack: evaluate_islands(p, x, st)
        fns[f"{method} tell and best"] = tell
    times = _interleaved(fns, rounds, number)
    return {
        method: {part: StepTiming(part, times[f"{method} {part}"]).as_dict() for part in STEP_PARTS}
        for method in methods
    }


def time_limit(
    dim: int = 30, pop_size: int = 40, islands: int = 4, rounds: int = 30, number: int = 50, seed: int = 0
) -> dict[str, dict]:
    """What numpy can do on arrays of the step's size (CPU seconds per call).

    ``"candidates"``: :func:`~island_aoa.aoa.aoa_candidates`, the whole
    arithmetic of eqs. 3-4 with clipping, on precomputed uniform numbers and
    one MOP per individual; ``"one pass"``: a single ``np.multiply`` into a
    preallocated array, the cheapest numpy expression over that many numbers.
    The candidates cycle through ``RANDOM_SETS`` sets of numbers: on one set
    repeated, the processor learns the branches of ``np.where`` on its random
    masks, which a run, drawing fresh numbers every step, never allows.
    """
    rng = np.random.default_rng(seed)
    n = pop_size // islands
    lower, upper = np.full(dim, -100.0), np.full(dim, 100.0)
    best = rng.uniform(-100.0, 100.0, (islands, 1, dim))
    sets = [(rng.random((islands, n, dim)), rng.random((islands, n, dim))) for _ in range(RANDOM_SETS)]
    mop_value = mop(100, 500, rng.uniform(0.1, 0.9, (islands, n, 1)))
    a, b, out = rng.random((islands, n, dim)), rng.random((islands, n, dim)), np.empty((islands, n, dim))
    turn = itertools.cycle(sets)

    def candidates() -> np.ndarray:
        r1, r_op = next(turn)
        return aoa_candidates(best, mop_value, 0.6, r1, r_op, r_op, lower, upper)

    fns = {"candidates": candidates, "one pass": lambda: np.multiply(a, b, out=out)}
    return {name: StepTiming(name, t).as_dict() for name, t in _interleaved(fns, rounds, number).items()}


def _one_run(method: str, problem, pop_size: int, maxiter: int, seed: int) -> tuple[float, float]:
    from island_aoa.optimize import minimize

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
    from reproduction.mealpy_bridge import run_mealpy

    problem = get_benchmark(function, dim)
    ours = {m: StepTiming(m) for m in ("apaoa", "aoa")}
    mealpy = StepTiming("mealpy OriginalAOA")
    finals: dict[str, list[float]] = {"apaoa": [], "aoa": [], "mealpy": []}
    versions: dict = {}
    nfev_mealpy = None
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
        versions, nfev_mealpy = res["versions"], res["nfev"]
    return {
        "ours": ours,
        "mealpy": mealpy,
        "finals": finals,
        "versions": versions,
        "nfev_mealpy": nfev_mealpy,
        "nfev_ours": pop_size * (maxiter + 1),
    }


_IMPORT_SNIPPET = "import time; t = time.perf_counter(); import {0}; print(time.perf_counter() - t)"


def _import_seconds(module: str) -> tuple[float, float]:
    """(seconds of the import statement, wall seconds of the whole interpreter) in a fresh interpreter."""
    env = checkout_env()
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", _IMPORT_SNIPPET.format(module)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        check=True,
    )
    return float(proc.stdout.strip()), time.perf_counter() - start


def time_imports(repeats: int = 9, modules: Sequence[str] = ("numpy", "island_aoa")) -> dict[str, dict]:
    """Import time of each module in fresh interpreters, interleaved (wall seconds).

    ``import`` is the import statement alone; ``process`` the whole
    interpreter run (start-up included).
    """
    statement: dict[str, list[float]] = {m: [] for m in modules}
    process: dict[str, list[float]] = {m: [] for m in modules}
    for _ in range(repeats):
        for m in modules:
            s, p = _import_seconds(m)
            statement[m].append(s)
            process[m].append(p)
    return {
        m: {"import": StepTiming(m, statement[m]).as_dict(), "process": StepTiming(m, process[m]).as_dict()}
        for m in modules
    }


def run_bench(
    quick: bool = False,
    mealpy_env: str | os.PathLike | None = None,
    seeds: int = 5,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Measure every figure of ``docs/performance-step.md``; returns a plain (JSON-able) dict.

    ``quick`` is a test of the machinery (50 iterations, few rounds), not a
    measurement.  Without ``mealpy_env`` the mealpy comparison is skipped.
    """
    say = progress or (lambda _msg: None)
    maxiter = 50 if quick else 500
    rounds = 3 if quick else 40
    data: dict[str, Any] = {
        "settings": {
            "function": "F1",
            "dim": 30,
            "pop_size": 40,
            "maxiter": maxiter,
            "quick": quick,
            "random_sets": RANDOM_SETS,
        },
        "machine": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "cpu_count": os.cpu_count(),
            "platform": platform.platform(),
            "niceness": os.nice(0) if hasattr(os, "nice") else None,
        },
        "load_before": load_average(),
    }
    say("step")
    data["step"] = time_steps(rounds=rounds, number=5 if quick else 20)
    say("parts of the step")
    data["parts"] = time_parts(rounds=rounds, number=5 if quick else 20)
    say("limit")
    data["limit"] = time_limit(rounds=rounds, number=10 if quick else 50)
    say("imports")
    data["imports"] = time_imports(repeats=2 if quick else 9)
    say("full runs")
    data["full_run"] = {
        m: time_full_run(m, maxiter=maxiter, seeds=range(2 if quick else seeds)).as_dict()
        for m in ("apaoa", "aoa")
    }
    if mealpy_env is not None:
        say("mealpy")
        cmp = compare_with_mealpy(mealpy_env, maxiter=maxiter, seeds=range(2 if quick else seeds))
        data["mealpy"] = {
            "versions": cmp["versions"],
            "nfev_ours": cmp["nfev_ours"],
            "nfev_mealpy": cmp["nfev_mealpy"],
            "mealpy": {**cmp["mealpy"].as_dict(), "seconds": cmp["mealpy"].seconds},
            "ours": {m: {**t.as_dict(), "seconds": t.seconds} for m, t in cmp["ours"].items()},
            "finals": cmp["finals"],
        }
    data["load_after"] = load_average()
    data["figures"] = figures(data)
    return data


def figures(data: dict) -> dict[str, float | None]:
    """The ratios the targets are read against, median over median and (``*_best``) best over best.

    None where not measured.  ``mealpy_ratio_full_run`` is mealpy's median
    against the median of the separate full-run measurement of APAOA.
    """
    step, imports = data["step"], data["imports"]
    out: dict[str, float | None] = {}
    for stat, suffix in (("median", ""), ("best", "_best")):
        out["step_ratio" + suffix] = step["apaoa ask"][stat] / step["aoa ask"][stat]
        out["iteration_ratio" + suffix] = step["apaoa iteration"][stat] / step["aoa iteration"][stat]
        out["import_ratio" + suffix] = (
            imports["island_aoa"]["import"][stat] / imports["numpy"]["import"][stat]
        )
        out["mealpy_ratio" + suffix] = None
        out["mealpy_ratio_aoa" + suffix] = None
        if "mealpy" in data:
            m = data["mealpy"]
            out["mealpy_ratio" + suffix] = m["mealpy"][stat] / m["ours"]["apaoa"][stat]
            out["mealpy_ratio_aoa" + suffix] = m["mealpy"][stat] / m["ours"]["aoa"][stat]
    out["mealpy_ratio_full_run"] = (
        data["mealpy"]["mealpy"]["median"] / data["full_run"]["apaoa"]["median"]
        if "mealpy" in data and "full_run" in data
        else None
    )
    return out


def _ns(seconds: float) -> str:
    return f"{seconds * 1e9:.1f} ns"


def _ratio(value: float | None) -> str:
    return "—" if value is None else f"{value:.3f}×" if value < 10 else f"{value:.1f}×"


def target_rows(fig: dict) -> list[tuple[str, str, str, str, str]]:
    """(what, target, median over median, best over best, verdict) for each of :data:`TARGETS`."""
    rows = []
    for key, what, bound, direction in TARGETS:
        median, best = fig.get(key), fig.get(key + "_best")
        sign = "≥" if direction == ">=" else "≤"
        rows.append(
            (
                what,
                f"{sign} {bound:g}×",
                _ratio(median),
                _ratio(best),
                target_verdict(median, best, bound, direction),
            )
        )
    return rows


def _targets_table(fig: dict) -> list[str]:
    lines = [
        "| what | target | median / median | best / best | reading |",
        "| --- | --- | --- | --- | --- |",
    ]
    for what, target, median, best, verdict in target_rows(fig):
        lines.append(f"| {what} | {target} | {median} | {best} | {verdict_cell(verdict)} |")
    lines += [
        "",
        "A target is met when the median against the median and the best against the best both pass it; "
        "not met when both fail; otherwise it is not shown on this host (`reproduction.stats.target_verdict`).",
    ]
    return lines


def _limit_table(data: dict) -> list[str]:
    """The limit rows: the APAOA step per coordinate against numpy's bound and floor."""
    s, lim, settings = data["step"], data["limit"], data["settings"]
    coords = settings["pop_size"] * settings["dim"]
    bound = lim["candidates"]["median"]
    return [
        "| | per coordinate (median) | per step (median) | × the bound |",
        "| --- | --- | --- | --- |",
        f"| APAOA step (`ask`) | {_ns(s['apaoa ask']['median'] / coords)} | {microseconds(s['apaoa ask']['median'])} | "
        f"{s['apaoa ask']['median'] / bound:.2f}× |",
        f"| numpy bound: the candidates formula | {_ns(bound / coords)} | {microseconds(bound)} | 1.00× |",
        f"| numpy floor: one pass | {_ns(lim['one pass']['median'] / coords)} | {microseconds(lim['one pass']['median'])} | "
        f"{lim['one pass']['median'] / bound:.2f}× |",
    ]


def _parts_table(data: dict) -> list[str]:
    """Each part of a step for APAOA and AOA, and what APAOA adds (medians)."""
    parts = data["parts"]
    lines = ["| part | APAOA | AOA | APAOA − AOA |", "| --- | --- | --- | --- |"]
    for part in STEP_PARTS:
        a, b = parts["apaoa"][part]["median"], parts["aoa"][part]["median"]
        lines.append(f"| {part} | {microseconds(a)} | {microseconds(b)} | {(a - b) * 1e6:+.1f} µs |")
    total = {m: sum(parts[m][part]["median"] for part in STEP_PARTS) for m in ("apaoa", "aoa")}
    lines.append(
        f"| sum | {microseconds(total['apaoa'])} | {microseconds(total['aoa'])} | {(total['apaoa'] - total['aoa']) * 1e6:+.1f} µs |"
    )
    return lines


def performance_section(data: dict, json_name: str = "performance-step.json") -> str:
    """The serial step's targets and its limit rows, for the marked block of ``docs/performance.md``."""
    settings = data["settings"]
    return "\n".join(
        [
            f"Measured by `python -m reproduction.bench_step --write` (load average {data['load_before']} before, "
            f"{data['load_after']} after; {settings['function']}, {settings['dim']}-D, population "
            f"{settings['pop_size']}); the data is [{json_name}]({json_name}), the whole page "
            "[performance-step.md](performance-step.md).",
            "",
            *_targets_table(figures(data)),
            "",
            "The limit: one APAOA step per coordinate against numpy's bound for the same arithmetic (one "
            "vectorised candidates formula over arrays of the same size) and a single numpy pass.",
            "",
            *_limit_table(data),
            *(
                ["", "Where the step's time goes (each part timed alone, medians):", "", *_parts_table(data)]
                if "parts" in data
                else []
            ),
        ]
    )


def _parts_reading(data: dict) -> list[str]:
    """The section on where the step's time goes (empty for data measured before the parts were)."""
    if "parts" not in data:
        return []
    parts = data["parts"]

    def extra(part: str) -> float:
        return (parts["apaoa"][part]["median"] - parts["aoa"][part]["median"]) * 1e6

    step = {name: t["median"] * 1e6 for name, t in data["step"].items()}
    aoa_ask, aoa_iteration = step["aoa ask"], step["aoa iteration"]
    added_ask, added_iteration = step["apaoa ask"] - aoa_ask, step["apaoa iteration"] - aoa_iteration

    return [
        "## Where the step's time goes",
        "",
        "Each part of one step timed on its own (CPU time per call, interleaved, the stacks of the table "
        "above): the draws of `ask` (one generator call per island), MOP (with the adaptive alpha for "
        "APAOA: `AOA.mop_values`), the candidates (`AOA.candidates`, cycling through random sets as the "
        "bound does), the evaluation of F1 (one call for every island), and the greedy tell with the "
        "best-ever update (given the same candidates each call, so nothing is replaced after the first).",
        "",
        *_parts_table(data),
        "",
        f"What APAOA adds is mostly its MOP ({extra('alpha and MOP'):+.1f} µs: the adaptive alpha and a MOP "
        "per member are some fifteen numpy calls on 40 numbers, each costing its call overhead rather than "
        f"its arithmetic), its candidates ({extra('candidates'):+.1f} µs: a MOP per member makes the step and "
        "the divisor of eqs. 3-4 one number per coordinate, where AOA's are `d` numbers) and its draws "
        f"({extra('draws'):+.1f} µs: four generator calls, one per island, where AOA makes one; each island "
        "draws from its own generator, which is what keeps its results the same alone, stacked or in another "
        "process). Inside `advance_stack` an island draws its numbers for a whole epoch in one call, so a "
        "run's iteration pays the draws' call overhead once per epoch, not once per step. The shared parts "
        "(the selects and clipping of the candidates, the evaluation, the tell) cost AOA and APAOA alike, so "
        "making them faster raises the ratio: for a ratio of 1.3, what APAOA adds to an ask "
        f"({added_ask:+.1f} µs here) would have to be at most 0.3× AOA's ask ({0.3 * aoa_ask:.1f} µs), "
        f"and what it adds to an iteration ({added_iteration:+.1f} µs) at most 0.3× AOA's iteration "
        f"({0.3 * aoa_iteration:.1f} µs).",
    ]


def render_markdown(data: dict, json_name: str = "performance-step.json") -> str:
    """``docs/performance-step.md`` from the measured data (every number comes from ``data``)."""
    s, lim, imp, fig = data["step"], data["limit"], data["imports"], figures(data)
    settings, machine = data["settings"], data["machine"]
    coords = settings["pop_size"] * settings["dim"]
    lines = [
        "# Cost of one step, of a full run, and of the import",
        "",
        f"Generated by `python -m reproduction.bench_step --write` from [{json_name}]({json_name}); "
        "the logic is `reproduction/bench.py`. Do not edit by hand.",
        "",
        f"- machine: {machine['cpu_count']} cores, {machine['platform']}, niceness {machine['niceness']}",
        f"- Python {machine['python']}, numpy {machine['numpy']}",
        f"- load average (1, 5, 15 min) before: {data['load_before']}, after: {data['load_after']} "
        "(the machine is shared: every comparison is interleaved, and ratios are read within this run)",
        f"- problem: {settings['function']}, {settings['dim']}-D, population {settings['pop_size']} "
        f"(APAOA: 4 islands of 10; AOA: 1 of 40), {settings['maxiter']} iterations per full run"
        + (" — **quick mode: a test of the script, not a measurement**" if settings["quick"] else ""),
        "",
        "## Targets",
        "",
        *_targets_table(fig),
        "",
        "## The step",
        "",
        "CPU time of this thread per call (`time.thread_time`), the calls of the four rows interleaved; "
        "`ask` draws the islands' random numbers, computes the adaptive alpha (APAOA) and MOP and "
        "returns the candidates; an iteration adds the evaluation of F1 (one call for every island: "
        "F1 is rowwise), the greedy tell and the best-ever update.",
        "",
        "| | median | best |",
        "| --- | --- | --- |",
    ]
    for name in ("apaoa ask", "aoa ask", "apaoa iteration", "aoa iteration"):
        lines.append(f"| {name} | {microseconds(s[name]['median'])} | {microseconds(s[name]['best'])} |")
    lines += [
        "",
        "## The limit",
        "",
        f"Per coordinate ({coords} coordinates a step): the APAOA step against what numpy can do on arrays "
        "of the same size. The bound is the candidates formula alone (eqs. 3-4 with clipping, "
        "`aoa_candidates`) on precomputed random numbers and one MOP per individual"
        + (
            f", cycling through {settings['random_sets']} sets of numbers (on one set repeated, the processor "
            "learns the branches of `np.where` on the random masks, which fresh numbers every step never allow)"
            if settings.get("random_sets")
            else ""
        )
        + "; the floor is a single `np.multiply` into a preallocated array.",
        "",
        *_limit_table(data),
        "",
        "",
        f"Reading: APAOA's step is {s['apaoa ask']['median'] / lim['candidates']['median']:.2f}× the candidates "
        f"formula alone. Its ask is {fig['step_ratio']:.2f}× AOA's and its iteration "
        f"{fig['iteration_ratio']:.2f}× AOA's.",
        "",
        *_parts_reading(data),
        "",
        "## Import",
        "",
        "Fresh interpreters, interleaved; `import` is the statement alone, `process` the whole "
        "interpreter run.",
        "",
        "| | import (median) | process (median) |",
        "| --- | --- | --- |",
    ]
    for m in ("numpy", "island_aoa"):
        lines.append(
            f"| `import {m}` | {imp[m]['import']['median'] * 1e3:.0f} ms | {imp[m]['process']['median'] * 1e3:.0f} ms |"
        )
    full = data["full_run"]
    lines += [
        "",
        "## Full runs",
        "",
        f"`minimize` at {settings['maxiter']} iterations, wall time.",
        "",
        "| method | median | best |",
        "| --- | --- | --- |",
    ]
    for m in ("apaoa", "aoa"):
        lines.append(f"| {m} | {full[m]['median'] * 1e3:.1f} ms | {full[m]['best'] * 1e3:.1f} ms |")
    if "mealpy" in data:
        mp = data["mealpy"]
        v = mp["versions"]
        lines += [
            "",
            "## Beside mealpy's OriginalAOA",
            "",
            f"mealpy {v.get('mealpy')} (numpy {v.get('numpy')}, in its own environment), the same budget "
            f"({mp['nfev_ours']} evaluations ours, {mp['nfev_mealpy']} counted in mealpy), "
            f"{mp['ours']['apaoa']['runs']} runs each, interleaved "
            "(APAOA, AOA, mealpy, ...); mealpy's time is its `solve()`, ours the whole `minimize`; wall time.",
            "",
            "The two evaluate the objective differently. mealpy calls its objective once per point "
            f"({mp['nfev_mealpy']} calls a run, each on one point, through `CountingObjective` over the same "
            "F1 code); `minimize` evaluates F1 as one vectorised call per iteration for every member of "
            f"every island at once (F1 is rowwise: {settings['maxiter'] + 1} calls of "
            f"{settings['pop_size']} points a run). The ratio is of the whole of each, the optimiser and "
            "the way it calls the objective; it does not separate the two.",
            "",
            "| | median | best | mealpy median / this median | mealpy best / this best |",
            "| --- | --- | --- | --- | --- |",
            f"| mealpy OriginalAOA | {mp['mealpy']['median']:.3f} s | {mp['mealpy']['best']:.3f} s | 1.0× | 1.0× |",
        ]
        for m in ("apaoa", "aoa"):
            t = mp["ours"][m]
            lines.append(
                f"| island_aoa {m} | {t['median'] * 1e3:.1f} ms | {t['best'] * 1e3:.1f} ms | "
                f"{mp['mealpy']['median'] / t['median']:.1f}× | {mp['mealpy']['best'] / t['best']:.1f}× |"
            )
        if fig.get("mealpy_ratio_full_run") is not None:
            lines += [
                "",
                f"Against the median of the separate full-run measurement of APAOA above "
                f"({data['full_run']['apaoa']['median'] * 1e3:.1f} ms, {data['full_run']['apaoa']['runs']} runs), "
                f"mealpy's median is {fig['mealpy_ratio_full_run']:.1f}× as long: on this shared host two "
                "measurements of the same configuration differ by that much.",
            ]
        lines += [
            "",
            "Final F1 values: "
            + "; ".join(f"{k} " + ", ".join(f"{f:.3g}" for f in vals) for k, vals in mp["finals"].items()),
        ]
    return "\n".join(lines) + "\n"
