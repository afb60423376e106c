"""What the process backend costs and gains: speedup, coordination overhead, faults.

:func:`run_timing` measures, on this machine,

* wall time and speedup of ``minimize`` with ``workers`` = 1 (in process),
  2 and 4 (an :class:`~island_aoa.IslandPool` started beforehand) for
  objectives of different costs: a cheap vectorised sphere and busy-loop
  objectives of about 0.1 ms, 1 ms and 10 ms per evaluation (a fixed amount
  of Python work, calibrated once at start: never ``sleep``, which would
  make idle waiting look parallel);
* the coordination overhead per epoch with a near-zero-cost objective, 4
  islands on 2 workers, two ways: the wall-time difference to the
  in-process run divided by the number of epochs, and the bare round trip
  of an epoch of zero iterations;
* start-up of a pool ("forkserver" and "spawn");
* the time from a worker's death (SIGKILL) or a Ctrl-C to the error in the
  caller, and the processes left behind;
* the same budgets on an archipelago of four ``pygmo.mp_island`` islands
  (pygmo's sade), when pygmo can be imported; it is never a dependency.

Each figure is the best of ``repeats`` runs, with the spread (max - min).
:func:`write_report` adds the result to the page data (``docs/performance.json``,
every measurement that still shows on the page) and writes ``docs/performance.md``
from it through ``reproduction/templates/performance.md.j2``, with a speedup plot.  ``COSTS`` is the registry of objective costs; later code adds
its own entries (the path-planning cost, say) with :func:`register_cost`.

Run as a script (from the repository root):


    python -m reproduction.timing                      # the full measurement (a few minutes)
    python -m reproduction.timing --out docs/performance.md
    python -m reproduction.timing --out docs/performance.md --costs "path (paper7)"
    # add a measurement of one cost to the page
    python -m reproduction.timing --out docs/performance.md --render
    # rewrite the page from its data, no measuring
    python -m reproduction.timing --quick              # tiny budgets, one repeat (a test, not a measurement)

    The logic is reproduction/timing.py.  With --out, the measurement is added to
    the page data (--json, default <stem>.json beside the page) and the page and
    its speedup plot (<stem>-speedup.png) are written from that data, each file
    atomically: every figure on the page comes from the data file.  pygmo's
    mp_island is timed beside ours when pygmo can be imported (it is never a
    dependency of the package).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import math
import os
import platform
import shlex
import signal
import statistics
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from island_aoa.atomic import write_bytes
from island_aoa.backends import IslandPool, WorkerDied
from island_aoa.optimize import minimize
from island_aoa.problem import Problem
from reproduction.pages import keep_marked_blocks, load_average, verdict_cell
from reproduction.stats import target_verdict

__all__ = [
    "COSTS",
    "TARGETS",
    "BusySphere",
    "Cost",
    "add_measurement",
    "calibrate",
    "read_page_data",
    "register_cost",
    "render_page",
    "run_timing",
    "write_report",
]

#: the targets the figures are checked against
TARGETS = {
    "speedup_2_workers_1ms": 1.85,  # at least
    "overhead_per_epoch_s": 2e-3,  # at most
    "death_to_error_s": 2.0,  # below
    "processes_left": 0,
}

DIM = 30
POP_SIZE = 40
ISLANDS = 4
WORKERS = (1, 2, 4)


# ---- objectives of a known cost ----------------------------------------------------


def spin(loops: int) -> float:
    """A fixed amount of pure-Python work (no numpy, no sleep)."""
    acc = 0.0
    for i in range(loops):
        acc += i * 1e-12
    return acc


def calibrate(repeats: int = 9, loops: int = 100_000) -> float:
    """Loops of :func:`spin` per second on this machine.

    The fastest of ``repeats`` short runs, so that a moment of load from
    other processes does not count as this machine's speed.
    """
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        spin(loops)
        best = min(best, time.perf_counter() - start)
    return loops / best


class BusySphere:
    """The sphere function plus ``loops`` of :func:`spin` per point: a known cost per evaluation.

    A module-level class, so it pickles by reference for any worker and for pygmo.
    """

    def __init__(self, loops: int):
        self.loops = int(loops)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        f = (X**2).sum(axis=1)
        for _ in range(X.shape[0]):
            spin(self.loops)
        return f


def _sphere_rows(X: np.ndarray) -> np.ndarray:
    return (X**2).sum(axis=1)


def sphere_problem(dim: int = DIM) -> Problem:
    """F1 (sphere) from ``island_aoa.benchmarks`` where that module exists, else a local one."""
    if importlib.util.find_spec("island_aoa.benchmarks") is not None:
        from island_aoa import benchmarks

        return benchmarks.get_benchmark("F1", dim=dim)
    return Problem(_sphere_rows, (np.full(dim, -100.0), np.full(dim, 100.0)), name="sphere", f_min=0.0)


def busy_problem(seconds: float, loops_per_second: float, dim: int = DIM) -> Problem:
    loops = max(1, round(seconds * loops_per_second))
    return Problem(
        BusySphere(loops), (np.full(dim, -100.0), np.full(dim, 100.0)), name=f"busy {seconds * 1e3:g} ms"
    )


@dataclass(frozen=True)
class Cost:
    """One objective cost of the timing table.

    ``make(loops_per_second)`` builds the problem; ``maxiter`` and
    ``quick_maxiter`` are the budgets of a full and a ``--quick`` run.
    ``nominal`` is the intended seconds per evaluation (None: whatever the
    objective costs; the measured cost is reported either way).
    """

    name: str
    make: Callable[[float], Problem]
    maxiter: int
    quick_maxiter: int
    nominal: float | None = None


#: the objective costs timed, by name; extend it with :func:`register_cost`
COSTS: dict[str, Cost] = {}


def register_cost(cost: Cost) -> Cost:
    COSTS[cost.name] = cost
    return cost


register_cost(Cost("sphere", lambda rate: sphere_problem(), maxiter=2000, quick_maxiter=100))


def path_planning_problem(scene: str = "paper7") -> Problem:
    """The path-planning cost of a built-in scene (3 waypoints, 100 samples)."""
    from island_aoa.pathplanning import SCENES, path_problem

    return path_problem(SCENES[scene])


register_cost(
    Cost("0.1 ms", lambda rate: busy_problem(1e-4, rate), maxiter=200, quick_maxiter=20, nominal=1e-4)
)
register_cost(Cost("1 ms", lambda rate: busy_problem(1e-3, rate), maxiter=60, quick_maxiter=10, nominal=1e-3))
register_cost(Cost("10 ms", lambda rate: busy_problem(1e-2, rate), maxiter=20, quick_maxiter=2, nominal=1e-2))
register_cost(Cost("path (paper7)", lambda rate: path_planning_problem(), maxiter=500, quick_maxiter=20))


def cost_per_evaluation(problem: Problem, repeats: int = 3) -> float:
    """Seconds per evaluation of ``problem``, timed in this process on a population's worth of points."""
    X = np.random.default_rng(0).uniform(problem.lower, problem.upper, size=(POP_SIZE, problem.dim))
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        problem.evaluate(X)
        best = min(best, time.perf_counter() - start)
    return best / POP_SIZE


# ---- measurements ------------------------------------------------------------------


@dataclass
class Timing:
    """Best of several wall times, and their spread."""

    times: list[float]

    @property
    def best(self) -> float:
        return min(self.times)

    @property
    def spread(self) -> float:
        return max(self.times) - min(self.times)

    def as_dict(self) -> dict:
        return {"best": self.best, "spread": self.spread, "times": list(self.times)}


def _timed(fn: Callable[[], Any], repeats: int) -> tuple[Timing, Any]:
    times, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - start)
    return Timing(times), out


def _same(a, b) -> bool:
    return (
        np.array_equal(a.x, b.x)
        and a.fun == b.fun
        and a.nfev == b.nfev
        and a.nit == b.nit
        and np.array_equal(a.history, b.history)
    )


def time_costs(
    costs: Sequence[Cost],
    rate: float,
    pools: dict[int, IslandPool],
    repeats: int,
    quick: bool,
    migration_interval: int = 10,
) -> list[dict]:
    """Wall time of ``minimize`` for each cost and worker count; repeats interleave the worker counts.

    Interleaving (1, 2, 4, 1, 2, 4, ...) spreads any load from other
    processes over every worker count instead of on one of them.
    """
    rows = []
    for cost in costs:
        problem = cost.make(rate)
        maxiter = cost.quick_maxiter if quick else cost.maxiter
        kw = dict(
            pop_size=POP_SIZE, islands=ISLANDS, maxiter=maxiter, migration_interval=migration_interval, seed=0
        )
        times: dict[int, list[float]] = {w: [] for w in WORKERS}
        results = {}
        for _ in range(repeats):
            for w in WORKERS:
                backend = 1 if w == 1 else pools[w]
                start = time.perf_counter()
                results[w] = minimize(problem, workers=backend, **kw)
                times[w].append(time.perf_counter() - start)
        row = {
            "name": cost.name,
            "nominal": cost.nominal,
            "per_eval": cost_per_evaluation(problem),
            "maxiter": maxiter,
            "nfev": POP_SIZE * (maxiter + 1),
            "identical": all(_same(results[1], results[w]) for w in WORKERS),
            "workers": {w: Timing(times[w]).as_dict() for w in WORKERS},
        }
        base = row["workers"][1]["best"]
        for w in WORKERS:
            row["workers"][w]["speedup"] = base / row["workers"][w]["best"]
        rows.append(row)
    return rows


def time_overhead(pool: IslandPool, repeats: int, quick: bool) -> dict:
    """Coordination cost per epoch, 4 islands on ``pool`` (2 workers), near-zero-cost objective."""
    problem = Problem(_sphere_rows, (np.full(4, -5.0), np.full(4, 5.0)), name="sphere 4D")
    maxiter = 100 if quick else 1000
    kw = dict(pop_size=16, islands=ISLANDS, maxiter=maxiter, migration_interval=1, seed=0)
    serial, _ = _timed(lambda: minimize(problem, workers=1, **kw), repeats)
    processes, _ = _timed(lambda: minimize(problem, workers=pool, **kw), repeats)
    diffs = [p - s for p, s in zip(processes.times, serial.times, strict=True)]
    # the bare protocol: an epoch of zero iterations, no immigrants
    from island_aoa.backends import RunSpec
    from island_aoa.methods import METHODS

    seeds = tuple(np.random.SeedSequence(0).spawn(ISLANDS))
    pool.start(RunSpec(problem, METHODS["apaoa"].strategy, seeds, 4, maxiter, 1))
    n = 200 if quick else 2000
    round_trip, _ = _timed(lambda: [pool.advance(0, {}) for _ in range(n)], repeats)
    return {
        "epochs": maxiter,
        "workers": pool.size,
        "serial": serial.as_dict(),
        "processes": processes.as_dict(),
        "per_epoch": {
            "best": min(diffs) / maxiter,
            "spread": (max(diffs) - min(diffs)) / maxiter,
            "times": [d / maxiter for d in diffs],
        },
        "round_trip": {
            "best": round_trip.best / n,
            "spread": round_trip.spread / n,
            "times": [t / n for t in round_trip.times],
        },
    }


def _spin_entry(loops: int) -> None:
    spin(loops)


def time_ceiling(rate: float, repeats: int, seconds: float = 0.5) -> dict:
    """What this machine gives right now: 2 plain processes doing fixed work, against 1 doing it twice.

    On a shared machine this is the ceiling any 2-worker speedup can reach
    at the moment of measuring (2.0 on idle cores).
    """
    import multiprocess

    ctx = multiprocess.get_context(
        "forkserver" if "forkserver" in multiprocess.get_all_start_methods() else "spawn"
    )
    loops = max(1, round(seconds * rate))
    serial, parallel = [], []
    for _ in range(repeats):
        start = time.perf_counter()
        spin(loops)
        spin(loops)
        serial.append(time.perf_counter() - start)
        procs = [ctx.Process(target=_spin_entry, args=(loops,)) for _ in range(2)]
        start = time.perf_counter()
        for p in procs:
            p.start()
        for p in procs:
            p.join(60 * seconds + 30)
        parallel.append(time.perf_counter() - start)
        for p in procs:
            if p.is_alive():
                p.kill()
                p.join(5)
    return {
        "seconds": seconds,
        "serial": Timing(serial).as_dict(),
        "parallel": Timing(parallel).as_dict(),
        "speedup": min(serial) / min(parallel),
    }


def time_startup(repeats: int, methods: Sequence[str] = ("forkserver", "spawn")) -> dict:
    """Seconds to start (and report ready) a pool of 2 workers, per start method.

    ``first`` is the first start in this process: for "forkserver" it
    includes starting the fork server (unless something already had).
    """
    out = {}
    for method in methods:
        times = []
        for _ in range(repeats + 1 if method == "forkserver" else repeats):
            start = time.perf_counter()
            with IslandPool(2, start_method=method):
                times.append(time.perf_counter() - start)
        first, later = times[0], (times[1:] if method == "forkserver" else times)
        out[method] = Timing(later).as_dict() | {"first": first}
    return out


# -- leftovers, faults -----------------------------------------------------------------


def leftover_processes() -> list[int]:
    """Descendants of this process, alive or zombie, except multiprocess's resource tracker and fork server.

    Linux only (reads /proc); elsewhere an empty list.
    """
    if not os.path.isdir("/proc"):
        return []
    table = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
                with open(f"/proc/{entry}/cmdline", "rb") as f:
                    cmdline = f.read()
            except OSError:
                continue
            table[int(entry)] = (int(fields[1]), fields[0], cmdline)
    me, found, frontier = os.getpid(), [], [os.getpid()]
    while frontier:
        parent = frontier.pop()
        for pid, (ppid, state, cmdline) in table.items():
            if ppid == parent:
                frontier.append(pid)
                service = b"resource_tracker" in cmdline or b"forkserver" in cmdline
                if not (parent == me and state != "Z" and service):
                    found.append(pid)
    return found


def _settled_leftovers(timeout: float = 2.0) -> list[int]:
    deadline = time.monotonic() + timeout
    while (left := leftover_processes()) and time.monotonic() < deadline:
        time.sleep(0.02)
    return left


def time_faults(rate: float, repeats: int) -> dict:
    """Delay from a worker's SIGKILL, and from a SIGINT to this process, to the error; leftovers."""
    problem = busy_problem(1e-3, rate, dim=4)
    kw = dict(pop_size=16, islands=ISLANDS, maxiter=100_000, migration_interval=5, seed=0)
    death, left = [], []
    for _ in range(repeats):
        with IslandPool(2) as pool:
            killed: list[float] = []
            victim = pool.pids[1]

            def kill(killed: list[float] = killed, victim: int = victim) -> None:
                time.sleep(0.3)
                killed.append(time.perf_counter())
                os.kill(victim, signal.SIGKILL)

            thread = threading.Thread(target=kill)
            thread.start()
            try:
                minimize(problem, workers=pool, **kw)
            except WorkerDied:
                death.append(time.perf_counter() - killed[0])
            finally:
                thread.join()
        left.append(len(_settled_leftovers()))
    out = {"death_to_error": Timing(death).as_dict(), "processes_left_after_death": max(left)}
    if (
        threading.current_thread() is threading.main_thread()
        and signal.getsignal(signal.SIGINT) is signal.default_int_handler
    ):
        stop, left = [], []
        kw["maxiter"] = 2000  # bounded even if the interrupt went astray
        for _ in range(repeats):
            with IslandPool(2) as pool:
                sent: list[float] = []

                def interrupt(sent: list[float] = sent) -> None:
                    time.sleep(0.3)
                    sent.append(time.perf_counter())
                    os.kill(os.getpid(), signal.SIGINT)

                thread = threading.Thread(target=interrupt)
                thread.start()
                try:
                    minimize(problem, workers=pool, **kw)
                except KeyboardInterrupt:
                    stop.append(time.perf_counter() - sent[0])
                finally:
                    thread.join()
            left.append(len(_settled_leftovers()))
        if stop:
            out["interrupt_to_stop"] = Timing(stop).as_dict()
            out["processes_left_after_interrupt"] = max(left)
    return out


# -- pygmo, for comparison --------------------------------------------------------------


class PygmoBusySphere:
    """A pygmo problem: the same cost as :class:`BusySphere` (``loops=0``: the plain sphere)."""

    def __init__(self, dim: int = DIM, loops: int = 0):
        self.dim, self.loops = dim, int(loops)

    def fitness(self, x):
        if self.loops:
            spin(self.loops)
        return [float(np.dot(x, x))]

    def get_bounds(self):
        return [-100.0] * self.dim, [100.0] * self.dim

    def get_name(self):
        return f"busy sphere ({self.loops} loops)"


def pygmo_available() -> bool:
    return importlib.util.find_spec("pygmo") is not None


def _pygmo_pool(pg, size: int) -> None:
    """A fresh mp_island pool of ``size`` processes, warmed up so that timings exclude its start."""
    pg.mp_island.shutdown_pool()
    pg.mp_island.init_pool(size)
    for _ in range(2):
        _archipelago_seconds(pg, PygmoBusySphere(2, 0), 1, 2)


def _archipelago_seconds(pg, udp, gen: int, rounds: int, seed: int = 0, construction: bool = True) -> float:
    """Wall time of an archipelago run; ``construction`` includes building it (which evaluates the
    initial populations, in this process), as ``minimize``'s time includes its initial evaluations."""
    start = time.perf_counter()
    algo = pg.algorithm(pg.sade(gen=gen, seed=seed))
    archi = pg.archipelago(
        n=ISLANDS,
        t=pg.ring(),
        algo=algo,
        prob=pg.problem(udp),
        pop_size=POP_SIZE // ISLANDS,
        udi=pg.mp_island(),
        seed=seed,
    )
    if not construction:
        start = time.perf_counter()
    archi.evolve(rounds)
    archi.wait_check()
    return time.perf_counter() - start


def time_pygmo(
    costs: Sequence[Cost],
    rate: float,
    repeats: int,
    quick: bool,
    migration_interval: int = 10,
    workers: Sequence[int] = WORKERS,
    overhead: bool = True,
) -> dict:
    """The same budgets on 4 ``pygmo.mp_island`` islands (sade), for each mp_island pool size.

    Each pool is started and warmed up before it is timed.  ``overhead``:
    also the per-round overhead, on a pool of 2 (or the largest below 2).
    """
    import pygmo as pg  # imported only here: never a dependency

    out: dict[str, Any] = {"version": pg.__version__, "rows": [], "overhead": None}
    try:
        for cost in costs:
            maxiter = cost.quick_maxiter if quick else cost.maxiter
            loops = 0 if cost.nominal is None else max(1, round(cost.nominal * rate))
            gen = min(migration_interval, maxiter)
            rounds = max(1, maxiter // gen)
            row = {
                "name": cost.name,
                "generations": gen * rounds,
                "nfev": POP_SIZE * (gen * rounds + 1),
                "workers": {},
            }
            for w in workers:
                _pygmo_pool(pg, w)
                row["workers"][w] = Timing(
                    [
                        _archipelago_seconds(pg, PygmoBusySphere(DIM, loops), gen, rounds)
                        for _ in range(repeats)
                    ]
                ).as_dict()
            for w in workers:
                row["workers"][w]["speedup"] = (
                    row["workers"][min(workers)]["best"] / row["workers"][w]["best"]
                )
            out["rows"].append(row)
        if overhead:
            pool = max((w for w in workers if w <= 2), default=min(workers))
            _pygmo_pool(pg, pool)
            out["overhead"] = _pygmo_overhead(pg, repeats, quick) | {"pool": pool}
    finally:
        pg.mp_island.shutdown_pool()
    return out


def _pygmo_overhead(pg, repeats: int, quick: bool) -> dict:
    """Per migration round: 1 generation per round, near-zero cost; archipelago minus in-process evolutions."""
    rounds = 20 if quick else 200
    udp = PygmoBusySphere(4, 0)
    archi = [_archipelago_seconds(pg, udp, 1, rounds, construction=False) for _ in range(repeats)]
    algo = pg.algorithm(pg.sade(gen=1, seed=0))
    pops = [pg.population(pg.problem(udp), POP_SIZE // ISLANDS, seed=i) for i in range(ISLANDS)]

    def in_process() -> None:
        for _ in range(rounds):
            for i in range(ISLANDS):
                pops[i] = algo.evolve(pops[i])

    local, _ = _timed(in_process, repeats)
    diffs = [a - s for a, s in zip(archi, local.times, strict=True)]
    return {
        "rounds": rounds,
        "per_round": {"best": min(diffs) / rounds, "spread": (max(diffs) - min(diffs)) / rounds},
    }


# ---- the whole run ------------------------------------------------------------------


def versions() -> dict:
    import dill
    import multiprocess

    out = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "multiprocess": multiprocess.__version__,
        "dill": dill.__version__,
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        "processor": _cpu_model(),
        "niceness": os.nice(0) if hasattr(os, "nice") else None,
    }
    return out


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def run_timing(
    quick: bool = False,
    repeats: int | None = None,
    pygmo: bool | None = None,
    costs: Sequence[str] | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict:
    """Measure everything in the module docstring; returns a plain dict (see :func:`write_report`).

    ``quick``: tiny budgets and one repeat (a test of the machinery, not a
    measurement).  ``pygmo``: None runs the pygmo comparison when pygmo can
    be imported.  ``costs``: names from ``COSTS`` (default all).
    """
    say = progress or (lambda message: None)
    repeats = (1 if quick else 3) if repeats is None else repeats
    selected = [COSTS[name] for name in (costs or list(COSTS))]
    started = time.perf_counter()
    result: dict[str, Any] = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "quick": quick,
        "repeats": repeats,
        "versions": versions(),
        "load_before": load_average(),
    }
    say("calibrating the busy loop")
    rate = calibrate()
    result["loops_per_second"] = rate
    say("pool start-up")
    # first, so that the fork server is started by a pool, with the package preloaded;
    # spawn costs seconds per start on a loaded machine: only the full run measures it
    result["startup"] = time_startup(repeats, ("forkserver",) if quick else ("forkserver", "spawn"))
    say("what two plain processes gain on this machine now")
    result["ceiling"] = time_ceiling(rate, repeats, seconds=0.05 if quick else 0.5)
    use_pygmo = pygmo_available() if pygmo is None else pygmo
    if use_pygmo and not pygmo_available():
        raise RuntimeError(
            "the pygmo comparison was asked for, but pygmo cannot be imported (pip install pygmo)"
        )
    result["costs"], pygmo_rows = [], []
    pools = {w: IslandPool(w) for w in WORKERS if w > 1}
    try:
        for pool in pools.values():
            pool.__enter__()
        for cost in selected:
            # each cost timed for ours, then for pygmo: close in time, so the same load hits both
            say(f"objective cost {cost.name}")
            result["costs"] += time_costs([cost], rate, pools, repeats, quick)
            if use_pygmo:
                say(f"objective cost {cost.name}, pygmo mp_island archipelago")
                pygmo_rows += time_pygmo([cost], rate, repeats, quick, overhead=False)["rows"]
        say("coordination overhead")
        result["overhead"] = time_overhead(pools[2], repeats, quick)
    finally:
        for pool in pools.values():
            pool.close()
    say("faults")
    result["faults"] = time_faults(rate, repeats)
    if use_pygmo:
        say("pygmo's overhead per migration round")
        result["pygmo"] = time_pygmo([], rate, repeats, quick) | {"rows": pygmo_rows}
    else:
        result["pygmo"] = None
        result["pygmo_note"] = (
            "pygmo is not installed here (`pip install pygmo`)"
            if not pygmo_available()
            else "pygmo was not run (disabled)"
        )
    result["load_after"] = load_average()
    result["seconds"] = time.perf_counter() - started
    return result


# ---- the report ---------------------------------------------------------------------


def _ms(seconds: float) -> str:
    """A duration in µs, ms or s, three significant digits."""
    if abs(seconds) < 1e-3:
        return f"{seconds * 1e6:.3g} µs"
    return f"{seconds * 1e3:.3g} ms" if abs(seconds) < 1 else f"{seconds:.3g} s"


def _fmt_time(t: dict) -> str:
    return f"{_ms(t['best'])} ± {_ms(t['spread'])}"


def _row_for(result: dict, name: str) -> dict | None:
    return next((r for r in result.get("costs", []) if r["name"] == name), None)


def check_targets(result: dict) -> list[tuple[str, str, str, str]]:
    """(what, target, measured, reading) for each target; the reading is
    :func:`reproduction.stats.target_verdict`'s: ``"met"``, ``"not met"`` or ``"not shown on this host"``.

    Each timed figure is read twice, median against median and best against
    best, and is met only when both pass; a speedup also only when neither
    exceeds the ceiling measured in the same run (two plain processes
    against one).
    """
    out = []
    row = _row_for(result, "1 ms")
    if row is not None:
        w1, w2 = row["workers"][1], row["workers"][2]
        best = w1["best"] / w2["best"]
        median = statistics.median(w1["times"]) / statistics.median(w2["times"])
        ceiling = result["ceiling"]["speedup"]
        bound = TARGETS["speedup_2_workers_1ms"]
        out.append(
            (
                "speedup, 2 workers over 1, ~1 ms per evaluation",
                f"≥ {bound}×",
                f"median/median {median:.2f}×, best/best {best:.2f}× (ceiling {ceiling:.2f}×)",
                target_verdict(median, best, bound, ">=", ceiling=ceiling),
            )
        )
    per_epoch = result["overhead"]["per_epoch"]
    o, o_median = per_epoch["best"], statistics.median(per_epoch["times"])
    rt = result["overhead"]["round_trip"]["best"]
    out.append(
        (
            "coordination overhead per epoch, 4 islands on 2 workers",
            f"≤ {_ms(TARGETS['overhead_per_epoch_s'])}",
            f"median {_ms(o_median)}, best {_ms(o)} (bare round trip {_ms(rt)})",
            target_verdict(o_median, o, TARGETS["overhead_per_epoch_s"], "<="),
        )
    )
    times = result["faults"]["death_to_error"]["times"]
    d, worst, d_median = min(times), max(times), statistics.median(times)
    out.append(
        (
            "worker death (SIGKILL) to error in the caller",
            f"< {TARGETS['death_to_error_s']:g} s",
            f"median {_ms(d_median)}, best {_ms(d)}, worst {_ms(worst)}",
            # every repeat below the bound: the median and the worst both pass
            target_verdict(d_median, worst, TARGETS["death_to_error_s"], "<"),
        )
    )
    left = result["faults"]["processes_left_after_death"] + result["faults"].get(
        "processes_left_after_interrupt", 0
    )
    out.append(
        (
            "processes left behind after a death / Ctrl-C",
            "0",
            str(left),
            "met" if left == TARGETS["processes_left"] else "not met",
        )
    )
    return out


def _worker_cells(w: dict) -> list[str]:
    """The times with 1, 2 and 4 workers (or pool processes), then the speedups of 2 and 4."""
    return [
        _fmt_time(w[1]),
        _fmt_time(w[2]),
        _fmt_time(w[4]),
        f"{w[2]['speedup']:.2f}×",
        f"{w[4]['speedup']:.2f}×",
    ]


def _cost_rows(result: dict) -> list[list[str]]:
    return [
        [r["name"], _ms(r["per_eval"]), str(r["maxiter"]), str(r["nfev"]), *_worker_cells(r["workers"])]
        for r in result["costs"]
    ]


def _break_even(result: dict) -> dict | None:
    """The cheapest objective (by measured cost) at which 2 workers beat 1, and the dearest at which they lose."""
    rows = sorted(result["costs"], key=lambda r: r["per_eval"])
    wins = [r for r in rows if r["workers"][2]["speedup"] > 1]
    losses = [r for r in rows if r["workers"][2]["speedup"] <= 1]
    if not rows:
        return None
    return {
        "first_win": wins[0]["name"] if wins else None,
        "first_win_cost": _ms(wins[0]["per_eval"]) if wins else None,
        "last_loss": losses[-1]["name"] if losses else None,
        "last_loss_cost": _ms(losses[-1]["per_eval"]) if losses else None,
    }


def _measurement_context(result: dict) -> dict:
    v = result["versions"]
    return {
        "m": result,
        "v": v,
        "niceness": v.get("niceness") or 0,
        "ceiling": f"{result['ceiling']['speedup']:.2f}",
        "ceiling_work": _ms(result["ceiling"]["seconds"]),
        "cost_rows": _cost_rows(result),
        "identical": all(r["identical"] for r in result["costs"]),
        "break_even": _break_even(result),
        "above_ceiling": [
            f"{r['name']} ({r['workers'][2]['speedup']:.2f}×)"
            for r in result["costs"]
            if r["workers"][2]["speedup"] > result["ceiling"]["speedup"]
        ],
    }


def page_context(data: dict, plot_name: str | None = None) -> dict:
    """What the template of ``performance.md`` shows: the latest measurement in full, and the
    cost rows that only an earlier measurement (with ``--costs``) timed, each with its own header."""
    measurements = data["measurements"]
    latest = measurements[-1]
    seen = {r["name"] for r in latest["costs"]}
    earlier = []
    for m in reversed(measurements[:-1]):
        own = [r for r in m["costs"] if r["name"] not in seen]
        if own:
            seen |= {r["name"] for r in own}
            earlier.append(_measurement_context({**m, "costs": own}))
    o = latest["overhead"]
    faults = latest["faults"]
    return {
        "latest": _measurement_context(latest),
        "targets": [
            [what, target, measured, verdict_cell(reading)]
            for what, target, measured, reading in check_targets(latest)
        ],
        "overhead": {
            "epochs": o["epochs"],
            "workers": o["workers"],
            "per_epoch": _fmt_time(o["per_epoch"]),
            "round_trip": _fmt_time(o["round_trip"]),
            "serial": _fmt_time(o["serial"]),
            "processes": _fmt_time(o["processes"]),
        },
        "startup": [
            [method, f"{_fmt_time(t)} (runs: {', '.join(_ms(x) for x in t['times'])})"]
            for method, t in latest["startup"].items()
        ],
        "startup_first": _ms(latest["startup"]["forkserver"]["first"])
        if "forkserver" in latest["startup"]
        else None,
        "faults": {
            "death": _fmt_time(faults["death_to_error"]),
            "death_left": faults["processes_left_after_death"],
            "interrupt": _fmt_time(faults["interrupt_to_stop"]) if "interrupt_to_stop" in faults else None,
            "interrupt_left": faults.get("processes_left_after_interrupt"),
        },
        "pygmo": _pygmo_context(latest),
        "earlier": earlier,
        "sections": data.get("sections", []),
        "plot_name": plot_name,
        "constants": {
            "pop_size": POP_SIZE,
            "islands": ISLANDS,
            "dim": DIM,
            "per_island": POP_SIZE // ISLANDS,
        },
    }


def _pygmo_context(result: dict) -> dict | None:
    p = result.get("pygmo")
    if not p:
        return None
    rows = []
    for r in p["rows"]:
        ours = _row_for(result, r["name"])
        rows.append(
            [
                r["name"],
                str(r["generations"]),
                *_worker_cells(r["workers"]),
                _fmt_time(ours["workers"][2]) if ours else "-",
            ]
        )
    po = p["overhead"]
    return {
        "version": p["version"],
        "rows": rows,
        "rounds": po["rounds"],
        "pool": po["pool"],
        "per_round": _fmt_time(po["per_round"]),
    }


def render_page(data: dict, plot_name: str | None = None) -> str:
    """``performance.md`` from the page data (:func:`add_measurement`), through ``templates/performance.md.j2``."""
    from reproduction.report import render_template

    return render_template("performance.md.j2", **page_context(data, plot_name))


#: the version of ``performance.json``'s layout
PAGE_FORMAT = 1


def read_page_data(path: str | os.PathLike) -> dict:
    """The measurements behind ``performance.md``, checked; a missing file gives an empty list.

    Raises
    ------
    ValueError
        Naming the file, if it is not a page-data file of this format.
    """
    import json

    path = Path(path)
    if not path.exists():
        return {"format": PAGE_FORMAT, "measurements": []}
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: not readable JSON ({exc})") from exc
    if (
        not isinstance(data, dict)
        or data.get("format") != PAGE_FORMAT
        or not isinstance(data.get("measurements"), list)
    ):
        raise ValueError(
            f"{path}: not a performance page-data file (format {PAGE_FORMAT} with 'measurements')"
        )
    for i, m in enumerate(data["measurements"]):
        if not isinstance(m, dict) or not isinstance(m.get("costs"), list):
            raise ValueError(f"{path}: measurement {i} has no 'costs' list")
        try:
            _int_workers(m)
        except (AttributeError, KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"{path}: measurement {i} has malformed worker rows ({exc})") from exc
    return data


def _int_workers(m: dict) -> dict:
    """A measurement with its worker counts as int keys again (JSON keeps only strings)."""
    rows = list(m.get("costs", [])) + list((m.get("pygmo") or {}).get("rows", []))
    for r in rows:
        r["workers"] = {int(k): v for k, v in r["workers"].items()}
    return m


def add_measurement(data: dict, result: dict) -> dict:
    """``data`` with ``result`` as the latest measurement; earlier ones whose every cost row it re-times are
    dropped (they no longer show on the page)."""
    names = {r["name"] for r in result["costs"]}
    kept = [m for m in data["measurements"] if not {r["name"] for r in m["costs"]} <= names]
    return {**data, "format": PAGE_FORMAT, "measurements": [*kept, _int_workers(_jsonable(result))]}


def plot_speedup(result: dict, path: Path) -> None:
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=120)
    rows = result["costs"]
    x = [r["per_eval"] for r in rows]
    for w, style in ((2, "o-"), (4, "s-")):
        ax.plot(x, [r["workers"][w]["speedup"] for r in rows], style, label=f"island_aoa, workers={w}")
    if result.get("pygmo"):
        # against the same baseline as ours (island_aoa in process), not pygmo's own pool of 1
        by_name = {r["name"]: r for r in result["pygmo"]["rows"]}
        shared = [r for r in rows if r["name"] in by_name]
        for w, style in ((2, "o--"), (4, "s--")):
            ax.plot(
                [r["per_eval"] for r in shared],
                [r["workers"][1]["best"] / by_name[r["name"]]["workers"][w]["best"] for r in shared],
                style,
                alpha=0.7,
                label=f"pygmo mp_island (sade), pool {w}",
            )
    cores = result["versions"]["cpu_count"]
    ax.axhline(cores, color="k", lw=1, ls=":", label=f"ideal ({cores} cores)")
    ax.axhline(1, color="grey", lw=0.8)
    ax.set_xscale("log")
    ax.set_xlabel("objective cost per evaluation (s)")
    ax.set_ylabel("speedup over island_aoa, workers=1 (in process)")
    ax.set_title(f"APAOA, {POP_SIZE} individuals on {ISLANDS} islands, {DIM}D")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    write_bytes(path, buf.getvalue())


def write_report(result: dict | None, out: str | os.PathLike, data_path: str | os.PathLike | None = None):
    """Add ``result`` to the page data and write the page, its plot and its data, each atomically.

    ``out`` is the markdown page; the plot goes beside it (``<stem>-speedup.png``) and the data to
    ``data_path`` (default ``<stem>.json`` beside it).  ``result`` None only re-renders the page
    from the data.  Returns the paths of the page, the plot and the data.
    """
    import json

    out = Path(out)
    data_path = Path(data_path) if data_path is not None else out.with_suffix(".json")
    data = read_page_data(data_path)
    if result is not None:
        data = add_measurement(data, result)
    if not data["measurements"]:
        raise ValueError(f"{data_path}: no measurement to render; run the timing first")
    png = out.with_name(f"{out.stem}-speedup.png")
    plot_speedup(data["measurements"][-1], png)
    page = render_page(data, png.name)
    if out.exists():  # blocks that other scripts write into the page stay
        page = keep_marked_blocks(page, out.read_text(encoding="utf-8"))
    write_bytes(out, page.encode())
    if result is not None:
        write_bytes(data_path, (json.dumps(data, indent=1) + "\n").encode())
    return out, png, data_path


def summary(result: dict) -> str:
    """A few lines for the terminal."""
    lines = [f"two plain processes: {result['ceiling']['speedup']:.2f}x over one (the machine's ceiling now)"]
    for r in result["costs"]:
        w = r["workers"]
        lines.append(
            f"{r['name']:>8}: {_ms(r['per_eval'])}/eval, w=1 {_ms(w[1]['best'])}, "
            f"w=2 {_ms(w[2]['best'])} ({w[2]['speedup']:.2f}x), w=4 {_ms(w[4]['best'])} "
            f"({w[4]['speedup']:.2f}x)"
        )
    for what, target, measured, reading in check_targets(result):
        lines.append(f"{reading}: {what}: {measured} (target {target})")
    return "\n".join(lines)


def _jsonable(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if dataclasses.is_dataclass(obj):
        return _jsonable(dataclasses.asdict(obj))
    return obj


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--quick", action="store_true", help="tiny budgets and one repeat")
    parser.add_argument("--out", help="markdown report to write (the plot goes beside it)")
    parser.add_argument("--json", help="the page data (default: <stem>.json beside --out)")
    parser.add_argument("--render", action="store_true", help="rewrite --out from its data; measure nothing")
    parser.add_argument("--repeats", type=int, help="runs per figure (default 3, 1 with --quick)")
    parser.add_argument(
        "--costs", nargs="+", choices=sorted(COSTS), help="objective costs to time (default all)"
    )
    pygmo = parser.add_mutually_exclusive_group()
    pygmo.add_argument(
        "--pygmo", dest="pygmo", action="store_true", default=None, help="require the pygmo comparison"
    )
    pygmo.add_argument("--no-pygmo", dest="pygmo", action="store_false", help="skip the pygmo comparison")
    args = parser.parse_args(argv)
    if args.repeats is not None and args.repeats < 1:
        parser.error("--repeats must be at least 1")
    if (args.render or args.json) and not args.out:
        parser.error("--render and --json need --out (the page)")
    result = None  # --render: the page from its data alone
    if not args.render:
        result = run_timing(
            quick=args.quick,
            repeats=args.repeats,
            pygmo=args.pygmo,
            costs=args.costs,
            progress=lambda message: print(f"... {message}", file=sys.stderr, flush=True),
        )
        result["command"] = " ".join(
            ["python -m reproduction.timing", *map(shlex.quote, argv or sys.argv[1:])]
        )
        print(summary(result))
    if args.out:
        try:
            md, png, data = write_report(result, args.out, args.json)
        except ValueError as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        print(f"wrote {md} and {png} from {data}" if result is None else f"wrote {md}, {png} and {data}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
