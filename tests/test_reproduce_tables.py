"""The reproduction of Tables 4-8: the --quick run end to end, its cache, and its statistics.

The end-to-end tests run ``reproduction/reproduce_tables.py --quick`` twice into a
temporary directory: the first run computes every cell, the second must
compute none and write the same numbers.  mealpy's peers are included only if
``ISLAND_AOA_MEALPY_ENV`` names a finished mealpy environment.
"""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from island_aoa.benchmarks import get_benchmark
from reproduction import tables
from reproduction.cache import Cell, CellCache
from reproduction.cells import DETERMINISTIC_FIELDS, mealpy_result, run_cell
from reproduction.parallel import Task, plan_tasks, run_cells, run_task
from reproduction.peers import BudgetRecorder, available, evaluation_grid, run_scipy_de
from reproduction.pool import imap_outcomes
from reproduction.tables import QUICK, friedman, rank_sum_p, seed_of

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ["-m", "reproduction.reproduce_tables"]
MEALPY_ENV = os.environ.get("ISLAND_AOA_MEALPY_ENV")
RUNS_LINE = re.compile(r"runs: (\d+) in all, (\d+) from the cache, (\d+) computed, (\d+) tasks failed")


def run_script(*args: str, timeout: float = 1800) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["MPLBACKEND"] = "Agg"
    if not MEALPY_ENV:
        env.pop("ISLAND_AOA_MEALPY_ENV", None)
    return subprocess.run(
        [sys.executable, *SCRIPT, *args, "--no-progress"],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        cwd=ROOT,
    )


def runs_line(stdout: str) -> tuple[int, int, int, int]:
    match = RUNS_LINE.search(stdout)
    assert match, stdout
    return tuple(int(g) for g in match.groups())


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """Two --quick runs into the same cache: (first, second) as (stdout, results, markdown)."""
    base = tmp_path_factory.mktemp("repro")
    cache, out = base / "cache", base / "out"
    outputs = []
    for _ in range(2):
        proc = run_script("--quick", "--cache", str(cache), "--out", str(out))
        assert proc.returncode == 0, proc.stderr[-3000:]
        results = (out / "results-quick.json").read_text()
        outputs.append((proc.stdout, json.loads(results), results, (out / "results-quick.md").read_text()))
    return {"cache": cache, "out": out, "first": outputs[0], "second": outputs[1]}


# ------------------------------------------------------------------ end to end


@pytest.mark.slow
def test_second_run_computes_nothing_and_writes_the_same_numbers(quick):
    total, cached, computed, failed = runs_line(quick["first"][0])
    assert failed == 0 and cached == 0 and computed == total > 0
    total2, cached2, computed2, failed2 = runs_line(quick["second"][0])
    assert (total2, cached2, computed2, failed2) == (total, total, 0, 0)
    # every number of the second run (all from the cache) is the first run's (all fresh)
    assert quick["second"][2] == quick["first"][2]
    assert quick["second"][3] == quick["first"][3]


@pytest.mark.slow
def test_one_file_per_run_in_the_cache(quick):
    total = runs_line(quick["first"][0])[0]
    files = list((quick["cache"] / "cells").rglob("*.json"))
    assert len(files) == total
    assert not list((quick["cache"] / "cells").rglob("*.tmp"))


@pytest.mark.slow
def test_cached_results_equal_fresh_reruns(quick):
    cache = CellCache(quick["cache"])
    seen = {}
    for path in sorted((quick["cache"] / "cells").rglob("*.json")):
        stored = json.loads(path.read_text())
        cell = Cell.from_dict(stored["cell"])
        if cell.runner != "mealpy":
            seen.setdefault((cell.runner, cell.shift_seed is None), cell)
    assert len(seen) >= 4  # island_aoa, scipy_de, cma/pygmo where installed; shifted and not
    for cell in seen.values():
        fresh = run_cell(cell)
        stored = cache.get(cell)
        for key in DETERMINISTIC_FIELDS:
            assert fresh[key] == stored[key], (cell, key)


def _in_unit(p):
    return p is None or (isinstance(p, float) and math.isnan(p)) or 0.0 <= p <= 1.0


@pytest.mark.slow
def test_tables_4_6_rows_and_values(quick):
    res = quick["first"][1]["results"]
    t = res["tables_4_6"]
    rows = t["rows"]
    assert [r["function"] for r in rows] == list(QUICK.functions_30d)
    for r in rows:
        assert set(r["methods"]) == {"AOA", "APAOA", "APAOA 4×40"}
        for m in r["methods"].values():
            assert m["n"] == QUICK.runs == len(m["values"])
            assert all(math.isfinite(m[k]) for k in ("mean", "std", "best", "median", "worst"))
            assert m["best"] <= m["mean"] <= m["worst"] and m["std"] >= 0
            assert m["best"] >= r["f_min"] - 1e-9
        # every run's evaluations are stored, in seed order: the 4 x 40 row spends four times
        # the budget, the equal budget the same, exactly
        assert r["methods"]["APAOA"]["nfev"] == r["methods"]["AOA"]["nfev"] == [QUICK.budget] * QUICK.runs
        assert r["methods"]["APAOA 4×40"]["nfev"] == [4 * QUICK.budget] * QUICK.runs
        assert set(r["paper"]) == {"AOA", "APAOA"}
    for label in ("APAOA", "APAOA 4×40"):
        comp = t["comparisons"][label]
        assert [c["function"] for c in comp] == list(QUICK.functions_30d)
        for c in comp:
            assert 0 <= c["p"] <= c["p_holm"] <= 1 and 0 <= c["a12"] <= 1
            assert c["verdict"] == tables.verdict(c["a12"], c["p_holm"])
        assert t["counts"][label]["n"] == len(rows)


def test_f7_is_judged_by_its_noise_free_value(quick):
    rows = {r["function"]: r for r in quick["first"][1]["results"]["tables_4_6"]["rows"]}
    cache = CellCache(quick["cache"])
    for m in tables.METHODS_30D:
        cells = m.cells("F7", QUICK.dim, QUICK.runs, QUICK)
        stored = [cache.get(c) for c in cells]
        assert rows["F7"]["methods"][m.label]["values"] == [r["fun_noise_free"] for r in stored]
        # the noisy value a run reports is the noise-free one plus the least noise draw seen
        assert all(0 <= r["fun"] - r["fun_noise_free"] < 1 for r in stored)


@pytest.mark.slow
def test_table_8_ranks_and_friedman(quick):
    t8 = quick["first"][1]["results"]["table_8"]
    fr = t8["friedman_all"]
    k = len(fr["methods"])
    assert k == 9 - 2 * (not available("pygmo")[0]) - (not available("cma")[0]) + 2 * bool(MEALPY_ENV)
    assert k >= 6 and k == len(t8["methods"])
    if MEALPY_ENV:
        assert "SSA" in t8["methods"] and "MFO" in t8["methods"]
    n_f = len(QUICK.functions_table8)
    for label, ranks in fr["ranks"].items():
        assert len(ranks) == n_f
        assert all(1 <= r <= k for r in ranks)
        assert 1 <= fr["mean_rank"][label] <= k
        assert 1 <= fr["final_rank"][label] <= k
        for _f, s in t8["methods"][label]["functions"].items():
            assert math.isfinite(s["mean"]) and s["n"] == t8["methods"][label]["runs"] == len(s["nfev"])
            assert set(s["nfev"]) <= set(t8["methods"][label]["nfev"])
    for j in range(n_f):  # each function's ranks are a permutation of 1..k (ties averaged)
        assert sum(fr["ranks"][m][j] for m in fr["methods"]) == pytest.approx(k * (k + 1) / 2)
    assert _in_unit(fr["p"]) and fr["statistic"] >= 0
    assert fr["tested"] == [m for m in fr["methods"] if t8["methods"][m]["runs"] >= QUICK.min_runs_friedman]
    assert fr["untested"] == (["SSA"] if MEALPY_ENV else [])
    for label, m in t8["methods"].items():
        lo, hi = fr["intervals"][label]
        assert lo <= fr["mean_rank"][label] <= hi
        if label == "DE (scipy)":  # may stop by its own test, never spends more
            assert max(m["nfev"]) <= QUICK.budget
        elif label == "DA":  # two evaluations per individual and epoch, half the epochs
            assert m["nfev"] == [2 * QUICK.pop * (QUICK.maxiter // 2 + 1)]
        else:
            assert m["nfev"] == [QUICK.budget], label
    assert set(t8["head_to_head"]) == set(t8["methods"]) - {"APAOA"}
    ps = t8["friedman_paper_set"]["methods"]
    named = t8["friedman_paper_named"]["methods"]
    assert ps[0] == named[0] == "APAOA" and set(named) <= set(ps)
    assert not any("IMODE" in m for m in named)


@pytest.mark.slow
def test_ablation_sensitivity_and_centre_bias(quick):
    res = quick["first"][1]["results"]
    ab = res["ablation"]
    assert ab["variants"] == ["AOA", "adaptive α, 1 island", "α = 5, 4 islands", "APAOA"]
    for st in (ab, res["sensitivity"]["migration_interval"], res["sensitivity"]["migrants"]):
        k = len(st["variants"])
        assert all(1 <= r <= k for ranks in st["friedman"]["ranks"].values() for r in ranks)
        assert _in_unit(st["friedman"]["p"])
    assert res["sensitivity"]["migration_interval"]["variants"] == [f"T = {t}" for t in QUICK.intervals]
    cb = res["centre_bias"]
    assert [r["function"] for r in cb["rows"]] == list(QUICK.functions_centre)
    for r in cb["rows"]:
        assert set(r["methods"]) == set(cb["methods"])
        for m in r["methods"].values():
            assert m["ratio"] >= 0
            assert math.isfinite(m["shifted"]["mean"]) and math.isfinite(m["unshifted"]["mean"])
    # the AOA family is drawn to the centre: shifting makes it worse on the sphere
    f1 = cb["rows"][0]["methods"]
    assert f1["AOA"]["shifted"]["mean"] > 10 * f1["AOA"]["unshifted"]["mean"]
    assert (res["crosscheck"] is not None) == bool(MEALPY_ENV)


@pytest.mark.slow
def test_page_and_figures(quick):
    md = quick["first"][3]
    for heading in ("## Tables 4–6", "## Table 8", "## Ablation", "## Centre-bias check", "## Reading"):
        assert heading in md
    assert "mealpy not run" in md or MEALPY_ENV
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert len(figures) == 4
    for rel in figures:
        path = quick["out"] / rel
        assert path.stat().st_size > 1000 and path.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_the_short_reading_follows_the_numbers(quick):
    md = quick["first"][3]
    res = quick["first"][1]["results"]
    short = md.split("In short:")[1].split("In detail:")[0]
    n = len(res["tables_4_6"]["rows"])
    for label in ("APAOA", "APAOA 4×40"):
        comp = res["tables_4_6"]["comparisons"][label]
        better = sum(c["verdict"] == "better" for c in comp)
        worse = sum(c["verdict"] == "worse" for c in comp)
        expected = claim_by_hand(better, worse)
        assert (
            f"**{expected}**: significantly better on {better} of {n} functions and significantly worse "
            f"on {worse} (sign test over those {better + worse}: p = " in short
        )
    assert "**Centre bias**" in short
    t8 = res["table_8"]["friedman_all"]
    k = 1 + sum(v < t8["mean_rank"]["APAOA"] for v in t8["mean_rank"].values())  # ties share the place
    assert (
        f"APAOA is {k}{ {1: 'st', 2: 'nd', 3: 'rd'}.get(k, 'th') } by mean rank ({t8['mean_rank']['APAOA']:.2f},"
        in short
    )


def claim_by_hand(better, worse, level=0.05):
    """Rule 2 written out: the two-sided exact sign test over the functions with a significant difference."""
    n = better + worse
    if n == 0:
        return "mixed"
    k = min(better, worse)
    p = min(1.0, 2 * sum(math.comb(n, i) for i in range(k + 1)) / 2**n)
    if p < level:
        return "holds" if better > worse else "does not hold"
    return "mixed"


@pytest.mark.parametrize(
    "better, worse, verdict",
    [
        (3, 11, "mixed"),  # sign test p = 0.057
        (6, 5, "mixed"),  # p = 1
        (2, 10, "does not hold"),  # p = 0.039
        (12, 1, "holds"),
        (6, 0, "holds"),  # p = 0.031
        (5, 0, "mixed"),  # p = 0.0625: five functions can never decide
        (0, 0, "mixed"),
    ],
)
def test_the_claim_verdict_is_the_sign_test_over_the_significant_counts(better, worse, verdict):
    from reproduction.stats import claim_verdict

    assert claim_verdict(better, worse)["verdict"] == verdict == claim_by_hand(better, worse)


def _skewed_pair():
    """APAOA-like runs: mostly higher than AOA's, with one disastrous AOA run that drags its mean up."""
    rng = np.random.default_rng(5)
    apaoa = 10.0 + rng.random(30)  # every run near 10
    aoa = 1.0 + rng.random(30)  # most runs near 1 ...
    aoa[:3] = 1e4  # ... but three fail badly
    return apaoa, aoa


def test_direction_comes_from_the_ranks_when_mean_and_ranks_disagree():
    apaoa, aoa = _skewed_pair()
    assert apaoa.mean() < aoa.mean()  # the mean says APAOA is better
    c = tables.compare_family([(apaoa, aoa)])[0]
    assert c["a12"] == pytest.approx(0.1)  # 3 of 30 AOA runs are above every APAOA run
    assert c["p"] < 1e-4 and c["shift"] > 0
    assert c["verdict"] == "worse"  # the ranks: APAOA's runs are mostly higher


def test_a_skewed_row_reads_as_worse_on_the_page():
    from reproduction.report import reading

    apaoa, aoa = _skewed_pair()
    res = _minimal_results({"F1": (apaoa, aoa), "F2": (aoa, apaoa), "F3": (apaoa, aoa)})
    r = reading(res)
    assert r["equal"]["better"] == 1 and r["equal"]["worse"] == 2
    assert r["equal"]["verdict"] == "mixed" and r["equal"]["p_sign"] == 1.0  # 1 against 2 decides nothing
    assert r["mean_lower"]["APAOA"] == 2  # by the means APAOA would have "won" 2 of 3
    # F1 and F3: lower mean, runs mostly higher; F2: higher mean, runs mostly lower
    assert r["mean_against_ranks"]["APAOA"] == ["F1", "F2", "F3"]


def _minimal_results(pairs):
    """A results dict with only the parts :func:`reading` reads, built by the analysis' own helpers."""
    rows, comp = [], []
    for f, (a, b) in pairs.items():
        rows.append(
            {
                "function": f,
                "methods": {
                    "AOA": tables.summary(b),
                    "APAOA": tables.summary(a),
                    "APAOA 4×40": tables.summary(a),
                },
                "paper": {},
                "paper_comparable": True,
            }
        )
    comp = tables.compare_family(
        [(r["methods"]["APAOA"]["values"], r["methods"]["AOA"]["values"]) for r in rows]
    )
    for r, c in zip(rows, comp, strict=True):
        c["function"] = r["function"]
        c["mean_lower"] = r["methods"]["APAOA"]["mean"] < r["methods"]["AOA"]["mean"]
    comparisons = {"APAOA": comp, "APAOA 4×40": comp}
    empty_rank = tables.ranking({"APAOA": [1.0], "AOA": [2.0]}, {"APAOA": 30, "AOA": 30}, 5)
    empty_rank["leader"] = tables.leader_reading(empty_rank, {"APAOA": [[1.0, 2.0]], "AOA": [[3.0, 4.0]]})
    counts = {k: tables.count_verdicts(v) for k, v in comparisons.items()}
    no_cb = {"better": 0, "worse": 0, "no difference": 1, "not tested": 0, "n": 1}
    return {
        "tables_4_6": {
            "rows": rows,
            "comparisons": comparisons,
            "counts": counts,
            "claims": {k: tables.claim(c) for k, c in counts.items()},
        },
        "table_8": {"methods": {}},
        "ablation": {"base": "AOA", "variants": ["AOA"], "counts": {}, "claims": {}},
        "crosscheck": None,
        "centre_bias": {
            "methods": ["APAOA", "AOA"],
            "functions": ["F1"],
            "dim": 30,
            "runs": {"APAOA": 30, "AOA": 30},
            "family": {"comparisons": 2, "tested": 2},
            "geomean_ratio": {"APAOA": 1.0, "AOA": 2.0},
            "geomean_median_ratio": {"APAOA": 1.0, "AOA": 2.0},
            "counts": {"APAOA": no_cb, "AOA": no_cb},
            "biased": {"APAOA": False, "AOA": False},
            "friedman_unshifted": empty_rank,
            "friedman_shifted": empty_rank,
        },
    }


def test_scheduler_without_dask_is_a_clear_error(tmp_path, monkeypatch):
    import reproduction.parallel as parallel

    real = parallel.importlib.util.find_spec
    monkeypatch.setattr(
        parallel.importlib.util,
        "find_spec",
        lambda name, *a: None if name == "distributed" else real(name, *a),
    )
    cells = [
        Cell("island_aoa", "AOA", "F1", 5, seed=s, maxiter=5, options=(("method", "aoa"),)) for s in (0, 1)
    ]
    with pytest.raises(RuntimeError, match="Dask extra"):
        run_cells(cells, CellCache(tmp_path), processes=1, scheduler="tcp://127.0.0.1:1", progress=False)
    assert not list(tmp_path.rglob("*.json"))


@pytest.mark.slow
def test_cells_on_a_dask_scheduler_equal_local_runs(tmp_path):
    distributed = pytest.importorskip("distributed")
    cells = [
        Cell("island_aoa", "AOA", "F1", 5, seed=s, maxiter=20, options=(("method", "aoa"),))
        for s in (0, 1, 2)
    ]
    local = CellCache(tmp_path / "local")
    run_cells(cells, local, processes=1, progress=False)
    # a scheduler given by address is reached over tcp:// (inproc:// addresses are refused)
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        remote = CellCache(tmp_path / "dask")
        report = run_cells(cells, remote, processes=1, scheduler=cluster.scheduler_address, progress=False)
    assert report.computed == 3 and not report.failed
    for cell in cells:
        a, b = local.get(cell), remote.get(cell)
        assert a["fun"] == b["fun"] and a["nfev"] == b["nfev"]


# ------------------------------------------------------------------ units


def test_rank_sum_p_and_friedman_by_hand():
    assert rank_sum_p([0.0] * 4, [0.0] * 4) == 1.0
    # by hand: U = 0, mean 12.5, sd sqrt(5 * 5 * 11 / 12), continuity correction 0.5
    z = (0 - 12.5 + 0.5) / math.sqrt(5 * 5 * 11 / 12)
    assert rank_sum_p([1, 2, 3, 4, 5], [6, 7, 8, 9, 10]) == pytest.approx(math.erfc(-z / math.sqrt(2)))
    assert rank_sum_p([6, 7, 8, 9, 10], [1, 2, 3, 4, 5]) == rank_sum_p([1, 2, 3, 4, 5], [6, 7, 8, 9, 10])
    assert rank_sum_p([1, 2, 3], [1, 2, 3]) == pytest.approx(1.0)
    r = friedman({"a": [1.0, 5.0], "b": [2.0, 4.0], "c": [3.0, 3.0]})
    assert r["ranks"] == {"a": [1.0, 3.0], "b": [2.0, 2.0], "c": [3.0, 1.0]}
    assert r["mean_rank"] == {"a": 2.0, "b": 2.0, "c": 2.0}
    assert r["final_rank"] == {"a": 1, "b": 1, "c": 1}
    tied = friedman({"a": [1.0, 1.0], "b": [1.0, 2.0], "c": [float("nan"), 0.0]})
    assert tied["ranks"]["a"] == [1.5, 2.0] and tied["ranks"]["c"] == [3.0, 1.0]


def test_seeds_are_fixed_and_documented():
    assert seed_of("F1", 0) == 1000 and seed_of("F13", 29) == 13029
    cells = tables.APAOA.cells("F9", 30, 3, QUICK)
    assert [c.seed for c in cells] == [9000, 9001, 9002]
    assert tables.AOA_OURS.cells("F9", 30, 3, QUICK)[1].seed == 9001  # methods share seeds run by run
    shifted = tables.APAOA.cells("F9", 30, 1, QUICK, shift=True)[0]
    assert shifted.shift_seed == 7009 and shifted.key() != cells[0].key()
    assert tables.APAOA_PAPER_BUDGET.cells("F9", 30, 1, QUICK)[0].pop_size == 160
    da = tables.MEALPY_PEERS["DA"].cells("F9", 100, 1, QUICK)[0]
    assert da.maxiter == QUICK.maxiter // 2 and da.option["grid_maxiter"] == QUICK.maxiter


def test_equal_budget_cells_are_shared_between_tables():
    plan = tables.plan(QUICK, mealpy=False, available={"cma": True, "pygmo": True})
    shared = set(plan["tables_4_6"]) & set(plan["ablation"]) & set(plan["sensitivity"])
    assert {c.method for c in shared} == {"APAOA"}  # APAOA at the default T, one migrant
    both = set(QUICK.functions_30d) & set(QUICK.functions_ablation)
    assert set(plan["tables_4_6"]) >= {
        c for c in plan["ablation"] if c.method in ("AOA", "APAOA") and c.function in both
    }


def test_cache_rejects_a_file_of_another_cell(tmp_path):
    cache = CellCache(tmp_path)
    a = Cell("island_aoa", "AOA", "F1", 5, seed=1, maxiter=5, options=(("method", "aoa"),))
    b = Cell("island_aoa", "AOA", "F1", 5, seed=2, maxiter=5, options=(("method", "aoa"),))
    record = {"fun": 1.0, "nfev": 5, "history": [1.0], "seconds": 0.1}
    cache.put(a, record)
    cache.path(b).write_text(cache.path(a).read_text())
    assert cache.get(a) == record
    with pytest.warns(UserWarning, match="holds another cell"):
        assert cache.get(b) is None
    with pytest.warns(UserWarning, match="holds another cell"):
        assert cache.missing([a, b, a]) == [b]


def test_run_cells_counts_computed_and_cached(tmp_path):
    cache = CellCache(tmp_path)
    cells = tables.AOA_OURS.cells("F1", 5, 2, replace(QUICK, maxiter=5))
    first = run_cells(cells + cells[:1], cache, processes=1, progress=False)
    assert (first.requested, first.from_cache, first.computed) == (2, 0, 2)
    second = run_cells(cells, cache, processes=1, progress=False)
    assert (second.from_cache, second.computed) == (2, 0)


def test_budget_recorder_counts_and_refuses_an_overrun():
    rec = BudgetRecorder(get_benchmark("F1", 3), budget=5)
    rec.batch(np.ones((3, 3)))
    assert rec.scalar(np.zeros(3)) == 0.0
    with pytest.raises(RuntimeError):
        rec.batch(np.ones((2, 3)))
    out = rec.result(np.array([1, 3, 4, 5]))
    assert out["nfev"] == 4 and out["fun"] == 0.0
    assert out["history"][:3] == [3.0, 3.0, 0.0] and math.isnan(out["history"][3])


def test_scipy_de_spends_exactly_the_budget():
    out = run_scipy_de(get_benchmark("F9", 4), pop_size=8, maxiter=10, seed=1)
    assert out["nfev"] == 8 * 11 and len(out["history"]) == 10
    assert out["history"] == sorted(out["history"], reverse=True)


def test_mealpy_history_goes_on_the_evaluation_grid():
    cell = Cell(
        "mealpy",
        "mealpy-DA",
        "F1",
        10,
        seed=1,
        pop_size=4,
        maxiter=3,
        options=(("algorithm", "DA"), ("grid_maxiter", 6)),
    )
    # DA: 2 * pop evaluations at the start and per epoch: epochs end at 16, 24, 32 evaluations
    raw = {"history": [9.0, 5.0, 2.0], "nfev": 32, "best_fitness": 2.0, "solve_time": 0.1, "mealpy_nfe": 32}
    out = mealpy_result(cell, raw, evaluation_grid(4, 6))  # grid 8, 12, ..., 28
    assert all(math.isnan(v) for v in out["history"][:2])
    assert out["history"][2:] == [9.0, 9.0, 5.0, 5.0]


def test_mealpy_cells_are_batched_by_algorithm_longest_first():
    s = tables.QUICK
    cells = (
        tables.MEALPY_PEERS["SSA"].cells("F1", 100, 2, s)
        + tables.MEALPY_PEERS["ALO"].cells("F1", 100, 2, s)
        + tables.APAOA.cells("F1", 30, 1, s)
    )
    tasks = plan_tasks(cells, mealpy_env="/nowhere")
    mealpy_tasks = [t for t in tasks if t.mealpy_env]
    assert all(len({c.option["algorithm"] for c in t.cells}) == 1 for t in mealpy_tasks)
    assert sum(len(t.cells) for t in mealpy_tasks) == 4
    assert tasks[0].cells[0].option["algorithm"] == "ALO"
    assert [t.seconds for t in tasks] == sorted((t.seconds for t in tasks), reverse=True)
    with pytest.raises(ValueError):
        plan_tasks(cells)


@pytest.mark.slow
def test_a_killed_worker_is_replaced_and_its_task_sent_again():
    import signal
    import threading
    import time

    from proctree import alive, children, command_line

    # about 2 s on a free core, several times that on a loaded one: the kill lands inside it
    slow = Task((Cell("island_aoa", "AOA", "F9", 10, seed=1, maxiter=20000, options=(("method", "aoa"),)),))
    quick_task = Task((Cell("island_aoa", "AOA", "F1", 5, seed=2, maxiter=5, options=(("method", "aoa"),)),))
    victims = []

    def kill():
        time.sleep(1.0)  # the worker has started and is inside the slow run
        victims.extend(p for p in children(os.getpid()) if "spawn_main" in command_line(p))
        for pid in victims:
            os.kill(pid, signal.SIGKILL)

    killer = threading.Thread(target=kill)
    killer.start()
    done = [outcome.result() for outcome in imap_outcomes(run_task, [slow, quick_task], 1)]
    killer.join()
    assert len(victims) == 1 and not alive(victims[0])
    assert {t.cells[0].seed for t, _, _ in done} == {1, 2}
    assert all(err is None and out[0]["nfev"] > 0 for _, out, err in done)


# ------------------------------------------------------------ what a cell records


def test_a_noisy_cell_records_the_noise_free_value_at_its_best_point():
    from island_aoa import minimize
    from island_aoa.benchmarks import quartic

    cell = tables.AOA_OURS.cells("F7", 5, 1, replace(QUICK, maxiter=20))[0]
    assert ("record", "noise-free value at the best point") in cell.options
    out = run_cell(cell)
    res = minimize(
        get_benchmark("F7", 5),
        method="aoa",
        islands=1,
        pop_size=cell.pop_size,
        maxiter=20,
        migration_interval=tables.DEFAULT_MIGRATION_INTERVAL,
        seed=cell.seed,
    )
    assert out["fun"] == res.fun
    assert out["fun_noise_free"] == float(quartic(np.asarray(res.x)[None, :])[0])
    # the reported (noisy) value is the noise-free one plus the least of the noise draws seen
    assert 0 <= out["fun"] - out["fun_noise_free"] < 1
    assert tables.final_value(cell, out) == out["fun_noise_free"]
    # a noise-free function keeps its value, and records nothing more
    plain = tables.AOA_OURS.cells("F1", 5, 1, replace(QUICK, maxiter=5))[0]
    got = run_cell(plain)
    assert "fun_noise_free" not in got and tables.final_value(plain, got) == got["fun"]
    with pytest.raises(KeyError, match="fun_noise_free"):
        tables.final_value(cell, {"fun": 1.0})


def test_a_shifted_noisy_cell_measures_from_the_shifted_minimiser():
    from reproduction.cells import noise_free_value, shift_vector

    shift = shift_vector("F7", 4, 7007)
    assert noise_free_value("F7", 4, 7007, shift) == 0.0
    assert noise_free_value("F7", 4, None, shift) > 0


def test_mealpy_cells_send_their_shift_and_get_the_noise_free_value():
    from island_aoa.benchmarks import quartic
    from reproduction.cells import mealpy_job, shift_vector

    s = replace(QUICK, maxiter=4)
    shifted = tables.MEALPY_PEERS["SSA"].cells("F7", 6, 1, s, shift=True)[0]
    job = mealpy_job(shifted)
    assert job["shift"] == shift_vector("F7", 6, tables.shift_seed_of("F7")).tolist()
    assert "shift" not in mealpy_job(tables.MEALPY_PEERS["SSA"].cells("F7", 6, 1, s)[0])
    x = np.linspace(-0.5, 0.5, 6)
    raw = {
        "best_fitness": 9.0,
        "nfev": 200,
        "history": [9.0] * 4,
        "solve_time": 0.1,
        "mealpy_nfe": 201,
        "best_position": x.tolist(),
    }
    got = mealpy_result(shifted, raw, evaluation_grid(40, 4))
    assert got["fun"] == 9.0
    assert got["fun_noise_free"] == pytest.approx(float(quartic((x - job["shift"])[None, :])[0]), rel=1e-12)


# --------------------------------------------- every statistic recomputes from the JSON


def _a12_by_hand(a, b):
    wins = sum((x < y) + 0.5 * (x == y) for x in a for y in b)
    return wins / (len(a) * len(b))


def _holm_by_hand(ps):
    idx = [i for i, p in enumerate(ps) if not math.isnan(p)]
    order = sorted(idx, key=lambda i: ps[i])
    out, running = [float("nan")] * len(ps), 0.0
    for k, i in enumerate(order):
        running = max(running, min(1.0, (len(order) - k) * ps[i]))
        out[i] = running
    return out


def _p_by_hand(a, b):
    from scipy.stats import mannwhitneyu

    if len(a) < 2 or len(b) < 2:
        return float("nan")
    if len(set(a) | set(b)) == 1:
        return 1.0
    return mannwhitneyu(a, b, alternative="two-sided", method="asymptotic").pvalue


def _same(x, y):
    return (math.isnan(x) and math.isnan(y)) or x == pytest.approx(y, rel=1e-9, abs=1e-12)


def check_recomputes(res):
    """Recompute the page's statistics from the per-run values in ``res`` with scipy and by hand."""
    from scipy.stats import friedmanchisquare, rankdata

    t = res["tables_4_6"]
    for label, comp in t["comparisons"].items():
        pairs = [(r["methods"][label]["values"], r["methods"]["AOA"]["values"]) for r in t["rows"]]
        ps = [_p_by_hand(a, b) for a, b in pairs]
        for c, (a, b), p, q in zip(comp, pairs, ps, _holm_by_hand(ps), strict=True):
            assert _same(c["p"], p) and _same(c["p_holm"], q)
            assert c["a12"] == pytest.approx(_a12_by_hand(a, b))
            assert c["mean_lower"] == (np.mean(a) < np.mean(b))
        for r in t["rows"]:
            m = r["methods"][label]
            assert m["mean"] == pytest.approx(np.mean(m["values"])) and m["best"] == min(m["values"])
    t8 = res["table_8"]
    fs = t8["functions"]
    # Holm over the whole head-to-head family of Table 8
    pairs = [
        (t8["methods"]["APAOA"]["functions"][f]["values"], t8["methods"][m]["functions"][f]["values"])
        for m in t8["head_to_head"]
        for f in fs
    ]
    ps = [_p_by_hand(a, b) for a, b in pairs]
    flat = [c for m in t8["head_to_head"] for c in t8["head_to_head"][m]]
    for c, p, q in zip(flat, ps, _holm_by_hand(ps), strict=True):
        assert _same(c["p"], p) and _same(c["p_holm"], q)
    # Friedman: ranks of the per-function means, the test over the methods with enough runs
    fa = t8["friedman_all"]
    means = {m: [np.mean(t8["methods"][m]["functions"][f]["values"]) for f in fs] for m in fa["methods"]}
    table = np.array([means[m] for m in fa["methods"]])
    ranks = np.column_stack([rankdata(table[:, j]) for j in range(len(fs))])
    for i, m in enumerate(fa["methods"]):
        assert fa["mean_rank"][m] == pytest.approx(ranks[i].mean())
    tested = [m for m in fa["methods"] if t8["methods"][m]["runs"] >= t8["min_runs_friedman"]]
    assert fa["tested"] == tested
    if len(tested) >= 3 and len(fs) >= 2:
        assert fa["p"] == pytest.approx(friedmanchisquare(*[means[m] for m in tested]).pvalue)
    cb = res["centre_bias"]
    pairs = [
        (r["methods"][m]["shifted"]["values"], r["methods"][m]["unshifted"]["values"])
        for r in cb["rows"]
        for m in cb["methods"]
    ]
    ps = [_p_by_hand(a, b) for a, b in pairs]
    flat = [r["methods"][m] for r in cb["rows"] for m in cb["methods"]]
    for c, p, q in zip(flat, ps, _holm_by_hand(ps), strict=True):
        assert _same(c["p"], p) and _same(c["p_holm"], q)


def test_the_quick_page_statistics_recompute_from_its_json(quick):
    check_recomputes(quick["first"][1]["results"])


def test_the_committed_page_statistics_recompute_from_its_json():
    committed = json.loads((ROOT / "docs" / "results.json").read_text())["results"]
    if "comparisons" not in committed["tables_4_6"]:
        pytest.skip("docs/results.json predates per-run values; regenerate it from the cache")
    check_recomputes(committed)
    # and the page shows what the JSON says
    md = (ROOT / "docs" / "results.md").read_text()
    eq = committed["tables_4_6"]["counts"]["APAOA"]
    assert f"significantly better on {eq['better']} of {eq['n']} functions" in md


def test_doctests_of_the_reproduction_modules():
    import doctest

    from reproduction import cells, report, stats

    for module in (stats, tables, report, cells):
        failed, attempted = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert attempted > 0 and failed == 0, module.__name__


def test_an_infinite_centre_bias_factor_reads_without_bound():
    from reproduction.report import _environment

    template = (ROOT / "reproduction" / "templates" / "results.md.j2").read_text()
    macro = template[template.index("{% macro cb_entry(e) -%}") :]
    macro = macro[: macro.index("{%- endmacro %}") + len("{%- endmacro %}")]
    entry = {"method": "M1", "worse": 5, "n": 5, "runs": 10, "factor": math.inf, "finite": False}
    entry |= {"median_factor": 200.0, "median_finite": True}
    text = _environment().from_string(macro + "{{ cb_entry(e) }}").render(e=entry)
    assert text == "M1 (5 of 5, 10 runs a side; without bound and 2.00e+02)"
    committed = (ROOT / "docs" / "results.md").read_text()
    assert "by inf" not in committed and "; inf and" not in committed


# --------------------------------------- every verdict recomputes from the JSON by its rule


def _verdicts_by_hand(pairs):
    """Rule 1 written out over one family: rank-sum p, Holm, direction from A; "not tested" for NaN p."""
    ps = [_p_by_hand(a, b) for a, b in pairs]
    out = []
    for (a, b), q in zip(pairs, _holm_by_hand(ps), strict=True):
        a12 = _a12_by_hand(a, b)
        if math.isnan(q):
            out.append("not tested")
        elif q < 0.05 and a12 != 0.5:
            out.append("better" if a12 > 0.5 else "worse")
        else:
            out.append("no difference")
    return out


def _intervals_by_hand(ranks, resamples=2000, seed=0):
    names = list(ranks)
    table = np.array([ranks[n] for n in names], dtype=float)
    picks = np.random.default_rng(seed).integers(0, table.shape[1], size=(resamples, table.shape[1]))
    means = table[:, picks].mean(axis=2)
    low, high = np.percentile(means, [2.5, 97.5], axis=1)
    return {n: (low[i], high[i]) for i, n in enumerate(names)}


def _leader_by_hand(mean_rank, ranks, values):
    """Rule 3 written out: (leader, verdict, tied_with) from per-function ranks and runs."""
    order = sorted(mean_rank, key=lambda m: (mean_rank[m], m))
    iv = _intervals_by_hand(ranks)
    lead = order[0]
    separated = {}
    for m in order[1:]:
        v = _verdicts_by_hand(list(zip(values[lead], values[m], strict=True)))
        wins, losses = v.count("better"), v.count("worse")
        apart = iv[lead][1] < iv[m][0]
        separated[m] = apart or (claim_by_hand(wins, losses) == "holds")
    if len(order) == 1 or separated[order[1]]:
        return lead, "first", []
    return lead, "tied first", [m for m in order[1:] if not separated[m]]


def _centre_bias_by_hand(cb):
    """Rule 1 over the whole centre-bias check (one Holm family): per method, its verdict on each function."""
    methods = cb["methods"]
    pairs = [
        (r["methods"][m]["shifted"]["values"], r["methods"][m]["unshifted"]["values"])
        for r in cb["rows"]
        for m in methods
    ]
    flat = _verdicts_by_hand(pairs)
    return {m: flat[i :: len(methods)] for i, m in enumerate(methods)}


def _leader_phrase(lead, verdict, tied):
    return f"**{lead} is {verdict}" + (f" with {', '.join(tied)}" if tied else "") + "**"


def check_verdicts(res, md):
    """Every verdict of ``res`` (and of the page ``md``) recomputed from the per-run values by the rules."""
    # rule 2 on Tables 4-6
    t = res["tables_4_6"]
    for label, claim in t["claims"].items():
        pairs = [(r["methods"][label]["values"], r["methods"]["AOA"]["values"]) for r in t["rows"]]
        v = _verdicts_by_hand(pairs)
        expected = claim_by_hand(v.count("better"), v.count("worse"))
        assert claim["verdict"] == expected, label
        assert (claim["better"], claim["worse"]) == (v.count("better"), v.count("worse"))
        assert f"**{expected}**: significantly better on {v.count('better')} of {len(v)} functions" in md
    # rule 3 on Table 8's three rankings, and rule 2 on its head to head
    t8 = res["table_8"]
    fs = t8["functions"]
    for key in ("friedman_all", "friedman_paper_set", "friedman_paper_named"):
        r = t8[key]
        if len(r["methods"]) < 2:  # the paper's set without mealpy: APAOA alone
            assert "leader" not in r
            continue
        values = {m: [t8["methods"][m]["functions"][f]["values"] for f in fs] for m in r["methods"]}
        got = _leader_by_hand(r["mean_rank"], r["ranks"], values)
        led = r["leader"]
        assert (led["leader"], led["verdict"], led["tied_with"]) == got, key
        assert _leader_phrase(*got) in md, key
    for m, claim in t8["head_to_head_claims"].items():
        v = [c["verdict"] for c in t8["head_to_head"][m]]
        expected = (
            "not tested"
            if v.count("not tested") == len(v)
            else claim_by_hand(v.count("better"), v.count("worse"))
        )
        assert claim["verdict"] == expected, m
        shown = {"holds": "**holds**", "does not hold": "**does not hold**"}.get(expected, expected)
        assert re.search(rf"^\| {re.escape(m)} \|.*\| {re.escape(shown)} \|$", md, re.M), m
    # rule 4 on the centre-bias check, and rule 3 on its two rankings
    cb = res["centre_bias"]
    for m, verdicts in _centre_bias_by_hand(cb).items():
        worse = verdicts.count("worse")
        biased = 2 * worse > len(cb["rows"])
        assert cb["biased"][m] == biased and cb["counts"][m]["worse"] == worse, m
        untested = verdicts.count("not tested") == len(cb["rows"])
        reading = "not tested" if untested else "**centre-biased**" if biased else "not shown"
        assert re.search(rf"^\| {re.escape(m)} \| .* \| {re.escape(reading)} \|$", md, re.M), m
    for key, side in (("friedman_unshifted", "unshifted"), ("friedman_shifted", "shifted")):
        r = cb[key]
        values = {m: [row["methods"][m][side]["values"] for row in cb["rows"]] for m in cb["methods"]}
        got = _leader_by_hand(r["mean_rank"], r["ranks"], values)
        assert (r["leader"]["leader"], r["leader"]["verdict"], r["leader"]["tied_with"]) == got, key
        assert _leader_phrase(*got) in md, key
    # rule 2 on the ablation
    ab = res["ablation"]
    for variant, claim in ab["claims"].items():
        v = [c["verdict"] for c in ab["vs_base"][variant]]
        assert claim["verdict"] == claim_by_hand(v.count("better"), v.count("worse")), variant


def test_the_quick_page_verdicts_follow_the_rules(quick):
    check_verdicts(quick["first"][1]["results"], quick["first"][3])


def test_the_committed_verdicts_follow_the_rules():
    committed = json.loads((ROOT / "docs" / "results.json").read_text())["results"]
    if "claims" not in committed["tables_4_6"]:
        pytest.skip("docs/results.json predates the written rules; regenerate it from the cache")
    check_verdicts(committed, (ROOT / "docs" / "results.md").read_text())


def test_the_readme_summary_is_generated_from_the_committed_results():
    from reproduction.report import README_MARKERS, render_readme_summary

    committed = json.loads((ROOT / "docs" / "results.json").read_text())["results"]
    if "claims" not in committed["tables_4_6"]:
        pytest.skip("docs/results.json predates the written rules; regenerate it from the cache")
    readme = (ROOT / "README.md").read_text()
    block = readme.split(README_MARKERS[0] + "\n")[1].split(README_MARKERS[1])[0]
    assert block == render_readme_summary(committed)
    # the README's only centre-bias figures are those of the generated block
    outside = readme.replace(block, "")
    assert "centre" not in outside.split("## Documents")[0].lower() or not re.search(
        r"centre[^\n]*\d", outside.split("## Documents")[0]
    )


def test_the_minimize_docstring_states_the_committed_centre_bias_counts():
    """The Notes of ``minimize``: shifted significantly worse on all five for AOA and APAOA, four for PSO,
    none for GA and ACO_R, 15 runs a side; recomputed here from the per-run values."""
    from island_aoa.optimize import minimize

    committed = json.loads((ROOT / "docs" / "results.json").read_text())["results"]
    if "claims" not in committed["tables_4_6"]:
        pytest.skip("docs/results.json predates the written rules; regenerate it from the cache")
    cb = committed["centre_bias"]
    worse = {m: verdicts.count("worse") for m, verdicts in _centre_bias_by_hand(cb).items()}
    assert [r["function"] for r in cb["rows"]] == ["F1", "F5", "F9", "F10", "F11"] and cb["dim"] == 30
    assert {m: worse[m] for m in ("AOA", "APAOA", "PSO", "GA", "ACO_R")} == {
        "AOA": 5,
        "APAOA": 5,
        "PSO": 4,
        "GA": 0,
        "ACO_R": 0,
    }
    assert all(cb["runs"][m] == 15 for m in ("AOA", "APAOA", "PSO", "GA", "ACO_R"))
    doc = " ".join(minimize.__doc__.split())
    assert (
        "significantly worse than the unshifted ones on all five functions for AOA and APAOA, on four "
        "for the package's PSO and on none for GA and ACO_R" in doc
    )


def test_the_figures_of_algorithm_md_section_9_are_the_settings():
    """docs/algorithm.md §9 states settings, not results; each figure it gives is checked here."""
    from island_aoa.optimize import DEFAULT_MIGRATION_INTERVAL
    from reproduction.mealpy_bridge import MEALPY_ALGORITHMS
    from reproduction.stats import rank_sum_p

    text = (ROOT / "docs" / "algorithm.md").read_text()
    section = " ".join(text[text.index("## 9. Reproducing") :].split())
    full = tables.FULL
    assert f"{full.pop} × {full.maxiter + 1} = {full.budget:,}" in section
    assert f"(T = {DEFAULT_MIGRATION_INTERVAL}, one migrant)" in section
    assert f"`archive_size` we pass ({MEALPY_ALGORITHMS['IMODE'].params['archive_size']})" in section
    assert f"makes {full.runs_crosscheck} runs per side" in section
    centre = {m.label: full.runs_centre_of(m) for m in tables.table8_methods(full, True)}
    assert centre.pop("ALO") == 1 and min(centre.values()) == 10
    assert "at least 10 runs per function and shift" in section
    p3, p5 = rank_sum_p([1, 2, 3], [4, 5, 6]), rank_sum_p([1, 2, 3, 4, 5], [6, 7, 8, 9, 10])
    assert f"with 3 runs a side the smallest rank-sum p is {p3:.2f}" in section
    assert f"with 5 it is {p5:.3f}" in section
    assert p3 > 0.05 and 4 * p5 < 0.05 < 5 * p5  # "only if it is multiplied by 4 or less"
    assert "only if it is multiplied by 4 or less" in section


def test_a_convergence_figure_with_spare_panels(tmp_path):
    """Five functions on a grid of four columns: the second row has three spare panels."""
    from reproduction.figures import convergence_figure

    nfev = np.array([40, 80, 120])
    hist = np.array([[3.0, 2.0, 1.0], [4.0, 2.5, 0.5]])
    functions = ["F1", "F2", "F3", "F4", "F5"]
    curves = {"A": {f: (nfev, hist) for f in functions}}
    path = tmp_path / "five.png"
    convergence_figure(curves, functions, dict.fromkeys(functions, 0.0), path, "five panels")
    assert path.stat().st_size > 0
