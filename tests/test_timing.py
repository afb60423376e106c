"""The timing experiment's quick mode: its figures are consistent, and the page shows exactly its data."""

import importlib
import json
from pathlib import Path

import numpy as np
import pytest

from reproduction import timing

ROOT = Path(__file__).resolve().parents[1]


def test_busy_objective_costs_a_fixed_amount_of_work():
    problem = timing.busy_problem(1e-4, timing.calibrate(repeats=2))
    X = np.ones((3, timing.DIM))
    np.testing.assert_array_equal(problem.evaluate(X), (X**2).sum(axis=1))
    assert problem.function.loops >= 1
    # the work grows with the loops (ten times the loops, clearly more time; best of 5 against load)
    small = timing.Problem(timing.BusySphere(2_000), problem.bounds)
    large = timing.Problem(timing.BusySphere(20_000), problem.bounds)
    assert timing.cost_per_evaluation(large, repeats=5) > 3 * timing.cost_per_evaluation(small, repeats=5)


def test_costs_registry_is_a_plain_dict_later_code_can_extend():
    assert list(timing.COSTS)[:5] == ["sphere", "0.1 ms", "1 ms", "10 ms", "path (paper7)"]
    extra = timing.Cost("tiny", lambda rate: timing.busy_problem(1e-5, rate), maxiter=10, quick_maxiter=2)
    timing.register_cost(extra)
    try:
        assert timing.COSTS["tiny"] is extra
    finally:
        del timing.COSTS["tiny"]


@pytest.fixture(scope="module")
def quick_result():
    return timing.run_timing(quick=True, pygmo=False)


@pytest.mark.slow
def test_quick_figures_are_consistent(quick_result):
    result = quick_result
    assert result["quick"] and result["repeats"] == 1 and result["pygmo"] is None
    assert [r["name"] for r in result["costs"]] == list(timing.COSTS)
    for row in result["costs"]:
        cost = timing.COSTS[row["name"]]
        assert row["identical"]  # every worker count gave the same result
        assert row["maxiter"] == cost.quick_maxiter
        assert row["nfev"] == timing.POP_SIZE * (cost.quick_maxiter + 1)
        assert set(row["workers"]) == {1, 2, 4}
        base = row["workers"][1]["best"]
        for w in row["workers"].values():
            assert w["best"] == min(w["times"]) and w["spread"] == max(w["times"]) - min(w["times"])
            assert w["speedup"] == base / w["best"]
        assert row["per_eval"] > 0
    # the busy objectives do ten times the work from one to the next
    per_eval = {r["name"]: r["per_eval"] for r in result["costs"]}
    assert per_eval["10 ms"] > per_eval["1 ms"] > per_eval["0.1 ms"]
    c = result["ceiling"]
    assert 0 < c["speedup"] <= 2.5 and c["seconds"] == pytest.approx(0.05)
    o = result["overhead"]
    assert o["workers"] == 2 and o["epochs"] == 100
    diffs = [p - s for p, s in zip(o["processes"]["times"], o["serial"]["times"], strict=True)]
    assert o["per_epoch"]["best"] == pytest.approx(min(diffs) / o["epochs"])
    assert 0 < o["round_trip"]["best"] < o["processes"]["best"]
    assert set(result["startup"]) == {"forkserver"}
    # "first" includes starting the fork server only when none runs yet; in a test session an
    # earlier test has started it, so the first start is no slower than the others by design
    assert result["startup"]["forkserver"]["first"] > 0 and result["startup"]["forkserver"]["best"] > 0
    faults = result["faults"]
    assert faults["processes_left_after_death"] == 0 and faults["processes_left_after_interrupt"] == 0
    assert max(faults["death_to_error"]["times"]) < timing.TARGETS["death_to_error_s"]
    assert result["load_before"] is None or len(result["load_before"]) == 3
    # the targets table is worked out from these figures, by the written rule
    targets = {what: (measured, reading) for what, _, measured, reading in timing.check_targets(result)}
    w = next(r for r in result["costs"] if r["name"] == "1 ms")["workers"]
    best = w[1]["best"] / w[2]["best"]
    median = float(np.median(w[1]["times"]) / np.median(w[2]["times"]))
    ceiling = result["ceiling"]["speedup"]
    measured, reading = targets["speedup, 2 workers over 1, ~1 ms per evaluation"]
    assert measured == f"median/median {median:.2f}×, best/best {best:.2f}× (ceiling {ceiling:.2f}×)"
    assert reading == speedup_reading_by_hand(median, best, ceiling, timing.TARGETS["speedup_2_workers_1ms"])


def speedup_reading_by_hand(median, best, ceiling, bound):
    """The rule, written out: met only if both figures pass and neither exceeds the ceiling."""
    if ceiling < bound or max(median, best) > ceiling:
        return "not shown on this host"
    if median >= bound and best >= bound:
        return "met"
    if median < bound and best < bound:
        return "not met"
    return "not shown on this host"


def test_the_committed_targets_follow_the_rule():
    """Every reading of docs/performance.md's targets, recomputed from docs/performance.json."""
    data = timing.read_page_data(ROOT / "docs" / "performance.json")
    latest = data["measurements"][-1]
    page = (ROOT / "docs" / "performance.md").read_text()
    rows = timing.check_targets(latest)
    assert rows, "no targets"
    for what, target, measured, reading in rows:
        shown = {"not met": "**not met**"}.get(reading, reading)
        assert f"| {what} | {target} | {measured} | {shown} |" in page
    w = timing._row_for(latest, "1 ms")["workers"]
    median = float(np.median(w[1]["times"]) / np.median(w[2]["times"]))
    best = min(w[1]["times"]) / min(w[2]["times"])
    ceiling = min(latest["ceiling"]["serial"]["times"]) / min(latest["ceiling"]["parallel"]["times"])
    by_hand = speedup_reading_by_hand(median, best, ceiling, timing.TARGETS["speedup_2_workers_1ms"])
    assert dict((r[0], r[3]) for r in rows)["speedup, 2 workers over 1, ~1 ms per evaluation"] == by_hand
    per_epoch = latest["overhead"]["per_epoch"]["times"]
    ok = max(float(np.median(per_epoch)), min(per_epoch)) <= timing.TARGETS["overhead_per_epoch_s"]
    assert (
        dict((r[0], r[3]) for r in rows)["coordination overhead per epoch, 4 islands on 2 workers"] == "met"
    ) == ok


@pytest.mark.slow
def test_the_page_shows_exactly_its_data(tmp_path, quick_result):
    md, png, data_path = timing.write_report(quick_result, tmp_path / "performance.md")
    assert png == tmp_path / "performance-speedup.png" and data_path == tmp_path / "performance.json"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = md.read_text()
    data = json.loads(data_path.read_text())
    (m,) = data["measurements"]
    for heading in (
        "## Targets",
        "## Wall time and speedup by objective cost",
        "## Coordination overhead per epoch",
        "## Start-up",
        "## Faults",
        "## Beside pygmo's mp_island",
        "performance-speedup.png",
    ):
        assert heading in text
    # every cost row of the page is the data's, figure for figure
    for row in m["costs"]:
        w = row["workers"]
        cells = [row["name"], timing._ms(row["per_eval"]), str(row["maxiter"]), str(row["nfev"])]
        cells += [timing._fmt_time(w[k]) for k in ("1", "2", "4")]
        cells += [f"{w['2']['speedup']:.2f}×", f"{w['4']['speedup']:.2f}×"]
        assert "| " + " | ".join(cells) + " |" in text
    assert f"{m['ceiling']['speedup']:.2f}× faster" in text
    assert str(m["load_before"]) in text and str(m["load_after"]) in text
    assert "--quick" in text and "freer machine" not in text
    # rendering again from the data alone gives the same page
    again = tmp_path / "again.md"
    timing.write_report(None, again, data_path)
    assert again.read_text() == text.replace("performance-speedup.png", "again-speedup.png")
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]  # atomic writes only


@pytest.mark.slow
def test_a_measurement_of_some_costs_keeps_its_own_header(tmp_path, quick_result):
    import copy

    data = timing.add_measurement({"format": timing.PAGE_FORMAT, "measurements": []}, quick_result)
    partial = copy.deepcopy(quick_result)
    partial["costs"] = [r for r in partial["costs"] if r["name"] == "path (paper7)"]
    partial["load_before"], partial["command"] = [9.5, 9.0, 8.5], "python -m reproduction.timing --costs path"
    data = timing.add_measurement(data, partial)
    assert len(data["measurements"]) == 2
    text = timing.render_page(data)
    # the path row shows with the partial measurement's load; the rest under its own header
    assert "[9.5, 9.0, 8.5]" in text and "### Measured separately: sphere" in text
    # a new full measurement re-times every row: both older ones drop out
    data = timing.add_measurement(data, quick_result)
    assert len(data["measurements"]) == 1


@pytest.mark.slow
def test_speedups_above_the_measured_ceiling_are_called_noise(quick_result):
    import copy

    result = copy.deepcopy(quick_result)
    ceiling = result["ceiling"]["speedup"]
    for k, row in enumerate(result["costs"]):
        row["workers"][2]["speedup"] = ceiling + 0.25 if k == 0 else min(ceiling, 1.0) * 0.5
    data = timing.add_measurement({"format": timing.PAGE_FORMAT, "measurements": []}, result)
    text = timing.render_page(data)
    first = result["costs"][0]["name"]
    assert f"The 2-worker speedups of {first} ({ceiling + 0.25:.2f}×) came out above the ceiling" in text
    assert "bounds every 2-worker speedup" not in text
    for row in result["costs"]:
        row["workers"][2]["speedup"] = ceiling
    text = timing.render_page(
        timing.add_measurement({"format": timing.PAGE_FORMAT, "measurements": []}, result)
    )
    assert "The ceiling above bounds every 2-worker speedup of this measurement." in text


def test_a_malformed_page_data_file_is_named(tmp_path):
    bad = tmp_path / "performance.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match=r"performance\.json"):
        timing.read_page_data(bad)
    bad.write_text(json.dumps({"format": timing.PAGE_FORMAT, "measurements": [{"costs": "x"}]}))
    with pytest.raises(ValueError, match="measurement 0"):
        timing.read_page_data(bad)
    with pytest.raises(ValueError, match="no measurement"):
        timing.write_report(None, tmp_path / "p.md", tmp_path / "missing.json")


@pytest.mark.slow
def test_pygmo_comparison_when_installed():
    pytest.importorskip("pygmo")
    out = timing.time_pygmo(
        [timing.COSTS["sphere"]], timing.calibrate(repeats=2), repeats=1, quick=True, workers=(1, 2)
    )
    (row,) = out["rows"]
    assert row["name"] == "sphere" and set(row["workers"]) == {1, 2} and row["workers"][1]["speedup"] == 1.0
    assert out["overhead"]["pool"] == 2 and out["overhead"]["rounds"] == 20


@pytest.mark.slow
def test_script_is_a_thin_wrapper(tmp_path, monkeypatch, capsys, quick_result):
    script = importlib.import_module("reproduction.timing")
    asked = {}

    def fake_run_timing(**kwargs):
        asked.update(kwargs)
        return quick_result

    monkeypatch.setattr(script, "run_timing", fake_run_timing)
    out = tmp_path / "perf.md"
    assert (
        script.main(
            [
                "--quick",
                "--no-pygmo",
                "--costs",
                "sphere",
                "1 ms",
                "--out",
                str(out),
                "--json",
                str(tmp_path / "perf.json"),
            ]
        )
        == 0
    )
    assert asked["quick"] and asked["pygmo"] is False and asked["costs"] == ["sphere", "1 ms"]
    assert "coordination overhead per epoch" in capsys.readouterr().out
    assert out.exists() and (tmp_path / "perf-speedup.png").exists()
    (m,) = json.loads((tmp_path / "perf.json").read_text())["measurements"]
    assert m["quick"] is True and m["command"].startswith("python -m reproduction.timing --quick")
    page = out.read_text()
    assert script.main(["--render", "--out", str(out), "--json", str(tmp_path / "perf.json")]) == 0
    assert out.read_text() == page
    with pytest.raises(SystemExit):
        script.main(["--repeats", "0"])
    with pytest.raises(SystemExit):
        script.main(["--render"])
