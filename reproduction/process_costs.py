"""What the process backend's design choices cost: the reply encoding, the exception rebuild, the cold start.

* **Reply encoding.**  A worker's reports are pickled (what the backend does)
  or could be packed as raw float64 buffers (:func:`raw_encode`, the codec
  the backend used to have).  Both are timed encode + decode, and put
  beside the measured round trip of an empty epoch of a running pool.
* **Exception rebuild.**  An exception class that travelled to the workers
  by value (defined in ``__main__`` or in a function) comes back as a copy;
  the backend maps it back to the caller's class.  Measured: whether
  ``except`` catches it with and without the mapping, and what the mapping
  costs on the error path (it costs nothing per epoch).
* **Cold start.**  The first ``minimize(workers=2)`` in a fresh interpreter
  against the first ``minimize(workers=1)``, each in its own fresh
  interpreter, alternating, median of the repeats.

Run as a script (from the repository root):


    python -m reproduction.process_costs                 # writes docs/process-costs.json and a block of docs/processes.md
    python -m reproduction.process_costs --quick --out-dir /tmp/costs
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import struct
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import dill
import numpy as np

from island_aoa import IslandPool, minimize
from island_aoa.atomic import write_bytes
from island_aoa.backends import RunSpec
from island_aoa.backends.processes import rebuild_exception
from island_aoa.island import IslandReport
from island_aoa.methods import METHODS
from island_aoa.problem import Problem
from reproduction.pages import checkout_env, load_average, microseconds

__all__ = ["COLD_START_TARGET", "cold_start", "exception_rebuild", "page_section", "raw_decode", "raw_encode"]
__all__ += ["reply_encoding", "run_all"]

#: the first minimize(workers=2) may be at most this much slower than in-process, in seconds
COLD_START_TARGET = 0.5
_HEADER = struct.Struct("<4q")


def raw_encode(reports: Sequence[IslandReport]) -> bytes:
    """Reports as one header and raw float64/int64 blocks (the alternative to pickling)."""
    k, d = reports[0].best_x.shape
    floats = np.concatenate(
        [r.best_x.ravel() for r in reports] + [r.best_f for r in reports] + [r.history for r in reports]
    )
    nfev = np.array([r.nfev for r in reports], dtype=np.int64)
    return _HEADER.pack(len(reports), k, d, len(reports[0].history)) + floats.tobytes() + nfev.tobytes()


def raw_decode(data: bytes, ids: Sequence[int]) -> list[IslandReport]:
    """The reports of :func:`raw_encode`, as views of ``data``."""
    n, k, d, t = _HEADER.unpack_from(data)
    count = n * (k * d + k + t)
    floats = np.frombuffer(data, np.float64, count, _HEADER.size)
    nfev = np.frombuffer(data, np.int64, n, _HEADER.size + 8 * count)
    x, f = floats[: n * k * d].reshape(n, k, d), floats[n * k * d : n * (k * d + k)].reshape(n, k)
    h = floats[n * (k * d + k) :].reshape(n, t)
    return [IslandReport(i, x[j], f[j], h[j], int(nfev[j])) for j, i in enumerate(ids)]


def _best_per_call(f, number: int, repeats: int = 5) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(number):
            f()
        best = min(best, (time.perf_counter() - start) / number)
    return best


def _sphere_rows(X: np.ndarray) -> np.ndarray:
    return (X**2).sum(axis=1)


def reply_encoding(
    islands: int = 2, k: int = 1, d: int = 30, iterations: int = 10, epochs: int = 1000
) -> dict:
    """Encode + decode of one worker's reply, pickled and raw, beside a pool's empty-epoch round trip."""
    rng = np.random.default_rng(0)
    reports = [
        IslandReport(i, rng.random((k, d)), rng.random(k), rng.random(iterations), 100)
        for i in range(islands)
    ]
    ids = list(range(islands))
    pickled = _best_per_call(
        lambda: pickle.loads(pickle.dumps(reports, protocol=pickle.HIGHEST_PROTOCOL)), 5000
    )
    raw = _best_per_call(lambda: raw_decode(raw_encode(reports), ids), 5000)
    problem = Problem(_sphere_rows, (np.full(d, -5.0), np.full(d, 5.0)), name="sphere")
    seeds = tuple(np.random.SeedSequence(0).spawn(2 * islands))
    with IslandPool(2) as pool:
        pool.start(RunSpec(problem, METHODS["apaoa"].strategy, seeds, 4, 10, k))
        round_trip = _best_per_call(lambda: pool.advance(0, {}), epochs, repeats=3)
    return {
        "islands_per_worker": islands,
        "k": k,
        "d": d,
        "iterations": iterations,
        "pickle_s": pickled,
        "raw_s": raw,
        "pickle_bytes": len(pickle.dumps(reports, protocol=pickle.HIGHEST_PROTOCOL)),
        "raw_bytes": len(raw_encode(reports)),
        "round_trip_s": round_trip,
        "saving_share_of_round_trip": (pickled - raw) / round_trip,
    }


def exception_rebuild() -> dict:
    """Whether a by-value exception class is caught as the caller's, with and without the mapping."""

    class Boom(Exception):  # defined in a function: dill sends it by value, as from __main__
        pass

    def bad(X):
        raise Boom("from a worker")

    caught_with = False
    with IslandPool(2) as pool:
        try:
            minimize(bad, [(-1, 1)] * 2, vectorized="rows", maxiter=2, workers=pool)
        except Boom:
            caught_with = True
        except Exception:
            pass
    # what the caller would get without the mapping: the copy that unpickling makes
    copy = dill.loads(dill.dumps(Boom("from a worker"), recurse=True))
    info = {
        "type": (Boom.__module__, Boom.__qualname__),
        "message": "from a worker",
        "traceback": "",
        "island": 0,
        "iteration": 1,
        "pid": 0,
        "exception": dill.dumps(Boom("x"), recurse=True),
        "pickle_error": None,
    }
    cost = _best_per_call(lambda: rebuild_exception(info, "island 0", [Boom]), 200)
    return {
        "caught_with_mapping": caught_with,
        "caught_without_mapping": isinstance(copy, Boom),
        "mapping_cost_s": cost,
    }


_COLD = (
    "import time, sys\n"
    "import island_aoa\n"
    "problem = island_aoa.get_benchmark('F9', dim=10)\n"
    "start = time.perf_counter()\n"
    "island_aoa.minimize(problem, maxiter=100, seed=0, workers=int(sys.argv[1]))\n"
    "print(time.perf_counter() - start)\n"
)


def cold_start(repeats: int = 7) -> dict:
    """First ``minimize`` of a fresh interpreter, workers=1 against workers=2 (alternating; medians)."""
    env = checkout_env()
    times: dict[str, list[float]] = {"1": [], "2": []}
    for _ in range(repeats):
        for workers in times:
            out = subprocess.run(
                [sys.executable, "-c", _COLD, workers], capture_output=True, text=True, env=env, check=True
            )
            times[workers].append(float(out.stdout.split()[-1]))
    one, two = float(np.median(times["1"])), float(np.median(times["2"]))
    return {
        "in_process": times["1"],
        "workers_2": times["2"],
        "delta_s": two - one,
        "target_s": COLD_START_TARGET,
        "load_average": load_average(),
    }


def run_all(repeats: int = 7, epochs: int = 1000) -> dict:
    """Every measurement of this module."""
    return {
        "cpus": os.cpu_count(),
        "reply_encoding": reply_encoding(epochs=epochs),
        "exception_rebuild": exception_rebuild(),
        "cold_start": cold_start(repeats),
    }


def page_section(costs: dict) -> str:
    """The figures of docs/processes.md's "Measured choices", from :func:`run_all`'s result."""
    e, x, c = costs["reply_encoding"], costs["exception_rebuild"], costs["cold_start"]
    met = "met" if c["delta_s"] <= c["target_s"] else "not met"
    return "\n".join(
        [
            f"Measured on {costs['cpus']} CPUs, load average {c['load_average'][0]:.1f} at the end.",
            "",
            "| choice | measured | decision |",
            "| --- | --- | --- |",
            f"| reply of a worker ({e['islands_per_worker']} islands, k = {e['k']}, d = {e['d']}, "
            f"T = {e['iterations']}): pickled | encode + decode {microseconds(e['pickle_s'])}, {e['pickle_bytes']} B | "
            "kept: one pickle call |",
            f"| the same as raw float64 buffers | {microseconds(e['raw_s'])}, {e['raw_bytes']} B | dropped: it saves "
            f"{microseconds(e['pickle_s'] - e['raw_s'])}, {e['saving_share_of_round_trip']:.0%} of the "
            f"{microseconds(e['round_trip_s'])} round trip of an empty epoch |",
            f"| exception class mapped back to the caller's | `except` catches it: "
            f"{'yes' if x['caught_with_mapping'] else 'no'} (without the mapping: "
            f"{'yes' if x['caught_without_mapping'] else 'no'}); {microseconds(x['mapping_cost_s'])} per error, "
            "nothing per epoch | kept |",
            f"| first `minimize(workers=2)` of a fresh interpreter against in-process (median of "
            f"{len(c['in_process'])}) | {np.median(c['workers_2']):.2f} s against "
            f"{np.median(c['in_process']):.2f} s: **{c['delta_s']:+.2f} s** | target ≤ +{c['target_s']:g} s: "
            f"{met} |",
        ]
    )


def save(costs: dict, docs: Path) -> list[Path]:
    """Write ``docs/process-costs.json`` and the generated block of ``docs/processes.md``."""
    from reproduction.pages import update_marked

    paths = [docs / "process-costs.json"]
    write_bytes(paths[0], json.dumps(costs, indent=1).encode())
    if update_marked(docs / "processes.md", "process-costs", page_section(costs)):
        paths.append(docs / "processes.md")
    return paths


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--repeats", type=int, default=7, help="fresh interpreters per cold-start figure")
    parser.add_argument("--out-dir", type=Path, default=Path(__file__).resolve().parent.parent / "docs")
    parser.add_argument("--quick", action="store_true", help="2 cold starts each, 100 epochs")
    args = parser.parse_args(argv)
    costs = run_all(repeats=2 if args.quick else args.repeats, epochs=100 if args.quick else 1000)
    print(page_section(costs))
    for path in save(costs, args.out_dir):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
