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

Run as a script (from the repository root):


    Writes docs/cluster-scaling.{json,md,png} and the generated figures of docs/cluster.md.

    python -m reproduction.cluster_scaling                      # a LocalCluster of 2 workers, writes docs/cluster-scaling.*
    python -m reproduction.cluster_scaling --quick --out-dir /tmp/scaling
    python -m reproduction.cluster_scaling --scheduler tcp://10.0.0.5:8786
    python -m reproduction.cluster_scaling --refit docs/cluster-scaling.json  # fit and plot again, no measuring

    Needs the dask extra: pip install "island_aoa[dask]".
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from island_aoa.atomic import write_bytes
from island_aoa.backends import RunSpec
from island_aoa.backends.dask_backend import DaskBackend
from island_aoa.methods import METHODS
from island_aoa.migration import MigrationPolicy
from island_aoa.optimize import minimize
from island_aoa.problem import Problem
from reproduction.pages import update_marked

__all__ = [
    "EPOCH_TARGET",
    "BusyRows",
    "break_even",
    "break_even_ranges",
    "calibrate",
    "cluster_page_section",
    "epoch_against_bare_round",
    "epoch_line",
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
#: the backend's epoch may cost at most this many bare Dask rounds of as many trivial tasks
EPOCH_TARGET = 1.5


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


def _noop(i: int) -> int:
    return i


def epoch_against_bare_round(client: Any, islands: int = 4, epochs: int = 50, repeats: int = 5) -> dict:
    """Seconds per epoch of the Dask backend against a bare round of ``islands`` trivial tasks.

    Both on ``client``, interleaved ``repeats`` times: ``epochs`` epochs of one
    iteration of a near-free objective, with the migrations the policy plans
    (every epoch), against as many rounds of ``client.map`` of a no-op over
    ``islands`` items, gathered.
    """
    problem = Problem(BusyRows(0), (np.full(DIM, -5.0), np.full(DIM, 5.0)), name="sphere")
    policy = MigrationPolicy(1, 1)
    root = np.random.SeedSequence(0)
    rng = np.random.default_rng(root.spawn(1)[0])
    seeds = tuple(root.spawn(islands))
    spec = RunSpec(problem, METHODS["apaoa"].strategy, seeds, ISLAND_SIZE, epochs * repeats + 1, 1)
    epoch_times, bare_times = [], []
    with DaskBackend(client, checkpoint_seconds=None) as backend:
        backend.start(spec)
        nit, immigrants = 0, {}
        for _ in range(repeats):
            start = time.perf_counter()
            for _ in range(epochs):
                reports = backend.advance(1, immigrants)
                nit += 1
                immigrants = policy.plan(nit, reports, rng)
            epoch_times.append((time.perf_counter() - start) / epochs)
            start = time.perf_counter()
            for _ in range(epochs):
                client.gather(client.map(_noop, range(islands), pure=False))
            bare_times.append((time.perf_counter() - start) / epochs)
    epoch, bare = float(np.median(epoch_times)), float(np.median(bare_times))
    return {
        "islands": islands,
        "epochs": epochs,
        "repeats": repeats,
        "epoch": epoch_times,
        "bare_round": bare_times,
        "ratio_of_medians": epoch / bare,
        "ratio_of_best": min(epoch_times) / min(bare_times),
        "target": EPOCH_TARGET,
    }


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
    model["serial_residuals"] = (np.array(model["serial_pred"]) / serial - 1).tolist()
    model["cluster_residuals"] = (np.array(model["cluster_pred"]) / cluster - 1).tolist()
    return model


def break_even_ranges(rows: Sequence[dict], islands: Sequence[int]) -> dict[str, list[float]]:
    """For each island count, [lowest, highest] break-even cost over the fits that leave one row out.

    How much the figure moves when one configuration is dropped: a poorly
    determined fit shows as a wide range (up to "never", inf).
    """
    fits = (
        [fit_models([r for j, r in enumerate(rows) if j != k]) for k in range(len(rows))]
        if len(rows) > 5
        else []
    )
    out = {}
    for I in islands:
        values = [break_even(m, I) for m in fits] or [break_even(fit_models(rows), I)]
        out[str(I)] = [min(values), max(values)]
    return out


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
    d = [(c - s) / r["epochs"] for c, s in zip(sorted(r["cluster"]), sorted(r["serial"]), strict=True)]
    cpu = [
        (c - s) / r["epochs"]
        for c, s in zip(sorted(r.get("cluster_cpu", [])), sorted(r.get("serial_cpu", [])), strict=True)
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
    for r, ps, pc in zip(rows, model["serial_pred"], model["cluster_pred"], strict=True):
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
        f"relative residuals (model / measured - 1): in-process {_spread(m['serial_residuals'])}, "
        f"cluster {_spread(m['cluster_residuals'])}",
        "",
        "break-even in-process cost per evaluation (leave-one-out range): "
        + ", ".join(
            f"{I} islands: {_ms(break_even(m, I))} ({_range(study, I)})" for I in study["break_even_islands"]
        ),
    ]
    ep = study.get("epoch_against_bare_round")
    if ep:
        out += ["", epoch_line(ep)]
    return "\n".join(out)


def _ms(seconds: float) -> str:
    return "never" if seconds == float("inf") else f"{seconds * 1e3:.3g} ms"


def _range(study: dict, islands: int) -> str:
    lo, hi = study.get("break_even_range_s", {}).get(str(islands), [float("nan")] * 2)
    return f"{_ms(lo)} to {_ms(hi)}"


def _spread(residuals: Sequence[float]) -> str:
    r = np.abs(residuals)
    return f"median |r| {np.median(r):.0%}, worst {max(residuals, key=abs):+.0%}"


def epoch_line(ep: dict) -> str:
    """The backend's epoch against a bare Dask round, with the target, as one line."""
    met = "met" if ep["ratio_of_medians"] <= ep["target"] else "NOT met"
    return (
        f"per epoch, {ep['islands']} islands (median of {ep['repeats']} x {ep['epochs']} epochs): backend "
        f"{np.median(ep['epoch']) * 1e3:.1f} ms, bare round of {ep['islands']} trivial tasks "
        f"{np.median(ep['bare_round']) * 1e3:.1f} ms; ratio {ep['ratio_of_medians']:.2f} (best against best "
        f"{ep['ratio_of_best']:.2f}); target <= {ep['target']:g}: {met}"
    )


def cluster_page_section(study: dict) -> str:
    """The "What the cluster costs" figures of docs/cluster.md, from the study alone."""
    m, rows = study["model"], study["rows"]
    la = study.get("load_average")
    load = "" if la is None else f" (load average {la['before'][0]:.1f} before, {la['after'][0]:.1f} after)"
    lines = [
        f"Measured on {study.get('cpus', '?')} CPUs{load}, a Dask cluster of {study['workers']} "
        f"single-threaded workers, best of {study['repeats']}; the raw data is `docs/cluster-scaling.json`, "
        "every row in `docs/cluster-scaling.md`.",
        "",
    ]
    ep = study.get("epoch_against_bare_round")
    if ep:
        lines += [
            "| per epoch, 4 islands | backend | bare Dask round of as many tasks | ratio | target |",
            "| --- | --- | --- | --- | --- |",
            f"| median of {ep['repeats']} x {ep['epochs']} epochs | {np.median(ep['epoch']) * 1e3:.1f} ms | "
            f"{np.median(ep['bare_round']) * 1e3:.1f} ms | {ep['ratio_of_medians']:.2f} | <= {ep['target']:g} "
            f"({'met' if ep['ratio_of_medians'] <= ep['target'] else 'not met'}) |",
            "",
        ]
    spreads = [max(r[k]) / min(r[k]) - 1 for r in rows for k in ("serial", "cluster")]
    lines += [
        "The fitted model, with `E` a run's evaluations, `R` its rounds and `t` the in-process cost of one "
        "evaluation:",
        "",
        "```",
        f"T_serial  = E · t + R · {m['s0'] * 1e3:.2f} ms",
        f"T_cluster = R · ({m['c0'] * 1e3:.1f} ms + {m['c1'] * 1e3:.2f} ms · islands) + E · t / {m['p']:.2f}",
        "```",
        "",
        f"How well it holds: relative residuals in-process {_spread(m['serial_residuals'])}, cluster "
        f"{_spread(m['cluster_residuals'])}; the repeats of one configuration spread by up to "
        f"{max(spreads):.0%} (worst / best − 1). So the break-even cost is given as the range over the fits "
        "that leave one configuration out, not as one figure:",
        "",
        "| islands | break-even t*, full fit | leave-one-out range |",
        "| --- | --- | --- |",
    ]
    lines += [f"| {I} | {_ms(break_even(m, I))} | {_range(study, I)} |" for I in study["break_even_islands"]]
    return "\n".join(lines)


def plot_scaling(study: dict) -> bytes:
    """Measured (markers) against fitted (lines) wall times, as PNG bytes."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, m = study["rows"], study["model"]
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    colors = dict(
        zip(
            sorted({r["islands"] for r in rows}),
            ["tab:blue", "tab:orange", "tab:green", "tab:red"],
            strict=False,
        )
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
    epochs_per_repeat: int = 50,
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
    epoch = epoch_against_bare_round(client, repeats=max(repeats, 3), epochs=epochs_per_repeat)
    study = {
        "epoch_against_bare_round": epoch,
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
    study["break_even_range_s"] = break_even_ranges(study["rows"], study["break_even_islands"])
    return study


def save_study(study: dict, out_dir: Path, name: str = "cluster-scaling") -> list[Path]:
    """Write ``name.json`` (the measurements), ``name.md`` (the report) and ``name.png`` atomically."""
    out_dir = Path(out_dir)
    paths = [out_dir / f"{name}.json", out_dir / f"{name}.md", out_dir / f"{name}.png"]
    write_bytes(paths[0], json.dumps(study, indent=1).encode())
    write_bytes(paths[1], (format_report(study) + "\n").encode())
    write_bytes(paths[2], plot_scaling(study))
    for page in ("cluster.md", "performance.md"):  # the pages beside the data, where they have the markers
        if update_marked(out_dir / page, "cluster-scaling", cluster_page_section(study)):
            paths.append(out_dir / page)
    return paths


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="measure on this Dask scheduler instead of a new LocalCluster",
    )
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers (without --scheduler)")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out-dir", type=Path, default=Path(__file__).resolve().parent.parent / "docs")
    parser.add_argument("--quick", action="store_true", help="two costs, two island counts, one repeat")
    parser.add_argument(
        "--refit",
        metavar="JSON",
        type=Path,
        default=None,
        help="measure nothing: fit, report and plot again the measurements saved in JSON",
    )
    args = parser.parse_args(argv)
    if args.refit is not None:
        study = refit(json.loads(args.refit.read_text()))
        print(format_report(study))
        for path in save_study(study, args.out_dir):
            print(f"wrote {path}")
        return
    from reproduction.fanout import open_client

    with contextlib.ExitStack() as stack:
        if args.scheduler is None:
            from distributed import LocalCluster

            cluster = stack.enter_context(
                LocalCluster(
                    n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None
                )
            )
            client = stack.enter_context(open_client(cluster.scheduler_address))
        else:
            client = stack.enter_context(open_client(args.scheduler))
        if args.quick:
            study = run_study(
                client,
                costs_ms=(0.0, 0.2),
                islands=(2, 4),
                repeats=1,
                eval_budget_s=0.1,
                max_iterations=20,
                min_iterations=10,
                epochs_per_repeat=10,
                log=print,
            )
        else:
            study = run_study(client, repeats=args.repeats, log=print)
    print()
    print(format_report(study))
    for path in save_study(study, args.out_dir):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
