"""The side of the mealpy bridge that runs inside the mealpy environment.

::

    python -m reproduction._mealpy_runner JOBS.json RESULTS.json
    python -m reproduction._mealpy_runner --describe OUT.json

reads a JSON list of jobs (see
:func:`reproduction.mealpy_bridge.validate_job`), runs each with a
fresh optimiser and problem, and writes a JSON list of results, all at once
and atomically: the results file either holds every result or does not
exist.  ``--describe`` imports every registered optimiser and writes its
constructor defaults instead.

The objective is the package's own benchmark
(``island_aoa.benchmarks.get_benchmark``), its vectorised ``evaluate``
wrapped into the scalar ``obj_func`` mealpy calls, with a counter.  mealpy is
seeded only through ``solve(..., seed=...)``; a noisy benchmark draws its
noise from a generator derived from the same seed, never the global one.
"""

from __future__ import annotations

import argparse
import importlib
import inspect
import json
import os
import sys
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from island_aoa.atomic import write_json
from reproduction.mealpy_bridge import (
    MEALPY_ALGORITHMS,
    resolve_algorithm,
    validate_job,
)

ImportModule = Callable[[str], Any]


class CountingObjective:
    """mealpy's scalar ``obj_func`` over a vectorised benchmark, counting calls.

    Parameters
    ----------
    benchmark : object
        Has ``evaluate(X)`` on an ``(n, d)`` array returning ``(n,)``; if its
        ``noisy`` attribute is true, ``evaluate(X, rng)``.
    rng : numpy.random.Generator, optional
        The noise generator of a noisy benchmark.

    Examples
    --------
    >>> class Sphere:
    ...     def evaluate(self, X):
    ...         return (X ** 2).sum(axis=1)
    >>> f = CountingObjective(Sphere())
    >>> f(np.array([1.0, 2.0])), f.nfev, f.min_value
    (5.0, 1, 5.0)
    """

    def __init__(self, benchmark: Any, rng: np.random.Generator | None = None):
        self.benchmark = benchmark
        self.noisy = bool(getattr(benchmark, "noisy", False))
        if self.noisy and rng is None:
            raise ValueError("a noisy benchmark needs a noise generator (rng)")
        self.rng = rng
        self.nfev = 0
        self.min_value = float("inf")

    def __call__(self, x: np.ndarray) -> float:
        X = np.asarray(x, dtype=float).reshape(1, -1)
        values = self.benchmark.evaluate(X, self.rng) if self.noisy else self.benchmark.evaluate(X)
        value = float(np.asarray(values, dtype=float).reshape(-1)[0])
        self.nfev += 1
        if value < self.min_value:  # NaN never counts as a minimum
            self.min_value = value
        return value


def _default_get_benchmark(name: str, dim: int | None, shift: Sequence[float] | None = None) -> Any:
    from island_aoa.benchmarks import get_benchmark

    return get_benchmark(name, dim=dim, shift=shift)


def _version(module: Any) -> str | None:
    return getattr(module, "__version__", None)


def _plain(value: Any) -> Any:
    """``value`` with numpy scalars and arrays turned into JSON-ready Python objects."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def run_job(
    job: Mapping[str, Any],
    *,
    import_module: ImportModule = importlib.import_module,
    get_benchmark: Callable[[str, int | None], Any] = _default_get_benchmark,
) -> dict[str, Any]:
    """Run one job with a fresh optimiser and problem and return its result.

    Parameters
    ----------
    job : mapping
        See :func:`~reproduction.mealpy_bridge.validate_job`.
    import_module : callable
        Imports ``mealpy`` and the optimiser's module; tests pass a stub.
    get_benchmark : callable
        ``get_benchmark(name, dim)`` (``get_benchmark(name, dim, shift)`` for
        a shifted job), returning an object with ``evaluate`` and
        ``bounds = (lower, upper)``.

    Returns
    -------
    dict
        The fields listed in
        :func:`~reproduction.mealpy_bridge.run_mealpy`.
    """
    job = validate_job(job)
    _, algorithm = resolve_algorithm(job["algorithm"])
    mealpy = import_module("mealpy")
    optimiser_class = getattr(import_module(algorithm.module), algorithm.class_name)

    if job["shift"] is None:
        benchmark = get_benchmark(job["function"], job["dim"])
    else:
        benchmark = get_benchmark(job["function"], job["dim"], job["shift"])
    lower, upper = (np.asarray(b, dtype=float).reshape(-1) for b in benchmark.bounds)
    # The noise stream is a child of the seed, apart from the one mealpy draws from.
    noise_rng = np.random.default_rng(np.random.SeedSequence(job["seed"]).spawn(1)[0])
    objective = CountingObjective(benchmark, noise_rng)

    params = {**algorithm.params, **job["params"]}
    model = optimiser_class(epoch=job["epochs"], pop_size=job["pop_size"], **params)
    problem = {
        "bounds": mealpy.FloatVar(lb=tuple(lower.tolist()), ub=tuple(upper.tolist()), name="x"),
        "minmax": "min",
        "obj_func": objective,
        "log_to": None,  # errors only
        "name": job["function"],
    }
    start = time.perf_counter()
    best = model.solve(problem, seed=job["seed"])
    solve_time = time.perf_counter() - start

    return _plain(
        {
            "job": job,
            "algorithm_class": algorithm.path,
            "params": params,
            "mealpy_parameters": dict(model.get_parameters()),
            "best_fitness": float(best.target.fitness),
            "best_position": np.asarray(best.solution, dtype=float),
            "history": [float(v) for v in model.history.list_global_best_fit],
            "nfev": objective.nfev,
            "mealpy_nfe": int(model.nfe_counter),
            "min_evaluated": objective.min_value,
            "solve_time": solve_time,
            "versions": {
                "python": sys.version.split()[0],
                "mealpy": _version(mealpy),
                "numpy": np.__version__,
            },
        }
    )


def run_jobs(
    jobs: Sequence[Mapping[str, Any]],
    *,
    import_module: ImportModule = importlib.import_module,
    get_benchmark: Callable[[str, int | None], Any] = _default_get_benchmark,
) -> list[dict[str, Any]]:
    """Run the jobs in order; a failing job stops the batch.

    Raises
    ------
    RuntimeError
        Naming the index and contents of the job that failed, chained to the
        original exception.
    """
    jobs = list(jobs)
    for i, job in enumerate(jobs):  # every job is checked before any runs
        try:
            validate_job(job)
        except ValueError as exc:
            raise RuntimeError(f"job {i}: {exc}") from exc
    results = []
    for i, job in enumerate(jobs):
        try:
            results.append(run_job(job, import_module=import_module, get_benchmark=get_benchmark))
        except Exception as exc:
            raise RuntimeError(f"job {i} {dict(job)!r} failed: {type(exc).__name__}: {exc}") from exc
    return results


def describe_algorithms(import_module: ImportModule = importlib.import_module) -> dict[str, Any]:
    """Import every registered optimiser and read its constructor defaults."""
    described = {}
    for key, algorithm in MEALPY_ALGORITHMS.items():
        entry: dict[str, Any] = {"path": algorithm.path, "defaults": None, "error": None}
        try:
            cls = getattr(import_module(algorithm.module), algorithm.class_name)
            entry["path"] = f"{cls.__module__}.{cls.__qualname__}"
            entry["defaults"] = _plain(
                {
                    name: p.default
                    for name, p in inspect.signature(cls.__init__).parameters.items()
                    if p.default is not inspect.Parameter.empty
                }
            )
        except Exception as exc:
            entry["error"] = f"{type(exc).__name__}: {exc}"
        described[key] = entry
    return described


def write_json_atomic(path: str | os.PathLike, data: Any) -> None:
    """Write ``data`` as JSON to ``path`` through a temporary file and ``os.replace``."""
    write_json(path, data, indent=None)


def main(
    argv: Sequence[str] | None = None,
    *,
    import_module: ImportModule = importlib.import_module,
    get_benchmark: Callable[[str, int | None], Any] = _default_get_benchmark,
) -> int:
    """Command-line entry point; returns the exit status (0 on success, 1 on failure)."""
    parser = argparse.ArgumentParser(
        prog="python -m reproduction._mealpy_runner", description="Run mealpy jobs from a JSON file."
    )
    parser.add_argument("--describe", metavar="OUT", help="write the registered optimisers' defaults")
    parser.add_argument("jobs", nargs="?", help="JSON list of jobs")
    parser.add_argument("results", nargs="?", help="where the JSON list of results goes")
    args = parser.parse_args(argv)
    if args.describe:
        write_json_atomic(args.describe, describe_algorithms(import_module))
        return 0
    if not (args.jobs and args.results):
        parser.error("give JOBS and RESULTS, or --describe OUT")
    try:
        jobs = json.loads(Path(args.jobs).read_text())
        if not isinstance(jobs, list):
            raise ValueError(f"{args.jobs} must hold a JSON list of jobs")
        results = run_jobs(jobs, import_module=import_module, get_benchmark=get_benchmark)
    except Exception:
        traceback.print_exc()
        return 1
    write_json_atomic(args.results, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
