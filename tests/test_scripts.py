"""The scripts' --quick modes: they run end to end and print what they measured."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def run_script(name, *args, timeout=120):
    """Run ``scripts/<name>`` (the demo) or ``python -m reproduction.<name>`` (the harness's scripts)."""
    command = [str(SCRIPTS / name)] if name.endswith(".py") else ["-m", f"reproduction.{name}"]
    proc = subprocess.run([sys.executable, *command, *args], capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


@pytest.mark.slow
def test_bench_step_quick_prints_iteration_and_run_costs():
    out = run_script("bench_step", "--quick")
    for method in ("apaoa", "aoa"):
        assert re.search(rf"one {method}\s+iteration: best\s+[\d.]+ us", out)
        assert re.search(rf"full {method}\s+run\s+: best\s+[\d.]+ ms", out)


@pytest.mark.slow
def test_migration_interval_study_quick_prints_a_ranked_table():
    out = run_script("study_migration_interval", "--quick", "--intervals", "5", "50")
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
        "10",
        "--seed",
        "2",
        "--quiet",
        "--out",
        str(tmp_path),
    )
    assert re.search(r"ratio\s+1\.00\d+", out)
    assert "collision     none" in out and "time" in out and "curvature" in out
    assert (tmp_path / "path-yarpiz3-apaoa-seed2.png").stat().st_size > 10_000
    summary = json.loads((tmp_path / "path-yarpiz3-apaoa-seed2.json").read_text())
    assert summary["collision_free"] and summary["ratio"] < 1.01 and summary["seeding"] == "homotopy"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temporary files left


def _plan(*args, timeout=120):
    return subprocess.run(
        [sys.executable, str(SCRIPTS / "plan_path.py"), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _scene_text(name):
    return json.dumps(
        {
            "name": name,
            "start": [0, 0],
            "goal": [4, 0],
            "obstacles": [[2, 0.3, 1]],
            "bounds": [[-1, 5], [-2, 2]],
        }
    )


@pytest.mark.parametrize(
    ("name", "stem"),
    [
        ("../x", "__x"),
        ("../../etc/passwd", "__._etc_passwd"),
        ("$x^$", "_x_"),
        ("a/b\\c d", "a_b_c_d"),
        ("..", "_"),
        ("é" * 150, "_"),
        ("x" * 200, "x" * 64),
    ],
)
def test_plan_path_keeps_every_file_inside_out_whatever_the_scene_name(tmp_path, name, stem):
    scene = tmp_path / "scene.json"
    scene.write_text(_scene_text(name), encoding="utf-8")
    out = tmp_path / "deep" / "out"
    proc = _plan("--scene-file", str(scene), "--workers", "1", "--quiet", "--no-refine", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    written = sorted(p.name for p in out.iterdir())
    assert written == [f"path-{stem}-apaoa-seed0.json", f"path-{stem}-apaoa-seed0.png"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep", "scene.json"]  # nothing else, anywhere
    assert sorted(p.name for p in (tmp_path / "deep").iterdir()) == ["out"]


def test_safe_stem_handles_nul_long_and_empty_names():
    from island_aoa.cli import safe_stem

    for name in ("a\x00b", "\x00", "x" * 500, "", "...", "-rf", ".hidden", "/abs/path", "C:\\x"):
        stem = safe_stem(name)
        assert stem and len(stem) <= 64 and ".." not in stem
        assert re.fullmatch(r"[A-Za-z0-9._-]+", stem) and stem[0] not in ".-"
    assert safe_stem("a\x00b") == "a_b"


BAD_FILES = {
    "missing": None,
    "a directory": "DIR",
    "not JSON": "{not json",
    "binary": b"\xff\xfe\x00\x01",
    "empty": "",
    "a list": "[1, 2]",
    "a negative radius": '{"start": [0, 0], "goal": [1, 1], "obstacles": [[0.5, 0.5, -1]], "bounds": [[0, 2], [0, 2]]}',
    "NaN": '{"start": [0, NaN], "goal": [1, 1], "obstacles": [], "bounds": [[0, 2], [0, 2]]}',
    "a NUL in the name": '{"name": "a\\u0000b", "start": [0, 0], "goal": [1, 1], "obstacles": [], "bounds": [[0, 2], [0, 2]]}',
    "a 500-character name": json.dumps(
        {"name": "n" * 500, "start": [0, 0], "goal": [1, 1], "obstacles": [], "bounds": [[0, 2], [0, 2]]}
    ),
    "an unknown field": '{"start": [0, 0], "goal": [1, 1], "obstacles": [], "bounds": [[0, 2], [0, 2]], "x": 1}',
    "deep nesting": "[" * 100_000 + "]" * 100_000,
}


@pytest.mark.parametrize("kind", sorted(BAD_FILES))
def test_plan_path_answers_every_bad_scene_file_with_one_line_and_exit_2(tmp_path, kind):
    content = BAD_FILES[kind]
    bad = tmp_path / "bad.json"
    if content == "DIR":
        bad.mkdir()
    elif isinstance(content, bytes):
        bad.write_bytes(content)
    elif content is not None:
        bad.write_text(content, encoding="utf-8")
    proc = _plan("--scene-file", str(bad), "--out", str(tmp_path / "out"), timeout=60)
    assert proc.returncode == 2, (kind, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0], (kind, proc.stderr)
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "out").exists()


def test_plan_path_exits_3_with_one_line_when_there_is_no_path(tmp_path):
    scene = tmp_path / "closed.json"
    scene.write_text(
        json.dumps(
            {"start": [0, 0], "goal": [4, 0], "obstacles": [[2, 0, 1.5]], "bounds": [[-1, 5], [-1, 1]]}
        )
    )
    proc = _plan("--scene-file", str(scene), "--out", str(tmp_path / "out"), timeout=60)
    assert proc.returncode == 3, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "no path" in proc.stderr
    assert "length" not in proc.stdout and not (tmp_path / "out").exists()


def test_plan_path_refuses_a_bad_argument_with_one_line(tmp_path):
    proc = _plan("--robot-radius", "-1", "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "--robot-radius" in proc.stderr and not (tmp_path / "out").exists()


def test_plan_path_without_matplotlib_still_prints_the_numbers(tmp_path):
    blocker = tmp_path / "block"
    blocker.mkdir()
    (blocker / "matplotlib.py").write_text("raise ImportError('no matplotlib here')\n")
    import os

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(blocker), os.environ["PYTHONPATH"]]))
    proc = subprocess.run(
        [
            sys.executable,
            str(SCRIPTS / "plan_path.py"),
            "--scene",
            "paper4",
            "--no-refine",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    assert "ratio" in proc.stdout and "island_aoa[plot]" in proc.stderr
    assert [p.suffix for p in (tmp_path / "o").iterdir()] == [".json"]


def test_island_aoa_console_script_entry_point_and_minimize(tmp_path):
    import tomllib

    pyproject = tomllib.loads((SCRIPTS.parent / "pyproject.toml").read_text())
    assert pyproject["project"]["scripts"]["island-aoa"] == "island_aoa.cli:main"
    proc = subprocess.run(
        [sys.executable, "-m", "island_aoa", "minimize", "F1", "--dim", "5", "--maxiter", "20"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "apaoa on F1 (5D)" in proc.stdout and "nfev  = 840" in proc.stdout


def test_plan_titles_escape_mathtext(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from island_aoa.pathplanning import SCENES, Scene, plan
    from island_aoa.pathplanning.plot import plot_plan, save_figure

    base = SCENES["paper4"]
    scene = Scene(
        start=base.start, goal=base.goal, obstacles=base.obstacles, bounds=base.bounds, name="$x^$ \\frac"
    )
    res = plan(scene, refine=False, waypoints=5, robot_radius=0.1)
    fig = plot_plan(res)
    assert save_figure(fig, tmp_path / "t.png").stat().st_size > 10_000
    assert fig.axes[0].get_title().startswith("\\$x^\\$")


@pytest.mark.slow
def test_reproduce_paths_quick_writes_tables_and_figures(tmp_path):
    out = run_script(
        "reproduce_paths",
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
        timeout=600,
    )
    md = (tmp_path / "results-pathplanning.md").read_text()
    rows = [line for line in md.splitlines() if line.startswith("| apaoa") or line.startswith("| pso")]
    assert len(rows) == 4  # two methods, two seedings
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[1] in ("random", "homotopy") and cells[2] == "2"
        assert cells[9] in ("0/2", "1/2", "2/2")
        best, mean, worst, ratio = float(cells[3]), float(cells[4]), float(cells[6]), float(cells[7])
        assert best <= mean <= worst and ratio >= 1.0
        if cells[1] == "homotopy":
            assert ratio < 1.01 and cells[9] == "2/2"
    assert "not comparable" in md and "What a curvature limit costs" in md
    assert (tmp_path / "results-pathplanning-paper4.png").exists()
    assert (tmp_path / "results-pathplanning-tables.json").exists()
    assert "limit 0.5" in out
