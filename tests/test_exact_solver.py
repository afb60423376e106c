"""The exact shortest path: polygons, overlapping obstacles, a robot radius, walls, no path."""

import math
import re
import subprocess
import sys

import numpy as np
import pytest

from island_aoa.pathplanning import (
    SCENES,
    NoPathError,
    Scene,
    path_collides,
    polyline_collides,
    polyline_length,
    scene_clearance,
    segment_polygon_sq_distances,
    segments_hit_discs,
    shortest_path,
)
from reproduction.exact_geometry import random_disc_scene

BOX = ((-10.0, 10.0), (-10.0, 10.0))
SQUARE = [(1.5, -0.5), (2.5, -0.5), (2.5, 0.5), (1.5, 0.5)]


def scene(obstacles=(), polygons=(), start=(0.0, 0.0), goal=(4.0, 0.0), bounds=BOX):
    return Scene(
        start=start, goal=goal, obstacles=list(obstacles), bounds=bounds, polygons=polygons, name="t"
    )


def dense_disc_reference(sc):
    """Shortest path among disjoint discs, walls ignored: the dense tangent graph, written independently.

    Every tangent point is a node; a segment is kept if it comes closer than
    r to no centre other than the two it is tangent to; arcs join angularly
    consecutive points of each circle; Dijkstra by scipy.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    c, r = sc.centres, sc.radii
    b = len(r)
    pts = [sc.start, sc.goal]
    owner, angle = [-1, -1], [0.0, 0.0]
    edges = [(0, 1, float(np.hypot(*(sc.goal - sc.start))), -1, -1)]

    def node(k, a):
        pts.append(c[k] + r[k] * np.array([math.cos(a), math.sin(a)]))
        owner.append(k)
        angle.append(a % (2 * math.pi))
        return len(pts) - 1

    for end in (0, 1):
        p = pts[end]
        for k in range(b):
            d = float(np.hypot(*(p - c[k])))
            base = math.atan2(*(p - c[k])[::-1])
            for s in (1, -1):
                edges.append(
                    (end, node(k, base + s * math.acos(r[k] / d)), math.sqrt(d * d - r[k] ** 2), k, -1)
                )
    for i in range(b):
        for j in range(i + 1, b):
            d = float(np.hypot(*(c[j] - c[i])))
            base = math.atan2(*(c[j] - c[i])[::-1])
            for s in (1, -1):
                a = math.acos((r[i] - r[j]) / d)
                edges.append(
                    (
                        node(i, base + s * a),
                        node(j, base + s * a),
                        math.sqrt(d * d - (r[i] - r[j]) ** 2),
                        i,
                        j,
                    )
                )
                a = math.acos((r[i] + r[j]) / d)
                edges.append(
                    (
                        node(i, base + s * a),
                        node(j, base + s * a + math.pi),
                        math.sqrt(d * d - (r[i] + r[j]) ** 2),
                        i,
                        j,
                    )
                )
    pts = np.array(pts)
    kept = []
    for u, v, w, i, j in edges:
        others = [k for k in range(b) if k not in (i, j)]
        if not others or not segments_hit_discs(pts[u], pts[v], sc.obstacles[others]).any():
            kept.append((u, v, w))
    owner, angle = np.array(owner), np.array(angle)
    for k in range(b):
        ids = np.flatnonzero(owner == k)
        ids = ids[np.argsort(angle[ids])]
        for a, z in zip(ids, np.roll(ids, -1), strict=True):
            kept.append((a, z, r[k] * ((angle[z] - angle[a]) % (2 * math.pi))))
    u, v, w = (np.array(x) for x in zip(*kept, strict=True))
    g = coo_matrix((np.r_[w, w], (np.r_[u, v], np.r_[v, u])), shape=(len(pts),) * 2).tocsr()
    return float(dijkstra(g, indices=0)[1])


def random_disjoint_discs(rng, n, side=10.0):
    discs = []
    while len(discs) < n:
        x, y, rad = rng.uniform(1, side - 1), rng.uniform(-side / 2, side / 2), rng.uniform(0.3, 1.2)
        if math.hypot(x, y) <= rad + 0.05 or math.hypot(x - side, y) <= rad + 0.05:
            continue
        if all(math.hypot(x - a, y - b_) > rad + q + 0.05 for a, b_, q in discs):
            discs.append((x, y, rad))
    return discs


def regular_polygon(cx, cy, radius, n, inscribed=True, phase=0.0):
    """Polygon inscribed in (or circumscribed about) the circle (c, radius)."""
    rho = radius if inscribed else radius / math.cos(math.pi / n)
    a = phase + 2 * math.pi * np.arange(n) / n
    return np.column_stack([cx + rho * np.cos(a), cy + rho * np.sin(a)])


class TestPolygons:
    def test_square_between_start_and_goal(self):
        # Round two corners: start -> (1.5, 0.5) -> (2.5, 0.5) -> goal.
        result = shortest_path(scene(polygons=[SQUARE]))
        assert result.length == pytest.approx(2 * math.hypot(1.5, 0.5) + 1.0, rel=1e-12)
        np.testing.assert_allclose(result.nodes, [(0, 0), (1.5, 0.5), (2.5, 0.5), (4, 0)], atol=1e-12)
        assert not path_collides(result.points, scene(polygons=[SQUARE]))

    def test_square_with_a_robot_radius(self):
        # Tangent to the corner circle of radius r, the pushed-out top edge, the mirror image.
        r = 0.3
        corner = np.array([1.5, 0.5])
        d = float(np.hypot(*corner))
        touch = math.pi + math.atan2(0.5, 1.5) - math.acos(r / d)  # normal angle at the tangent point
        expected = 2 * math.sqrt(d * d - r * r) + 1.0 + 2 * r * (touch - math.pi / 2)
        sc = scene(polygons=[SQUARE])
        result = shortest_path(sc, robot_radius=r)
        assert result.length == pytest.approx(expected, rel=1e-12)
        assert result.robot_radius == r
        assert scene_clearance(result.points, sc) >= r - 1e-9
        assert not path_collides(result.points, sc, robot_radius=r)

    def test_straight_offset_edges_and_quarter_arcs(self):
        # Start and goal on the grown square's boundary, level with its centre:
        # up the left offset edge, a quarter arc, the top, a quarter arc, down: 2 + pi r.
        r = 0.25
        sc = scene(polygons=[SQUARE], start=(1.5 - r, 0.0), goal=(2.5 + r, 0.0))
        result = shortest_path(sc, robot_radius=r)
        assert result.length == pytest.approx(2.0 + math.pi * r, rel=1e-12)
        assert scene_clearance(result.points, sc) >= r - 1e-12

    def test_moving_along_an_edge_is_allowed(self):
        sc = scene(polygons=[SQUARE], start=(0.0, 0.5), goal=(4.0, 0.5))
        assert shortest_path(sc).length == 4.0
        assert not path_collides([(0.0, 0.5), (4.0, 0.5)], sc)
        assert path_collides([(0.0, 0.49), (4.0, 0.49)], sc)

    def test_overlapping_squares_make_one_obstacle(self):
        # [1, 2.5] x [-1, 1] and [1.5, 3] x [-1, 1]: the union is [1, 3] x [-1, 1]; the
        # corners (1.5, +-1) and (2.5, +-1) lie on its edge, so the path is 2 sqrt 2 + 2.
        left = [(1, -1), (2.5, -1), (2.5, 1), (1, 1)]
        right = [(1.5, -1), (3, -1), (3, 1), (1.5, 1)]
        result = shortest_path(scene(polygons=[left, right]))
        assert result.length == pytest.approx(2 * math.sqrt(2) + 2, rel=1e-12)
        # A tilted pair: the inner corners of each lie inside the other.
        tilted = [(2, -1.2), (3, 0), (2, 1.2), (1, 0)]
        result = shortest_path(scene(polygons=[SQUARE, tilted]))
        assert result.length == pytest.approx(2 * math.hypot(2, 1.2), rel=1e-12)

    def test_polygon_and_disc_overlapping(self):
        # The disc (2.5, 0, 0.6) swallows the square's right corners: round the corner
        # v = (1.5, 0.5), then tangent to the disc, along it, and tangent to the goal.
        c, r = np.array([2.5, 0.0]), 0.6
        v, goal = np.array([1.5, 0.5]), np.array([4.0, 0.0])
        dv, dg = float(np.hypot(*(v - c))), float(np.hypot(*(goal - c)))
        leave = math.atan2(*(v - c)[::-1]) - math.acos(r / dv)  # normal angles of the tangent points
        arrive = math.atan2(*(goal - c)[::-1]) + math.acos(r / dg)
        expected = (
            float(np.hypot(*v))
            + math.sqrt(dv * dv - r * r)
            + r * (leave - arrive)
            + math.sqrt(dg * dg - r * r)
        )
        sc = scene(obstacles=[(2.5, 0.0, r)], polygons=[SQUARE])
        result = shortest_path(sc)
        assert result.length == pytest.approx(expected, rel=1e-12)
        assert not path_collides(result.points, sc, tol=1e-9)

    @pytest.mark.parametrize("seed", range(3))
    def test_discs_between_inscribed_and_circumscribed_polygons(self, seed):
        # Overlapping discs: the optimum lies between the optima round inscribed
        # polygons (smaller obstacles) and circumscribed ones (larger).
        rng = np.random.default_rng(seed)
        discs = [(rng.uniform(1.5, 2.5), rng.uniform(-0.6, 0.6), rng.uniform(0.5, 0.9)) for _ in range(3)]
        exact = shortest_path(scene(discs)).length
        n = 48
        inner = shortest_path(scene(polygons=[regular_polygon(*d, n, True) for d in discs])).length
        outer = shortest_path(scene(polygons=[regular_polygon(*d, n, False) for d in discs])).length
        assert inner <= exact <= outer
        assert outer - inner < 0.01 * exact


class TestOverlapsAndWalls:
    def test_two_overlapping_discs(self):
        # Round the union: tangent to the first disc, the outer bitangent y = -1 from
        # x = 2.5 to 3.5, tangent to the goal; the arcs end where the tangents meet y = -1.
        sc = scene([(2.5, 0.0, 1.0), (3.5, 0.0, 1.0)], goal=(6.0, 0.0))
        d = 2.5
        expected = 2 * math.sqrt(d * d - 1) + 1.0 + 2 * (math.pi / 2 - math.acos(1 / d))
        result = shortest_path(sc)
        assert result.length == pytest.approx(expected, rel=1e-12)
        assert not polyline_collides(result.points, sc.obstacles, tol=1e-9)

    def test_an_arc_inside_another_disc_is_cut(self):
        # Disc 1 pokes out of the top of disc 0 and disc 2 closes the way below.  The
        # tangents to disc 0 at 120 and 60 degrees miss disc 1, but the arc between
        # them runs through it: kept, it would give 2 sqrt 3 + pi / 3; cut, the path
        # must climb over disc 1.
        sc = scene([(2.0, 0.0, 1.0), (2.0, 1.0, 0.4), (2.0, -1.5, 1.0)])
        over_disc_0 = 2 * math.sqrt(3) + math.pi / 3
        result = shortest_path(sc)
        assert result.length > over_disc_0 + 1e-3
        assert not polyline_collides(result.points, sc.obstacles, tol=1e-9)
        assert np.max(result.points[:, 1]) >= 1.4 - 1e-9

    @pytest.mark.parametrize("inside", ["goal", "start"])
    def test_ring_of_overlapping_discs_is_no_path(self, inside):
        ring = [(3 + 1.5 * math.cos(a), 1.5 * math.sin(a), 0.5) for a in np.linspace(0, 2 * math.pi, 13)[:-1]]
        ends = {"goal": ((-3.0, 0.0), (3.0, 0.0)), "start": ((3.0, 0.0), (-3.0, 0.0))}[inside]
        sc = scene(ring, start=ends[0], goal=ends[1])
        with pytest.raises(NoPathError, match="enclose the start or the goal"):
            shortest_path(sc)
        # Open one gap and a path appears.
        opened = scene(ring[1:], start=ends[0], goal=ends[1])
        assert np.isfinite(shortest_path(opened).length)

    def test_workspace_sealed_by_a_wall_of_discs(self):
        wall = [(0.0, y, 0.6) for y in np.arange(-4.0, 4.1, 1.0)]
        sc = scene(wall, start=(-3.0, 0.0), goal=(3.0, 0.0), bounds=((-5, 5), (-4, 4)))
        with pytest.raises(NoPathError, match="inside the workspace bounds"):
            shortest_path(sc)
        free = shortest_path(sc, respect_bounds=False)  # round the end of the wall, outside
        assert free.length > 6.0

    def test_a_robot_too_wide_for_a_gap(self):
        sc = scene([(2.0, 1.0, 0.8), (2.0, -1.0, 0.8)])
        assert shortest_path(sc).length == 4.0  # the gap is 0.4 wide
        wide = shortest_path(sc, robot_radius=0.25)  # needs 0.5
        assert wide.length > 4.0
        assert scene_clearance(wide.points, sc) >= 0.25 - 1e-9

    def test_start_inside_a_grown_obstacle(self):
        sc = scene([(2.0, 2.0, 1.0)], polygons=[[(-1, 1), (1, 1), (0, 2)]])
        shortest_path(sc, robot_radius=0.5)
        with pytest.raises(NoPathError, match=r"start .* inside an obstacle grown by the robot radius 1\.5"):
            shortest_path(sc, robot_radius=1.5)

    def test_start_equals_goal(self):
        sc = scene([(2.0, 0.0, 1.0)], start=(4.0, 0.0), goal=(4.0, 0.0))
        result = shortest_path(sc)
        assert result.length == 0.0 and result.unconstrained_length == 0.0
        assert result.points.tolist() == [[4.0, 0.0]]
        assert not result.bounds_active

    def test_bad_robot_radius(self):
        # One rule across the package: a bad value is a ValueError, a wrong type a TypeError.
        for bad, error in ((-0.1, ValueError), (float("nan"), ValueError), ("wide", TypeError)):
            with pytest.raises(error, match="robot_radius must be a finite real number >= 0; got"):
                shortest_path(SCENES["paper4"], robot_radius=bad)


class TestAgainstReferences:
    @pytest.mark.parametrize("seed", range(6))
    def test_random_disjoint_discs_match_the_dense_graph(self, seed):
        rng = np.random.default_rng(seed)
        sc = scene(random_disjoint_discs(rng, 6), goal=(10.0, 0.0), bounds=((-30, 30), (-30, 30)))
        assert shortest_path(sc, respect_bounds=False).length == pytest.approx(
            dense_disc_reference(sc), abs=1e-9
        )

    @pytest.mark.parametrize("name", sorted(SCENES))
    def test_built_in_scenes_keep_their_optimum(self, name):
        expected = {"paper4": 7.605103, "paper7": 7.627478, "yarpiz3": 7.489709}[name]
        assert shortest_path(SCENES[name]).length == pytest.approx(expected, abs=5e-7)
        assert shortest_path(SCENES[name]).length == pytest.approx(
            dense_disc_reference(SCENES[name]), abs=1e-9
        )

    @pytest.mark.parametrize("seed", range(4))
    def test_a_robot_radius_is_the_same_as_grown_discs(self, seed):
        rng = np.random.default_rng(10 + seed)
        discs = np.array(random_disjoint_discs(rng, 5))
        R = 0.15
        grown = discs.copy()
        grown[:, 2] += R
        a = shortest_path(scene(discs, goal=(10.0, 0.0), bounds=((-30, 30), (-30, 30))), robot_radius=R)
        b = shortest_path(scene(grown, goal=(10.0, 0.0), bounds=((-30, 30), (-30, 30))))
        assert a.length == pytest.approx(b.length, rel=1e-12)

    @pytest.mark.parametrize("seed", range(4))
    def test_robot_radius_is_honoured_among_mixed_obstacles(self, seed):
        rng = np.random.default_rng(20 + seed)
        discs = [(rng.uniform(1, 9), rng.uniform(-3, 3), rng.uniform(0.3, 1.0)) for _ in range(6)]
        polys = [
            regular_polygon(
                rng.uniform(1, 9), rng.uniform(-3, 3), 0.8, int(rng.integers(3, 7)), phase=rng.uniform(0, 3)
            )
            for _ in range(3)
        ]
        R = 0.2
        sc = scene(discs, polys, goal=(10.0, 0.0), bounds=((-1, 11), (-6, 6)))
        if path_collides(np.array([sc.start, sc.goal])[:1], sc, R) or path_collides(
            np.array([sc.goal]), sc, R
        ):
            pytest.skip("an end point is inside a grown obstacle")
        try:
            result = shortest_path(sc, robot_radius=R)
        except NoPathError:
            pytest.skip("no path in this random scene")
        assert scene_clearance(result.points, sc) >= R - 1e-9
        assert not path_collides(result.points, sc, robot_radius=R, tol=1e-9)
        assert np.all((result.points >= sc.lower - 1e-9) & (result.points <= sc.upper + 1e-9))
        drawn = polyline_length(result.points)
        assert result.length <= drawn <= result.length * 1.001
        # Pushing the path's nodes outward a little never gives a shorter feasible path.
        centre = result.nodes.mean(axis=0)
        pushed = result.nodes + 0.05 * (result.nodes - centre)
        pushed[0], pushed[-1] = sc.start, sc.goal
        if not path_collides(pushed, sc, R):
            assert polyline_length(pushed) >= result.length


def test_random_disc_fields_are_solved_and_drawn_outside_the_discs():
    sc = random_disc_scene(60, seed=1)
    result = shortest_path(sc)
    assert not polyline_collides(result.points, sc.obstacles, tol=1e-9)
    assert result.length >= sc.straight_length


def test_bench_exact_quick_prints_time_and_memory():
    proc = subprocess.run(
        [sys.executable, "-m", "reproduction.bench_exact", "--quick"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    rows = re.findall(
        r"^\s+(\d+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+(\S+.*)$", proc.stdout, flags=re.M
    )
    assert [int(r[0]) for r in rows][:1] == [30] and len(rows) == 2
    assert all(float(r[3]) >= float(r[4]) > 0 for r in rows)  # peak >= baseline
    for name in SCENES:
        assert re.search(rf"^\s+{name}\s+[\d.]+ ms\s+[\d.]+ ms\s+[\d.]+ ms\s+\d", proc.stdout, flags=re.M), (
            name
        )


def polygon_visibility_reference(sc):
    """Shortest path among open convex polygons (no discs): the classic visibility graph, brute force.

    Nodes are start, goal and every vertex; an edge is kept when the segment
    does not enter any polygon's interior (path_collides at radius 0).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    pts = np.vstack([sc.start, sc.goal] + list(sc.polygons))
    n = len(pts)
    i, j = np.triu_indices(n, k=1)
    free = ~path_collides(np.stack([pts[i], pts[j]], axis=1), sc)
    rows, cols = list(i[free]), list(j[free])
    weights = list(np.hypot(*(pts[j[free]] - pts[i[free]]).T))
    g = coo_matrix((weights + weights, (rows + cols, cols + rows)), shape=(n, n)).tocsr()
    return float(dijkstra(g, indices=0)[1])


def clear_of_ends(polygon, margin, ends=((0.0, 0.0), (10.0, 0.0))):
    return all(segment_polygon_sq_distances(e, e, polygon) > margin**2 for e in ends)


def random_convex_polygon(rng, centre, size):
    k = int(rng.integers(3, 8))
    while True:
        a = np.sort(rng.uniform(0, 2 * math.pi, k))
        if np.max(np.diff(np.r_[a, a[0] + 2 * math.pi])) < math.pi * 0.9:
            break
    rho = size * np.ones(k)  # points on a circle: convex
    return np.asarray(centre) + np.column_stack([rho * np.cos(a), rho * np.sin(a)])


@pytest.mark.parametrize("seed", range(5))
def test_overlapping_polygons_match_the_brute_force_visibility_graph(seed):
    rng = np.random.default_rng(100 + seed)
    polys = [
        random_convex_polygon(rng, rng.uniform([1, -3], [9, 3]), rng.uniform(0.6, 1.8)) for _ in range(6)
    ]
    polys = [p for p in polys if clear_of_ends(p, 0.3)]
    sc = scene(polygons=polys, goal=(10.0, 0.0), bounds=((-30, 30), (-30, 30)))
    assert shortest_path(sc).length == pytest.approx(polygon_visibility_reference(sc), abs=1e-9)


def rounded_polygon(V, R, n_arc, outer):
    """A polygon approximating the polygon V (ccw) grown by R: each corner arc by n_arc chords.

    ``outer``: edges tangent to the arc (contains the grown polygon); else chords (inside it).
    """
    V = np.asarray(V, float)
    E = np.roll(V, -1, axis=0) - V
    normal = np.stack([E[:, 1], -E[:, 0]], axis=1) / np.hypot(E[:, 0], E[:, 1])[:, None]
    out = []
    for i in range(len(V)):
        a0 = math.atan2(*normal[i - 1][::-1])
        a1 = math.atan2(*normal[i][::-1])
        sweep = (a1 - a0) % (2 * math.pi)
        if outer:
            step = sweep / n_arc
            rho = R / math.cos(step / 2)
            angles = a0 + step * (np.arange(n_arc) + 0.5)  # edges tangent at a0, a0 + step, ..., a1
            out.extend(V[i] + rho * np.column_stack([np.cos(angles), np.sin(angles)]))
        else:
            angles = a0 + sweep * np.arange(n_arc + 1) / n_arc
            out.extend(V[i] + R * np.column_stack([np.cos(angles), np.sin(angles)]))
    return np.array(out)


@pytest.mark.parametrize("seed", range(3))
def test_grown_polygons_lie_between_inner_and_outer_approximations(seed):
    # The rounded polygon of radius R sits between a polygon through points of its
    # corner arcs (inside it) and one with edges tangent to them (outside it).
    rng = np.random.default_rng(200 + seed)
    polys = [
        random_convex_polygon(rng, rng.uniform([2, -2], [8, 2]), rng.uniform(0.8, 1.5)) for _ in range(4)
    ]
    R = 0.2
    sc = scene(polygons=polys, goal=(10.0, 0.0), bounds=((-30, 30), (-30, 30)))
    if path_collides(np.array([sc.start]), sc, R) or path_collides(np.array([sc.goal]), sc, R):
        pytest.skip("an end point is inside a grown polygon")
    exact = shortest_path(sc, robot_radius=R).length
    approx = {}
    for outer in (False, True):
        grown = [rounded_polygon(p, R, 8, outer) for p in sc.polygons]
        approx[outer] = shortest_path(
            scene(polygons=grown, goal=(10.0, 0.0), bounds=((-30, 30), (-30, 30)))
        ).length
    assert approx[False] <= exact + 1e-9 and exact <= approx[True] + 1e-9
    assert approx[True] - approx[False] < 2e-3 * exact


def test_bad_arguments_are_named():
    sc = SCENES["paper4"]
    with pytest.raises(TypeError, match="scene must be a Scene; got dict"):
        shortest_path(sc.to_dict())
    with pytest.raises(ValueError, match=r"barriers must be finite segments .* got shape \(3,\)"):
        shortest_path(sc, barriers=[1, 2, 3])
    with pytest.raises(ValueError, match="barriers must be finite"):
        shortest_path(sc, barriers=[[(0, 0), (1, float("nan"))]])
    with pytest.raises(ValueError, match=r"arc_step must be an angle in \(0, pi\]"):
        shortest_path(sc, arc_step=0)
    with pytest.raises(TypeError, match="scene must be a Scene"):
        path_collides([(0, 0), (1, 1)], "paper4")
    # One barrier given as a single segment is accepted.
    assert shortest_path(sc, barriers=[(10, 10), (11, 11)]).length == shortest_path(sc).length


def test_start_on_a_circle_runs_along_it():
    # From the disc's leftmost point: along the arc to the tangent point at -60 degrees
    # (120 degrees of arc), then the tangent of length sqrt 3 to the goal.
    sc = scene([(2.0, 0.0, 1.0)], start=(1.0, 0.0))
    result = shortest_path(sc)
    assert result.length == pytest.approx(2 * math.pi / 3 + math.sqrt(3), rel=1e-12)
    np.testing.assert_allclose(result.nodes, [(1, 0), (2.5, -math.sqrt(3) / 2), (4, 0)], atol=1e-12)
    assert not path_collides(result.points, sc)
