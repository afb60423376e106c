"""The certificate of a spline path: its clearance, speed, extent and curvature, proven over the whole curve."""

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from island_aoa.pathplanning import PathCost, Scene, plan, scene_clearance
from island_aoa.pathplanning.certify import (
    SPEED_FLOOR,
    bezier_pieces,
    certified_clearance,
    certified_speed,
    certify,
    spline_extent,
    spline_length,
    spline_max_curvature,
)
from reproduction.family_study import dense_spline
from reproduction.scenes import family_scenes


def _knots(rng, k=5):
    return np.vstack([[0.0, 0.0], rng.uniform(-1, 5, (k, 2)), [4.0, 0.0]])


def test_the_bezier_pieces_are_scipys_spline():
    rng = np.random.default_rng(0)
    knots = _knots(rng)
    pieces = bezier_pieces(knots)
    spline = CubicSpline(np.linspace(0, 1, len(knots)), knots)
    t = np.linspace(0, 1, 1001)
    np.testing.assert_allclose(dense_spline(pieces, 1001), spline(t), atol=1e-12)
    fine = spline(np.linspace(0, 1, 400_001))
    assert spline_length(pieces) == pytest.approx(np.hypot(*np.diff(fine, axis=0).T).sum(), rel=1e-9)
    low, high = spline_extent(pieces)
    np.testing.assert_allclose(low, fine.min(axis=0), atol=1e-9)
    np.testing.assert_allclose(high, fine.max(axis=0), atol=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_the_clearance_bound_holds_and_is_tight(seed):
    rng = np.random.default_rng(seed)
    scene = Scene(
        start=(0, 0),
        goal=(4, 0),
        obstacles=[(2.0, 1.2, 0.6), (1.0, -1.0, 0.4)],
        polygons=[[(3, -1.5), (3.8, -1.2), (3.4, -0.6)]],
        bounds=((-2, 6), (-3, 6)),
    )
    pieces = bezier_pieces(_knots(rng))
    lower, upper = certified_clearance(pieces, scene)
    points = dense_spline(pieces, 200_001)
    sampled = scene_clearance(points[:, None, :], scene).min()  # points of the curve: above the least
    assert lower <= upper <= sampled + 1e-6  # upper is a point of the curve too, found by the search
    assert upper - lower <= 1e-9 * 6 + 1e-12


def test_a_spline_that_dips_between_samples_is_not_certified():
    # The parabola through (0, 0), (2, 0.35), (4, 0) bulges above its chords: at x = 1 it is at
    # 0.2625, the chord at 0.175, so a disc above the chord catches the curve but not the polyline.
    scene = Scene(start=(0, 0), goal=(4, 0), obstacles=[(1.0, 0.5, 0.28)], bounds=((-1, 5), (-2, 3)))
    cost = PathCost(scene, waypoints=1, samples=3, margin=0.0, encoding="workspace")
    z = cost.encode([[2.0, 0.35]])
    assert not cost.path(z).collides  # the 3-point polyline (0,0)-(2,0.35)-(4,0) clears the disc
    certificate = cost.certificate(z)
    assert not certificate.collision_free(0.0) and certificate.min_clearance < 0


def test_a_cusp_is_caught_and_a_smooth_path_is_not():
    # Knots doubling back on themselves: the speed vanishes on the way.
    pieces = bezier_pieces(np.array([[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [3.0, 0.0]]))
    assert certified_speed(pieces) == pytest.approx(0.0, abs=1e-6)
    scene = Scene(start=(0, 0), goal=(3, 0), obstacles=[], bounds=((-1, 5), (-1, 1)))
    assert not certify(pieces, scene).cusp_free
    straight = bezier_pieces(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]]))
    assert certify(straight, scene).min_speed_ratio == pytest.approx(1.0)


def test_the_speed_bound_is_below_every_sampled_speed():
    rng = np.random.default_rng(5)
    for _ in range(5):
        knots = _knots(rng)
        spline = CubicSpline(np.linspace(0, 1, len(knots)), knots)
        speeds = np.hypot(*spline(np.linspace(0, 1, 100_001), 1).T)
        bound = certified_speed(bezier_pieces(knots))
        assert bound <= speeds.min() <= bound + 0.05 * speeds.mean()


def test_the_largest_curvature_is_found():
    t = np.linspace(0, 1, 6)
    knots = np.stack([np.cos(np.pi * t), np.sin(np.pi * t)], axis=1) * 2.0
    pieces = bezier_pieces(knots)
    spline = CubicSpline(np.linspace(0, 1, 6), knots)
    d1, d2 = spline(np.linspace(0, 1, 400_001), 1), spline(np.linspace(0, 1, 400_001), 2)
    kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    assert spline_max_curvature(pieces) == pytest.approx(kappa.max(), rel=1e-6)


def test_every_plan_on_the_families_is_certified_and_the_dense_check_agrees():
    scenes = family_scenes(21, 1)
    for family, (scene,) in scenes.items():
        res = plan(scene, seed=0, robot_radius=0.2, refine=False)
        assert res.success and res.collision_free and res.cusp_free, family
        assert res.min_speed_ratio >= SPEED_FLOOR
        points = dense_spline(res.pieces, 20_001)
        assert scene_clearance(points[:, None, :], scene).min() >= res.min_clearance >= 0.2
