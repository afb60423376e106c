"""reproduction/bench_step.py: its --quick mode end to end, and the committed page is generated from its JSON."""

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_bench_step_quick_writes_json_and_a_page_rendered_from_it(tmp_path):
    out_json, out_md = tmp_path / "step.json", tmp_path / "step.md"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "reproduction.bench_step",
            "--quick",
            "--json",
            str(out_json),
            "--markdown",
            str(out_md),
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads(out_json.read_text())
    for key in ("apaoa ask", "aoa ask", "apaoa iteration", "aoa iteration"):
        assert data["step"][key]["median"] > 0
    assert data["limit"]["candidates"]["median"] > data["limit"]["one pass"]["median"] > 0
    for method in ("apaoa", "aoa"):
        assert list(data["parts"][method]) == [
            "draws",
            "alpha and MOP",
            "candidates",
            "evaluation",
            "tell and best",
        ]
        assert all(t["median"] > 0 and t["runs"] == 3 for t in data["parts"][method].values())
    assert data["imports"]["island_aoa"]["import"]["median"] > 0
    assert data["figures"]["import_ratio"] > 0 and data["figures"]["mealpy_ratio"] is None
    assert len(data["load_before"]) == 3
    page = out_md.read_text()
    assert "quick mode" in page and "| APAOA step (`ask`) |" in page
    assert "## Where the step's time goes" in page and "| alpha and MOP |" in page
    assert f"{data['figures']['step_ratio']:.2f}×" in page
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # written atomically

    again = tmp_path / "again.md"
    render = [sys.executable, "-m", "reproduction.bench_step", "--render", "--json", str(out_json)]
    subprocess.run([*render, "--markdown", str(again)], check=True, capture_output=True, timeout=60)
    assert again.read_text() == page


def test_committed_page_is_the_rendering_of_the_committed_json():
    from reproduction.bench import render_markdown

    data = json.loads((ROOT / "docs" / "performance-step.json").read_text())
    assert (ROOT / "docs" / "performance-step.md").read_text() == render_markdown(data)
    assert not data["settings"]["quick"]


def test_performance_page_shows_the_committed_step_figures():
    from reproduction.bench import performance_section

    data = json.loads((ROOT / "docs" / "performance-step.json").read_text())
    assert performance_section(data) in (ROOT / "docs" / "performance.md").read_text()


def test_committed_step_targets_follow_the_rule():
    """Each target of performance-step.md, recomputed from the JSON: met only if median/median and
    best/best both pass, not met if both fail, otherwise not shown on this host."""
    from reproduction.bench import TARGETS, figures, target_rows

    data = json.loads((ROOT / "docs" / "performance-step.json").read_text())
    step, imports, mealpy = data["step"], data["imports"], data["mealpy"]
    raw = {
        "mealpy_ratio": [mealpy["mealpy"][k] / mealpy["ours"]["apaoa"][k] for k in ("median", "best")],
        "step_ratio": [step["apaoa ask"][k] / step["aoa ask"][k] for k in ("median", "best")],
        "iteration_ratio": [
            step["apaoa iteration"][k] / step["aoa iteration"][k] for k in ("median", "best")
        ],
        "import_ratio": [
            imports["island_aoa"]["import"][k] / imports["numpy"]["import"][k] for k in ("median", "best")
        ],
    }
    page = (ROOT / "docs" / "performance-step.md").read_text()
    for (key, _, bound, direction), row in zip(TARGETS, target_rows(figures(data)), strict=True):
        passes = [x >= bound if direction == ">=" else x <= bound for x in raw[key]]
        expected = "met" if all(passes) else "not met" if not any(passes) else "not shown on this host"
        assert row[4] == expected, key
        assert f"| {row[0]} | {row[1]} | {row[2]} | {row[3]} |" in page
    # the committed figures: the mealpy target is not shown (42.1x median, 37.8x best against 40x)
    assert raw["mealpy_ratio"][0] >= 40 > raw["mealpy_ratio"][1]


def test_minimize_calls_a_rowwise_objective_once_per_iteration_for_every_island():
    """What the mealpy comparison's page says about how this package evaluates F1."""
    import numpy as np

    import island_aoa
    from island_aoa.benchmarks import get_benchmark
    from island_aoa.problem import Problem

    f1 = get_benchmark("F1", 30)
    assert f1.rowwise
    calls = []

    def counted(X):
        calls.append(X.shape[0])
        return f1.evaluate(X)

    res = island_aoa.minimize(Problem(counted, f1.bounds, rowwise=True), pop_size=40, maxiter=20, seed=0)
    assert len(calls) == 21 and set(calls) == {40} and res.nfev == 21 * 40
    assert np.isfinite(res.fun)
