"""The timing experiment's quick mode: it runs, and its report has the expected structure."""

import importlib.util
import json
import os
from pathlib import Path

import numpy as np
import pytest

from benchmarks import timing

ROOT = Path(__file__).resolve().parents[1]


def test_busy_objective_costs_a_fixed_amount_of_work():
    problem = timing.busy_problem(1e-4, timing.calibrate(repeats=2))
    X = np.ones((3, timing.DIM))
    np.testing.assert_array_equal(problem.evaluate(X), (X**2).sum(axis=1))
    assert problem.function.loops >= 1
    assert timing.cost_per_evaluation(problem) > 2e-5  # work, not an empty loop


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
def test_quick_run_and_report(tmp_path, quick_result):
    result = quick_result
    assert result["quick"] and result["repeats"] == 1 and result["pygmo"] is None
    assert [r["name"] for r in result["costs"]] == list(timing.COSTS)
    for row in result["costs"]:
        assert row["identical"]  # every worker count gave the same result
        assert set(row["workers"]) == {1, 2, 4} and row["workers"][1]["speedup"] == 1.0
        assert all(w["best"] > 0 for w in row["workers"].values())
    assert result["ceiling"]["speedup"] > 0
    assert result["overhead"]["workers"] == 2 and result["overhead"]["round_trip"]["best"] > 0
    assert set(result["startup"]) == {"forkserver"} and result["startup"]["forkserver"]["first"] > 0
    faults = result["faults"]
    assert faults["processes_left_after_death"] == 0 and faults["death_to_error"]["best"] < 2.0
    md, png = timing.write_report(result, tmp_path / "performance.md")
    assert png == tmp_path / "performance-speedup.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = md.read_text()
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
    assert f"{os.cpu_count()} cores" in text and "multiprocess" in text and "numpy" in text
    assert "| 1 ms |" in text and "--quick" in text
    assert not [
        p for p in tmp_path.iterdir() if p.name.endswith(".tmp")
    ]  # atomic writes leave nothing behind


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
    spec = importlib.util.spec_from_file_location("timing_script", ROOT / "scripts" / "timing.py")
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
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
    assert json.loads((tmp_path / "perf.json").read_text())["quick"] is True
    with pytest.raises(SystemExit):
        script.main(["--repeats", "0"])
