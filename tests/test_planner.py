"""plan(): a collision-free path on every built-in scene, measured against the exact optimum."""

import numpy as np
import pytest

from island_aoa.pathplanning import SCENES, Scene, encoding_box, path_problem, plan, shortest_path
from island_aoa.pathplanning.cost import PathCost
from island_aoa.pathplanning.geometry import paths_collision_free, polyline_collides


@pytest.mark.parametrize("name", sorted(SCENES))
def test_plan_returns_a_collision_free_path_near_the_optimum(name):
    res = plan(name, seed=0)
    scene = SCENES[name]
    assert res.collision_free and res.inside_workspace and res.success
    assert not polyline_collides(res.points, scene.obstacles)
    np.testing.assert_allclose(res.points[[0, -1]], [scene.start, scene.goal])
    assert res.points.shape == (100, 2) and res.waypoints.shape == (3, 2)
    assert res.optimum == pytest.approx(shortest_path(scene).length)
    assert 1.0 <= res.ratio < 1.05
    assert res.length == pytest.approx(res.ratio * res.optimum)
    assert res.nfev == 40 * 501 and res.history.shape == (500,)
    assert res.cost == pytest.approx(res.fun)


def test_plan_is_reproducible_and_accepts_minimize_options():
    a = plan("paper4", method="aoa", seed=3, maxiter=60, pop_size=20)
    b = plan(SCENES["paper4"], method="aoa", seed=3, maxiter=60, pop_size=20)
    np.testing.assert_array_equal(a.points, b.points)
    assert a.nfev == 20 * 61


@pytest.mark.parametrize("method", ["pso", "ga", "aco"])
def test_plan_with_baselines(method):
    res = plan("paper7", method=method, seed=1, maxiter=100)
    assert res.nfev == 40 * 101 and np.isfinite(res.length)


def test_unknown_scene_and_encoding():
    with pytest.raises(ValueError, match="scene must be a Scene or one of paper4, paper7, yarpiz3"):
        plan("nowhere")
    with pytest.raises(ValueError, match="encoding must be one of hull, workspace"):
        plan("paper4", encoding="polar")
    with pytest.raises(ValueError, match="clearance"):
        plan("paper4", clearance=-0.1)


@pytest.mark.parametrize("name", sorted(SCENES))
def test_hull_box_holds_the_exact_optimum(name):
    scene = SCENES[name]
    lo, hi = encoding_box(scene).T
    pts = shortest_path(scene).points
    assert np.all(pts >= lo - 1e-9) and np.all(pts <= hi + 1e-9)
    ws = encoding_box(scene, "workspace")
    np.testing.assert_array_equal(ws, np.asarray(scene.bounds, dtype=float))


def test_hull_box_is_never_flat():
    scene = Scene(start=(0, 0), goal=(4, 0), obstacles=[], bounds=((-1, 5), (-1, 1)))
    lo, hi = encoding_box(scene).T
    assert np.all(hi > lo)


def test_clearance_keeps_zero_penalty_paths_off_the_true_discs():
    rng = np.random.default_rng(0)
    for name, scene in SCENES.items():
        cost = PathCost(scene, clearance=0.05)
        Z = rng.random((400, 6))
        zero = cost.terms(Z)[1] == 0
        paths = cost.sample_paths(Z[zero])
        grown = scene.obstacles.copy()
        grown[:, 2] *= 1.05
        assert zero.any(), name
        assert not polyline_collides(paths, grown).any()


def test_encoding_changes_only_the_map_not_the_cost_of_a_path():
    scene = SCENES["yarpiz3"]
    hull = PathCost(scene, clearance=0.0)
    work = PathCost(scene, clearance=0.0, encoding="workspace")
    waypoints = np.array([[2.0, 1.0], [4.5, 1.2], [5.2, 4.5]])
    a, b = hull.path(hull.encode(waypoints)), work.path(work.encode(waypoints))
    np.testing.assert_allclose(a.points, b.points, atol=1e-12)
    assert a.cost == pytest.approx(b.cost, rel=1e-12)
    assert path_problem(scene).dim == 6


def test_a_violation_however_slight_doubles_the_cost():
    scene = SCENES["paper4"]
    cost = PathCost(scene, clearance=0.0)
    rng = np.random.default_rng(3)
    Z = rng.random((300, 6))
    length, obstacle, outside = cost.terms(Z)
    feasible = paths_collision_free(cost.sample_paths(Z), scene.obstacles) & (outside == 0)
    base = length * (1 + 10.0 * (obstacle + outside))
    np.testing.assert_allclose(cost(Z), np.where(feasible, base, 2 * base), rtol=1e-13)
    assert feasible.any() and (~feasible).any()


@pytest.mark.slow
def test_path_study_in_processes_equals_serial():
    from benchmarks.paths import run_path_study

    kwargs = dict(scenes=["paper4"], methods=["apaoa", "pso"], seeds=[0, 1], maxiter=10)
    seen = []
    serial = run_path_study(processes=1, **kwargs)
    pooled = run_path_study(processes=2, progress=seen.append, **kwargs)
    assert len(seen) == 4
    assert [(r["method"], r["seed"], r["length"]) for r in pooled] == [
        (r["method"], r["seed"], r["length"]) for r in serial
    ]
    for a, b in zip(serial, pooled):
        np.testing.assert_array_equal(a["points"], b["points"])
