"""plan(): homotopy seeding, the robot radius, curvature, start == goal, reproducibility."""

import numpy as np
import pytest

from island_aoa.pathplanning import (
    SCENES,
    NoPathError,
    Scene,
    encoding_box,
    path_collides,
    path_problem,
    plan,
    scene_clearance,
    shortest_path,
    winding_signature,
)
from island_aoa.pathplanning import planner as planner_module
from island_aoa.pathplanning.cost import PathCost
from island_aoa.pathplanning.geometry import paths_collision_free
from island_aoa.pathplanning.planner import feasible_seed, fit_waypoints, homotopy_candidates


def dense_spline(pieces, samples):
    """The spline of Bezier ``pieces`` ``(n, 4, 2)`` at ``samples`` equally spaced parameters."""
    n = len(pieces)
    t = np.linspace(0.0, n, samples)
    i = np.minimum(t.astype(int), n - 1)
    u = (t - i)[:, None]
    P = pieces[i]
    return (
        (1 - u) ** 3 * P[:, 0]
        + 3 * (1 - u) ** 2 * u * P[:, 1]
        + 3 * (1 - u) * u**2 * P[:, 2]
        + u**3 * P[:, 3]
    )


@pytest.mark.parametrize("name", sorted(SCENES))
def test_plan_defaults_give_a_collision_free_path_within_one_percent(name):
    res = plan(name, seed=0)
    scene = SCENES[name]
    assert res.collision_free and res.inside_workspace and res.success
    assert not path_collides(res.points, scene)
    np.testing.assert_allclose(res.points[[0, -1]], [scene.start, scene.goal])
    assert res.points.shape == (100, 2) and res.waypoints.shape == (res.n_waypoints, 2)
    assert res.n_waypoints in (5, 7, 9)
    assert res.optimum == pytest.approx(shortest_path(scene).length)
    assert 1.0 <= res.ratio < 1.01
    assert res.length == pytest.approx(res.ratio * res.optimum)
    # The certified clearance is a lower bound on the whole spline's: no point of the curve is
    # closer, and some point is within 1e-9 of the scene's scale of it.
    dense = dense_spline(res.pieces, 20_001)
    points_clearance = scene_clearance(dense[:, None, :], scene).min()
    assert res.min_clearance <= points_clearance <= res.min_clearance + 1e-6
    assert res.min_clearance <= res.clearance_upper <= res.min_clearance + 1e-8
    assert res.cusp_free and res.min_speed_ratio >= 0.05
    # The margin keeps the converged path off the discs, but only just.
    assert 0 < res.min_clearance < 0.02
    assert np.isfinite(res.max_curvature) and res.max_curvature > 0


@pytest.mark.parametrize("name", ["paper4", "yarpiz3"])
@pytest.mark.parametrize("radius", [0.1, 0.15])
def test_the_robot_radius_is_honoured(name, radius):
    res = plan(name, seed=1, robot_radius=radius, maxiter=10)
    scene = SCENES[name]
    assert res.collision_free and res.success
    assert res.min_clearance >= radius
    assert not path_collides(res.points, scene, robot_radius=radius)
    assert res.optimum == pytest.approx(shortest_path(scene, robot_radius=radius).length)
    assert 1.0 <= res.ratio < 1.01


def test_the_robot_radius_is_honoured_on_a_random_scene():
    from reproduction.scenes import random_scene

    scene = random_scene(7, polygon_share=0.0, overlaps=False)
    res = plan(scene, seed=0, robot_radius=0.1, refine=False)
    assert res.collision_free and res.min_clearance >= 0.1
    assert 1.0 <= res.ratio < 1.02


def _polygon_scene():
    base = SCENES["paper4"]
    return Scene(
        start=base.start,
        goal=base.goal,
        obstacles=base.obstacles,
        bounds=base.bounds,
        polygons=[[(4.4, 2.6), (5.6, 2.9), (5.0, 4.0)], [(0.2, 2.4), (1.1, 2.5), (0.9, 3.2), (0.3, 3.1)]],
        name="paper4-polygons",
    )


def test_the_robot_radius_is_honoured_on_a_scene_with_polygons():
    scene = _polygon_scene()
    try:
        shortest_path(scene, robot_radius=0.1)
    except NotImplementedError:
        pytest.skip("the exact solver does not take polygons yet")
    res = plan(scene, seed=0, robot_radius=0.1, refine=False)
    assert res.collision_free and res.min_clearance >= 0.1


def test_zero_penalty_seeds_keep_the_radius_from_polygons_too():
    # The cost side alone, without the exact solver: fits pushed out of discs and polygons.
    scene = _polygon_scene()
    polyline = np.array([scene.start, (0.6, 2.0), (2.5, 3.2), (5.0, 3.5), scene.goal])
    for radius in (0.0, 0.15):
        cost = PathCost(scene, waypoints=7, robot_radius=radius)
        z, _ = feasible_seed(cost, polyline)
        evaluation = cost.path(z)
        if evaluation.obstacle_penalty == 0:
            assert scene_clearance(evaluation.points, scene) >= radius + cost.margin * (1 - 1e-9)


def test_no_path_is_raised_before_any_optimisation(monkeypatch):
    # A disc across the whole strip-shaped workspace: no way round inside the walls.
    scene = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 0, 1.5)], bounds=((-1, 5), (-1, 1)))

    def refuse(*args, **kwargs):
        raise AssertionError("minimize must not run")

    monkeypatch.setattr(planner_module, "minimize", refuse)
    monkeypatch.setattr(planner_module, "polish", refuse)
    for seeding in ("homotopy", "random"):
        with pytest.raises(NoPathError):
            plan(scene, seeding=seeding)
    open_scene = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 0.5, 1)], bounds=((-1, 5), (-3, 3)))
    with pytest.raises(NoPathError, match="robot radius"):
        plan(open_scene, robot_radius=1.5)  # the start lies within 1.5 of the disc


def test_start_equal_to_goal_gives_the_point_itself():
    scene = Scene(start=(1, 1), goal=(1, 1), obstacles=[(3, 3, 1)], bounds=((0, 5), (0, 5)))
    for seeding in ("homotopy", "random"):
        res = plan(scene, seeding=seeding, seed=0)
        assert res.length == 0.0 and res.optimum == 0.0 and res.ratio == 1.0
        assert res.nfev == 0 and res.success and res.collision_free
        np.testing.assert_array_equal(res.points, np.repeat([[1.0, 1.0]], 100, axis=0))
        assert res.min_clearance == pytest.approx(np.hypot(2, 2) - 1)


def test_homotopy_seeding_beats_random_where_random_takes_the_wrong_class():
    scene = SCENES["yarpiz3"]
    best_class = shortest_path(scene).signature
    random = plan(scene, method="aoa", seeding="random", seed=2, maxiter=60, pop_size=20)
    seeded = plan(scene, method="aoa", seed=2, maxiter=10)
    assert winding_signature(random.points, scene) != best_class and random.ratio > 1.1
    assert winding_signature(seeded.points, scene) == best_class and seeded.ratio < 1.005


def test_same_seed_same_path_for_one_and_two_workers():
    a = plan("paper7", seed=5, workers=1, maxiter=10, waypoints=5)
    b = plan("paper7", seed=5, workers=2, maxiter=10, waypoints=5)
    c = plan("paper7", seed=5, workers=1, maxiter=10, waypoints=5)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.points, c.points)
    assert a.nfev == b.nfev and a.length == b.length


def test_refinement_and_polish_alone_both_run_and_polish_alone_ignores_the_seed():
    refined = plan("paper4", seed=0, maxiter=10, waypoints=7)
    alone = [plan("paper4", seed=s, refine=False, waypoints=7) for s in (0, 1)]
    np.testing.assert_array_equal(alone[0].points, alone[1].points)  # no random draw at all
    assert alone[0].nit == 0 and refined.nit == 10
    assert refined.nfev > alone[0].nfev
    for res in (refined, *alone):
        assert res.success and res.ratio < 1.01


def test_max_curvature_is_the_spline_curvature_and_a_limit_is_kept():
    free = plan("paper4", seed=0, refine=False, waypoints=5)
    # The reported curvature against a finite-difference estimate on a fine resampling.
    cost = PathCost(SCENES["paper4"], waypoints=5, samples=4001)
    pts = cost.sample_paths(free.x[None, :])[0]
    d1 = np.gradient(pts, axis=0)
    d2 = np.gradient(d1, axis=0)
    kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    assert free.max_curvature == pytest.approx(kappa[2:-2].max(), rel=0.02)
    limit = 0.8 * free.max_curvature
    limited = plan("paper4", seed=0, max_curvature=limit, maxiter=20)
    assert limited.success, limited.message
    assert limited.max_curvature <= limit * 1.01
    assert limited.length >= free.length * (1 - 1e-6) - 1e-9 or limited.ratio >= 1.0


def test_bad_arguments_are_refused_before_any_work():
    with pytest.raises(ValueError, match="scene must be a Scene or one of paper4, paper7, yarpiz3"):
        plan("nowhere")
    with pytest.raises(ValueError, match="seeding must be one of 'homotopy', 'random'; got 'clever'"):
        plan("paper4", seeding="clever")
    with pytest.raises(ValueError, match=r"waypoints must be an integer >= 1; got 0"):
        plan("paper4", waypoints=[5, 0])
    with pytest.raises(ValueError, match=r"robot_radius must be a finite real number >= 0; got -0.1"):
        plan("paper4", robot_radius=-0.1)
    with pytest.raises(ValueError, match=r"max_curvature must be a finite real number > 0; got 0"):
        plan("paper4", max_curvature=0)
    with pytest.raises(ValueError, match=r"method must be one of .*'apaoa'.*; got 'simplex'"):
        plan("paper4", method="simplex")
    with pytest.raises(ValueError, match="encoding must be one of 'hull', 'workspace'; got 'polar'"):
        plan("paper4", encoding="polar")


def test_one_rule_for_argument_errors_across_pathplanning():
    # A wrong type is a TypeError, a bad value a ValueError, in the cost, the solver and the planner alike.
    scene = SCENES["paper4"]
    for call in (
        lambda v: PathCost(scene, robot_radius=v),
        lambda v: shortest_path(scene, robot_radius=v),
        lambda v: path_collides(scene.start[None], scene, robot_radius=v),
        lambda v: plan(scene, robot_radius=v),
    ):
        with pytest.raises(
            TypeError, match=r"robot_radius must be a finite real number >= 0; got 'x' \(str\)"
        ):
            call("x")
        for bad in (float("nan"), -1.0, float("inf")):
            with pytest.raises(ValueError, match="robot_radius must be a finite real number >= 0; got"):
                call(bad)
    with pytest.raises(ValueError, match="target_ratio must be a finite real number >= 1; got nan"):
        plan(scene, target_ratio=float("nan"))
    with pytest.raises(TypeError, match=r"target_ratio must be a finite real number >= 1; got 'x' \(str\)"):
        plan(scene, target_ratio="x")
    with pytest.raises(TypeError, match=r"refine must be True or False; got 1 \(int\)"):
        plan(scene, refine=1)
    with pytest.raises(TypeError, match=r"classes must be an integer >= 1; got 2.5 \(float\)"):
        plan(scene, classes=2.5)
    with pytest.raises(TypeError, match=r"waypoints must be an integer >= 1; got True \(bool\)"):
        plan(scene, waypoints=[True])


def test_random_seeding_is_the_paper_experiment():
    a = plan("paper4", method="aoa", seeding="random", seed=3, maxiter=60, pop_size=20)
    b = plan(SCENES["paper4"], method="aoa", seeding="random", seed=3, maxiter=60, pop_size=20)
    np.testing.assert_array_equal(a.points, b.points)
    assert a.nfev == 20 * 61 and a.n_waypoints == 3 and a.history.shape == (60,)


@pytest.mark.parametrize("method", ["pso", "ga", "aco"])
def test_plan_with_baselines(method):
    res = plan("paper7", method=method, seed=1, maxiter=10, waypoints=5)
    assert res.success and res.ratio < 1.02


def test_fit_recovers_the_waypoints_of_a_spline():
    cost = PathCost(SCENES["paper7"], waypoints=7)
    z = np.random.default_rng(0).uniform(0.2, 0.8, 14)
    np.testing.assert_allclose(fit_waypoints(cost, cost.sample_paths(z[None, :])[0]), z, atol=1e-9)


@pytest.mark.parametrize("name", sorted(SCENES))
def test_every_class_seed_is_made_feasible(name):
    scene = SCENES[name]
    for radius in (0.0, 0.1):
        cost = PathCost(scene, waypoints=5, robot_radius=radius)
        # The best two classes; a worse one may squeeze through a gap narrower than
        # the pushes (paper7's fourth class passes 0.02 from a wall at radius 0.1).
        for candidate in homotopy_candidates(scene, radius, 4)[:2]:
            z, spent = feasible_seed(cost, np.asarray(candidate.points))
            evaluation = cost.path(z)
            assert evaluation.feasible and spent == len(planner_module.push_distances(cost))
            assert evaluation.length < 1.05 * candidate.length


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


def test_the_margin_keeps_zero_penalty_paths_off_the_grown_discs():
    rng = np.random.default_rng(0)
    found = 0
    for scene in SCENES.values():
        for radius in (0.0, 0.2):
            cost = PathCost(scene, robot_radius=radius, margin=0.05)
            Z = rng.random((2000, 6))
            zero = cost.terms(Z)[1] == 0
            found += int(zero.sum())
            clearance = scene_clearance(cost.sample_paths(Z[zero]), scene)
            assert np.all(clearance >= radius + 0.05 - 1e-12)
    assert found > 50


def test_encoding_changes_only_the_map_not_the_cost_of_a_path():
    scene = SCENES["yarpiz3"]
    hull = PathCost(scene, margin=0.0)
    work = PathCost(scene, margin=0.0, encoding="workspace")
    waypoints = np.array([[2.0, 1.0], [4.5, 1.2], [5.2, 4.5]])
    a, b = hull.path(hull.encode(waypoints)), work.path(work.encode(waypoints))
    np.testing.assert_allclose(a.points, b.points, atol=1e-12)
    assert a.cost == pytest.approx(b.cost, rel=1e-12)
    assert path_problem(scene).dim == 6


def test_a_violation_however_slight_doubles_the_cost():
    scene = SCENES["paper4"]
    cost = PathCost(scene, margin=0.0)
    rng = np.random.default_rng(3)
    Z = rng.random((300, 6))
    length, obstacle, outside = cost.terms(Z)
    feasible = paths_collision_free(cost.sample_paths(Z), scene.obstacles) & (outside == 0)
    base = length * (1 + 10.0 * (obstacle + outside + cost.penalties(Z)["speed"]))
    np.testing.assert_allclose(cost(Z), np.where(feasible, base, 2 * base), rtol=1e-13)
    assert feasible.any() and (~feasible).any()


@pytest.mark.slow
def test_path_study_in_processes_equals_serial():
    from reproduction.paths import run_path_study

    kwargs = dict(scenes=["paper4"], methods=["apaoa", "pso"], seeds=[0, 1], maxiter=10, seeding="random")
    seen = []
    serial = run_path_study(processes=1, **kwargs)
    pooled = run_path_study(processes=2, progress=seen.append, **kwargs)
    assert len(seen) == 4
    assert [(r["method"], r["seed"], r["length"]) for r in pooled] == [
        (r["method"], r["seed"], r["length"]) for r in serial
    ]
    for a, b in zip(serial, pooled, strict=True):
        np.testing.assert_array_equal(a["points"], b["points"])


@pytest.mark.parametrize(("gap", "radius"), [(0.004, 0.0), (0.0004, 0.0), (0.204, 0.1)])
def test_a_passage_narrower_than_twice_the_margin_is_still_threaded(gap, radius):
    # Two discs leave a passage of width gap - 2 * radius for the robot's centre,
    # narrower than twice the margin (0.0044 here): that penalty would close it,
    # and the best path would go round a disc (about 8% longer).
    scene = Scene(
        start=(0, 0.3),
        goal=(4, -0.2),
        obstacles=[(2, 1 + gap / 2, 1), (2, -1 - gap / 2, 1)],
        bounds=((-1, 5), (-3, 3)),
    )
    width = gap - 2 * radius
    best = homotopy_candidates(scene, radius)[0]
    assert planner_module.class_margin(scene, best, radius, 0.0044) == pytest.approx(width / 4)
    res = plan(scene, seed=0, robot_radius=radius, margin=0.0044)
    assert res.ratio < 1.01
    assert res.collision_free and res.min_clearance >= radius
    assert 2 * res.margin > width  # the margin asked for, which would have closed the passage


def test_a_wide_class_keeps_the_default_margin():
    scene = SCENES["yarpiz3"]
    for candidate in homotopy_candidates(scene, 0.0):
        assert planner_module.class_margin(scene, candidate, 0.0, 0.006) == 0.006


def test_plan_runs_with_one_blas_thread_and_restores_the_limit(monkeypatch):
    from threadpoolctl import threadpool_info, threadpool_limits

    def blas_threads():
        return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]

    seen = []
    inner = planner_module._plan

    def spy(*args, **kwargs):
        seen.append(blas_threads())
        return inner(*args, **kwargs)

    monkeypatch.setattr(planner_module, "_plan", spy)
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        plan("paper4", seed=0, refine=False, waypoints=5)
        assert blas_threads() == before
    assert seen and all(n == 1 for n in seen[0])


@pytest.mark.parametrize("gap", [0.003, 0.0005])
def test_a_passage_along_a_wall_narrower_than_the_margin_is_still_threaded(gap):
    # A disc leaves a passage of width gap under the top wall, narrower than the
    # default margin (0.0066 here); the only other way round is much longer.
    scene = Scene(
        start=(0, 2.5),
        goal=(6, 2.5),
        obstacles=[(3, 1 - gap, 2), (3, -1.5, 1.6)],
        bounds=((-1, 7), (-3, 3)),
    )
    best = homotopy_candidates(scene, 0.0)[0]
    assert planner_module.class_margin(scene, best, 0.0, 0.0066) == pytest.approx(gap / 2)
    res = plan(scene, seed=0)
    assert res.ratio < 1.01 and res.collision_free and res.inside_workspace
