"""Time per evaluation of island_aoa beside its peers, interleaved in one run; the loop around the step.

    python -m reproduction.per_evaluation                       # 5 rounds; prints the figures
    python -m reproduction.per_evaluation --mealpy-env DIR      # with mealpy 3.0.3 (its own environment)
    python -m reproduction.per_evaluation --write               # and docs/performance-peers.json + performance.md
    python -m reproduction.per_evaluation --render              # the page block again from the JSON
    python -m reproduction.per_evaluation --quick --out /tmp/p  # 2 rounds, 50 iterations (a smoke test)

Every entry minimises the sphere F1 in 30-D on ``[-100, 100]^30`` with a
population of 40 for 500 iterations (generations), and is timed as a whole
call (its set-up, its initial population and its result included), one entry
after the other in each round, so that a drift of the machine's speed falls
on every entry alike.  The time per evaluation is the call's CPU time
(``time.process_time``: every thread of this process, and not the time spent
waiting for a core, which on a shared machine would fall on whichever entry
happened to wait) over the evaluations the entry reports (pygmo: the
problem's ``get_fevals``).  mealpy runs in an environment of its own: its
figure is the wall time of its ``solve()`` measured there.
How each entry calls the objective is in :data:`ENTRIES`; the figures are
medians over the rounds, with the least and the most.  The same run measures
the loop around the step (:mod:`reproduction.loop_cost`).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import platform
import sys
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from island_aoa import get_benchmark, minimize
from island_aoa.atomic import write_json
from island_aoa.threads import blas_threads_limited
from reproduction.loop_cost import measure as measure_loop
from reproduction.pages import load_average, update_marked
from reproduction.stats import target_verdict

DOCS = Path(__file__).resolve().parents[1] / "docs"
DIM, POP, ITERATIONS = 30, 40, 500
BOUND = 100.0
PAGE_BLOCK = "per-evaluation"


def sphere(x: np.ndarray) -> float:
    """The objective a user writes: one point, one Python float."""
    return float(np.dot(x, x))


def sphere_rows(X: np.ndarray) -> np.ndarray:
    """The same, vectorised over rows ``(n, d)``."""
    return np.einsum("ij,ij->i", X, X)


def sphere_columns(X: np.ndarray) -> np.ndarray:
    """The same in scipy's layout, one point per column ``(d, S)``."""
    return np.einsum("ij,ij->j", X, X)


@dataclass(frozen=True)
class Entry:
    """One timed call: who, how it calls the objective, and the call (returning its evaluations)."""

    name: str
    calls: str
    run: Callable[[int, int], int]  # (iterations, seed) -> evaluations
    needs: str = ""  # the module it needs, if it is optional


def _ours(method: str, vectorised: bool) -> Callable[[int, int], int]:
    def run(iterations: int, seed: int) -> int:
        if vectorised:
            res = minimize(
                get_benchmark("F1", DIM), method=method, pop_size=POP, maxiter=iterations, seed=seed
            )
        else:
            bounds = [(-BOUND, BOUND)] * DIM
            res = minimize(sphere, bounds, method=method, pop_size=POP, maxiter=iterations, seed=seed)
        return int(res.nfev)

    return run


class _SpherePygmo:
    """A pygmo user-defined problem in Python: ``fitness`` is called once per point."""

    def fitness(self, x: np.ndarray) -> list[float]:
        return [sphere(np.asarray(x))]

    def get_bounds(self) -> tuple[list[float], list[float]]:
        return [-BOUND] * DIM, [BOUND] * DIM


def _pygmo(algorithm: str, compiled: bool) -> Callable[[int, int], int]:
    def run(iterations: int, seed: int) -> int:
        import pygmo as pg

        prob = pg.problem(pg.rosenbrock(DIM) if compiled else _SpherePygmo())
        algo = pg.algorithm(getattr(pg, algorithm)(gen=iterations, seed=seed))
        pop = pg.population(prob, size=POP, seed=seed)
        pop = algo.evolve(pop)
        return int(pop.problem.get_fevals())

    return run


def _scipy_de(iterations: int, seed: int) -> int:
    from scipy.optimize import differential_evolution

    rng = np.random.default_rng(seed)
    init = rng.uniform(-BOUND, BOUND, (POP, DIM))
    res = differential_evolution(
        sphere_columns,
        [(-BOUND, BOUND)] * DIM,
        maxiter=iterations,
        init=init,
        tol=0,
        polish=False,
        vectorized=True,
        updating="deferred",
        rng=seed,
    )
    return POP * (int(res.nit) + 1)  # points (scipy counts one per vectorised call)


#: pyswarms' logging configuration here: one that leaves the process's logging alone
PYSWARMS_LOGGING = Path(__file__).with_name("pyswarms_logging.yml")


@contextlib.contextmanager
def _pyswarms_logging() -> Iterator[None]:
    """pyswarms configures logging whenever it makes a Reporter (on import, and in every optimiser).

    Its default sends every INFO record of the process to ``report.log`` in
    the working directory; its ``LOG_CFG`` variable names a configuration to
    use instead, here one that changes nothing (:data:`PYSWARMS_LOGGING`).
    """
    before = os.environ.get("LOG_CFG")
    os.environ["LOG_CFG"] = str(PYSWARMS_LOGGING)
    try:
        yield
    finally:
        if before is None:
            del os.environ["LOG_CFG"]
        else:
            os.environ["LOG_CFG"] = before


def _pyswarms(iterations: int, seed: int) -> int:
    with _pyswarms_logging():
        import pyswarms as ps

        np.random.seed(seed)  # noqa: NPY002 (pyswarms draws from numpy's global generator: seeded for it)
        bounds = (np.full(DIM, -BOUND), np.full(DIM, BOUND))
        optimizer = ps.single.GlobalBestPSO(POP, DIM, options={"c1": 1.5, "c2": 1.5, "w": 0.7}, bounds=bounds)
        optimizer.optimize(sphere_rows, iters=iterations, verbose=False)
    return POP * iterations


def _cmaes(iterations: int, seed: int) -> int:
    from cmaes import CMA

    bounds = np.tile([-BOUND, BOUND], (DIM, 1))
    cma = CMA(mean=np.zeros(DIM), sigma=BOUND / 3, bounds=bounds, population_size=POP, seed=seed)
    for _ in range(iterations):
        told = [(x, sphere(x)) for x in (cma.ask() for _ in range(POP))]
        cma.tell(told)
    return POP * iterations


ENTRIES: tuple[Entry, ...] = (
    Entry("island_aoa APAOA, scalar Python function", "one call per point", _ours("apaoa", False)),
    Entry("island_aoa AOA, scalar Python function", "one call per point", _ours("aoa", False)),
    Entry("island_aoa PSO, scalar Python function", "one call per point", _ours("pso", False)),
    Entry(
        "island_aoa APAOA, vectorised Problem (F1)",
        "one call per iteration, all islands",
        _ours("apaoa", True),
    ),
    Entry("island_aoa AOA, vectorised Problem (F1)", "one call per iteration", _ours("aoa", True)),
    Entry("island_aoa PSO, vectorised Problem (F1)", "one call per iteration", _ours("pso", True)),
    Entry(
        "pygmo sade, scalar Python function",
        "C++ core, one Python call per point",
        _pygmo("sade", False),
        "pygmo",
    ),
    Entry(
        "pygmo pso, scalar Python function",
        "C++ core, one Python call per point",
        _pygmo("pso", False),
        "pygmo",
    ),
    Entry(
        "pygmo sade, its C++ Rosenbrock",
        "no Python at all (the compiled floor)",
        _pygmo("sade", True),
        "pygmo",
    ),
    Entry("scipy differential_evolution, vectorised", "one call per generation, (d, S)", _scipy_de),
    Entry("pyswarms GlobalBestPSO, vectorised", "one call per iteration, (n, d)", _pyswarms, "pyswarms"),
    Entry("cmaes CMA, ask/tell", "one Python call per point, one ask per point", _cmaes, "cmaes"),
)
MEALPY = "mealpy 3.0.3 OriginalAOA, scalar (its environment)"


def _available(module: str) -> bool:
    import importlib.util

    return not module or importlib.util.find_spec(module) is not None


def _mealpy_seconds(env: str, iterations: int, seed: int) -> tuple[float, int]:
    from reproduction.bench import MEALPY_AOA_PARAMS
    from reproduction.mealpy_bridge import run_mealpy

    job = {"algorithm": "AOA", "function": "F1", "dim": DIM, "pop_size": POP, "epochs": iterations}
    [res] = run_mealpy([{**job, "seed": int(seed), "params": MEALPY_AOA_PARAMS}], env)
    return float(res["solve_time"]), int(res["nfev"])


def run(rounds: int = 5, iterations: int = ITERATIONS, mealpy_env: str | None = None) -> dict[str, Any]:
    """Every available entry, interleaved over ``rounds``; seconds per evaluation per round."""
    entries = [e for e in ENTRIES if _available(e.needs)]
    skipped = [e.name for e in ENTRIES if not _available(e.needs)]
    per_eval: dict[str, list[float]] = {e.name: [] for e in entries}
    if mealpy_env:
        per_eval[MEALPY] = []
    load_before = load_average()
    # One BLAS thread in this process while it measures: CPU time is counted over all of
    # the process's threads, and OpenBLAS threads woken by one entry's larger products
    # (cmaes' and scipy's) spin on for a while after, so without the limit the entry
    # that ran next was charged with the previous one's spinning (measured: APAOA with a
    # scalar function, which ran after cmaes, 8.8 us per evaluation of CPU against 4.5 us
    # of wall time; 4.4 us either way before any product had woken the threads).
    with blas_threads_limited(1):
        for entry in entries:  # imports, caches and compilation happen here, not in a timed call
            entry.run(min(iterations, 20), 99)
        for r in range(rounds):
            order = entries[r % len(entries) :] + entries[: r % len(entries)]  # who goes first rotates
            for entry in order:
                start = time.process_time()
                nfev = entry.run(iterations, r)
                per_eval[entry.name].append((time.process_time() - start) / nfev)
            if mealpy_env:
                seconds, nfev = _mealpy_seconds(mealpy_env, iterations, r)
                per_eval[MEALPY].append(seconds / nfev)
        loop = measure_loop("apaoa", maxiter=iterations, rounds=rounds)
    calls = {e.name: e.calls for e in entries}
    calls[MEALPY] = "one Python call per point (mealpy's Problem.obj_func), timed inside its solve()"
    return {
        "settings": {
            "function": "F1",
            "dim": DIM,
            "pop_size": POP,
            "iterations": iterations,
            "rounds": rounds,
        },
        "per_eval": per_eval,
        "calls": calls,
        "skipped": skipped,
        "loop": {k: loop[k] for k in ("ratio", "parts_median", "steps_median", "total_median")},
        "load_before": load_before,
        "load_after": load_average(),
        "machine": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "cpu": platform.processor(),
        },
    }


def _median(values: list[float]) -> float:
    return float(np.median(values))


def targets(data: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    """(what, target, measured, verdict) for each target, from the data alone.

    The verdict is :func:`reproduction.stats.target_verdict` of the ratio of
    medians and the ratio of the bests (the least time of each).
    """
    per = data["per_eval"]
    rows = []
    sade = "pygmo sade, scalar Python function"
    for ours in ("island_aoa APAOA, scalar Python function", "island_aoa APAOA, vectorised Problem (F1)"):
        if sade not in per or ours not in per:
            continue
        median = _median(per[ours]) / _median(per[sade])
        best = min(per[ours]) / min(per[sade])
        verdict = target_verdict(median, best, 1.0, "<=")
        rows.append((f"{ours} / {sade}", "<= 1", f"{median:.2f} (best over best {best:.2f})", verdict))
    loop = data["loop"]["ratio"]
    verdict = target_verdict(loop["median"], loop["min"], 1.2, "<=")
    rows.append(
        (
            "APAOA full run / the sum of its steps",
            "<= 1.2",
            f"{loop['median']:.3f} (least {loop['min']:.3f})",
            verdict,
        )
    )
    return rows


def render(data: dict[str, Any], command: str) -> str:
    """The block of docs/performance.md, from the data alone."""
    st = data["settings"]
    per = data["per_eval"]
    lines = [
        f"*Generated by `{command}` from [performance-peers.json](performance-peers.json).* "
        f"F1 (sphere) in {st['dim']}-D on [-100, 100]^{st['dim']}, population {st['pop_size']}, "
        f"{st['iterations']} iterations; every entry timed as a whole call, one after the other in each of "
        f"{st['rounds']} rounds (the first to go rotates), CPU time of this process over the evaluations it "
        f"reports, one BLAS thread (mealpy: the wall time of its solve(), in its own environment); load "
        f"average {data['load_before']} before, {data['load_after']} after.",
        "",
        "| what | how it calls the objective | per evaluation (median) | least | most |",
        "| --- | --- | --- | --- | --- |",
    ]
    for name in sorted(per, key=lambda n: _median(per[n])):
        t = per[name]
        lines.append(
            f"| {name} | {data['calls'][name]} | {_median(t) * 1e6:.2f} us | {min(t) * 1e6:.2f} us | "
            f"{max(t) * 1e6:.2f} us |"
        )
    if data["skipped"]:
        lines += ["", f"Not installed, so not timed: {', '.join(data['skipped'])}."]
    parts = data["loop"]["parts_median"]
    steps = data["loop"]["steps_median"]
    lines += [
        "",
        "| target | bound | measured | verdict |",
        "| --- | --- | --- | --- |",
        *[f"| {a} | {b} | {c} | {d} |" for a, b, c, d in targets(data)],
        "",
        f"The loop around APAOA's step ({st['iterations']} iterations; `reproduction/loop_cost.py`): the "
        f"steps took {steps * 1e3:.1f} ms of a {data['loop']['total_median'] * 1e3:.1f} ms run; the rest: "
        + ", ".join(f"{k} {v * 1e3:.2f} ms" for k, v in sorted(parts.items(), key=lambda kv: -kv[1]))
        + '. A verdict is "met" when the ratio of medians and the ratio of the bests both pass, "not '
        'met" when both fail, "not shown on this host" otherwise (`reproduction.stats.target_verdict`).',
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument(
        "--quick",
        action="store_true",
        help="2 rounds of 50 iterations; writes only with --write or an --out of its own",
    )
    parser.add_argument("--mealpy-env", help="mealpy's virtual environment (reproduction.mealpy_bridge)")
    parser.add_argument("--write", action="store_true", help="write the JSON and the block of performance.md")
    parser.add_argument(
        "--render", action="store_true", help="the block again from the JSON; measure nothing"
    )
    parser.add_argument(
        "--out", type=Path, default=None, help="folder of performance-peers.json and performance.md (docs/)"
    )
    args = parser.parse_args(argv)
    if args.rounds < 1:
        parser.error("--rounds must be at least 1")
    out = args.out if args.out is not None else DOCS
    json_path, page = out / "performance-peers.json", out / "performance.md"
    command = "python -m reproduction.per_evaluation --write"
    if args.render:
        data = json.loads(json_path.read_text())
    else:
        data = run(2 if args.quick else args.rounds, 50 if args.quick else ITERATIONS, args.mealpy_env)
        if args.quick:
            command = "python -m reproduction.per_evaluation --quick"
    block = render(data, command)
    print(block)
    # a smoke test never overwrites the committed figures unless asked to
    if args.write or args.render or (args.quick and args.out is not None):
        if not args.render:
            write_json(json_path, data)
        if page.exists() and update_marked(page, PAGE_BLOCK, block):
            print(f"wrote {page}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
