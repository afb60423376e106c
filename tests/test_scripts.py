"""The scripts' --quick modes: they run end to end and print what they measured."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def run_script(name, *args, timeout=120):
    proc = subprocess.run(
        [sys.executable, str(SCRIPTS / name), *args], capture_output=True, text=True, timeout=timeout
    )
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.mark.slow
def test_bench_step_quick_prints_iteration_and_run_costs():
    out = run_script("bench_step.py", "--quick")
    for method in ("apaoa", "aoa"):
        assert re.search(rf"one {method}\s+iteration: best\s+[\d.]+ us", out)
        assert re.search(rf"full {method}\s+run\s+: best\s+[\d.]+ ms", out)


@pytest.mark.slow
def test_migration_interval_study_quick_prints_a_ranked_table():
    out = run_script("study_migration_interval.py", "--quick", "--intervals", "5", "50")
    assert "| F1 |" in out and "| F10 |" in out
    ranks = [float(x) for x in re.findall(r"\*\*(\d+\.\d+)\*\*", out)]
    assert len(ranks) == 2 and all(1.0 <= r <= 2.0 for r in ranks)
    assert sum(ranks) == pytest.approx(3.0)  # two intervals: the ranks of each block sum to 3


def test_plan_path_script_prints_and_writes_the_figure(tmp_path):
    out = run_script(
        "plan_path.py",
        "--scene",
        "yarpiz3",
        "--workers",
        "1",
        "--maxiter",
        "60",
        "--seed",
        "2",
        "--quiet",
        "--out",
        str(tmp_path),
    )
    assert re.search(r"ratio\s+1\.\d+", out)
    assert "collision" in out and "time" in out
    assert (tmp_path / "path-yarpiz3-apaoa-seed2.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "path-yarpiz3-apaoa-seed2.json").read_text())["nfev"] == 40 * 61
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary files left


def test_plan_path_script_rejects_a_bad_scene_file(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(
        '{"start": [0, 0], "goal": [1, 1], "obstacles": [[0.5, 0.5, -1]], "bounds": [[0, 2], [0, 2]]}'
    )
    proc = subprocess.run(
        [
            sys.executable,
            str(SCRIPTS / "plan_path.py"),
            "--scene-file",
            str(bad),
            "--out",
            str(tmp_path / "out"),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2 and "radius" in proc.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_reproduce_paths_quick_writes_tables_and_figures(tmp_path):
    out = run_script(
        "reproduce_paths.py",
        "--quick",
        "--scenes",
        "paper4",
        "--methods",
        "apaoa",
        "pso",
        "--processes",
        "1",
        "--out",
        str(tmp_path),
        timeout=300,
    )
    md = (tmp_path / "results-pathplanning.md").read_text()
    rows = [line for line in md.splitlines() if line.startswith("| apaoa") or line.startswith("| pso")]
    assert len(rows) == 2
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[1] == "2" and cells[8] in ("0/2", "1/2", "2/2")
        best, mean, worst, ratio = float(cells[2]), float(cells[3]), float(cells[5]), float(cells[6])
        assert best <= mean <= worst and ratio >= 1.0
    assert (tmp_path / "results-pathplanning-paper4.png").exists()
    assert "paper4" in out
