"""What running islands on a Dask cluster costs, and when it pays off.

``minimize`` runs in this process and on a cluster at several costs per
evaluation (a busy-CPU objective: a calibrated pure-Python loop per point,
never a sleep) and island counts, each configuration ``repeats`` times,
alternating the two backends; the best of the repeats is kept, with the
spread.  Two models are then fitted by least squares on relative error::

    T_serial  = a * E * t_eval + R * s0
    T_cluster = R * (c0 + c1 * islands) + E * t_eval / w

with ``E`` the evaluations of a run (``nfev``), ``R`` its rounds (epochs
plus the start, which is one round trip too) and ``t_eval`` the calibrated
cost of one evaluation.  ``a`` is what an evaluation really cost in-process
relative to the calibration (1 on an idle machine, more on a loaded one)
and ``w`` the same for the cluster's workers, taken together.  In terms of
the in-process cost ``t = a * t_eval`` the models read::

    T_serial  = E * t + R * s0
    T_cluster = R * (c0 + c1 * islands) + E * t / p,     p = a * w

``p`` is the speed-up of the evaluations themselves (ideally the number of
workers).  Equal times give the break-even in-process cost per evaluation,
for ``T`` iterations per epoch and ``n`` individuals per island::

    t* = (c0 + c1 * islands - s0) / (islands * n * T * (1 - 1 / p))
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from island_aoa.atomic import write_bytes
from island_aoa.optimize import minimize
from island_aoa.problem import Problem

__all__ = [
    "BusyRows",
    "break_even",
    "calibrate",
    "fit_models",
    "format_report",
    "measure",
    "plot_scaling",
    "refit",
    "run_study",
    "save_study",
]

ISLAND_SIZE = 10
INTERVAL = 10
DIM = 10


def _spin(units: int) -> float:
    acc = 0.0
    for _ in range(units):
        acc += 1e-9
    return acc


class BusyRows:
    """A vectorised sphere whose every row first burns ``units`` loop steps of CPU (picklable)."""

    def __init__(self, units: int) -> None:
        self.units = int(units)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        if self.units:
            for _ in range(X.shape[0]):
                _spin(self.units)
        return (X**2).sum(axis=1)


def calibrate(repeats: int = 5) -> float:
    """Loop steps of :func:`_spin` per second in this process (best of ``repeats``)."""
    units = 200_000
    best = min(_timed(_spin, units) for _ in range(repeats))
    return units / best


def _timed(f, *args) -> float:
    start = time.perf_counter()
    f(*args)
    return time.perf_counter() - start


def eval_cost(units: int, repeats: int = 5) -> float:
    """Measured seconds per evaluation of ``BusyRows(units)`` in this process (best of ``repeats``)."""
    X = np.zeros((ISLAND_SIZE, DIM))
    f = BusyRows(units)
    return min(_timed(f, X) for _ in range(repeats)) / ISLAND_SIZE


def _cpu_seconds() -> float:
    t = os.times()
    return t.user + t.system


def _cpu_seconds_and_pid() -> tuple[float, int]:
    return _cpu_seconds(), os.getpid()


def cluster_cpu_seconds(client: Any) -> float:
    """CPU seconds used so far by this process, the workers and the scheduler (each counted once)."""
    total = time.process_time() + sum(client.run(_cpu_seconds).values())
    scheduler_cpu, scheduler_pid = client.run_on_scheduler(_cpu_seconds_and_pid)
    if scheduler_pid != os.getpid():  # a LocalCluster's scheduler runs in this process
        total += scheduler_cpu
    return total


@dataclass(frozen=True)
class Config:
    islands: int
    units: int
    t_eval: float  # seconds per evaluation, measured
    maxiter: int


def measure(
    client: Any,
    configs: Sequence[Config],
    repeats: int = 3,
    log=None,
) -> list[dict]:
    """Wall times of both backends for every configuration (``repeats`` each, alternating)."""
    rows = []
    for cfg in configs:
        problem = Problem(BusyRows(cfg.units), (np.full(DIM, -5.0), np.full(DIM, 5.0)), name="busy-sphere")
        kw = dict(
            islands=cfg.islands,
            pop_size=cfg.islands * ISLAND_SIZE,
            maxiter=cfg.maxiter,
            migration_interval=INTERVAL,
            seed=0,
        )
        times: dict[str, list[float]] = {"serial": [], "cluster": []}
        cpu: dict[str, list[float]] = {"serial": [], "cluster": []}
        for _ in range(repeats):
            for name, workers in (("serial", 1), ("cluster", client)):
                cpu_before = cluster_cpu_seconds(client) if name == "cluster" else time.process_time()
                start = time.perf_counter()
                res = minimize(problem, workers=workers, **kw)
                times[name].append(time.perf_counter() - start)
                cpu_after = cluster_cpu_seconds(client) if name == "cluster" else time.process_time()
                cpu[name].append(cpu_after - cpu_before)
        epochs = -(-cfg.maxiter // INTERVAL)
        row = {
            "islands": cfg.islands,
            "units": cfg.units,
            "t_eval": cfg.t_eval,
            "maxiter": cfg.maxiter,
            "epochs": epochs,
            "rounds": epochs + 1,
            "evaluations": int(res.nfev),
            "serial": times["serial"],
            "cluster": times["cluster"],
            "serial_cpu": cpu["serial"],
            "cluster_cpu": cpu["cluster"],
        }
        rows.append(row)
        if log is not None:
            log(
                f"islands {cfg.islands}, t_eval {cfg.t_eval * 1e3:.3g} ms, {epochs} epochs: "
                f"in-process {min(times['serial']):.3f} s, cluster {min(times['cluster']):.3f} s (best of {repeats})"
            )
    return rows


def _wls(A: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Least squares on relative error: minimise sum(((A @ p - y) / y) ** 2)."""
    w = 1.0 / y
    p, *_ = np.linalg.lstsq(A * w[:, None], y * w, rcond=None)
    return p


def fit_models(rows: Sequence[dict]) -> dict:
    """Fit ``a, s0`` (in-process) and ``c0, c1, w`` (cluster) to the best times."""
    E = np.array([r["evaluations"] for r in rows], float)
    R = np.array([r["rounds"] for r in rows], float)
    t = np.array([r["t_eval"] for r in rows])
    islands = np.array([r["islands"] for r in rows], float)
    serial = np.array([min(r["serial"]) for r in rows])
    cluster = np.array([min(r["cluster"]) for r in rows])
    a, s0 = _wls(np.column_stack([E * t, R]), serial)
    c0, c1, inv_w = _wls(np.column_stack([R, R * islands, E * t]), cluster)
    model = {
        "a": float(a),
        "s0": float(s0),
        "c0": float(c0),
        "c1": float(c1),
        "w": float(1 / inv_w),
        "p": float(a / inv_w),
    }
    model["serial_pred"] = (a * E * t + R * s0).tolist()
    model["cluster_pred"] = (R * (c0 + c1 * islands) + E * t * inv_w).tolist()
    return model


def break_even(model: dict, islands: int, island_size: int = ISLAND_SIZE, interval: int = INTERVAL) -> float:
    """The in-process cost per evaluation (s) above which the cluster is faster; inf if it never is."""
    gain = 1 - 1 / model["p"]
    if gain <= 0:
        return float("inf")
    return max(
        0.0, (model["c0"] + model["c1"] * islands - model["s0"]) / (islands * island_size * interval * gain)
    )


def per_epoch_overhead(rows: Sequence[dict], islands: int = 4) -> dict | None:
    """(cluster - in-process) / epochs at the cheapest objective, best and worst of the repeats."""
    cheap = [r for r in rows if r["islands"] == islands]
    if not cheap:
        return None
    r = min(cheap, key=lambda r: r["t_eval"])
    d = [(c - s) / r["epochs"] for c, s in zip(sorted(r["cluster"]), sorted(r["serial"]))]
    cpu = [
        (c - s) / r["epochs"]
        for c, s in zip(sorted(r.get("cluster_cpu", [])), sorted(r.get("serial_cpu", [])))
    ]
    return {
        "cpu_per_epoch_best": min(cpu, default=None),
        "cpu_per_epoch_worst": max(cpu, default=None),
        "islands": islands,
        "t_eval": r["t_eval"],
        "epochs": r["epochs"],
        "serial_best": min(r["serial"]),
        "serial_worst": max(r["serial"]),
        "cluster_best": min(r["cluster"]),
        "cluster_worst": max(r["cluster"]),
        "per_epoch_best": min(d),
        "per_epoch_worst": max(d),
        "serial_per_epoch": min(r["serial"]) / r["epochs"],
    }


def format_report(study: dict) -> str:
    """The measurements, the fitted models and the break-even costs, as markdown."""
    rows, model = study["rows"], study["model"]
    out = [
        f"workers: {study['workers']} (threads_per_worker=1), island size {ISLAND_SIZE}, T = {INTERVAL}, "
        f"d = {DIM}, best of {study['repeats']} (spread = worst / best - 1)"
        + (
            ""
            if "load_average" not in study
            else f"; {study['cpus']} CPUs, load average {study['load_average']['before'][0]:.1f} before and "
            f"{study['load_average']['after'][0]:.1f} after"
        ),
        "",
        "| islands | calibrated t_eval (ms) | epochs | in-process (s) | spread | cluster (s) | spread | "
        "model in-process (s) | model cluster (s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r, ps, pc in zip(rows, model["serial_pred"], model["cluster_pred"]):
        s, c = r["serial"], r["cluster"]
        out.append(
            f"| {r['islands']} | {r['t_eval'] * 1e3:.3g} | {r['epochs']} | {min(s):.3f} | "
            f"{max(s) / min(s) - 1:.0%} | {min(c):.3f} | {max(c) / min(c) - 1:.0%} | {ps:.3f} | {pc:.3f} |"
        )
    ov = study.get("overhead")
    if ov:
        out += [
            "",
            f"per-epoch overhead, {ov['islands']} islands, t_eval {ov['t_eval'] * 1e3:.3g} ms, "
            f"{ov['epochs']} epochs: {ov['per_epoch_best'] * 1e3:.1f} ms best, "
            f"{ov['per_epoch_worst'] * 1e3:.1f} ms worst (in-process: "
            f"{ov['serial_per_epoch'] * 1e3:.2f} ms per epoch in all)"
            + (
                ""
                if ov["cpu_per_epoch_best"] is None
                else f"; CPU time it adds, summed over the coordinator, the scheduler and the workers: "
                f"{ov['cpu_per_epoch_best'] * 1e3:.1f} to {ov['cpu_per_epoch_worst'] * 1e3:.1f} ms per epoch"
            ),
        ]
    m = model
    out += [
        "",
        f"fitted: a = {m['a']:.3f}, s0 = {m['s0'] * 1e3:.2f} ms, c0 = {m['c0'] * 1e3:.1f} ms, "
        f"c1 = {m['c1'] * 1e3:.2f} ms, w = {m['w']:.3f}; p = a * w = {m['p']:.2f}",
        "with t the in-process cost of one evaluation (t = a * t_eval):",
        f"T_serial  = E * t + R * {m['s0'] * 1e3:.2f} ms",
        f"T_cluster = R * ({m['c0'] * 1e3:.1f} ms + {m['c1'] * 1e3:.2f} ms * islands) + E * t / {m['p']:.2f}",
        "",
        "break-even in-process cost per evaluation: "
        + ", ".join(f"{I} islands: {break_even(m, I) * 1e3:.3g} ms" for I in study["break_even_islands"]),
    ]
    return "\n".join(out)


def plot_scaling(study: dict) -> bytes:
    """Measured (markers) against fitted (lines) wall times, as PNG bytes."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, m = study["rows"], study["model"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    colors = dict(
        zip(sorted({r["islands"] for r in rows}), ["tab:blue", "tab:orange", "tab:green", "tab:red"])
    )
    for I, color in colors.items():
        mine = sorted((r for r in rows if r["islands"] == I), key=lambda r: r["t_eval"])
        t = np.array([r["t_eval"] for r in mine]) * m["a"]  # in-process cost per evaluation
        # per evaluation-round cost: time / epochs, so runs of different lengths compare
        per = np.array([r["epochs"] for r in mine], float)
        left.plot(t * 1e3, [min(r["serial"]) for r in mine] / per, "o", color=color, mfc="none")
        left.plot(t * 1e3, [min(r["cluster"]) for r in mine] / per, "s", color=color)
        grid = np.geomspace(t.min(), t.max(), 50)
        E_per, R_per = I * ISLAND_SIZE * INTERVAL, 1.0  # one epoch
        left.plot(grid * 1e3, E_per * grid + R_per * m["s0"], "--", color=color, lw=1)
        left.plot(
            grid * 1e3,
            R_per * (m["c0"] + m["c1"] * I) + E_per * grid / m["p"],
            "-",
            color=color,
            lw=1,
            label=f"{I} islands: break-even {break_even(m, I) * 1e3:.2g} ms",
        )
    left.set(
        xscale="log",
        yscale="log",
        xlabel="in-process cost per evaluation (ms)",
        ylabel="wall time per epoch (s)",
        title="in-process (circles, dashed) vs cluster (squares, solid)",
    )
    left.legend()
    measured = np.array([min(r[k]) for k in ("serial", "cluster") for r in rows])
    predicted = np.array(m["serial_pred"] + m["cluster_pred"])
    n = len(rows)
    right.plot(measured[:n], predicted[:n], "o", mfc="none", label="in-process")
    right.plot(measured[n:], predicted[n:], "s", label="cluster")
    lim = [min(measured.min(), predicted.min()) * 0.8, max(measured.max(), predicted.max()) * 1.25]
    right.plot(lim, lim, "k:", lw=1)
    right.set(
        xscale="log",
        yscale="log",
        xlim=lim,
        ylim=lim,
        xlabel="measured (s)",
        ylabel="model (s)",
        title="model against measurement, every run",
    )
    right.legend()
    fig.suptitle(
        f"APAOA on a Dask LocalCluster of {study['workers']} workers "
        f"(island size {ISLAND_SIZE}, T = {INTERVAL}); best of {study['repeats']}"
    )
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return buf.getvalue()


def run_study(
    client: Any,
    costs_ms: Sequence[float] = (0.0, 0.1, 1.0, 10.0),
    islands: Sequence[int] = (2, 4, 8),
    repeats: int = 3,
    eval_budget_s: float = 2.0,
    max_iterations: int = 500,
    min_iterations: int = 20,
    log=None,
) -> dict:
    """Calibrate, measure every (cost, islands) configuration and fit the models.

    ``maxiter`` is chosen per configuration so that the evaluations take
    about ``eval_budget_s`` in-process, within ``[min_iterations, max_iterations]``.
    """
    speed = calibrate()
    configs = []
    for ms in costs_ms:
        units = round(ms * 1e-3 * speed)
        t_eval = eval_cost(units)
        for I in islands:
            wanted = eval_budget_s / max(t_eval * I * ISLAND_SIZE, 1e-12)
            maxiter = int(np.clip(round(wanted / INTERVAL) * INTERVAL, min_iterations, max_iterations))
            configs.append(Config(I, units, t_eval, maxiter))
    workers = len(client.scheduler_info()["workers"])
    load_before = os.getloadavg()
    # warm up: the workers import the package and the objective's module on first use
    measure(client, [Config(min(islands), 0, 0.0, min_iterations)], repeats=1)
    rows = measure(client, configs, repeats, log=log)
    study = {
        "workers": workers,
        "repeats": repeats,
        "rows": rows,
        "break_even_islands": sorted(set(islands)),
        "spin_steps_per_second": speed,
        "cpus": os.cpu_count(),
        "load_average": {"before": load_before, "after": os.getloadavg()},
    }
    return refit(study)


def refit(study: dict) -> dict:
    """The study with its models and break-even costs fitted again from its measurements."""
    study = dict(study)
    study["model"] = fit_models(study["rows"])
    study["overhead"] = per_epoch_overhead(study["rows"])
    study["break_even_s"] = {str(I): break_even(study["model"], I) for I in study["break_even_islands"]}
    return study


def save_study(study: dict, out_dir: Path, name: str = "cluster-scaling") -> list[Path]:
    """Write ``name.json`` (the measurements), ``name.md`` (the report) and ``name.png`` atomically."""
    out_dir = Path(out_dir)
    paths = [out_dir / f"{name}.json", out_dir / f"{name}.md", out_dir / f"{name}.png"]
    write_bytes(paths[0], json.dumps(study, indent=1).encode())
    write_bytes(paths[1], (format_report(study) + "\n").encode())
    write_bytes(paths[2], plot_scaling(study))
    return paths
