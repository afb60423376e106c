"""The reproduction of the paper's Tables 4-8, with statistics, figures and checks.

What is run (:func:`plan`), each as seeded cells stored one file each in a
cache (:mod:`~reproduction.cache`) and computed in parallel across
runs (:mod:`~reproduction.parallel`):

* **Tables 4-6**: APAOA against AOA on F1-F18 at 30D (F14-F18 at their own
  dimension), pop 40, 500 iterations, twice: at an equal evaluation budget
  (APAOA's 40 split over 4 islands) and with four groups of 40
  (``pop_size=160``, four times the evaluations).  Per function: mean, std,
  median, best, and against AOA the rank-sum p, Vargha-Delaney A, the
  Hodges-Lehmann shift, Holm's adjusted p over the row's 18 functions and a
  verdict whose direction is the ranks' (:mod:`~reproduction.stats`), beside
  the values the paper published.
* **Table 8**: F1-F13 at 100D, APAOA against the paper's peers (run by mealpy
  in its own environment), scipy's differential evolution, CMA-ES, pygmo's
  SADE and PSO, our PSO/GA/ACO and AOA, all at pop 40 and 500 iterations'
  worth of evaluations; mean ranks over functions with bootstrap intervals,
  the Friedman test over the methods with enough runs, the paper's ranking
  with and without the IMODE stand-in for MTDE, and APAOA head to head with
  every method (Holm over the table).
* **Cross-check** of our AOA against mealpy's ``OriginalAOA``.
* **Ablation**: adaptive alpha and islands, one without the other, each
  against AOA; and the sensitivity to ``migration_interval`` and ``migrants``.
* **Centre-bias check** (Kudela 2022): every method of Table 8 on shifted
  copies of F1, F5, F9, F10 and F11.

A noisy benchmark (F7) is judged by the noise-free value at each run's best
point (:func:`final_value`).  Every run's final value is kept in the results
(``summary(...)["values"]``), so every statistic recomputes from
``results.json``.

Seeds: run ``r`` (0-based) of function ``Fi`` has seed ``1000 * i + r`` for
every method, so the methods share seeds run by run; a shifted copy of ``Fi``
has the shift vector drawn from ``numpy.random.default_rng(7000 + i)``.

>>> s = QUICK
>>> cells = plan(s, mealpy=False, available={"cma": True, "pygmo": True})
>>> sorted(cells)[:2]
['ablation', 'centre_bias']
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from island_aoa.benchmarks import BENCHMARK_INFO
from island_aoa.optimize import DEFAULT_MIGRATION_INTERVAL
from reproduction.cache import Cell, append_jsonl
from reproduction.cache import read_jsonl as _read_jsonl
from reproduction.cells import function_index, make_problem
from reproduction.mealpy_bridge import MEALPY_ALGORITHMS, PAPER_PEERS
from reproduction.paper import PAPER_TABLE_8, PAPER_TABLE_8_MEAN_RANK, PAPER_TABLES_4_6, paper_float
from reproduction.peers import CMA_SETTINGS, DE_SETTINGS, PYGMO_ALGORITHMS, evaluation_grid
from reproduction.stats import (
    LEVEL,
    bootstrap_rank_intervals,
    centre_biased,
    claim_verdict,
    compare,
    friedman,
    holm,
    leader_verdict,
    rank_sum_p,
    verdict,
)

__all__ = [
    "FULL",
    "MEALPY_AOA_PARAMS",
    "METHODS_30D",
    "QUICK",
    "Method",
    "Settings",
    "analyse",
    "friedman",
    "plan",
    "rank_sum_p",
    "seed_of",
    "shift_seed_of",
    "summary",
]

#: mealpy's OriginalAOA at the paper's settings, as near as mealpy allows (it
#: rejects moa_max = 1.0 and takes alpha as an integer).
MEALPY_AOA_PARAMS = {"alpha": 5, "miu": 0.499, "moa_min": 0.2, "moa_max": 0.999999}
#: The shift vector of Fi in the centre-bias check is drawn from default_rng(SHIFT_SEED_BASE + i).
SHIFT_SEED_BASE = 7000


def seed_of(function: str, run: int) -> int:
    """The seed of run ``run`` (0-based) on ``function``: ``1000 * i + run`` for ``Fi``."""
    return 1000 * function_index(function) + run


def shift_seed_of(function: str) -> int:
    """The seed of ``function``'s shift vector: ``7000 + i`` for ``Fi``."""
    return SHIFT_SEED_BASE + function_index(function)


# ----------------------------------------------------------------------------- methods


@dataclass(frozen=True)
class Method:
    """A column of a table: how its cells are made.

    ``name`` is the cell's method name, shared by every table that runs the
    same computation (APAOA's cells at equal budget serve Tables 4-5, the
    ablation and the sensitivity study alike); ``label`` is what a table
    shows.  ``pop_factor`` multiplies the population (the paper's budget);
    ``epoch_factor`` the iterations (the dragonfly algorithm, which spends
    two evaluations per individual and epoch).
    """

    label: str
    name: str
    runner: str
    options: tuple[tuple[str, Any], ...] = ()
    pop_factor: int = 1
    epoch_factor: float = 1.0
    requires: str | None = None
    note: str = ""

    def cells(
        self, function: str, dim: int, runs: int, settings: Settings, shift: bool = False
    ) -> list[Cell]:
        info = BENCHMARK_INFO[function]
        d = dim if info.scalable else info.dim
        maxiter = max(1, round(settings.maxiter * self.epoch_factor))
        options = self.options
        if maxiter != settings.maxiter:
            options = options + (("grid_maxiter", settings.maxiter),)
        if info.noisy:
            # such a cell also records the noise-free value at its best point: a result of
            # another kind, so a cell of its own (a cache from before holds no such value)
            options = options + (("record", "noise-free value at the best point"),)
        return [
            Cell(
                self.runner,
                self.name,
                function,
                int(d),
                seed_of(function, r),
                pop_size=settings.pop * self.pop_factor,
                maxiter=maxiter,
                options=options,
                shift_seed=shift_seed_of(function) if shift else None,
            )
            for r in range(runs)
        ]


def _island(
    name: str,
    label: str,
    *,
    interval: int = DEFAULT_MIGRATION_INTERVAL,
    migrants: int = 1,
    pop_factor: int = 1,
    **options: Any,
) -> Method:
    opts = {"migration_interval": interval, "migrants": migrants, **options}
    return Method(label, name, "island_aoa", tuple(sorted(opts.items())), pop_factor=pop_factor)


APAOA = replace(
    _island("APAOA", "APAOA", method="apaoa", islands=4),
    note=f"island_aoa: adaptive α (eqs. 5–6) on 4 islands of 10, T = {DEFAULT_MIGRATION_INTERVAL}, "
    "one migrant",
)
APAOA_PAPER_BUDGET = replace(
    _island("APAOA", "APAOA 4×40", method="apaoa", islands=4, pop_factor=4),
    note="four groups of 40 (pop_size = 160): four times AOA's evaluations",
)
AOA_OURS = replace(
    _island("AOA", "AOA", method="aoa", islands=1), note="island_aoa: α = 5, μ = 0.499, one population"
)
PSO = replace(
    _island("PSO", "PSO", method="pso", islands=1),
    note="island_aoa baseline, Table 7 settings (docs/baselines.md)",
)
GA = replace(
    _island("GA", "GA", method="ga", islands=1),
    note="island_aoa baseline, Table 7 settings (docs/baselines.md)",
)
ACO = replace(
    _island("ACO", "ACO_R", method="aco", islands=1), note="island_aoa baseline, ACO_R (docs/baselines.md)"
)
ALPHA_ONLY = _island("AOA-adaptive-alpha", "adaptive α, 1 island", adaptive_alpha=True, alpha=5.0, islands=1)
ISLANDS_ONLY = _island("AOA-islands", "α = 5, 4 islands", adaptive_alpha=False, alpha=5.0, islands=4)


def _settings(values: Mapping[str, Any]) -> tuple[tuple[str, Any], ...]:
    # what ran is part of a cell's identity: changed settings make new cells, never stale hits
    return (("settings", json.dumps(dict(values), sort_keys=True)),)


DE = Method(
    "DE (scipy)",
    "DE-scipy",
    "scipy_de",
    _settings(DE_SETTINGS),
    note="scipy.optimize.differential_evolution, best1bin, 40 points (Latin hypercube init), "
    "polish=False, tol=atol=0",
)
CMAES = Method(
    "CMA-ES",
    "CMA-ES",
    "cma",
    _settings(CMA_SETTINGS),
    requires="cma",
    note="cma, default population 4 + 3 ln d, sigma0 = 0.3 of the box, BoundTransform, IPOP restarts",
)
SADE = Method(
    "SADE (pygmo)",
    "SADE-pygmo",
    "pygmo",
    (("algorithm", "sade"),) + _settings(PYGMO_ALGORITHMS["sade"]),
    requires="pygmo",
    note="pygmo.sade defaults (variant 2, jDE adaptation), ftol = xtol = 0",
)
PSO_PYGMO = Method(
    "PSO (pygmo)",
    "PSO-pygmo",
    "pygmo",
    (("algorithm", "pso"),) + _settings(PYGMO_ALGORITHMS["pso"]),
    requires="pygmo",
    note="pygmo.pso defaults (constriction variant 5, lbest ring of 4)",
)


def _mealpy_method(
    paper_name: str, key: str, params: Mapping[str, Any] | None = None, label: str | None = None
) -> Method:
    algorithm = MEALPY_ALGORITHMS[key]
    # the full constructor arguments, so that the cell says what ran
    options = (
        ("algorithm", key),
        ("params", json.dumps({**algorithm.params, **(params or {})}, sort_keys=True)),
    )
    if label is None:
        label = paper_name if paper_name == key else f"{paper_name} ({key})"
    return Method(
        label,
        f"mealpy-{key}" + ("-paper-params" if params else ""),
        "mealpy",
        options,
        epoch_factor=0.5 if key == "DA" else 1.0,
        requires="mealpy",
        note=f"mealpy {algorithm.path}: {algorithm.note}",
    )


#: The paper's Table 8 peers as run by mealpy, keyed by the paper's name.
MEALPY_PEERS: dict[str, Method] = {paper: _mealpy_method(paper, key) for paper, key in PAPER_PEERS.items()}
AOA_MEALPY = _mealpy_method("AOA", "AOA", MEALPY_AOA_PARAMS, label="AOA (mealpy OriginalAOA)")

METHODS_30D = (AOA_OURS, APAOA, APAOA_PAPER_BUDGET)
OUR_BASELINES = (APAOA, AOA_OURS, PSO, GA, ACO)
STRONG_BASELINES = (DE, CMAES, SADE, PSO_PYGMO)
ABLATION = (AOA_OURS, ALPHA_ONLY, ISLANDS_ONLY, APAOA)


# ---------------------------------------------------------------------------- settings


def _fs(a: int, b: int) -> tuple[str, ...]:
    return tuple(f"F{i}" for i in range(a, b + 1))


@dataclass(frozen=True)
class Settings:
    """Everything that sizes the reproduction; :data:`FULL` and :data:`QUICK` are the two used.

    ``runs_by_method`` overrides ``runs`` for the Table 8 methods named
    (by label): the slow mealpy peers; ``runs_centre_by_method`` overrides
    ``runs_centre`` in the centre-bias check the same way.  A method with
    fewer than ``min_runs_friedman`` runs per function stays out of the
    Friedman test (its mean over so few runs is not a location estimate);
    its ranks are shown with bootstrap intervals over functions instead.
    """

    mode: str
    runs: int = 30
    pop: int = 40
    maxiter: int = 500
    dim: int = 30
    dim_table8: int = 100
    functions_30d: tuple[str, ...] = _fs(1, 18)
    functions_table8: tuple[str, ...] = _fs(1, 13)
    functions_ablation: tuple[str, ...] = _fs(1, 13)
    intervals: tuple[int, ...] = (1, 5, 10, 20, 50, 500)
    migrants: tuple[int, ...] = (1, 2, 4)
    runs_sensitivity: int = 10
    functions_centre: tuple[str, ...] = ("F1", "F5", "F9", "F10", "F11")
    runs_centre: int = 15
    functions_crosscheck: tuple[str, ...] = ("F1", "F5", "F9", "F10", "F12")
    runs_crosscheck: int = 10
    mealpy_peers: tuple[str, ...] = tuple(PAPER_PEERS)
    runs_by_method: tuple[tuple[str, int], ...] = ()
    runs_centre_by_method: tuple[tuple[str, int], ...] = ()
    min_runs_friedman: int = 5

    def runs_of(self, method: Method) -> int:
        """Runs per function of ``method`` in Table 8."""
        return dict(self.runs_by_method).get(method.label, self.runs)

    def runs_centre_of(self, method: Method) -> int:
        """Runs per function (and per shift) of ``method`` in the centre-bias check."""
        return dict(self.runs_centre_by_method).get(method.label, self.runs_centre)

    @property
    def budget(self) -> int:
        return self.pop * (self.maxiter + 1)


#: The full reproduction.  The slow mealpy peers make fewer runs so that the
#: whole of it fits in about 100 minutes on two free cores (seconds per run at
#: 100D: ALO ~119, MVO ~27, SCA ~26, DA ~5.6, IMODE ~4; at 30D ALO ~41, MVO
#: ~13, SCA ~9).  ALO's single run per function keeps it out of the Friedman
#: test (``min_runs_friedman``); docs/results.md gives the measured seconds
#: per run behind each number.  In the centre-bias check every method but ALO
#: makes at least 10 runs per function and shift: with 3 runs a side the
#: rank-sum p is at least 0.081, and with 5 at least 0.012, which Holm's
#: adjustment over the check's 75 tests leaves below 0.05 only if all but four
#: of them were rejected first; with 10 it can be 1.8e-4.
FULL = Settings(
    mode="full",
    runs_by_method=(("ALO", 1), ("SCA", 5), ("MVO", 5), ("DA", 5), ("MTDE (IMODE)", 10), ("CMA-ES", 15)),
    runs_centre_by_method=(
        ("ALO", 1),
        ("SCA", 10),
        ("MVO", 10),
        ("DA", 10),
        ("MTDE (IMODE)", 10),
        ("SSA", 10),
        ("MFO", 10),
    ),
)

#: A few functions, few runs and 50 iterations, for the tests and for development.
QUICK = Settings(
    mode="quick",
    runs=3,
    maxiter=50,
    functions_30d=("F1", "F7", "F9", "F15"),
    functions_table8=("F1", "F7", "F9", "F10"),
    functions_ablation=("F1", "F9", "F10"),
    intervals=(1, 10, 50),
    migrants=(1, 2),
    runs_sensitivity=3,
    functions_centre=("F1", "F9"),
    runs_centre=3,
    functions_crosscheck=("F1", "F9"),
    runs_crosscheck=2,
    mealpy_peers=("SSA", "MFO"),
    runs_by_method=(("SSA", 2),),
    runs_centre_by_method=(("SSA", 2),),
    min_runs_friedman=3,
)


def usable(method: Method, mealpy: bool, available: Mapping[str, bool]) -> bool:
    """Whether ``method`` can run: mealpy given for a mealpy peer, its library importable otherwise."""
    if method.requires == "mealpy":
        return mealpy
    return method.requires is None or bool(available.get(method.requires))


def table8_methods(settings: Settings, mealpy: bool) -> list[Method]:
    methods = list(OUR_BASELINES) + list(STRONG_BASELINES)
    if mealpy:
        methods += [MEALPY_PEERS[p] for p in settings.mealpy_peers]
    return methods


def sensitivity_methods(settings: Settings) -> dict[str, list[tuple[str, Method]]]:
    """The APAOA variants of the sensitivity study: T with one migrant, then migrants at the default T."""
    by_interval = [
        (f"T = {t}", _island("APAOA", f"T = {t}", method="apaoa", islands=4, interval=t))
        for t in settings.intervals
    ]
    by_migrants = [
        (f"migrants = {m}", _island("APAOA", f"migrants = {m}", method="apaoa", islands=4, migrants=m))
        for m in settings.migrants
    ]
    return {"migration_interval": by_interval, "migrants": by_migrants}


def plan(settings: Settings, *, mealpy: bool, available: Mapping[str, bool]) -> dict[str, list[Cell]]:
    """The cells of every experiment, by experiment name (a cell may serve several).

    ``available`` says which optional libraries (``"cma"``, ``"pygmo"``) can
    run; methods needing a missing one, or mealpy when ``mealpy`` is False,
    are left out (the tables say so).
    """

    def ok(m: Method) -> bool:
        return usable(m, mealpy, available)

    s = settings
    out: dict[str, list[Cell]] = {}
    out["tables_4_6"] = [
        c for f in s.functions_30d for m in METHODS_30D for c in m.cells(f, s.dim, s.runs, s)
    ]
    out["table_8"] = [
        c
        for f in s.functions_table8
        for m in table8_methods(s, mealpy)
        if ok(m)
        for c in m.cells(f, s.dim_table8, s.runs_of(m), s)
    ]
    out["crosscheck"] = (
        [
            c
            for f in s.functions_crosscheck
            for m in (AOA_OURS, AOA_MEALPY)
            for c in m.cells(f, s.dim, s.runs_crosscheck, s)
        ]
        if mealpy
        else []
    )
    out["ablation"] = [
        c for f in s.functions_ablation for m in ABLATION for c in m.cells(f, s.dim, s.runs, s)
    ]
    out["sensitivity"] = [
        c
        for f in s.functions_ablation
        for group in sensitivity_methods(s).values()
        for _, m in group
        for c in m.cells(f, s.dim, s.runs_sensitivity, s)
    ]
    out["centre_bias"] = [
        c
        for f in s.functions_centre
        for m in table8_methods(s, mealpy)
        if ok(m)
        for shift in (False, True)
        for c in m.cells(f, s.dim, s.runs_centre_of(m), s, shift=shift)
    ]
    return out


# -------------------------------------------------------------------------- statistics


def summary(values: Sequence[float], nfev: Sequence[int] | None = None) -> dict[str, Any]:
    """Mean, standard deviation (ddof = 1), best, median, worst, and the values themselves.

    ``values`` are the runs' final values in seed order, kept so that every
    statistic of the pages can be recomputed from ``results.json``; ``nfev``,
    if given, the evaluations each of those runs spent, in the same order.

    >>> summary([1.0, 3.0])["std"]
    1.4142135623730951
    >>> summary([1.0, 3.0], nfev=[40, 40])["nfev"]
    [40, 40]
    """
    v = np.asarray(values, dtype=float)
    out = {
        "n": int(v.size),
        "mean": float(np.mean(v)),
        "std": float(np.std(v, ddof=1)) if v.size > 1 else 0.0,
        "best": float(np.min(v)),
        "median": float(np.median(v)),
        "worst": float(np.max(v)),
        "values": [float(x) for x in v],
    }
    if nfev is not None:
        if len(nfev) != v.size:
            raise ValueError(f"{len(nfev)} evaluation counts for {v.size} values")
        out["nfev"] = [int(n) for n in nfev]
    return out


def final_value(cell: Cell, result: Mapping[str, Any]) -> float:
    """The value a run is judged by: its final best, or on a noisy benchmark the noise-free value there.

    Raises
    ------
    KeyError
        For a noisy cell whose result holds no noise-free value.
    """
    if BENCHMARK_INFO[cell.function].noisy:
        if "fun_noise_free" not in result:
            raise KeyError(f"the result of the noisy cell {cell} holds no 'fun_noise_free'")
        return float(result["fun_noise_free"])
    return float(result["fun"])


def _values(lookup: Callable[[Cell], dict], cells: Sequence[Cell]) -> np.ndarray:
    return np.array([final_value(c, lookup(c)) for c in cells], dtype=float)


def _summary(lookup: Callable[[Cell], dict], cells: Sequence[Cell]) -> dict[str, Any]:
    """:func:`summary` of the cells' final values, with each run's evaluation count."""
    return summary(_values(lookup, cells), nfev=[int(lookup(c)["nfev"]) for c in cells])


def _histories(lookup: Callable[[Cell], dict], cells: Sequence[Cell]) -> np.ndarray:
    return np.array([lookup(c)["history"] for c in cells], dtype=float)


def compare_family(pairs: Sequence[tuple[Sequence[float], Sequence[float]]]) -> list[dict[str, Any]]:
    """:func:`~reproduction.stats.compare` for each (a, b), Holm-adjusted over the family, with the verdict.

    >>> out = compare_family([([1, 2, 3, 4, 5], [6, 7, 8, 9, 10]), ([1, 2], [1, 2])])
    >>> [(o["a12"], o["verdict"]) for o in out]
    [(1.0, 'better'), (0.5, 'no difference')]
    """
    rows = [compare(a, b) for a, b in pairs]
    adjusted = holm([r["p"] for r in rows])
    for r, q in zip(rows, adjusted, strict=True):
        r["p_holm"] = q
        r["verdict"] = verdict(r["a12"], q) if not math.isnan(r["p"]) else "not tested"
    return rows


def claim(counts: Mapping[str, int]) -> dict[str, Any]:
    """:func:`~reproduction.stats.claim_verdict` of a family's counts; ``"not tested"`` if none was.

    >>> claim({"better": 0, "worse": 0, "not tested": 13, "n": 13})["verdict"]
    'not tested'
    >>> claim({"better": 6, "worse": 5, "not tested": 0, "n": 18})["p_sign"]
    1.0
    """
    if counts.get("n") and counts.get("not tested") == counts["n"]:
        return {"verdict": "not tested", "better": 0, "worse": 0, "p_sign": float("nan")}
    return claim_verdict(counts["better"], counts["worse"])


def count_verdicts(rows: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    """How many comparisons came out ``better``, ``worse``, ``no difference`` and ``not tested``."""
    out = {"better": 0, "worse": 0, "no difference": 0, "not tested": 0}
    for r in rows:
        out[r["verdict"]] += 1
    out["n"] = len(rows)
    return out


def ranking(
    means: Mapping[str, Sequence[float]], runs: Mapping[str, int], min_runs: int, seed: int = 0
) -> dict[str, Any]:
    """Mean ranks over every method, the Friedman test over those with at least ``min_runs`` runs.

    Adds ``intervals``: bootstrap percentile intervals (95 %, functions
    resampled) of every method's mean rank, and ``untested``: the methods
    left out of the test.
    """
    tested = [m for m in means if runs[m] >= min_runs]
    out = friedman(means, tested=tested)
    out["untested"] = [m for m in means if m not in tested]
    out["intervals"] = bootstrap_rank_intervals(out["ranks"], seed=seed)
    out["min_runs"] = min_runs
    return out


def leader_reading(r: Mapping[str, Any], values: Mapping[str, Sequence[Sequence[float]]]) -> dict[str, Any]:
    """Whether ranking ``r``'s leader is first: :func:`~reproduction.stats.leader_verdict` with its pairs.

    ``values[method][j]`` are the method's runs on the ``j``-th function of
    the ranking.  The leader (lowest mean rank, ties by name) is compared
    with every other method function by function (rank-sum, Holm over the
    pair's functions, direction from A); a function where either side has a
    single run is not tested.  Adds ``order`` and, per pair, ``not tested``.

    >>> low, high = [1, 2, 3, 4, 5], [6, 7, 8, 9, 10]
    >>> r = ranking({"a": [3.0, 8.0], "b": [8.0, 3.0]}, {"a": 5, "b": 5}, 3)
    >>> out = leader_reading(r, {"a": [low, high], "b": [high, low]})
    >>> out["leader"], out["verdict"], out["tied_with"], out["pairs"]["b"]["better"]
    ('a', 'tied first', ['b'], 1)
    """
    order = sorted(r["mean_rank"], key=lambda m: (r["mean_rank"][m], m))
    leader = order[0]
    counts = {}
    for m in order[1:]:
        fam = compare_family([(a, b) for a, b in zip(values[leader], values[m], strict=True)])
        counts[m] = count_verdicts(fam)
    out = leader_verdict(order, r["intervals"], counts)
    for m in order[1:]:
        out["pairs"][m]["not tested"] = counts[m]["not tested"]
        out["pairs"][m]["n"] = counts[m]["n"]
    out["order"] = order
    return out


def paper_step_not_comparable(paper_row: Mapping[str, Sequence[str]]) -> bool:
    """Whether the paper's printed F6 values cannot come from our floor step function.

    ``sum floor(x + 0.5)^2`` takes integer values only, so a printed best that
    is not an integer shows that the paper ran the smooth ``sum (x + 0.5)^2``.

    >>> paper_step_not_comparable({"AOA": ("2.56e+00", "2.10e-01", "2.34e+00")})
    True
    """
    bests = [paper_float(v[2]) for v in paper_row.values() if len(v) > 2]
    return any(math.isfinite(b) and b != round(b) for b in bests)


# ---------------------------------------------------------------------------- analysis


def analyse(
    settings: Settings, lookup: Callable[[Cell], dict], *, mealpy: bool, available: Mapping[str, bool]
) -> dict[str, Any]:
    """Every table's numbers from the cells' results (``lookup(cell) -> result``).

    The returned structure is plain JSON data (written as ``results.json``),
    with every run's final value beside the statistics computed from them;
    :mod:`reproduction.report` renders it.  Directions of differences come from
    the ranks (:func:`~reproduction.stats.prob_lower`), significance from the
    rank-sum test after Holm's adjustment over each table's family.
    """
    s = settings

    def ok(m: Method) -> bool:
        return usable(m, mealpy, available)

    out: dict[str, Any] = {
        "mode": s.mode,
        "budget": s.budget,
        "pop": s.pop,
        "maxiter": s.maxiter,
        "migration_interval": DEFAULT_MIGRATION_INTERVAL,
        "level": LEVEL,
        "noisy_functions": [f for f in BENCHMARK_INFO if BENCHMARK_INFO[f].noisy],
    }

    # Tables 4-6 ------------------------------------------------------------------
    rows = []
    for f in s.functions_30d:
        d = METHODS_30D[0].cells(f, s.dim, 1, s)[0].dim
        row: dict[str, Any] = {"function": f, "dim": d, "f_min": make_problem(f, d).f_min, "methods": {}}
        for m in METHODS_30D:
            cells = m.cells(f, s.dim, s.runs, s)
            row["methods"][m.label] = _summary(lookup, cells)
        row["paper"] = {k: list(v) for k, v in PAPER_TABLES_4_6.get(f, {}).items()}
        row["paper_comparable"] = not (f == "F6" and row["paper"] and paper_step_not_comparable(row["paper"]))
        rows.append(row)
    comparisons = {}
    for m in METHODS_30D:
        if m is AOA_OURS:
            continue
        family = compare_family(
            [(r["methods"][m.label]["values"], r["methods"][AOA_OURS.label]["values"]) for r in rows]
        )
        for r, c in zip(rows, family, strict=True):
            c["function"] = r["function"]
            c["mean_lower"] = r["methods"][m.label]["mean"] < r["methods"][AOA_OURS.label]["mean"]
        comparisons[m.label] = family
    out["tables_4_6"] = {
        "rows": rows,
        "seeds": _seed_note(s.runs),
        "runs": s.runs,
        "baseline": AOA_OURS.label,
        "comparisons": comparisons,
        "counts": {k: count_verdicts(v) for k, v in comparisons.items()},
    }
    out["tables_4_6"]["claims"] = {k: claim(c) for k, c in out["tables_4_6"]["counts"].items()}

    # Table 8 -----------------------------------------------------------------------
    methods = [m for m in table8_methods(s, mealpy) if ok(m)]
    skipped = [{"label": m.label, "requires": m.requires} for m in table8_methods(s, True) if not ok(m)]
    t8: dict[str, Any] = {
        "functions": list(s.functions_table8),
        "dim": s.dim_table8,
        "methods": {},
        "skipped": skipped,
    }
    for m in methods:
        per_f = {}
        seconds = []
        nfev = []
        for f in s.functions_table8:
            cells = m.cells(f, s.dim_table8, s.runs_of(m), s)
            per_f[f] = _summary(lookup, cells)
            results = [lookup(c) for c in cells]
            seconds += [r["seconds"] for r in results]
            nfev += [r["nfev"] for r in results]
        t8["methods"][m.label] = {
            "runs": s.runs_of(m),
            "functions": per_f,
            "note": m.note,
            "seconds_per_run": float(np.mean(seconds)),
            "seconds_total": float(np.sum(seconds)),
            "nfev": sorted(set(int(n) for n in nfev)),
            "epochs": m.cells(s.functions_table8[0], s.dim_table8, 1, s)[0].maxiter,
        }
    means = {
        m.label: [t8["methods"][m.label]["functions"][f]["mean"] for f in s.functions_table8] for m in methods
    }
    runs = {m.label: s.runs_of(m) for m in methods}
    t8["min_runs_friedman"] = s.min_runs_friedman
    t8["friedman_all"] = ranking(means, runs, s.min_runs_friedman)
    peers = [p for p in PAPER_PEERS if mealpy and p in s.mealpy_peers]
    paper_set = [APAOA.label] + [MEALPY_PEERS[p].label for p in peers]
    # the paper's MTDE is not in mealpy; IMODE stands in for it, so the paper's ranking is
    # given with and without the stand-in
    named = [APAOA.label] + [MEALPY_PEERS[p].label for p in peers if p == PAPER_PEERS[p]]
    t8["paper_set"] = paper_set
    t8["paper_named"] = named
    t8["stand_ins"] = [MEALPY_PEERS[p].label for p in peers if p != PAPER_PEERS[p]]
    t8["friedman_paper_set"] = ranking(
        {k: means[k] for k in paper_set if k in means}, runs, s.min_runs_friedman
    )
    t8["friedman_paper_named"] = ranking(
        {k: means[k] for k in named if k in means}, runs, s.min_runs_friedman
    )
    others = [m for m in methods if m is not APAOA]
    family = compare_family(
        [
            (
                t8["methods"][APAOA.label]["functions"][f]["values"],
                t8["methods"][m.label]["functions"][f]["values"],
            )
            for m in others
            for f in s.functions_table8
        ]
    )
    h2h: dict[str, list[dict[str, Any]]] = {}
    k = 0
    for m in others:
        h2h[m.label] = []
        for f in s.functions_table8:
            family[k]["function"] = f
            h2h[m.label].append(family[k])
            k += 1
    t8["head_to_head"] = h2h
    t8["head_to_head_counts"] = {label: count_verdicts(v) for label, v in h2h.items()}
    # APAOA's claim against each method, over the functions (the sign test over the significant ones)
    t8["head_to_head_claims"] = {label: claim(c) for label, c in t8["head_to_head_counts"].items()}
    t8["head_to_head_family"] = {
        "comparisons": len(family),
        "tested": sum(not math.isnan(c["p"]) for c in family),
        "methods_tested": [label for label, v in h2h.items() if any(not math.isnan(c["p"]) for c in v)],
    }
    runs_values = {
        label: [t8["methods"][label]["functions"][f]["values"] for f in s.functions_table8]
        for label in t8["methods"]
    }
    for key in ("friedman_all", "friedman_paper_set", "friedman_paper_named"):
        if len(t8[key]["methods"]) > 1:
            t8[key]["leader"] = leader_reading(t8[key], runs_values)
    t8["paper"] = {k: {f: list(v) for f, v in d.items()} for k, d in PAPER_TABLE_8.items()}
    t8["paper_mean_rank"] = {k: list(v) for k, v in PAPER_TABLE_8_MEAN_RANK.items()}
    paper_means = {k: [paper_float(PAPER_TABLE_8[k][f][0]) for f in _fs(1, 13)] for k in PAPER_TABLE_8}
    t8["paper_reranked"] = friedman(paper_means)
    t8["paper_rank_mismatch"] = [
        f
        for j, f in enumerate(_fs(1, 13))
        if any(float(PAPER_TABLE_8[k][f][2]) != t8["paper_reranked"]["ranks"][k][j] for k in PAPER_TABLE_8)
    ]
    out["table_8"] = t8

    # evaluations actually spent, per method ------------------------------------------
    budgets: dict[str, list[int]] = {}
    for r in rows:
        for label, e in r["methods"].items():
            budgets.setdefault(label + " (30D)", [])
            budgets[label + " (30D)"] = sorted(set(budgets[label + " (30D)"]) | set(e["nfev"]))
    for label, m8 in t8["methods"].items():
        budgets[label] = m8["nfev"]
    out["evaluations"] = budgets

    # cross-check against mealpy's AOA --------------------------------------------------
    if mealpy:
        cc_rows = []
        for f in s.functions_crosscheck:
            ours = _summary(lookup, AOA_OURS.cells(f, s.dim, s.runs_crosscheck, s))
            theirs = _summary(lookup, AOA_MEALPY.cells(f, s.dim, s.runs_crosscheck, s))
            cc_rows.append({"function": f, "ours": ours, "mealpy": theirs})
        for r, c in zip(
            cc_rows,
            compare_family([(r["ours"]["values"], r["mealpy"]["values"]) for r in cc_rows]),
            strict=True,
        ):
            r.update(c)
        out["crosscheck"] = {
            "rows": cc_rows,
            "runs": s.runs_crosscheck,
            "params": MEALPY_AOA_PARAMS,
            "dim": s.dim,
            "counts": count_verdicts(cc_rows),
        }
    else:
        out["crosscheck"] = None

    # ablation and sensitivity ----------------------------------------------------------
    def study(variants: Sequence[tuple[str, Method]], n_runs: int, base: str | None = None) -> dict[str, Any]:
        per = {
            label: {f: _summary(lookup, m.cells(f, s.dim, n_runs, s)) for f in s.functions_ablation}
            for label, m in variants
        }
        labels = [label for label, _ in variants]
        fr = ranking(
            {label: [per[label][f]["mean"] for f in s.functions_ablation] for label in labels},
            {label: n_runs for label in labels},
            s.min_runs_friedman,
        )
        result: dict[str, Any] = {
            "variants": labels,
            "functions": list(s.functions_ablation),
            "summaries": per,
            "friedman": fr,
            "runs": n_runs,
        }
        if base is not None:
            against = [v for v in labels if v != base]
            fam = compare_family(
                [(per[v][f]["values"], per[base][f]["values"]) for v in against for f in s.functions_ablation]
            )
            vs: dict[str, list[dict[str, Any]]] = {}
            for i, v in enumerate(against):
                vs[v] = fam[i * len(s.functions_ablation) : (i + 1) * len(s.functions_ablation)]
                for c, f in zip(vs[v], s.functions_ablation, strict=True):
                    c["function"] = f
            result["base"] = base
            result["vs_base"] = vs
            result["counts"] = {v: count_verdicts(c) for v, c in vs.items()}
            result["claims"] = {v: claim(c) for v, c in result["counts"].items()}
        return result

    out["ablation"] = study([(m.label, m) for m in ABLATION], s.runs, base=AOA_OURS.label)
    out["sensitivity"] = {k: study(v, s.runs_sensitivity) for k, v in sensitivity_methods(s).items()}

    # centre bias ---------------------------------------------------------------------
    cm = [m for m in table8_methods(s, mealpy) if ok(m)]
    cb_rows = []
    pairs = []
    for f in s.functions_centre:
        row = {"function": f, "shift_seed": shift_seed_of(f), "methods": {}}
        for m in cm:
            n = s.runs_centre_of(m)
            plain = _summary(lookup, m.cells(f, s.dim, n, s))
            shifted = _summary(lookup, m.cells(f, s.dim, n, s, shift=True))
            row["methods"][m.label] = {
                "unshifted": plain,
                "shifted": shifted,
                "ratio": _ratio(shifted["mean"], plain["mean"]),
                "median_ratio": _ratio(shifted["median"], plain["median"]),
            }
            pairs.append((row["methods"][m.label], shifted["values"], plain["values"]))
        cb_rows.append(row)
    for (entry, _, _), c in zip(pairs, compare_family([(a, b) for _, a, b in pairs]), strict=True):
        entry.update(c)  # a12 > 0.5: the shifted runs tend to be lower (better)
    labels = [m.label for m in cm]
    centre_runs = {m.label: s.runs_centre_of(m) for m in cm}
    counts = {m: count_verdicts([r["methods"][m] for r in cb_rows]) for m in labels}
    out["centre_bias"] = {
        "rows": cb_rows,
        "methods": labels,
        "runs": centre_runs,
        "functions": list(s.functions_centre),
        "dim": s.dim,
        "family": {
            "comparisons": len(pairs),
            "tested": sum(not math.isnan(e["p"]) for e, _, _ in pairs),
        },
        "geomean_ratio": {m: _geomean([r["methods"][m]["ratio"] for r in cb_rows]) for m in labels},
        "geomean_median_ratio": {
            m: _geomean([r["methods"][m]["median_ratio"] for r in cb_rows]) for m in labels
        },
        "counts": counts,
        # the rule: significantly worse shifted ("worse": shifted runs higher) on more than half
        "biased": {m: centre_biased(counts[m]["worse"], counts[m]["n"]) for m in labels},
        "package_methods": [m.label for m in cm if m.runner == "island_aoa"],
        "friedman_unshifted": ranking(
            {m: [r["methods"][m]["unshifted"]["mean"] for r in cb_rows] for m in labels},
            centre_runs,
            s.min_runs_friedman,
        ),
        "friedman_shifted": ranking(
            {m: [r["methods"][m]["shifted"]["mean"] for r in cb_rows] for m in labels},
            centre_runs,
            s.min_runs_friedman,
        ),
    }
    for key, side in (("friedman_unshifted", "unshifted"), ("friedman_shifted", "shifted")):
        if len(labels) > 1:
            out["centre_bias"][key]["leader"] = leader_reading(
                out["centre_bias"][key],
                {m: [r["methods"][m][side]["values"] for r in cb_rows] for m in labels},
            )
    return out


def _ratio(a: float, b: float) -> float:
    """``a / b`` for error means (``f_min = 0`` on every centre-bias function); inf for b = 0 < a."""
    if b == 0:
        return 1.0 if a == 0 else float("inf")
    return a / b


def _geomean(values: Sequence[float]) -> float:
    """The geometric mean of positive ratios; inf if any is inf (NaN and 0 left out)."""
    v = np.asarray(values, dtype=float)
    if np.any(np.isinf(v)):
        return float("inf")
    v = v[np.isfinite(v) & (v > 0)]
    return float(np.exp(np.mean(np.log(v)))) if v.size else float("nan")


def _seed_note(runs: int) -> str:
    return f"seed = 1000 * i + r for function Fi and run r = 0..{runs - 1}"


def curves(
    settings: Settings,
    lookup: Callable[[Cell], dict],
    methods: Sequence[Method],
    functions: Sequence[str],
    dim: int,
) -> dict[str, dict[str, tuple[np.ndarray, np.ndarray]]]:
    """Histories for :func:`~reproduction.figures.convergence_figure`."""
    s = settings
    out: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]] = {}
    for m in methods:
        out[m.label] = {}
        for f in functions:
            cells = m.cells(f, dim, s.runs_of(m) if dim == s.dim_table8 else s.runs, s)
            pop = cells[0].pop_size
            hist = _histories(lookup, cells)
            out[m.label][f] = (evaluation_grid(pop, hist.shape[1]), hist)
    return out


def machine() -> dict[str, Any]:
    """Cores, CPU, Python and library versions of this machine."""
    import importlib.metadata as md

    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions = {}
    for dist in ("numpy", "scipy", "matplotlib", "multiprocess", "cma", "pygmo", "tqdm"):
        try:
            versions[dist] = md.version(dist)
        except md.PackageNotFoundError:
            versions[dist] = None
    return {
        "cores": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "versions": versions,
        "implementation": sys.implementation.name,
    }


def finite_or_none(x: float) -> float | None:
    return x if isinstance(x, (int, float)) and math.isfinite(x) else None


# --------------------------------------------------------------------------- reproduce


FIGURE_GROUPS_30D = {
    "Table 4: unimodal functions, 30D": ("convergence-30d-F1-F7.png", _fs(1, 7)),
    "Table 5: multimodal functions, 30D": ("convergence-30d-F8-F13.png", _fs(8, 13)),
    "Table 6: fixed-dimension multimodal functions": ("convergence-F14-F18.png", _fs(14, 18)),
}


def reproduce(
    settings: Settings,
    out_dir: str,
    cache_dir: str,
    *,
    processes: int = 2,
    mealpy_env: str | None = None,
    create_mealpy_env: bool = False,
    scheduler: str | None = None,
    progress: bool = True,
    command: str = "python -m reproduction.reproduce_tables",
    log: Callable[[str], None] = print,
    readme: str | None = None,
) -> dict[str, Any]:
    """Run (or read from the cache) every cell, then write the tables, figures and results.md.

    Parameters
    ----------
    settings : Settings
        :data:`FULL` or :data:`QUICK` (or a variant of them).
    out_dir : str
        Where ``results.md``, ``results.json`` and the figures go (``docs/``).
    cache_dir : str
        The cell cache (``.cache/tables/``).
    processes : int
        Worker processes for the runs (one run per process at a time).
    mealpy_env : str, optional
        The mealpy virtual environment; without it the mealpy peers and the
        cross-check are skipped (the page says so).
    create_mealpy_env : bool
        Create ``mealpy_env`` if it does not exist yet.
    scheduler : str, optional
        A Dask scheduler address (needs ``reproduction.fanout``).
    command : str
        The command line shown in results.md.
    readme : str, optional
        A README whose results summary (between
        :data:`~reproduction.report.README_MARKERS`) is rewritten from the reading.

    Returns
    -------
    dict
        ``results`` (the numbers), ``report`` (the :class:`RunReport` as a
        dict) and ``paths`` (files written).
    """
    import time
    from dataclasses import asdict

    from island_aoa.atomic import write_text
    from reproduction.cache import CellCache, write_json_atomic
    from reproduction.figures import convergence_figure
    from reproduction.parallel import check_scheduler, run_cells
    from reproduction.peers import available as lib_available
    from reproduction.report import README_MARKERS, render_readme_summary, render_results, replace_marked

    start = time.perf_counter()
    if scheduler is not None:
        check_scheduler()  # before any work, not after the first task
    available = {lib: lib_available(lib)[0] for lib in ("cma", "pygmo")}
    for lib, ok in available.items():
        if not ok:
            log(f"note: {lib_available(lib)[1]}; its rows are left out")
    if mealpy_env is not None:
        from reproduction.mealpy_bridge import ensure_mealpy_env, read_env_marker

        if create_mealpy_env:
            ensure_mealpy_env(mealpy_env)
        elif read_env_marker(mealpy_env) is None:
            raise RuntimeError(
                f"no finished mealpy environment at {mealpy_env}; pass --create-mealpy-env to create it"
            )
        mealpy_env = os.path.abspath(mealpy_env)
    else:
        log("note: no mealpy environment given; the paper's peers and the cross-check are left out")
    mealpy = mealpy_env is not None

    cells_by_experiment = plan(settings, mealpy=mealpy, available=available)
    cells = list(dict.fromkeys(c for cs in cells_by_experiment.values() for c in cs))
    cache = CellCache(cache_dir)
    started, load_before = time.strftime("%Y-%m-%d %H:%M:%S"), os.getloadavg()[0]
    report = run_cells(
        cells,
        cache,
        processes=processes,
        mealpy_env=mealpy_env,
        scheduler=scheduler,
        progress=progress,
        desc=f"{settings.mode} runs",
    )
    log(
        f"runs: {report.requested} in all, {report.from_cache} from the cache, {report.computed} computed, "
        f"{len(report.failed)} tasks failed ({report.wall_seconds:.0f} s)"
    )
    invocations_path = os.path.join(cache_dir, f"invocations-{settings.mode}.jsonl")
    if report.computed:
        append_jsonl(
            invocations_path,
            {
                "started": started,
                "wall_seconds": report.wall_seconds,
                "computed": report.computed,
                "processes": processes,
                "load_before": load_before,
                "load_after": os.getloadavg()[0],
            },
        )
    if report.failed:
        failed_path = os.path.join(cache_dir, "failed.json")
        write_json_atomic(failed_path, report.failed)
        raise RuntimeError(
            f"{len(report.failed)} tasks failed (details in {failed_path}); the finished runs "
            f"are cached, rerun to retry. First failure:\n{report.failed[0]['traceback']}"
        )

    memo: dict[Cell, dict] = {}

    def lookup(cell: Cell) -> dict:
        if cell not in memo:
            got = cache.get(cell)
            if got is None:
                raise KeyError(f"no result for {cell}")
            memo[cell] = got
        return memo[cell]

    results = analyse(settings, lookup, mealpy=mealpy, available=available)

    os.makedirs(out_dir, exist_ok=True)
    fig_dir = os.path.join(out_dir, "figures")
    os.makedirs(fig_dir, exist_ok=True)
    prefix = "" if settings.mode == "full" else "quick-"
    figures: dict[str, str] = {}
    f_min = {}
    for title, (name, fs) in FIGURE_GROUPS_30D.items():
        fs = [f for f in fs if f in settings.functions_30d]
        if not fs:
            continue
        for f in fs:
            d = METHODS_30D[0].cells(f, settings.dim, 1, settings)[0].dim
            f_min[f] = make_problem(f, d).f_min
        path = os.path.join(fig_dir, prefix + name)
        convergence_figure(
            curves(settings, lookup, METHODS_30D, fs, settings.dim),
            fs,
            f_min,
            path,
            f"{title}: median and inter-quartile range of {settings.runs} runs",
        )
        figures[title] = os.path.relpath(path, out_dir)
    t8_methods = [m for m in table8_methods(settings, mealpy) if usable(m, mealpy, available)]
    f8 = {f: make_problem(f, settings.dim_table8).f_min for f in settings.functions_table8}
    path = os.path.join(fig_dir, prefix + "convergence-100d-table8.png")
    convergence_figure(
        curves(settings, lookup, t8_methods, settings.functions_table8, settings.dim_table8),
        settings.functions_table8,
        f8,
        path,
        f"Table 8 methods at {settings.dim_table8}D: median (band: inter-quartile range, "
        "APAOA and AOA only) of the runs",
        band=[APAOA.label, AOA_OURS.label],
    )
    figures["Table 8"] = os.path.relpath(path, out_dir)

    mealpy_versions = None
    for c in cells:
        if c.runner == "mealpy":
            mealpy_versions = lookup(c).get("versions")
            break
    meta = {
        "command": command,
        "machine": machine(),
        "invocations": _read_jsonl(invocations_path),
        "cells_total": len(cells),
        "worker_seconds": float(sum(lookup(c)["seconds"] for c in cells)),
        "processes": processes,
        "mealpy_versions": mealpy_versions,
    }
    name = "results.md" if settings.mode == "full" else "results-quick.md"
    md_path = os.path.join(out_dir, name)
    json_path = os.path.join(out_dir, name.replace(".md", ".json"))
    write_text(md_path, render_results(results, meta, figures))
    write_json_atomic(json_path, {"results": results, "settings": asdict(settings)})
    if readme is not None:
        with open(readme) as fh:
            old = fh.read()
        write_text(readme, replace_marked(old, render_readme_summary(results), README_MARKERS, name=readme))
        log(f"rewrote the results summary of {readme}")
    log(f"wrote {md_path}, {json_path} and {len(figures)} figures ({time.perf_counter() - start:.0f} s)")
    return {"results": results, "report": asdict(report), "paths": [md_path, json_path, *figures.values()]}
