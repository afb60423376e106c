"""The generalisation study: random scenes as specified, the study's --quick run and its page."""

import json
import subprocess
import sys

import numpy as np
import pytest

from island_aoa.pathplanning import path_collides, shortest_path
from reproduction.paths_page import render_page
from reproduction.planner_study import run_study, scene_set, summarise
from reproduction.scenes import random_scene, random_scenes


@pytest.mark.parametrize("overlaps", [False, True])
def test_random_scenes_meet_their_specification(overlaps):
    scenes = random_scenes(5, 8, polygon_share=0.0, overlaps=overlaps)
    for scene in scenes:
        assert 3 <= len(scene.obstacles) <= 10
        assert np.all((scene.radii >= 0.3) & (scene.radii <= 1.2))
        assert path_collides(np.array([scene.start, scene.goal]), scene)  # the straight line is blocked
        ends = np.array([[scene.start], [scene.goal]])
        assert not np.any(path_collides(ends, scene, robot_radius=0.3))
        if not overlaps:
            assert shortest_path(scene, robot_radius=0.1).length > scene.straight_length
    assert len({s.name for s in scenes}) == 8


def test_random_scenes_with_polygons_are_valid_scenes():
    scenes = random_scenes(6, 6, polygon_share=0.5)
    assert sum(len(s.polygons) for s in scenes) > 0
    for scene in scenes:
        for polygon in scene.polygons:
            assert 3 <= len(polygon) <= 6


def test_the_same_seed_gives_the_same_scene_and_the_sets_differ():
    assert random_scene(3) == random_scene(3)
    assert random_scene(3) != random_scene(4)
    a, b = scene_set("random", 3, polygon_share=0.0), scene_set("holdout", 3, polygon_share=0.0)
    assert not any(np.array_equal(x.obstacles, y.obstacles) for x in a for y in b)


def test_run_study_summary_counts_and_ratios():
    sets = {"builtin": scene_set("builtin")[:1]}
    results = run_study(
        sets, ["homotopy-norefine", "random"], seeds=[0, 1], robot_radii=(0.0,), processes=1, maxiter=5
    )
    assert [r["config"] for r in results] == ["homotopy-norefine"] + [
        "random"
    ] * 2  # a deterministic config runs once
    rows = {r["config"]: r for r in summarise(results)}
    assert rows["homotopy-norefine"]["runs"] == 1 and rows["random"]["runs"] == 2
    assert rows["homotopy-norefine"]["ratio_worst"] < 1.01 and rows["random"]["ratio_mean"] >= 1.0


def test_study_quick_writes_json_and_the_page(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "reproduction.study_planner",
            "--quick",
            "--processes",
            "1",
            "--out",
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads((tmp_path / "results-pathplanning-study.json").read_text())
    assert data["command"] == "python -m reproduction.study_planner --quick"
    keys = {(r["set"], r["config"], r["robot_radius"]) for r in data["summary"]}
    assert len(keys) == 3 * 3 * 2
    assert all(
        r["collision_free"] == r["runs"] for r in data["summary"] if r["config"].startswith("homotopy")
    )
    page = (tmp_path / "results-pathplanning.md").read_text()
    assert "| holdout | apaoa, homotopy seeding (default) | 0.1 |" in page
    assert "python -m reproduction.study_planner --quick" in page and "mean length / optimum" in proc.stdout


def test_the_page_says_the_paper_figures_are_not_comparable():
    tables = {
        "command": "python -m reproduction.reproduce_paths",
        "wall_seconds": 1.0,
        "machine": "m",
        "processes": 1,
        "settings": "s",
        "optima": {"paper4": 7.6051},
        "scenes": {},
    }
    page = render_page(tables, None)
    assert "not comparable" in page and "7.40" in page and "7.6051" in page
    assert page.startswith("# Path planning on our own scenes")
