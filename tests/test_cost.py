"""PathCost: polygons, overlaps, the robot radius, the margin and the curvature, against exact geometry."""

import numpy as np
import pytest

from island_aoa.pathplanning import SCENES, Scene, path_collides, scene_clearance
from island_aoa.pathplanning.cost import (
    CURVATURE_MARGIN,
    INFEASIBLE_FACTOR,
    PathCost,
    PreparedPolygon,
    _segment_polygon_signed,
    path_clearance,
    spline_curvature_bases,
)

TRIANGLE = np.array([(0.0, 0.0), (2.0, 0.0), (1.0, 1.5)])


def _brute_signed(p, q, vertices, n=4001):
    """Signed distance of a segment to a convex polygon by dense sampling (minus the midpoint depth inside)."""
    t = np.linspace(0, 1, n)[:, None]
    pts = p + t * (q - p)
    poly = PreparedPolygon(vertices)
    inside = (pts @ poly.normals.T - poly.offsets).max(axis=1) < 0
    edges = [(vertices[i], vertices[(i + 1) % len(vertices)]) for i in range(len(vertices))]

    def point_edge(x, a, b):
        d = b - a
        s = np.clip(((x - a) @ d) / (d @ d), 0, 1)
        return np.hypot(*(x - (a + s[:, None] * d)).T)

    dist = np.min([point_edge(pts, a, b) for a, b in edges], axis=0)
    if inside.any():
        idx = np.flatnonzero(inside)
        mid = pts[(idx[0] + idx[-1]) // 2]
        return -float(np.min([point_edge(mid[None], a, b) for a, b in edges]))
    return float(dist.min())


def test_segment_polygon_signed_distance_matches_dense_sampling():
    rng = np.random.default_rng(0)
    P = rng.uniform(-1, 3, (300, 2))
    Q = rng.uniform(-1, 3, (300, 2))
    D = Q - P
    got = _segment_polygon_signed(P[:, 0], P[:, 1], D[:, 0], D[:, 1], PreparedPolygon(TRIANGLE))
    want = np.array([_brute_signed(p, q, TRIANGLE) for p, q in zip(P, Q, strict=True)])
    np.testing.assert_allclose(got, want, atol=2e-3)
    assert (got < 0).any() and (got > 0).any()


def test_a_segment_along_an_edge_or_through_a_vertex_only_touches():
    poly = PreparedPolygon(TRIANGLE)
    along = _segment_polygon_signed(np.array([-1.0]), np.array([0.0]), np.array([4.0]), np.array([0.0]), poly)
    vertex = _segment_polygon_signed(np.array([0.0]), np.array([1.5]), np.array([2.0]), np.array([0.0]), poly)
    assert along[0] == 0 and vertex[0] == pytest.approx(0, abs=1e-12)


def _scene_with_polygons(**kw):
    return Scene(
        start=(0, 0),
        goal=(6, 0),
        obstacles=[(2.0, 0.2, 0.8), (2.6, -0.2, 0.6)],  # two overlapping discs
        polygons=[[(3.8, -0.6), (4.8, -0.4), (4.3, 0.7)]],
        bounds=((-1, 7), (-3, 3)),
        **kw,
    )


@pytest.mark.parametrize("radius", [0.0, 0.1])
def test_the_exact_flag_agrees_with_the_geometry_on_discs_polygons_and_overlaps(radius):
    scene = _scene_with_polygons()
    cost = PathCost(scene, waypoints=3, robot_radius=radius)
    Z = np.random.default_rng(1).random((500, 6))
    paths = cost.sample_paths(Z)
    collides = path_collides(paths, scene, robot_radius=radius)
    inside = np.all((paths >= scene.lower) & (paths <= scene.upper), axis=(1, 2))
    infeasible = collides | ~inside
    length, obstacle, outside = cost.terms(Z)
    terms = cost.penalties(Z)
    np.testing.assert_array_equal(terms["infeasible"], infeasible)
    base = length * (1 + cost.omega * (obstacle + outside + terms["speed"]))
    np.testing.assert_allclose(cost(Z), np.where(infeasible, INFEASIBLE_FACTOR * base, base), rtol=1e-12)
    assert infeasible.any() and (~infeasible).any()
    # Zero penalty means clear of every obstacle grown by radius + margin.
    zero = obstacle == 0
    assert zero.any()
    assert np.all(scene_clearance(paths[zero], scene) >= radius + cost.margin - 1e-12)


def test_the_penalty_grows_with_depth_into_a_polygon():
    scene = _scene_with_polygons()
    cost = PathCost(scene, waypoints=1, samples=50)
    # One waypoint straight above the polygon's centroid, lowered into it step by step.
    heights = np.linspace(2.0, 0.3, 10)
    W = np.stack([np.full(10, 4.3), heights], axis=1)[:, None, :]
    Z = cost.encode(W)
    penalties = cost.terms(Z)[1]
    assert np.all(np.diff(penalties) >= -1e-12) and penalties[-1] > penalties[0]


def test_path_clearance_matches_the_geometry():
    scene = _scene_with_polygons()
    paths = PathCost(scene, waypoints=3).sample_paths(np.random.default_rng(2).random((50, 6)))
    got = np.array([path_clearance(p, scene) for p in paths])
    want = scene_clearance(paths, scene)
    # Outside they are the same distances; inside both are depths, measured differently.
    outside = want > 0
    np.testing.assert_allclose(got[outside], want[outside], rtol=1e-12, atol=1e-12)
    assert np.all((got <= 0) == (want <= 0))


def test_curvature_bases_give_the_curvature_of_a_circle():
    # Knots on a quarter circle of radius 2: the spline's curvature is close to 1/2.
    angles = np.linspace(0, np.pi / 2, 9)
    knots = 2.0 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    B1, B2 = spline_curvature_bases(7, 201)
    d1, d2 = B1 @ knots, B2 @ knots
    kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.hypot(*d1.T) ** 3
    np.testing.assert_allclose(kappa[20:-20], 0.5, rtol=5e-3)


def test_a_curvature_limit_is_a_penalty_and_an_exact_flag():
    scene = SCENES["yarpiz3"]
    free = PathCost(scene, waypoints=5)
    limited = PathCost(scene, waypoints=5, max_curvature=16.0)
    # Waypoints scattered round a wide detour east of the discs: gentle and sharp bends.
    line = np.array([(2.5, 0.0), (5.0, 0.8), (5.8, 3.0), (5.5, 5.0), (4.5, 6.0)])
    W = line + np.random.default_rng(3).normal(0, 0.4, (200, 5, 2))
    Z = free.encode(W)
    kappa = limited.curvatures(Z)
    over = ~(kappa <= 16.0).all(axis=1)
    assert over.any() and (~over).any()
    ratio = limited(Z) / free(Z)
    # Within the limit and feasible otherwise: the same cost; over it: a penalty and the factor.
    feasible_free = free(Z) == free.terms(Z)[0] * (1 + 10 * (free.terms(Z)[1] + free.terms(Z)[2]))
    # (the penalty starts CURVATURE_MARGIN below the limit; the exact flag at the limit)
    under = (kappa <= 16.0 * (1 - CURVATURE_MARGIN)).all(axis=1)
    np.testing.assert_allclose(ratio[under & feasible_free], 1.0, rtol=1e-12)
    assert (under & feasible_free).sum() > 10
    assert np.all(ratio[over] > 1.0)


def test_bad_cost_arguments_name_themselves():
    scene = SCENES["paper4"]
    for kwargs, word in [
        ({"robot_radius": -1}, "robot_radius"),
        ({"margin": -0.1}, "margin"),
        ({"max_curvature": 0}, "max_curvature"),
        ({"omega": float("nan")}, "omega"),
    ]:
        with pytest.raises(ValueError, match=word):
            PathCost(scene, **kwargs)
