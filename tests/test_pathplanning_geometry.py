"""Scenes, exact geometry, the exact optimum and the spline-path cost."""

import itertools
import json
import math
import os
import pickle

import numpy as np
import pytest

from island_aoa.pathplanning import (
    SCENES,
    PathCost,
    Scene,
    SceneError,
    decode_waypoints,
    encode_waypoints,
    evaluate_path,
    path_problem,
    paths_collision_free,
    polyline_collides,
    polyline_length,
    segment_disc_distances,
    segment_sq_distances,
    segments_hit_discs,
    shortest_path,
    shortest_path_length,
    spline_basis,
)
from island_aoa.problem import Problem

BOX = ((-10.0, 10.0), (-10.0, 10.0))


def scene(obstacles, start=(0.0, 0.0), goal=(4.0, 0.0), bounds=BOX):
    return Scene(start=start, goal=goal, obstacles=obstacles, bounds=bounds, name="test")


def straight_z(cost):
    """Decision vector whose waypoints sit on the start-goal segment at the spline's knot parameters."""
    k = cost.n_waypoints
    t = np.arange(1, k + 1) / (k + 1)
    waypoints = cost.scene.start + t[:, None] * (cost.scene.goal - cost.scene.start)
    return cost.encode(waypoints)


def reference_terms(cost, Z):
    """Length and penalties by brute force over every (segment, obstacle) pair."""
    pts = cost.sample_paths(Z)
    P, d = pts[:, :-1], np.diff(pts, axis=1)
    sc = cost.scene
    d2 = segment_sq_distances(
        P[..., 0, None],
        P[..., 1, None],
        d[..., 0, None],
        d[..., 1, None],
        sc.obstacles[:, 0],
        sc.obstacles[:, 1],
    )
    r2 = sc.radii**2
    obstacle = (np.maximum(r2 - d2, 0) / r2).mean(axis=1).sum(axis=1)
    span = sc.upper - sc.lower
    outside = ((np.maximum(sc.lower - pts, 0) + np.maximum(pts - sc.upper, 0)) / span).sum(-1).mean(1)
    return polyline_length(pts), obstacle, outside


# --------------------------------------------------------------------------
# Exact collision tests
# --------------------------------------------------------------------------


class TestCollision:
    disc = ((0.0, 0.0, 1.0),)

    def test_tangent_segment_does_not_collide(self):
        assert not polyline_collides([(-2.0, 1.0), (2.0, 1.0)], self.disc)
        # A slanted tangent with exact numbers: 3x + 4y = 25 touches the r = 5 circle at (3, 4).
        assert segment_disc_distances((7.0, 1.0), (-1.0, 7.0), [(0.0, 0.0)])[0] == 5.0
        assert not polyline_collides([(7.0, 1.0), (-1.0, 7.0)], [(0.0, 0.0, 5.0)])

    def test_tangent_at_an_end_point_does_not_collide(self):
        assert not polyline_collides([(1.0, -3.0), (1.0, 0.0)], self.disc)

    def test_crossing_collides(self):
        assert polyline_collides([(-2.0, 0.5), (2.0, 0.5)], self.disc)

    def test_near_miss_and_near_hit(self):
        assert not polyline_collides([(-2.0, 1.0 + 1e-12), (2.0, 1.0 + 1e-12)], self.disc)
        assert polyline_collides([(-2.0, 1.0 - 1e-12), (2.0, 1.0 - 1e-12)], self.disc)

    def test_end_point_inside(self):
        assert polyline_collides([(0.5, 0.0), (3.0, 0.0)], self.disc)
        assert polyline_collides([(3.0, 0.0), (0.2, 0.1)], self.disc)
        assert polyline_collides([(-0.1, 0.0), (0.1, 0.0)], self.disc)  # wholly inside
        assert polyline_collides([(0.3, 0.3)], self.disc)  # a single point

    def test_segment_cuts_disc_between_outside_points(self):
        points = [(-3.0, -0.9), (3.0, 0.9)]
        assert all(np.hypot(*p) > 1 for p in points)
        assert polyline_collides(points, self.disc)

    def test_tolerance(self):
        graze = [(-2.0, 0.999), (2.0, 0.999)]
        assert polyline_collides(graze, self.disc)
        assert not polyline_collides(graze, self.disc, tol=0.01)
        assert polyline_collides([(-2.0, 1.005), (2.0, 1.005)], self.disc, tol=-0.01)  # clearance

    def test_distance_to_segment(self):
        # Closest point inside the segment, at an end point, and a degenerate segment.
        d = segment_disc_distances([(-2, 2), (2, 3), (1, 1)], [(2, 2), (5, 7), (1, 1)], [(0.0, 0.0)])
        np.testing.assert_allclose(d[:, 0], [2.0, np.hypot(2, 3), np.sqrt(2)])

    def test_vectorised_over_paths_segments_and_obstacles(self):
        rng = np.random.default_rng(3)
        paths = rng.uniform(-3, 3, size=(50, 6, 2))
        obstacles = np.column_stack([rng.uniform(-3, 3, (4, 2)), rng.uniform(0.2, 1.0, 4)])
        free = paths_collision_free(paths, obstacles)
        assert free.shape == (50,) and 0 < free.sum() < 50
        for path, ok in zip(paths, free, strict=True):
            hit = any(segments_hit_discs(p, q, obstacles).any() for p, q in itertools.pairwise(path))
            assert ok == (not hit)
        assert segments_hit_discs(paths[:, :-1], paths[:, 1:], obstacles).shape == (50, 5, 4)

    def test_polyline_length(self):
        assert polyline_length([(0, 0), (3, 4), (3, 5)]) == 6.0
        np.testing.assert_allclose(polyline_length(np.zeros((2, 3, 2))), [0.0, 0.0])


# --------------------------------------------------------------------------
# Exact optimum
# --------------------------------------------------------------------------


def detour_length(a, D, r):
    """Start (0, 0), goal (D, 0), one disc of radius r centred at (a, 0): tangent, arc, tangent."""
    b = D - a
    return (
        math.sqrt(a * a - r * r)
        + math.sqrt(b * b - r * r)
        + r * (math.pi - math.acos(r / a) - math.acos(r / b))
    )


class TestShortestPath:
    def test_no_obstacle_in_the_way_is_the_straight_line(self):
        assert shortest_path_length(scene([])) == 4.0
        assert shortest_path_length(scene([(2.0, 2.0, 1.0), (2.0, -1.0, 0.9)])) == 4.0

    def test_tangent_obstacle_leaves_the_straight_line(self):
        assert shortest_path_length(scene([(2.0, 1.0, 1.0)])) == 4.0

    def test_disc_on_the_midpoint(self):
        D, r = 4.0, 1.0
        expected = 2 * math.sqrt((D / 2) ** 2 - r * r) + r * (math.pi - 2 * math.acos(r / (D / 2)))
        assert expected == pytest.approx(2 * math.sqrt(3) + math.pi / 3)
        result = shortest_path(scene([(2.0, 0.0, r)]))
        assert result.length == pytest.approx(expected, rel=1e-12)
        assert not result.bounds_active

    @pytest.mark.parametrize("a, D, r", [(1.5, 4.0, 1.0), (3.0, 7.0, 0.5), (5.0, 6.0, 0.9)])
    def test_disc_off_the_midpoint(self, a, D, r):
        result = shortest_path(scene([(a, 0.0, r)], goal=(D, 0.0)))
        assert result.length == pytest.approx(detour_length(a, D, r), rel=1e-12)

    def test_rotated_scene_gives_the_same_length(self):
        angle = 0.7
        rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
        goal = rot @ [4.0, 0.0]
        centre = rot @ [1.5, 0.0]
        result = shortest_path(scene([(*centre, 1.0)], goal=tuple(goal)))
        assert result.length == pytest.approx(detour_length(1.5, 4.0, 1.0), rel=1e-12)

    def test_drawn_path_is_collision_free_and_slightly_longer(self):
        for name, sc in SCENES.items():
            result = shortest_path(sc)
            assert not polyline_collides(result.points, sc.obstacles, tol=1e-9), name
            drawn = polyline_length(result.points)
            assert result.length <= drawn <= result.length * 1.001, name
            np.testing.assert_allclose(result.points[0], sc.start)
            np.testing.assert_allclose(result.points[-1], sc.goal)

    def test_optimum_is_no_longer_than_constructed_collision_free_paths(self):
        rng = np.random.default_rng(7)
        for name, sc in SCENES.items():
            optimum = shortest_path_length(sc)
            cost = PathCost(sc, waypoints=3, samples=60)
            Z = rng.random((3000, cost.dim))
            pts = cost.sample_paths(Z)
            inside = np.all((pts >= sc.lower) & (pts <= sc.upper), axis=(1, 2))
            ok = paths_collision_free(pts, sc.obstacles) & inside
            assert ok.sum() > 10, name
            assert polyline_length(pts[ok]).min() >= optimum, name
            # Hand-made detours: through the tangent points pushed outwards a little.
            nodes = shortest_path(sc).nodes
            centre = nodes.mean(axis=0)
            pushed = nodes + 0.05 * (nodes - centre)
            pushed[0], pushed[-1] = sc.start, sc.goal
            if not polyline_collides(pushed, sc.obstacles):
                assert polyline_length(pushed) >= optimum

    def test_workspace_walls_force_the_other_side(self):
        # The disc sits slightly above the line: the way below is shorter but
        # dips to y = -0.7, outside a workspace that ends at y = -0.5.
        sc = scene([(2.0, 0.3, 1.0)], bounds=((-1.0, 5.0), (-0.5, 5.0)))
        d = math.hypot(2.0, 0.3)
        phi = math.pi + math.atan2(0.3, 2.0)  # direction centre -> start
        top = phi - math.acos(1.0 / d)  # tangent point angles
        bottom = phi + math.acos(1.0 / d)
        over = 2 * math.sqrt(d * d - 1) + 2 * (top - math.pi / 2)
        under = 2 * math.sqrt(d * d - 1) + 2 * (3 * math.pi / 2 - bottom)
        assert under < over
        result = shortest_path(sc)
        assert result.bounds_active
        assert result.unconstrained_length == pytest.approx(under, rel=1e-12)
        assert result.length == pytest.approx(over, rel=1e-12)
        assert np.all(result.points[:, 1] >= -0.5)
        free = shortest_path(sc, respect_bounds=False)
        assert free.length == pytest.approx(under, rel=1e-12) and not free.bounds_active

    def test_blocked_workspace_is_an_error(self):
        sc = scene([(2.0, 0.0, 1.0)], bounds=((-1.0, 5.0), (-0.9, 0.9)))
        with pytest.raises(ValueError, match="inside the workspace"):
            shortest_path(sc)

    def test_barrier_selects_the_other_side(self):
        sc = scene([(2.0, 0.2, 1.0)])
        assert shortest_path_length(sc) == pytest.approx(detour_length_offset(0.2))
        blocked = shortest_path(sc, barriers=[[(2.0, 0.2), (2.0, -10.0)]])
        assert blocked.length == pytest.approx(detour_length_offset(-0.2))
        assert np.all(blocked.points[:, 1] >= -1e-9)

    def test_overlapping_and_touching_discs_are_solved(self):
        # Round the union of two overlapping discs, and of two touching ones: no way
        # between them, the path follows the outer bitangent.
        sc = scene([(2.0, 0.0, 1.0), (3.5, 0.0, 1.0)], goal=(6.0, 0.0))
        assert sc.overlapping_obstacles() == [(0, 1)]
        result = shortest_path(sc)
        assert not polyline_collides(result.points, sc.obstacles, tol=1e-9)
        touching = scene([(2.0, 0.0, 1.0), (4.0, 0.0, 1.0)], goal=(6.0, 3.0))
        result = shortest_path(touching)
        assert not polyline_collides(result.points, touching.obstacles, tol=1e-9)
        assert result.length > math.hypot(6.0, 3.0)


def detour_length_offset(h, r=1.0):
    """Start (0, 0), goal (4, 0), unit disc at (2, h): the way below (for h > 0 the shorter)."""
    d = math.hypot(2.0, h)
    phi = math.pi + math.atan2(h, 2.0)
    bottom = phi + math.acos(r / d)
    return 2 * math.sqrt(d * d - r * r) + 2 * r * (3 * math.pi / 2 - bottom)


# --------------------------------------------------------------------------
# Scenes
# --------------------------------------------------------------------------


class TestScene:
    def test_arrays_are_read_only(self):
        sc = SCENES["yarpiz3"]
        with pytest.raises(ValueError):
            sc.obstacles[0, 0] = 5.0
        with pytest.raises(AttributeError):
            sc.start = np.zeros(2)

    def test_start_inside_an_obstacle(self):
        with pytest.raises(SceneError, match=r"'start'.*inside obstacle 1 \(centre \(1, 1\)"):
            scene([(5.0, 5.0, 1.0), (1.0, 1.0, 1.5)])

    def test_goal_outside_the_bounds(self):
        with pytest.raises(SceneError, match=r"'goal'.*outside the workspace"):
            scene([], goal=(7.0, 0.0), bounds=((0, 6), (0, 6)))
        scene([], goal=(6.0, 6.0), bounds=((0, 6), (0, 6)))  # the edge is inside

    def test_non_positive_radius(self):
        with pytest.raises(SceneError, match="obstacle 0 has non-positive radius 0"):
            scene([(3.0, 3.0, 0.0)])
        with pytest.raises(SceneError, match="non-positive radius -1"):
            scene([(3.0, 3.0, 1.0), (6.0, 3.0, -1.0)])

    def test_empty_bounds(self):
        with pytest.raises(SceneError, match="'bounds': ymin must be < ymax"):
            scene([], bounds=((-5, 5), (2, 2)))

    @pytest.mark.parametrize(
        "change, message",
        [
            ({"goal": None}, "missing required field 'goal'"),
            ({"start": "origin"}, "'start' must be a point"),
            ({"start": [0, 0, 0]}, "'start' must be a point"),
            ({"obstacles": [[1, 2]]}, "'obstacles' must be a list of"),
            ({"obstacles": [[1, 2, "big"]]}, "'obstacles' must be a list of"),
            ({"obstacles": [[1, 2, 3], [4, 5]]}, "'obstacles'"),
            ({"bounds": [0, 6]}, "'bounds' must be"),
            ({"name": 3}, "'name' must be a string"),
            ({"obstacle": []}, "unknown field 'obstacle'"),
            ({"start": [0, float("nan")]}, "'start' must be finite"),
            ({"start": [True, False]}, "'start' must be a point"),
        ],
    )
    def test_malformed_dict_names_the_field(self, change, message):
        data = SCENES["paper4"].to_dict()
        for key, value in change.items():
            if value is None:
                del data[key]
            else:
                data[key] = value
        with pytest.raises(SceneError, match=message):
            Scene.from_dict(data)

    def test_not_a_dict(self):
        with pytest.raises(SceneError, match="must be a dict"):
            Scene.from_dict([1, 2, 3])

    def test_overlapping_obstacles_are_allowed_in_a_scene(self):
        sc = scene([(2.0, 0.0, 1.0), (2.5, 0.5, 1.0)])
        assert sc.overlapping_obstacles() == [(0, 1)]

    def test_json_round_trip(self, tmp_path):
        for name, sc in SCENES.items():
            path = tmp_path / f"{name}.json"
            sc.save(path)
            assert Scene.load(path) == sc
            assert json.loads(path.read_text())["name"] == name
        assert sorted(os.listdir(tmp_path)) == sorted(f"{n}.json" for n in SCENES)  # no temp files left

    def test_save_replaces_atomically(self, tmp_path, monkeypatch):
        path = tmp_path / "scene.json"
        SCENES["paper4"].save(path)
        before = path.read_text()

        def broken_replace(src, dst):
            raise OSError("disk full")

        monkeypatch.setattr(os, "replace", broken_replace)
        with pytest.raises(OSError, match="disk full"):
            SCENES["paper7"].save(path)
        assert path.read_text() == before  # the old file is untouched
        assert os.listdir(tmp_path) == ["scene.json"]  # and the temp file is gone

    def test_invalid_json_names_file_and_line(self, tmp_path):
        path = tmp_path / "bad.json"
        path.write_text('{\n  "start": [0, 0],\n  "goal": [4, 6\n}\n')
        with pytest.raises(SceneError, match=r"bad\.json: invalid JSON at line 4"):
            Scene.load(path)

    def test_invalid_scene_file_names_file_and_field(self, tmp_path):
        path = tmp_path / "scene.json"
        data = SCENES["paper4"].to_dict()
        del data["bounds"]
        path.write_text(json.dumps(data))
        with pytest.raises(SceneError, match=r"scene\.json: scene is missing required field 'bounds'"):
            Scene.load(path)

    @pytest.mark.parametrize("name", ["paper4", "paper7"])
    def test_paper_scenes_force_a_detour(self, name):
        sc = SCENES[name]
        assert sc.bounds.tolist() == [[0, 6], [0, 6]]
        assert sc.start.tolist() == [0, 0] and sc.goal.tolist() == [4, 6]
        assert len(sc.radii) == {"paper4": 4, "paper7": 7}[name]
        assert sc.overlapping_obstacles() == []
        assert polyline_collides([sc.start, sc.goal], sc.obstacles)
        result = shortest_path(sc)
        assert result.length >= 1.03 * sc.straight_length
        assert not result.bounds_active
        assert np.all((result.points >= sc.lower - 1e-9) & (result.points <= sc.upper + 1e-9))

    def test_paper_scenes_have_competing_homotopy_classes(self):
        # Forcing the optimum to the other side of the obstacle it first wraps
        # around costs little: the optimiser has real alternatives to choose from.
        for name in ("paper4", "paper7"):
            sc = SCENES[name]
            best = shortest_path(sc)
            wrapped = int(np.argmin(np.abs(np.hypot(*(sc.centres - best.nodes[1]).T) - sc.radii)))
            c = sc.centres[wrapped]
            u = (sc.goal - sc.start) / sc.straight_length
            v = best.nodes[1] - c
            side = np.sign(u[0] * v[1] - u[1] * v[0])  # which way round the optimum goes
            normal = side * np.array([-u[1], u[0]])
            other = shortest_path(sc, barriers=[[c, c + 20 * normal]])
            assert best.length < other.length <= 1.02 * best.length, name

    def test_yarpiz_scene(self):
        sc = SCENES["yarpiz3"]
        np.testing.assert_array_equal(sc.obstacles, [[1.5, 4.5, 1.5], [4.0, 3.0, 1.0], [1.2, 1.5, 0.8]])
        assert sc.bounds.tolist() == [[-10, 10], [-10, 10]]
        assert polyline_collides([sc.start, sc.goal], sc.obstacles)
        assert shortest_path_length(sc) >= 1.03 * sc.straight_length


# --------------------------------------------------------------------------
# Cost
# --------------------------------------------------------------------------


class TestCost:
    def test_encoding_layout_and_round_trip(self):
        bounds = ((0.0, 6.0), (-1.0, 1.0))
        z = np.array([0.5, 0.0, 1.0, 0.25])  # [x1, x2, y1, y2]
        np.testing.assert_allclose(decode_waypoints(z, bounds), [[3.0, 1.0], [0.0, -0.5]])
        rng = np.random.default_rng(0)
        Z = rng.random((5, 8))
        np.testing.assert_allclose(encode_waypoints(decode_waypoints(Z, bounds), bounds), Z)

    def test_spline_basis(self):
        B = spline_basis(3, 50)
        assert B.shape == (50, 5)
        np.testing.assert_allclose(B.sum(axis=1), 1.0)
        # Spline of data sampled from a cubic reproduces it (not-a-knot ends).
        t = np.linspace(0, 1, 5)
        ts = np.linspace(0, 1, 50)
        np.testing.assert_allclose(B @ (t**3 - t), ts**3 - ts, atol=1e-12)

    def test_straight_line_without_obstacles_costs_its_length(self):
        cost = PathCost(scene([], goal=(4.0, 3.0)), waypoints=3, samples=100)
        z = straight_z(cost)
        assert cost(z[None])[0] == pytest.approx(5.0, rel=1e-12)
        _length, obstacle, outside = cost.terms(z[None])
        assert obstacle[0] == 0.0 and outside[0] == 0.0

    def test_through_costs_more_than_around(self):
        sc = scene([(2.0, 0.0, 0.5)])
        cost = PathCost(sc, waypoints=3)
        through = straight_z(cost)
        around = cost.encode([[1.0, 0.9], [2.0, 1.1], [3.0, 0.9]])
        c_through, c_around = cost(np.vstack([through, around]))
        assert cost.path(around).feasible and not cost.path(through).feasible
        assert cost.terms(around[None])[1][0] == 0.0
        assert c_around == pytest.approx(cost.path(around).length)
        assert c_through > c_around

    def test_penalty_grows_with_depth(self):
        penalties = []
        for offset in [1.5, 1.0, 0.75, 0.5, 0.25, 0.0]:
            cost = PathCost(scene([(2.0, offset, 1.0)]), waypoints=3, margin=0.0, encoding="workspace")
            penalties.append(cost.terms(straight_z(cost)[None])[1][0])
        assert penalties[0] == 0.0 and penalties[1] == 0.0  # clear, then tangent
        assert all(b > a for a, b in itertools.pairwise(penalties[1:]))

    def test_paper_penalty_sign_is_wrong_and_ours_is_not(self):
        # Eq. 10 adds mean(min(d, 0)), d = dist / r - 1: negative inside an obstacle.
        cost = PathCost(scene([(2.0, 0.0, 1.0)]), waypoints=3, margin=0.0, encoding="workspace")
        pts = cost.sample_paths(straight_z(cost)[None])[0]
        d = np.hypot(*(pts - [2.0, 0.0]).T) / 1.0 - 1
        assert np.mean(np.minimum(d, 0)) < 0  # the paper's term lowers the cost
        assert cost.terms(straight_z(cost)[None])[1][0] > 0  # ours raises it

    def test_penalty_sees_a_segment_cutting_between_samples(self):
        # Three samples along the line (0,0)-(4,0): (0,0), (2,0), (4,0); a small
        # disc at (1, 0.05) lies between them, clear of every sample.
        sc = scene([(1.0, 0.05, 0.2)])
        cost = PathCost(sc, waypoints=1, samples=3)
        z = cost.encode([[2.0, 0.0]])
        pts = cost.sample_paths(z[None])[0]
        assert np.all(np.hypot(*(pts - [1.0, 0.05]).T) > 0.2)  # every sample is outside
        length, obstacle, _ = cost.terms(z[None])
        assert obstacle[0] > 0
        assert cost(z[None])[0] > length[0]
        assert cost.path(z).collides

    def test_zero_penalty_iff_collision_free(self):
        rng = np.random.default_rng(11)
        for name, sc in SCENES.items():
            cost = PathCost(sc, margin=0.0, encoding="workspace")
            Z = rng.random((400, cost.dim))
            free = paths_collision_free(cost.sample_paths(Z), sc.obstacles)
            assert 0 < free.sum() < 400, name
            np.testing.assert_array_equal(cost.terms(Z)[1] == 0, free)

    def test_matches_brute_force_and_rows_are_independent(self):
        rng = np.random.default_rng(5)
        for _name, sc in SCENES.items():
            cost = PathCost(sc, waypoints=4, samples=80, omega=7.0, margin=0.0, encoding="workspace")
            Z = rng.uniform(-0.3, 1.3, size=(60, cost.dim))  # some paths leave the workspace
            length, obstacle, outside = cost.terms(Z)
            ref_length, ref_obstacle, ref_outside = reference_terms(cost, Z)
            np.testing.assert_allclose(length, ref_length, rtol=1e-12)
            np.testing.assert_allclose(obstacle, ref_obstacle, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(outside, ref_outside, rtol=1e-12, atol=1e-15)
            assert outside.max() > 0
            full = cost(Z)
            infeasible = ~paths_collision_free(cost.sample_paths(Z), sc.obstacles) | (outside > 0)
            speed = cost.penalties(Z)["speed"]
            expected = length * (1 + 7.0 * (obstacle + outside + speed)) * np.where(infeasible, 2.0, 1.0)
            np.testing.assert_allclose(full, expected, rtol=1e-13)
            one_by_one = np.array([cost(z[None])[0] for z in Z])
            np.testing.assert_allclose(full, one_by_one, rtol=1e-13)

    def test_leaving_the_workspace_is_penalised(self):
        sc = scene([], bounds=((-1.0, 5.0), (-1.0, 1.0)))
        cost = PathCost(sc, waypoints=2, margin=0.0, encoding="workspace")
        inside = cost.encode([[4 / 3, 0.5], [8 / 3, 0.5]])
        outside = cost.encode([[4 / 3, 0.95], [8 / 3, 0.95]])  # the cubic peaks at y = 1.07
        assert cost.path(inside).inside_workspace and cost.terms(inside[None])[2][0] == 0
        assert not cost.path(outside).inside_workspace and cost.terms(outside[None])[2][0] > 0

    def test_path_evaluation(self):
        sc = SCENES["yarpiz3"]
        problem = path_problem(sc, waypoints=3, samples=50)
        z = np.full(6, 0.5)
        ev = evaluate_path(problem, z)
        assert ev.points.shape == (50, 2) and ev.waypoints.shape == (3, 2)
        np.testing.assert_allclose(ev.points[[0, -1]], [sc.start, sc.goal])
        assert ev.length == pytest.approx(polyline_length(ev.points))
        assert ev.cost == pytest.approx(problem.evaluate(z[None])[0])
        assert ev.collides == polyline_collides(ev.points, sc.obstacles)

    def test_problem_bounds_and_pickle(self):
        problem = path_problem(SCENES["paper7"], waypoints=3, samples=100, omega=10.0)
        assert isinstance(problem, Problem)
        assert problem.dim == 6
        np.testing.assert_array_equal(problem.lower, np.zeros(6))
        np.testing.assert_array_equal(problem.upper, np.ones(6))
        X = np.random.default_rng(2).random((40, 6))
        clone = pickle.loads(pickle.dumps(problem))
        np.testing.assert_array_equal(clone.evaluate(X), problem.evaluate(X))

    def test_bad_arguments(self):
        cost = PathCost(SCENES["paper4"])
        with pytest.raises(ValueError, match=r"shape \(n, 6\)"):
            cost(np.zeros((3, 5)))
        with pytest.raises(ValueError, match="waypoints must be an integer >= 1"):
            PathCost(SCENES["paper4"], waypoints=0)
        with pytest.raises(ValueError, match="samples must be an integer >= 2"):
            PathCost(SCENES["paper4"], samples=1)
        with pytest.raises(ValueError, match="omega"):
            PathCost(SCENES["paper4"], omega=-1)
        with pytest.raises(TypeError, match="Scene"):
            PathCost({"start": [0, 0]})


def test_narrow_passages_between_discs_polygons_and_walls():
    from island_aoa.pathplanning.exact import narrow_passages

    # A square and a disc 0.3 apart, a triangle 0.2 from the top wall.
    scene = Scene(
        start=(0, 0),
        goal=(6, 0),
        obstacles=[(3, -1.3, 1)],
        polygons=[[(2, 0), (4, 0), (4, 2), (2, 2)], [(0, 2.6), (1, 2.8), (0.5, 2.3)]],
        bounds=((-1, 7), (-3, 3)),
    )
    straight = [(0, -0.15), (6, -0.15)]  # between the square and the disc
    assert narrow_passages(straight, scene, below=1.0) == (pytest.approx(0.3), math.inf)
    assert narrow_passages(straight, scene, robot_radius=0.1, below=1.0) == (pytest.approx(0.1), math.inf)
    assert narrow_passages(straight, scene, below=0.3) == (math.inf, math.inf)  # only narrower ones count
    over = [(0, 0), (0.5, 2.9), (3, 2.5), (6, 0)]  # between the triangle and the wall y = 3
    pair, wall = narrow_passages(over, scene, below=1.0)
    assert pair == math.inf and wall == pytest.approx(0.2)
    # Two squares 0.05 apart (vertex to edge).
    squares = Scene(
        start=(0, 0),
        goal=(4, 0),
        obstacles=[],
        polygons=[[(1, 0.025), (3, 0.025), (3, 2), (1, 2)], [(2, -0.025), (3, -1), (2, -2), (1, -1)]],
        bounds=((-1, 5), (-3, 3)),
    )
    assert narrow_passages([(0, 0), (4, 0)], squares, below=1.0)[0] == pytest.approx(0.05)
    # Overlapping obstacles leave no passage.
    sealed = Scene(
        start=(0, 0), goal=(4, 0), obstacles=[(2, 0.9, 1), (2, -0.9, 1)], bounds=((-1, 5), (-3, 3))
    )
    assert narrow_passages([(0, 3), (4, 3)], sealed, below=1.0)[0] == math.inf


def test_segments_on_one_line_meet_only_where_they_overlap():
    from island_aoa.pathplanning.geometry import segments_intersect

    P, Q = np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]])
    A = np.array([[10.0, 0.0], [0.5, 0.0], [1.0, 0.0], [0.5, -1.0], [2.0, -1.0]])
    B = np.array([[12.0, 0.0], [3.0, 0.0], [2.0, 0.0], [0.5, 1.0], [2.0, 1.0]])
    # collinear and apart, collinear and overlapping, touching at an end, crossing, apart
    assert segments_intersect(P, Q, A, B).tolist() == [[False, True, True, True, False]]
