"""What a full run costs beyond its steps: the loop around ask -> evaluate -> tell, part by part.

A run's **steps** are its iterations' work: the strategy's draws, MOP and
candidates, the evaluation and the tell with the best-ever update (the body
of :func:`~island_aoa.island.advance_stack`), and the initial population's
evaluation.  Everything else is the **loop**: migration (its plan and its
application), the islands' reports, the coordinator (history, evaluation
count, stopping rules, callbacks), and the optimiser's set-up and result.

:func:`measure` runs whole ``minimize`` calls with ``time.perf_counter``
around the run and around the loop's own functions only, so the steps are
the run's total less what those functions took: the sum of *its* steps,
measured in the same run, not a step timed elsewhere.  (``time.thread_time``
would not count waiting for a core, but one call costs 1.4 us on these
machines, a system call, against 0.14 us; the wrappers add about 1,500
calls per run.)
"""

from __future__ import annotations

import contextlib
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from island_aoa import coordinator, get_benchmark, island, migration, optimize, optimizer
from island_aoa.backends import serial

__all__ = ["LOOP_PARTS", "measure"]

#: (label, object, attribute) of every function of the loop that is timed; a part's time excludes the
#: parts it calls (the coordinator's excludes the migration plan), so no second is counted twice
LOOP_PARTS = (
    ("migration plan", migration.MigrationPolicy, "plan"),
    ("applying immigrants", island, "apply_immigrants"),
    ("reports", island, "island_reports"),
    ("coordinator", coordinator.Coordinator, "observe"),
    ("optimiser step", optimizer.IslandOptimizer, "_step"),
    ("set-up", optimizer.IslandOptimizer, "_setup"),
    ("result", optimizer.IslandOptimizer, "result"),
)
#: what runs inside a timed loop part but is a step: its time is taken back out of the part
STEP_PARTS = (("advance", serial.SerialBackend, "advance"), ("start", serial.SerialBackend, "start"))


class _Clock:
    """CPU seconds per part, each part's own time only (the parts it calls are taken out)."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = defaultdict(float)
        self._stack: list[list[Any]] = []  # [label, start, time of the parts called inside]

    def wrap(self, label: str, function: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            frame = [label, time.perf_counter(), 0.0]
            self._stack.append(frame)
            try:
                return function(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - frame[1]
                self._stack.pop()
                self.seconds[label] += elapsed - frame[2]
                if self._stack:
                    self._stack[-1][2] += elapsed

        return timed


@contextlib.contextmanager
def _timed_loop(clock: _Clock) -> Iterator[None]:
    saved = []
    for label, owner, name in (*LOOP_PARTS, *STEP_PARTS):
        original = owner.__dict__[name]
        saved.append((owner, name, original))
        setattr(owner, name, clock.wrap(label, original))
    # the modules that imported apply_immigrants and island_reports by name
    for module in (serial, optimizer):
        for name in ("apply_immigrants", "island_reports"):
            if name in module.__dict__:
                saved.append((module, name, module.__dict__[name]))
                setattr(module, name, getattr(island, name))
    try:
        yield
    finally:
        for owner, name, original in reversed(saved):
            setattr(owner, name, original)


def measure(
    method: str = "apaoa",
    function: str = "F1",
    dim: int = 30,
    maxiter: int = 500,
    rounds: int = 5,
    scalar: bool = False,
) -> dict[str, Any]:
    """Per round: the run's CPU seconds, its loop's parts and its steps (the rest); medians and spreads."""
    problem = get_benchmark(function, dim)
    fun: Any = problem
    bounds = None
    if scalar:
        fun, bounds = (lambda x: float(np.dot(x, x))), list(zip(problem.lower, problem.upper, strict=True))
    optimize.minimize(fun, bounds, method=method, maxiter=20, seed=0)  # imports, caches
    rows = []
    for r in range(rounds):
        clock = _Clock()
        with _timed_loop(clock):
            start = time.perf_counter()
            optimize.minimize(fun, bounds, method=method, maxiter=maxiter, seed=r)
            total = time.perf_counter() - start
        loop = sum(clock.seconds[label] for label, _, _ in LOOP_PARTS)
        rows.append({"total": total, "loop": loop, "steps": total - loop, "parts": dict(clock.seconds)})
    ratios = [row["total"] / row["steps"] for row in rows]
    return {
        "method": method,
        "function": function,
        "dim": dim,
        "maxiter": maxiter,
        "scalar": scalar,
        "rounds": rows,
        "ratio": {"median": float(np.median(ratios)), "min": min(ratios), "max": max(ratios)},
        "parts_median": {
            label: float(np.median([row["parts"].get(label, 0.0) for row in rows]))
            for label, _, _ in LOOP_PARTS
        },
        "steps_median": float(np.median([row["steps"] for row in rows])),
        "total_median": float(np.median([row["total"] for row in rows])),
    }


def format_report(result: dict[str, Any]) -> str:
    """A few lines for the terminal."""
    n = result["maxiter"]
    lines = [
        f"{result['method']}, {result['function']} {result['dim']}-D, {n} iterations"
        f"{', scalar objective' if result['scalar'] else ''}: full run {result['total_median'] * 1e3:.1f} ms, "
        f"its steps {result['steps_median'] * 1e3:.1f} ms; full / steps {result['ratio']['median']:.3f} "
        f"(min {result['ratio']['min']:.3f}, max {result['ratio']['max']:.3f})"
    ]
    for label, seconds in sorted(result["parts_median"].items(), key=lambda kv: -kv[1]):
        lines.append(f"  {label:20s} {seconds * 1e3:7.2f} ms  ({seconds / n * 1e6:6.2f} us per iteration)")
    return "\n".join(lines)


if __name__ == "__main__":
    import sys

    for method in sys.argv[1:] or ["apaoa", "aoa", "pso"]:
        print(format_report(measure(method)))
