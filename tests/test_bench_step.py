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
