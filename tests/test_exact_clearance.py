"""Clearance and collision primitives for discs and convex polygons."""

import numpy as np
import pytest

from island_aoa.pathplanning import (
    SCENES,
    Scene,
    path_collides,
    polyline_collides,
    scene_clearance,
    segment_polygon_sq_distances,
)

SQUARE = [(0, 0), (1, 0), (1, 1), (0, 1)]
BOX = ((-10.0, 10.0), (-10.0, 10.0))


def brute_distance(P, Q, polygon, samples=600):
    """Distance from a segment to a convex polygon by dense sampling of both boundaries (and inside)."""
    V = np.asarray(polygon, float)
    t = np.linspace(0, 1, samples)[:, None]
    seg = P + t * (np.asarray(Q) - P)
    edges = [V[i] + t * (V[(i + 1) % len(V)] - V[i]) for i in range(len(V))]
    boundary = np.vstack(edges)
    x, y = seg[:, 0], seg[:, 1]
    E = np.roll(V, -1, axis=0) - V
    inside = np.all(E[:, 0] * (y[:, None] - V[:, 1]) - E[:, 1] * (x[:, None] - V[:, 0]) >= 0, axis=1)
    if inside.any():
        return 0.0
    d = np.hypot(*(seg[:, None, :] - boundary[None, :, :]).transpose(2, 0, 1))
    return float(d.min())


class TestSegmentPolygon:
    def test_hand_values(self):
        P = [(2, 0), (-1, 0.5), (3, 3), (0.5, 0.5), (-1, -1), (2, 2)]
        Q = [(2, 1), (2, 0.5), (3, 3), (0.6, 0.6), (-2, -2), (3, 0)]
        # Beside an edge; through; a point off a corner; inside; off a corner; the last
        # passes the corner (1, 1) closest at (2.2, 1.6) (projection t = 0.2): 1.2^2 + 0.6^2.
        expected = [1.0, 0.0, 8.0, 0.0, 2.0, 1.8]
        got = segment_polygon_sq_distances(P, Q, SQUARE)
        np.testing.assert_allclose(got, expected, rtol=1e-12)

    def test_orientation_does_not_matter_and_touching_is_zero(self):
        P, Q = np.array([(1, 0.5), (2, 1)]), np.array([(3, 0.5), (3, 1)])
        np.testing.assert_array_equal(
            segment_polygon_sq_distances(P, Q, SQUARE), segment_polygon_sq_distances(P, Q, SQUARE[::-1])
        )
        assert segment_polygon_sq_distances((1, 0.5), (3, 0.5), SQUARE) == 0.0  # starts on the edge

    def test_against_dense_sampling(self):
        rng = np.random.default_rng(4)
        hexagon = np.column_stack([np.cos(np.arange(6) * np.pi / 3), np.sin(np.arange(6) * np.pi / 3)]) * 1.3
        P = rng.uniform(-3, 3, (40, 2))
        Q = rng.uniform(-3, 3, (40, 2))
        got = np.sqrt(segment_polygon_sq_distances(P, Q, hexagon))
        ref = np.array([brute_distance(p, q, hexagon) for p, q in zip(P, Q, strict=True)])
        np.testing.assert_allclose(got, ref, atol=1e-2)
        assert (got == 0).sum() == (ref == 0).sum()

    def test_broadcasts_over_paths(self):
        P = np.zeros((5, 7, 2)) - 1
        assert segment_polygon_sq_distances(P, P + 0.5, SQUARE).shape == (5, 7)


class TestClearanceAndCollision:
    sc = Scene(
        start=(0, 0), goal=(4, 0), obstacles=[(2, 2, 1)], polygons=[[(3, -1), (4, -1), (4, -0.5)]], bounds=BOX
    )

    def test_clearance_by_hand(self):
        assert scene_clearance([(0, 0), (4, 0)], self.sc) == 0.5  # the triangle's top vertex
        assert scene_clearance([(0, 0), (2, 0.5)], self.sc) == pytest.approx(0.5)  # the disc
        assert scene_clearance([(2, 2)], self.sc) == -1.0  # at the disc's centre: 1 deep
        # Through the triangle: depth of its deepest point on the segment (negative clearance).
        inside = scene_clearance([(3.2, -0.9), (3.9, -0.9)], self.sc)
        assert inside < 0
        assert (
            scene_clearance([(0, 0), (4, 0)], Scene(start=(0, 0), goal=(1, 1), obstacles=[], bounds=BOX))
            == np.inf
        )

    def test_penetration_depth_of_a_square(self):
        sq = Scene(
            start=(-1, 0),
            goal=(2, 0),
            obstacles=[],
            polygons=[[(0, -1), (2, -1), (2, 1), (0, 1)]],
            bounds=BOX,
        )
        assert scene_clearance([(-1, 0), (3, 0)], sq) == pytest.approx(-1.0)  # through the centre line
        assert scene_clearance([(-1, 0.75), (3, 0.75)], sq) == pytest.approx(-0.25)
        assert scene_clearance([(-1, 1), (3, 1)], sq) == 0.0  # along the top edge

    def test_path_collides_with_a_radius(self):
        line = [(0, 0), (4, 0)]
        assert not path_collides(line, self.sc)
        assert not path_collides(line, self.sc, robot_radius=0.5)  # exactly 0.5 away: tangency
        assert path_collides(line, self.sc, robot_radius=0.5 + 1e-9)
        assert path_collides([(3.2, -0.9), (3.9, -0.9)], self.sc)
        assert not path_collides([(3.2, -0.9), (3.9, -0.9)], self.sc, tol=1.0)

    def test_polygon_touch_is_not_a_collision(self):
        unit = Scene(start=(-1, 3), goal=(3, -1), obstacles=[], polygons=[SQUARE], bounds=BOX)
        assert not path_collides([(-1, 1), (3, 1)], unit)  # along the top edge
        assert not path_collides([(-1, 3), (3, -1)], unit)  # x + y = 2 touches the corner (1, 1)
        assert path_collides([(-1, 0.999), (3, 0.999)], unit)
        assert path_collides([(-1, 2.999), (3, -1.001)], unit)

    def test_agrees_with_the_disc_test_bit_for_bit(self):
        rng = np.random.default_rng(1)
        sc = SCENES["paper7"]
        paths = rng.uniform(0, 6, (200, 5, 2))
        np.testing.assert_array_equal(path_collides(paths, sc), polyline_collides(paths, sc.obstacles))
        clearance = scene_clearance(paths, sc)
        np.testing.assert_array_equal(clearance < 0, polyline_collides(paths, sc.obstacles))

    def test_bad_robot_radius(self):
        with pytest.raises(ValueError, match="robot_radius"):
            path_collides([(0, 0), (1, 1)], self.sc, robot_radius=-1)
