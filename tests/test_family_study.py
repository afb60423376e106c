"""The comparison with OMPL: the scene families as specified, the exact validator, the --quick run."""

import json
import subprocess
import sys

import numpy as np
import pytest

from island_aoa.pathplanning import path_collides, shortest_path
from reproduction.family_study import dense_spline
from reproduction.ompl_planners import ExactChecker, menger_curvature, ompl_available
from reproduction.scenes import FAMILIES, FAMILY_ROBOT_RADIUS, family_scene, family_scenes


def test_every_family_meets_its_specification():
    scenes = family_scenes(5, 3)
    assert list(scenes) == list(FAMILIES)
    for family, group in scenes.items():
        for scene in group:
            assert path_collides(np.array([scene.start, scene.goal]), scene), (
                scene.name
            )  # the line is blocked
            shortest_path(scene, robot_radius=FAMILY_ROBOT_RADIUS)  # a path exists for the robot
            count = len(scene.obstacles) + len(scene.polygons)
            if family == "dense":
                assert 15 <= count <= 40
            if family == "simple":
                assert scene.overlapping_obstacles() == []
    assert family_scenes(5, 3)["mixed"][0] == scenes["mixed"][0]  # seeded


def test_mixed_scenes_have_slits_and_narrow_ones_doors():
    slits = 0
    for seed in range(12):
        scene = family_scene("mixed", seed)
        P = [np.asarray(p) for p in scene.polygons]
        gaps = [
            min(np.hypot(*(a[:, None, :] - b[None, :, :]).transpose(2, 0, 1)).min() for b in P[j + 1 :])
            for j, a in enumerate(P[:-1])
        ]
        slits += any(0.001 <= g <= 0.0101 for g in gaps)
    assert slits >= 3
    with pytest.raises(ValueError, match="family must be one of"):
        family_scene("maze", 0)


def test_the_exact_checker_agrees_with_path_collides():
    rng = np.random.default_rng(0)
    for family, group in family_scenes(7, 2).items():
        for scene in group:
            for radius in (0.0, 0.2):
                checker = ExactChecker(scene, radius)
                P = rng.uniform(0, 10, (200, 2, 2))
                P[:80, 1] = P[:80, 0] + rng.normal(0, 0.3, (80, 2))  # short segments near obstacles too
                mine = np.array([checker.segment_free(p, q) for p, q in P])
                np.testing.assert_array_equal(mine, ~path_collides(P, scene, radius), err_msg=family)


def test_menger_curvature_and_the_dense_spline():
    t = np.linspace(0, np.pi, 30)
    assert menger_curvature(3 * np.stack([np.cos(t), np.sin(t)], axis=1)) == pytest.approx(1 / 3)
    assert menger_curvature(np.array([[0, 0], [1, 0], [2, 0]])) == 0.0
    pieces = np.array([[[0, 0], [1, 1], [2, 1], [3, 0]], [[3, 0], [4, -1], [5, -1], [6, 0]]], dtype=float)
    dense = dense_spline(pieces, 5)
    np.testing.assert_allclose(dense[[0, 2, 4]], [[0, 0], [3, 0], [6, 0]])


@pytest.mark.skipif(not ompl_available(), reason="ompl (the experiments extra) is not installed")
def test_ompl_paths_are_collision_free_with_the_exact_validator():
    from reproduction.ompl_planners import run_ompl

    scene = family_scene("simple", 3)
    out = run_ompl(scene, "BITstar", 0.2, robot_radius=0.2)
    assert out["solved"]
    for variant in ("simplified", "smoothed"):
        assert out[variant]["collision_free"] and out[variant]["min_clearance"] >= 0.2
        assert out[variant]["length"] >= shortest_path(scene, robot_radius=0.2).length - 1e-9
    assert out["simplified"]["max_curvature"] == np.inf and np.isfinite(out["smoothed"]["max_curvature"])


def test_family_study_quick_writes_json_and_the_page(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "reproduction.study_families", "--quick", "--no-ompl", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    data = json.loads((tmp_path / "results-pathplanning-families.json").read_text())
    assert data["command"] == "python -m reproduction.study_families --quick"
    assert len(data["runs"]) == len(FAMILIES)
    assert all(r["ours"]["collision_free"] and r["ours"]["dense_free"] for r in data["runs"])
    page = (tmp_path / "results-pathplanning.md").read_text()
    assert "## plan() beside OMPL's optimal planners on four scene families" in page
    assert "### narrow:" in page and "certified" in page
