"""Running one experiment cell, whoever runs it.

:func:`run_cell` turns a :class:`~reproduction.cache.Cell` into a
result record::

    {"fun": final best value, "nfev": evaluations spent,
     "history": best-so-far on the grid pop_size * (k + 1), k = 1..maxiter,
     "seconds": wall time of the run, "cpu_seconds": its process CPU time}

and, on a noisy benchmark (F7), ``"fun_noise_free"``: the noise-free part of
the objective at the point the run returned (:func:`noise_free_value`).  The
value a noisy run reports is the least of many noise draws (about
``1 / nfev`` for F7, whatever the optimiser did); the noise-free value at its
best point is what it actually found.

for our methods (:func:`~island_aoa.minimize`), scipy's differential
evolution, CMA-ES and pygmo, all in this interpreter; mealpy cells go to their
own environment in batches (:func:`run_mealpy_batch`).  A cell's result depends
only on the cell: every run is seeded by the cell's seed, so it is the same
whichever process, and in whatever order, it ran.

>>> from reproduction.cache import Cell
>>> cell = Cell("island_aoa", "AOA", "F1", 5, seed=1000, maxiter=20, options=(("method", "aoa"),))
>>> out = run_cell(cell)
>>> out["nfev"], len(out["history"])
(840, 20)
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from island_aoa.aoa import AOAParams
from island_aoa.benchmarks import BENCHMARK_INFO, get_benchmark, quartic, random_shift
from island_aoa.optimize import DEFAULT_MIGRATION_INTERVAL, minimize
from island_aoa.problem import Problem
from island_aoa.strategies import AOA
from reproduction.cache import Cell
from reproduction.peers import evaluation_grid, run_cma, run_pygmo, run_scipy_de

__all__ = [
    "DETERMINISTIC_FIELDS",
    "function_index",
    "make_problem",
    "mealpy_job",
    "mealpy_result",
    "noise_free_value",
    "run_cell",
    "run_mealpy_batch",
    "shift_vector",
]

#: The fields of a result that a rerun of the cell reproduces exactly (times excluded).
DETERMINISTIC_FIELDS = ("fun", "nfev", "history")

#: The noise-free part of each noisy benchmark (a vectorised function of X).
NOISE_FREE_PART = {"F7": quartic}


def function_index(name: str) -> int:
    """``"F9"`` -> 9."""
    return int(name.upper().lstrip("F"))


def shift_vector(function: str, dim: int, shift_seed: int) -> np.ndarray:
    """The shifted minimiser of ``function`` for the centre-bias check.

    Drawn by :func:`~island_aoa.benchmarks.random_shift` (uniform on the
    centred sub-box with 0.8 of the box's half-widths) from
    ``numpy.random.default_rng(shift_seed)``.
    """
    return random_shift(function, dim, np.random.default_rng(shift_seed))


def make_problem(function: str, dim: int, shift_seed: int | None = None) -> Problem:
    """The benchmark of a cell (fixed-dimension functions at their own dimension)."""
    info = BENCHMARK_INFO[function]
    d = dim if info.scalable else None
    shift = None if shift_seed is None else shift_vector(function, dim, shift_seed)
    return get_benchmark(function, d, shift=shift)


def noise_free_value(function: str, dim: int, shift_seed: int | None, x: Sequence[float]) -> float:
    """The noise-free part of noisy benchmark ``function`` at ``x`` (shifted like the cell's problem).

    >>> noise_free_value("F7", 2, None, [1.0, 1.0])
    3.0
    """
    part = NOISE_FREE_PART[function]
    point = np.asarray(x, dtype=float).reshape(1, -1)
    if point.shape[1] != dim:
        raise ValueError(f"x has {point.shape[1]} coordinates; {function} here has dim = {dim}")
    if shift_seed is not None:
        point = point - shift_vector(function, dim, shift_seed)
    return float(part(point)[0])


def _island_strategy(options: Mapping[str, Any]) -> Any:
    """The ``method`` argument of :func:`minimize` for an ``island_aoa`` cell."""
    if "adaptive_alpha" in options:
        return AOA(
            AOAParams(adaptive_alpha=bool(options["adaptive_alpha"]), alpha=float(options.get("alpha", 5.0)))
        )
    return options["method"]


def _run_island_aoa(cell: Cell, problem: Problem) -> dict[str, Any]:
    opt = cell.option
    res = minimize(
        problem,
        method=_island_strategy(opt),
        islands=opt.get("islands"),
        pop_size=cell.pop_size,
        maxiter=cell.maxiter,
        migration_interval=opt.get("migration_interval", DEFAULT_MIGRATION_INTERVAL),
        migrants=opt.get("migrants", 1),
        seed=cell.seed,
    )
    return {
        "fun": float(res.fun),
        "nfev": int(res.nfev),
        "history": np.asarray(res.history, float).tolist(),
        "x": np.asarray(res.x, float).tolist(),
    }


def run_cell(cell: Cell) -> dict[str, Any]:
    """Run one cell in this process and return its result record (see the module docstring).

    Raises
    ------
    ValueError
        For a ``mealpy`` cell (use :func:`run_mealpy_batch`) or an unknown runner.
    """
    problem = make_problem(cell.function, cell.dim, cell.shift_seed)
    start, cpu = time.perf_counter(), time.process_time()
    if cell.runner == "island_aoa":
        out = _run_island_aoa(cell, problem)
    elif cell.runner == "scipy_de":
        out = run_scipy_de(problem, cell.pop_size, cell.maxiter, cell.seed)
    elif cell.runner == "cma":
        out = run_cma(problem, cell.pop_size, cell.maxiter, cell.seed)
    elif cell.runner == "pygmo":
        out = run_pygmo(problem, cell.option["algorithm"], cell.pop_size, cell.maxiter, cell.seed)
    else:
        raise ValueError(f"run_cell cannot run a {cell.runner!r} cell here")
    x = out.pop("x", None)
    if problem.noisy:
        if x is None:
            raise RuntimeError(f"{cell.runner} returned no point for the noisy cell {cell}")
        out["fun_noise_free"] = noise_free_value(cell.function, problem.dim, cell.shift_seed, x)
    out["seconds"] = time.perf_counter() - start
    out["cpu_seconds"] = time.process_time() - cpu
    return out


# ------------------------------------------------------------------ mealpy cells


def mealpy_job(cell: Cell) -> dict[str, Any]:
    """The :func:`~reproduction.mealpy_bridge.run_mealpy` job of a mealpy cell.

    ``cell.maxiter`` is mealpy's number of epochs; options ``algorithm`` (a
    key of ``MEALPY_ALGORITHMS``) and ``params`` (JSON text of the
    constructor arguments that override the registry's).  A shifted cell
    sends its shift vector (drawn here, so that both environments use the
    same one).
    """
    if cell.runner != "mealpy":
        raise ValueError(f"not a mealpy cell: {cell}")
    opt = cell.option
    job: dict[str, Any] = {
        "algorithm": opt["algorithm"],
        "function": cell.function,
        "dim": cell.dim,
        "pop_size": cell.pop_size,
        "epochs": cell.maxiter,
        "seed": cell.seed,
        "params": json.loads(opt.get("params", "{}")),
    }
    if cell.shift_seed is not None:
        d = make_problem(cell.function, cell.dim).dim
        job["shift"] = shift_vector(cell.function, d, cell.shift_seed).tolist()
    return job


def mealpy_result(cell: Cell, raw: Mapping[str, Any], grid: np.ndarray) -> dict[str, Any]:
    """A mealpy result record, its per-epoch history put on the common evaluation ``grid``.

    mealpy records the best after every epoch.  The start and every epoch
    cost the same number of evaluations, ``nfev / (epochs + 1)``
    (``pop_size`` for most optimisers, ``2 * pop_size`` for the dragonfly
    algorithm, as counted), so epoch ``e`` ends after ``(e + 1)`` times that;
    a grid point takes the best-so-far of the last epoch that ended at or
    before it (NaN before the first).
    """
    epochs = cell.maxiter
    hist = np.asarray(raw["history"], dtype=float)[-epochs:]
    nfev = int(raw["nfev"])
    per_epoch = max(1, round(nfev / (epochs + 1)))
    ends = nfev - per_epoch * epochs + per_epoch * np.arange(1, hist.size + 1)
    idx = np.searchsorted(ends, np.asarray(grid), side="right") - 1
    on_grid = np.where(idx >= 0, hist[np.clip(idx, 0, None)], np.nan)
    out = {
        "fun": float(raw["best_fitness"]),
        "nfev": nfev,
        "history": on_grid.tolist(),
        "seconds": float(raw["solve_time"]),
        "cpu_seconds": None,
        "mealpy_nfe": int(raw["mealpy_nfe"]),
        "versions": dict(raw.get("versions", {})),
    }
    if BENCHMARK_INFO[cell.function].noisy:
        x = np.asarray(raw["best_position"], dtype=float)
        out["fun_noise_free"] = noise_free_value(cell.function, x.size, cell.shift_seed, x)
    return out


def run_mealpy_batch(cells: Sequence[Cell], env_path: str) -> list[dict[str, Any]]:
    """Run mealpy cells in one call of the runner in the mealpy environment.

    Each history is put on the evaluation grid ``pop_size * (k + 1)``,
    ``k = 1 .. grid_maxiter`` (option ``grid_maxiter``, by default the cell's
    number of epochs; the dragonfly algorithm runs half the epochs of the
    others on the same grid).
    """
    from reproduction.mealpy_bridge import run_mealpy

    raws = run_mealpy([mealpy_job(c) for c in cells], env_path)
    return [
        mealpy_result(c, r, evaluation_grid(c.pop_size, c.option.get("grid_maxiter", c.maxiter)))
        for c, r in zip(cells, raws, strict=True)
    ]
