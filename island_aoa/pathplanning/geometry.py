"""Exact planar geometry for disc obstacles: collisions and the shortest path.

Conventions used throughout the package:

* an obstacle is an *open* disc ``(cx, cy, r)``: a point or segment at
  distance exactly ``r`` from the centre (tangency) does **not** collide;
* a path is a polyline, an array of points of shape ``(..., m, 2)``, and it
  collides when one of its ``m - 1`` segments comes closer than ``r`` to a
  centre -- the exact segment distance, not just the distance of the points
  (computed as ``d^2 < r^2``, see :func:`segment_sq_distances`).

The exact optimum (:func:`shortest_path`) is the shortest path in the closed
free space among pairwise disjoint discs, found on the tangent visibility
graph (tangent segments plus arcs of the disc boundaries) with Dijkstra.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

if TYPE_CHECKING:  # pragma: no cover
    from .scene import Scene

__all__ = [
    "NoPathError",
    "ShortestPath",
    "homotopy_paths",
    "overlapping_obstacles",
    "path_collides",
    "paths_collision_free",
    "polyline_collides",
    "polyline_length",
    "scene_clearance",
    "segment_disc_distances",
    "segment_polygon_sq_distances",
    "segment_sq_distances",
    "segments_hit_discs",
    "shortest_path",
    "shortest_path_length",
    "winding_signature",
]

_TWO_PI = 2.0 * np.pi


class NoPathError(ValueError):
    """No collision-free path joins start and goal; the message says why.

    Raised by :func:`shortest_path` (and by the planner, which calls it before
    any optimisation) when overlapping obstacles wall the goal or the start in,
    when obstacles crossing the workspace walls seal it, or when the start or
    goal lies inside an obstacle grown by the robot radius.
    """


def _as_obstacles(obstacles) -> np.ndarray:
    arr = np.asarray(obstacles, dtype=float)
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 3)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(
            f"obstacles must have shape (b, 3), one (cx, cy, r) row per disc; got shape {arr.shape}"
        )
    return arr


def segment_sq_distances(px, py, dx, dy, cx, cy) -> np.ndarray:
    """Squared distance from points ``(cx, cy)`` to segments ``p + t d``, ``t in [0, 1]``.

    The one kernel behind every segment test in the package (the path cost
    uses it too), so "collides" means the same thing everywhere, to the last
    bit.  All arguments broadcast against each other.

    Parameters
    ----------
    px, py : array_like
        Segment start points.
    dx, dy : array_like
        Segment vectors ``q - p``; a zero vector is the point ``p``.
    cx, cy : array_like
        Points to measure from.

    Returns
    -------
    ndarray
        ``|p + t* d - c|^2`` with ``t*`` the clamped projection parameter.

    Examples
    --------
    >>> float(segment_sq_distances(0.0, 0.0, 4.0, 0.0, 2.0, 3.0))
    9.0
    """
    wx = np.subtract(cx, px)
    wy = np.subtract(cy, py)
    len2 = np.multiply(dx, dx) + np.multiply(dy, dy)
    dot = wx * dx + wy * dy
    t = np.divide(dot, len2, out=np.zeros(np.broadcast(dot, len2).shape), where=len2 > 0)
    np.clip(t, 0.0, 1.0, out=t)
    ex = wx - t * dx
    ey = wy - t * dy
    return ex * ex + ey * ey


def _segment_sq_distances_to_discs(P, Q, obstacles):
    """``(..., b)`` squared distances from every disc centre to segments ``P -> Q`` ``(..., 2)``."""
    P = np.asarray(P, dtype=float)[..., None, :]
    Q = np.asarray(Q, dtype=float)[..., None, :]
    d = Q - P
    return segment_sq_distances(P[..., 0], P[..., 1], d[..., 0], d[..., 1], obstacles[:, 0], obstacles[:, 1])


def segment_disc_distances(P, Q, centres) -> np.ndarray:
    """Exact distance from each centre to each segment ``P -> Q``.

    Parameters
    ----------
    P, Q : array_like, shape (..., 2)
        Segment end points (broadcast against each other).  A segment with
        ``P == Q`` is the point ``P``.
    centres : array_like, shape (b, 2)
        Points to measure from (usually disc centres).

    Returns
    -------
    ndarray, shape (..., b)
        ``min over t in [0, 1] of |P + t (Q - P) - c|`` for every centre.

    Examples
    --------
    >>> segment_disc_distances([-2.0, 1.0], [2.0, 1.0], [[0.0, 0.0], [3.0, 1.0]])
    array([1., 1.])
    """
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    return np.sqrt(_segment_sq_distances_to_discs(P, Q, centres))


def segments_hit_discs(P, Q, obstacles, tol: float = 0.0) -> np.ndarray:
    """Which segments enter which discs.

    A segment hits a disc when its exact distance to the centre is less than
    ``r - tol``.  Tangency (distance exactly ``r``) is **not** a hit.  With the
    default ``tol = 0`` the test is ``d^2 < r^2`` on the squared distance of
    :func:`segment_sq_distances`, the same numbers the path cost uses, so a
    path with zero obstacle penalty is collision-free by this test exactly.
    A positive ``tol`` forgives grazes up to ``tol`` deep; a negative one
    demands a clearance of ``-tol``.

    Parameters
    ----------
    P, Q : array_like, shape (..., 2)
        Segment end points.
    obstacles : array_like, shape (b, 3)
        One ``(cx, cy, r)`` row per disc.
    tol : float
        Tolerance on the distance, default 0 (exact).

    Returns
    -------
    ndarray of bool, shape (..., b)

    Examples
    --------
    >>> segments_hit_discs([[-2, 1], [-2, 0.5]], [[2, 1], [2, 0.5]], [[0, 0, 1]])
    array([[False],
           [ True]])
    """
    obstacles = _as_obstacles(obstacles)
    d2 = _segment_sq_distances_to_discs(P, Q, obstacles)
    radii = obstacles[:, 2]
    if tol == 0:
        return d2 < radii * radii
    return np.sqrt(d2) < radii - tol


def polyline_collides(points, obstacles, tol: float = 0.0) -> np.ndarray | bool:
    """Whether a polyline (or a stack of them) enters any disc.

    Parameters
    ----------
    points : array_like, shape (..., m, 2)
        Polyline vertices, ``m >= 1`` (a single point is a degenerate path).
    obstacles : array_like, shape (b, 3)
    tol : float
        See :func:`segments_hit_discs`.

    Returns
    -------
    bool or ndarray of bool, shape (...)
        True where some segment comes closer than ``r - tol`` to a centre.

    Examples
    --------
    >>> polyline_collides([[0, 0], [4, 0], [4, 4]], [[2, 1, 1]])   # tangent at (2, 0)
    False
    >>> polyline_collides([[0, 0], [4, 0], [4, 4]], [[2, 1, 1.5]])
    True
    """
    points = np.asarray(points, dtype=float)
    if points.ndim < 2 or points.shape[-1] != 2 or points.shape[-2] < 1:
        raise ValueError(f"points must have shape (..., m, 2) with m >= 1; got shape {points.shape}")
    if points.shape[-2] == 1:
        P = Q = points
    else:
        P, Q = points[..., :-1, :], points[..., 1:, :]
    hits = segments_hit_discs(P, Q, obstacles, tol)
    out = hits.any(axis=(-1, -2))
    return bool(out) if out.ndim == 0 else out


def paths_collision_free(points, obstacles, tol: float = 0.0) -> np.ndarray:
    """For a stack of polylines ``(n, m, 2)``, the ``(n,)`` mask of collision-free ones.

    Examples
    --------
    >>> paths = [[[0, 0], [4, 0]], [[0, 0.5], [4, 0.5]]]
    >>> paths_collision_free(paths, [[2, 1, 1]])
    array([ True, False])
    """
    return np.logical_not(polyline_collides(points, obstacles, tol))


def polyline_length(points) -> np.ndarray | float:
    """Length of a polyline ``(..., m, 2)``: the sum of its segment lengths.

    Examples
    --------
    >>> polyline_length([[0, 0], [3, 4], [3, 5]])
    6.0
    """
    points = np.asarray(points, dtype=float)
    steps = np.diff(points, axis=-2)
    out = np.hypot(steps[..., 0], steps[..., 1]).sum(axis=-1)
    return float(out) if out.ndim == 0 else out


def overlapping_obstacles(obstacles) -> list[tuple[int, int]]:
    """Pairs ``(i, j)``, ``i < j``, of discs that overlap or touch (centre distance <= r_i + r_j).

    Examples
    --------
    >>> overlapping_obstacles([[0, 0, 1], [1.5, 0, 1], [5, 5, 1]])
    [(0, 1)]
    """
    obstacles = _as_obstacles(obstacles)
    c, r = obstacles[:, :2], obstacles[:, 2]
    gap = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1)) - (r[:, None] + r[None, :])
    i, j = np.nonzero(np.triu(gap <= 0, k=1))
    return [(int(a), int(b)) for a, b in zip(i, j)]


# --------------------------------------------------------------------------
# Convex polygons: distances, penetration, clearance
# --------------------------------------------------------------------------


def _ccw_polygon(polygon) -> np.ndarray:
    V = np.asarray(polygon, dtype=float)
    if V.ndim != 2 or V.shape[1] != 2 or V.shape[0] < 3:
        raise ValueError(f"polygon must have shape (v, 2) with v >= 3; got shape {V.shape}")
    area2 = np.sum(V[:, 0] * np.roll(V[:, 1], -1) - np.roll(V[:, 0], -1) * V[:, 1])
    return V[::-1] if area2 < 0 else V


def _segment_ends(P, Q):
    P = np.asarray(P, dtype=float)
    Q = np.asarray(Q, dtype=float)
    P, Q = np.broadcast_arrays(P, Q)
    if P.shape[-1:] != (2,):
        raise ValueError(f"segment end points must have shape (..., 2); got shape {P.shape}")
    return P, Q


def _clip_to_polygon(P, D, V):
    """Cyrus-Beck: ``(t_lo, t_hi)`` of the part of ``P + t D``, ``t in [0, 1]``, in the closed polygon.

    ``V`` is counter-clockwise; the part is empty when ``t_lo > t_hi``.
    """
    E = np.roll(V, -1, axis=0) - V
    W = P[..., None, :] - V  # (..., v, 2)
    a = E[:, 0] * W[..., 1] - E[:, 1] * W[..., 0]  # >= 0 inside edge i's half-plane at t = 0
    b = E[:, 0] * D[..., None, 1] - E[:, 1] * D[..., None, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -a / b
    lo = np.where(b > 0, t, -np.inf).max(axis=-1)
    hi = np.where(b < 0, t, np.inf).min(axis=-1)
    parallel_outside = np.any((b == 0) & (a < 0), axis=-1)
    t_lo = np.maximum(lo, 0.0)
    t_hi = np.minimum(hi, 1.0)
    t_hi = np.where(parallel_outside, -np.inf, t_hi)
    return t_lo, t_hi


def segment_polygon_sq_distances(P, Q, polygon) -> np.ndarray:
    """Squared distance from each segment ``P -> Q`` to a closed convex polygon; 0 when they meet.

    Exact: two disjoint convex polygons are closest at a vertex of one and
    an edge of the other, so the answer is the least of the polygon's
    vertices to the segment and the segment's end points to the polygon's
    edges, all from :func:`segment_sq_distances`; a segment that touches or
    enters the polygon (Cyrus-Beck clipping) gets 0.

    Parameters
    ----------
    P, Q : array_like, shape (..., 2)
        Segment end points (broadcast); ``P == Q`` is the point ``P``.
    polygon : array_like, shape (v, 2)
        A convex polygon, either orientation.

    Returns
    -------
    ndarray, shape (...)

    Examples
    --------
    >>> square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    >>> segment_polygon_sq_distances([[2, 0], [-1, 0.5], [3, 3]], [[2, 1], [2, 0.5], [3, 3]], square)
    array([1., 0., 8.])
    """
    P, Q = _segment_ends(P, Q)
    V = _ccw_polygon(polygon)
    E = np.roll(V, -1, axis=0) - V
    D = Q - P
    vertex = segment_sq_distances(
        P[..., None, 0], P[..., None, 1], D[..., None, 0], D[..., None, 1], V[:, 0], V[:, 1]
    )
    from_p = segment_sq_distances(V[:, 0], V[:, 1], E[:, 0], E[:, 1], P[..., None, 0], P[..., None, 1])
    from_q = segment_sq_distances(V[:, 0], V[:, 1], E[:, 0], E[:, 1], Q[..., None, 0], Q[..., None, 1])
    d2 = np.minimum(np.minimum(vertex, from_p), from_q).min(axis=-1)
    t_lo, t_hi = _clip_to_polygon(P, D, V)
    return np.where(t_lo <= t_hi, 0.0, d2)


def _segment_polygon_depths(P, Q, V) -> np.ndarray:
    """How deep each segment reaches into the open convex polygon ``V`` (ccw): > 0 iff it enters.

    The depth of a point is its distance to the nearest edge line, ``min_i
    h_i(x)``, positive inside; along a segment it is concave and piecewise
    linear in ``t``, so its maximum is at ``t = 0``, ``t = 1`` or where two
    edge terms are equal.
    """
    E = np.roll(V, -1, axis=0) - V
    length = np.hypot(E[:, 0], E[:, 1])
    D = Q - P
    W = P[..., None, :] - V
    a = (E[:, 0] * W[..., 1] - E[:, 1] * W[..., 0]) / length  # (..., v)
    b = (E[:, 0] * D[..., None, 1] - E[:, 1] * D[..., None, 0]) / length
    i, j = np.triu_indices(V.shape[0], k=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (a[..., j] - a[..., i]) / (b[..., i] - b[..., j])
    t = np.where(np.isfinite(t), np.clip(t, 0.0, 1.0), 0.0)
    zeros = np.zeros(P.shape[:-1] + (1,))
    t = np.concatenate([zeros, zeros + 1.0, t], axis=-1)  # (..., C)
    depth = (a[..., None, :] + t[..., :, None] * b[..., None, :]).min(axis=-1)
    return depth.max(axis=-1)


def _polyline_segments(points):
    points = np.asarray(points, dtype=float)
    if points.ndim < 2 or points.shape[-1] != 2 or points.shape[-2] < 1:
        raise ValueError(f"points must have shape (..., m, 2) with m >= 1; got shape {points.shape}")
    if points.shape[-2] == 1:
        return points, points
    return points[..., :-1, :], points[..., 1:, :]


def _obstacle_gaps(P, Q, scene, robot_radius: float):
    """Per obstacle: (gap, collides) of the segments, reduced over the segment axis.

    ``gap`` is the signed clearance (distance to the true shape, negative
    inside); ``collides`` is the exact test ``gap < robot_radius`` done on
    squared distances where possible, as :func:`segments_hit_discs` does.
    """
    gaps, hits = [], []
    obstacles = np.asarray(scene.obstacles, dtype=float)
    if len(obstacles):
        d2 = _segment_sq_distances_to_discs(P, Q, obstacles)  # (..., s, b)
        gaps.append((np.sqrt(d2) - obstacles[:, 2]).min(axis=-2))
        grown = obstacles[:, 2] + robot_radius
        hits.append((d2 < grown * grown).any(axis=-2))
    for polygon in scene.polygons:
        V = _ccw_polygon(polygon)
        d2 = segment_polygon_sq_distances(P, Q, V)
        depth = _segment_polygon_depths(P, Q, V)
        gap = np.where(depth > 0, -depth, np.sqrt(d2)).min(axis=-1)
        gaps.append(gap[..., None])
        hit = depth > 0 if robot_radius == 0 else d2 < robot_radius * robot_radius
        hits.append(hit.any(axis=-1)[..., None])
    return gaps, hits


def scene_clearance(points, scene: Scene) -> np.ndarray | float:
    """Least distance from a polyline (or a stack of them) to the obstacles' true shapes.

    For each segment and obstacle: the exact distance to the disc minus its
    radius, or the exact distance to the polygon; when a segment enters an
    obstacle, minus how deep it reaches (for a polygon, the largest distance
    from a point of the segment to the polygon's boundary).  Positive:
    collision-free with that margin; zero: touching; negative: inside.

    Parameters
    ----------
    points : array_like, shape (..., m, 2)
        Polyline vertices, ``m >= 1``.
    scene : Scene

    Returns
    -------
    float or ndarray, shape (...)
        ``inf`` for a scene without obstacles.

    Examples
    --------
    >>> from island_aoa.pathplanning import Scene
    >>> sc = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 2, 1)], bounds=((-5, 5), (-5, 5)),
    ...            polygons=[[(3, -1), (4, -1), (4, -0.5)]])
    >>> float(scene_clearance([(0, 0), (4, 0)], sc))
    0.5
    """
    P, Q = _polyline_segments(points)
    gaps, _ = _obstacle_gaps(P, Q, scene, 0.0)
    if not gaps:
        out = np.full(P.shape[:-2], np.inf)
    else:
        out = np.concatenate(gaps, axis=-1).min(axis=-1)
    return float(out) if np.ndim(out) == 0 else out


def path_collides(points, scene: Scene, robot_radius: float = 0.0, tol: float = 0.0) -> np.ndarray | bool:
    """Whether a robot of radius ``robot_radius`` following the polyline touches an obstacle.

    True when the clearance (:func:`scene_clearance`) is below
    ``robot_radius - tol``.  Passing at exactly ``robot_radius`` is **not** a
    collision (open obstacles, as for the discs).  With ``tol = 0`` the disc
    test is ``d^2 < (r + robot_radius)^2`` on the squared distance of
    :func:`segment_sq_distances`, bit for bit the test of
    :func:`polyline_collides` when ``robot_radius = 0``; a polygon is hit
    when the polyline enters its interior (radius 0) or comes closer than
    ``robot_radius``.  A positive ``tol`` forgives grazes up to ``tol`` deep.

    Parameters
    ----------
    points : array_like, shape (..., m, 2)
    scene : Scene
    robot_radius : float
        The robot's radius, ``>= 0``.
    tol : float
        Tolerance on the distance, default 0 (exact).

    Returns
    -------
    bool or ndarray of bool, shape (...)

    Examples
    --------
    >>> from island_aoa.pathplanning import Scene
    >>> sc = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 2, 1)], bounds=((-5, 5), (-5, 5)))
    >>> path_collides([(0, 0), (4, 0)], sc), path_collides([(0, 0), (4, 0)], sc, robot_radius=1.0)
    (False, False)
    >>> path_collides([(0, 0), (4, 0)], sc, robot_radius=1.01)
    True
    """
    robot_radius = float(robot_radius)
    if not (robot_radius >= 0 and np.isfinite(robot_radius)):
        raise ValueError(f"robot_radius must be a finite number >= 0; got {robot_radius!r}")
    P, Q = _polyline_segments(points)
    if tol == 0:
        _, hits = _obstacle_gaps(P, Q, scene, robot_radius)
        if not hits:
            out = np.zeros(P.shape[:-2], dtype=bool)
        else:
            out = np.concatenate(hits, axis=-1).any(axis=-1)
    else:
        out = np.asarray(scene_clearance(points, scene) < robot_radius - tol)
    return bool(out) if out.ndim == 0 else out


def _reference_points(scene: Scene) -> np.ndarray:
    """One interior point per obstacle (disc centres, then polygon vertex means)."""
    refs = [np.asarray(scene.obstacles, dtype=float)[:, :2]]
    refs += [np.asarray(p, dtype=float).mean(axis=0)[None, :] for p in scene.polygons]
    return np.vstack(refs) if refs else np.zeros((0, 2))


def winding_signature(points, scene: Scene) -> tuple[int, ...]:
    """Which way a start-goal path goes round each obstacle, as one integer per obstacle.

    For obstacle ``k`` (discs first, then polygons) with interior reference
    point ``c`` (a disc's centre, a polygon's vertex mean), the entry is the
    winding number about ``c`` of the closed loop "the path, then the
    straight segment from goal back to start": the angle the path sweeps
    round ``c`` minus the angle the straight segment sweeps, over ``2 pi``.
    0: the path passes ``c`` on the same side as the straight segment; +1:
    it goes round ``c`` counter-clockwise relative to it (passing it on the
    left of the segment when the segment has it on its right); -1 the other
    way; larger values wrap more than once.  When the straight segment runs
    through ``c``, its sweep counts as ``+pi`` (the segment is taken to pass
    just right of ``c``).  Paths that can be deformed into each other
    without crossing an obstacle have the same signature, so distinct
    signatures mean distinct homotopy classes.

    Examples
    --------
    >>> from island_aoa.pathplanning import Scene
    >>> sc = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 0.5, 1)], bounds=((-5, 5), (-5, 5)))
    >>> winding_signature([(0, 0), (2, -1), (4, 0)], sc), winding_signature([(0, 0), (2, 2), (4, 0)], sc)
    ((0,), (-1,))
    """
    points = np.asarray(points, dtype=float)
    refs = _reference_points(scene)
    if len(refs) == 0:
        return ()
    start, goal = points[0], points[-1]

    def sweep(polyline):
        v = polyline[None, :, :] - refs[:, None, :]  # (k, m, 2)
        a, b = v[:, :-1], v[:, 1:]
        cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        dot = np.sum(a * b, axis=-1)
        return np.arctan2(cross, dot).sum(axis=-1)

    path_sweep = sweep(points) if len(points) > 1 else np.zeros(len(refs))
    chord_sweep = sweep(np.stack([start, goal]))
    # A chord through c sweeps +/- pi; arctan2 gives +pi for cross == 0, dot < 0 ("just right of c").
    return tuple(int(w) for w in np.rint((path_sweep - chord_sweep) / _TWO_PI))


# --------------------------------------------------------------------------
# Exact shortest path: the tangent visibility graph
# --------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ShortestPath:
    """The exact shortest collision-free path of a scene.

    Attributes
    ----------
    length : float
        Exact length: tangent segments plus exact arc lengths.
    points : ndarray, shape (m, 2)
        The path as a polyline for drawing: tangent segments, with every arc
        drawn as a circumscribed polygon whose edges touch the circle, so the
        polyline never enters a disc (up to rounding) and is slightly longer
        than ``length``.
    nodes : ndarray, shape (p, 2)
        Start, the tangent points where the path switches between a
        segment and an arc, in order, and goal.
    bounds_active : bool
        True if the shortest path among the discs alone leaves the workspace,
        so the workspace walls changed the answer (``length`` is then the
        optimum inside the workspace).
    unconstrained_length : float
        Shortest length among the obstacles when the workspace walls are ignored.
    signature : tuple of int
        :func:`winding_signature` of the path: one winding number per
        obstacle (discs, then polygons); paths with different signatures are
        in different homotopy classes.
    robot_radius : float
        The robot radius the path was planned for (its clearance from every
        obstacle is at least this).
    """

    length: float
    points: np.ndarray
    nodes: np.ndarray
    bounds_active: bool
    unconstrained_length: float
    signature: tuple[int, ...] = ()
    robot_radius: float = 0.0


def _point_tangents(p: np.ndarray, centres: np.ndarray, radii: np.ndarray):
    """Tangent points from ``p`` to every circle: angles (b, 2) and tangent length (b,)."""
    v = p - centres
    dist = np.hypot(v[:, 0], v[:, 1])
    base = np.arctan2(v[:, 1], v[:, 0])
    half = np.arccos(np.clip(radii / dist, -1.0, 1.0))
    angles = np.stack([base + half, base - half], axis=1)
    return angles, np.sqrt(np.maximum(dist**2 - radii**2, 0.0))


def _on_circle(centres, radii, angles):
    return centres + radii[..., None] * np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def _arc_bounding_box(centre, radius, start_angle, sweep):
    """Axis-aligned bounding box of a counter-clockwise arc (sweep >= 0)."""
    end = start_angle + sweep
    xs = [np.cos(start_angle), np.cos(end)]
    ys = [np.sin(start_angle), np.sin(end)]
    # Axis extremes reached inside the arc: angles 0, pi/2, pi, 3pi/2 (mod 2pi).
    for k, (ux, uy) in enumerate([(1, 0), (0, 1), (-1, 0), (0, -1)]):
        a = k * np.pi / 2
        offset = (a - start_angle) % _TWO_PI
        if offset <= sweep:
            xs.append(ux)
            ys.append(uy)
    xs = centre[0] + radius * np.array(xs)
    ys = centre[1] + radius * np.array(ys)
    return xs.min(), xs.max(), ys.min(), ys.max()


def _sample_arc(centre, radius, start_angle, sweep, max_step):
    """Vertices (excluding the first end point) of a circumscribed polygon along an arc.

    ``sweep`` is signed (positive = counter-clockwise).  The polygon's edges are
    tangent to the circle at ``n + 1`` equally spaced angles, so the drawn path
    stays outside the open disc.
    """
    n = max(1, int(np.ceil(abs(sweep) / max_step)))
    step = sweep / n
    mid = start_angle + step * (np.arange(n) + 0.5)
    rho = radius / np.cos(step / 2)
    inner = centre + rho * np.stack([np.cos(mid), np.sin(mid)], axis=1)
    end = centre + radius * np.array([np.cos(start_angle + sweep), np.sin(start_angle + sweep)])
    return np.vstack([inner, end])


def _cross2(ax, ay, bx, by):
    return ax * by - ay * bx


def _segments_intersect(A, B, P, Q) -> np.ndarray:
    """``(E, w)``: closed segments ``A[e] B[e]`` and ``P[j] Q[j]`` share a point."""
    A, B = A[:, None, :], B[:, None, :]
    P, Q = P[None, :, :], Q[None, :, :]

    def orient(o, a, b):
        return np.sign(
            _cross2(
                a[..., 0] - o[..., 0], a[..., 1] - o[..., 1], b[..., 0] - o[..., 0], b[..., 1] - o[..., 1]
            )
        )

    def within(o, a, b):  # b collinear with o-a: inside its bounding box
        return (
            (np.minimum(o[..., 0], a[..., 0]) <= b[..., 0])
            & (b[..., 0] <= np.maximum(o[..., 0], a[..., 0]))
            & (np.minimum(o[..., 1], a[..., 1]) <= b[..., 1])
            & (b[..., 1] <= np.maximum(o[..., 1], a[..., 1]))
        )

    o1, o2, o3, o4 = orient(A, B, P), orient(A, B, Q), orient(P, Q, A), orient(P, Q, B)
    proper = (o1 * o2 < 0) & (o3 * o4 < 0)
    touching = (
        ((o1 == 0) & within(A, B, P))
        | ((o2 == 0) & within(A, B, Q))
        | ((o3 == 0) & within(P, Q, A))
        | ((o4 == 0) & within(P, Q, B))
    )
    return proper | touching


def _arcs_intersect(centres, radii, start, sweep, P, Q) -> np.ndarray:
    """``(E, w)``: counter-clockwise arcs (sweep >= 0) meet segments ``P[j] Q[j]``."""
    d = (Q - P)[None, :, :]
    f = P[None, :, :] - centres[:, None, :]
    a = np.einsum("...i,...i->...", d, d)
    b = 2 * np.einsum("...i,...i->...", f, d)
    c = np.einsum("...i,...i->...", f, f) - radii[:, None] ** 2
    disc = b * b - 4 * a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    hit = np.zeros(disc.shape, dtype=bool)
    for sign in (-1.0, 1.0):
        t = (-b + sign * root) / (2 * a)
        point = f + t[..., None] * d
        angle = np.arctan2(point[..., 1], point[..., 0])
        on_arc = np.mod(angle - start[:, None], _TWO_PI) <= sweep[:, None]
        hit |= (disc >= 0) & (t >= 0) & (t <= 1) & on_arc
    return hit


def _disjoint_disc_shortest_path(
    scene: Scene, *, respect_bounds: bool = True, barriers=None, arc_step: float = np.radians(3.0)
) -> ShortestPath:
    """Exact shortest collision-free path from start to goal among disjoint discs (dense graph).

    The shortest path in the plane minus open discs is a chain of straight
    segments tangent to the discs, joined by arcs of their boundaries.  The
    tangent visibility graph holds every such piece: start/goal-to-disc
    tangents, the outer and inner bitangents of every pair of discs, the
    straight start-goal segment, and the arcs between consecutive tangent
    points on each circle.  A segment is kept only if it enters no disc
    (tangency allowed); arcs cannot enter another disc because the discs are
    disjoint.  Dijkstra (``scipy.sparse.csgraph``) then gives the optimum.

    The workspace walls are handled exactly: the workspace is convex, so a
    segment between two points inside it stays inside, and a taut path never
    bends at a wall.  The shortest path among the discs alone is computed
    first; if it leaves the workspace (and ``respect_bounds``), the search is
    repeated on the graph without the tangent points and arcs outside it,
    which gives the optimum inside the workspace, and ``bounds_active`` is set.

    Parameters
    ----------
    scene : Scene
        Start, goal, obstacles and workspace bounds.
    respect_bounds : bool
        Keep the path inside the workspace (default).  If False the walls are
        ignored.
    barriers : array_like, shape (w, 2, 2), optional
        Line segments ``((x0, y0), (x1, y1))`` the path may not cross or
        touch.  A ray from an obstacle's centre to the wall restricts the
        path to pass that obstacle on the other side, so barriers give the
        shortest path of one homotopy class.
    arc_step : float
        Largest angle (radians) of one polygon edge when drawing an arc.

    Returns
    -------
    ShortestPath

    Raises
    ------
    ValueError
        If two discs overlap or touch (the method needs pairwise disjoint
        discs), if start or goal lies inside a disc, or if no collision-free
        path exists inside the workspace.

    Examples
    --------
    >>> from island_aoa.pathplanning import Scene
    >>> scene = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 0, 1)], bounds=((-5, 5), (-5, 5)))
    >>> round(shortest_path(scene).length, 6)   # 2 sqrt(3) + pi/3
    4.511299
    """
    obstacles = np.asarray(scene.obstacles, dtype=float)
    centres, radii = obstacles[:, :2], obstacles[:, 2]
    start = np.asarray(scene.start, dtype=float)
    goal = np.asarray(scene.goal, dtype=float)
    pairs = overlapping_obstacles(obstacles)
    if pairs:
        i, j = pairs[0]
        gap = float(np.hypot(*(centres[i] - centres[j])))
        raise ValueError(
            f"the exact shortest path needs pairwise disjoint discs, but obstacles {i} and {j} "
            f"overlap or touch (centre distance {gap:.6g} <= r{i} + r{j} = {radii[i] + radii[j]:.6g})"
            + (f"; {len(pairs)} overlapping pairs in all" if len(pairs) > 1 else "")
        )
    for label, p in (("start", start), ("goal", goal)):
        inside = np.flatnonzero(np.hypot(*(p - centres).T) < radii) if len(radii) else []
        if len(inside):
            k = int(inside[0])
            raise ValueError(
                f"{label} {tuple(p.tolist())} lies inside obstacle {k} "
                f"(centre {tuple(centres[k].tolist())}, radius {radii[k]:g})"
            )

    b = len(radii)
    node_xy = [start[None, :], goal[None, :]]
    node_disc = [np.array([-1, -1])]
    node_angle = [np.array([0.0, 0.0])]
    seg_u, seg_v, seg_len, seg_own = [], [], [], []
    n_nodes = 2

    def add_nodes(discs, angles):
        nonlocal n_nodes
        discs = np.asarray(discs).ravel()
        angles = np.asarray(angles, dtype=float).ravel()
        node_xy.append(_on_circle(centres[discs], radii[discs], angles))
        node_disc.append(discs)
        node_angle.append(np.mod(angles, _TWO_PI))
        ids = np.arange(n_nodes, n_nodes + discs.size)
        n_nodes += discs.size
        return ids

    # Straight start-goal segment.
    seg_u.append(np.array([0])), seg_v.append(np.array([1]))
    seg_len.append(np.array([np.hypot(*(goal - start))]))
    seg_own.append(np.array([[-1, -1]]))

    if b:
        # Start/goal to disc tangents: two tangent points per disc.
        for node, p in ((0, start), (1, goal)):
            angles, lengths = _point_tangents(p, centres, radii)
            discs = np.repeat(np.arange(b), 2)
            ids = add_nodes(discs, angles)
            seg_u.append(np.full(ids.size, node)), seg_v.append(ids)
            seg_len.append(np.repeat(lengths, 2))
            seg_own.append(np.stack([discs, np.full(ids.size, -1)], axis=1))

        # Bitangents of every pair i < j: two outer, two inner.
        i, j = np.triu_indices(b, k=1)
        if i.size:
            delta = centres[j] - centres[i]
            dist = np.hypot(delta[:, 0], delta[:, 1])
            base = np.arctan2(delta[:, 1], delta[:, 0])
            outer = np.arccos((radii[i] - radii[j]) / dist)
            inner = np.arccos((radii[i] + radii[j]) / dist)
            # Outer: the same normal n at both ends, n.(cj - ci) = ri - rj.
            # Inner: opposite normals, n.(cj - ci) = ri + rj; the point on j is at -n.
            ang_i = np.stack([base + outer, base - outer, base + inner, base - inner], axis=1)
            ang_j = np.stack([base + outer, base - outer, base + inner + np.pi, base - inner + np.pi], axis=1)
            lengths = np.stack(
                [np.sqrt(dist**2 - (radii[i] - radii[j]) ** 2)] * 2
                + [np.sqrt(dist**2 - (radii[i] + radii[j]) ** 2)] * 2,
                axis=1,
            )
            di = np.repeat(i, 4)
            dj = np.repeat(j, 4)
            ids_i = add_nodes(di, ang_i)
            ids_j = add_nodes(dj, ang_j)
            seg_u.append(ids_i), seg_v.append(ids_j), seg_len.append(lengths.ravel())
            seg_own.append(np.stack([di, dj], axis=1))

    node_xy = np.vstack(node_xy)
    node_disc = np.concatenate(node_disc)
    node_angle = np.concatenate(node_angle)
    seg_u, seg_v = np.concatenate(seg_u), np.concatenate(seg_v)
    seg_len, seg_own = np.concatenate(seg_len), np.concatenate(seg_own)

    # Keep the segments that enter no disc; the discs a segment is tangent to
    # by construction are left out of its test (rounding could flag them).
    if b:
        d2 = _segment_sq_distances_to_discs(node_xy[seg_u], node_xy[seg_v], obstacles)
        rows = np.arange(seg_u.size)
        for col in range(2):
            own = seg_own[:, col]
            mask = own >= 0
            d2[rows[mask], own[mask]] = np.inf
        visible = np.all(d2 >= radii * radii, axis=1)
    else:
        visible = np.ones(seg_u.size, dtype=bool)
    seg_u, seg_v, seg_len = seg_u[visible], seg_v[visible], seg_len[visible]

    # Arcs between angularly consecutive tangent points on each circle.
    arc_u, arc_v, arc_len, arc_start, arc_sweep, arc_disc = [], [], [], [], [], []
    for k in range(b):
        # Every circle holds at least the four start/goal tangent points, so
        # consecutive pairs are distinct and no node pair gets two arcs.
        ids = np.flatnonzero(node_disc == k)
        ids = ids[np.argsort(node_angle[ids], kind="stable")]
        a = node_angle[ids]
        nxt = np.roll(ids, -1)
        sweep = np.mod(np.roll(a, -1) - a, _TWO_PI)
        arc_u.append(ids), arc_v.append(nxt), arc_len.append(radii[k] * sweep)
        arc_start.append(a), arc_sweep.append(sweep), arc_disc.append(np.full(ids.size, k))
    if arc_u:
        arc_u, arc_v = np.concatenate(arc_u), np.concatenate(arc_v)
        arc_len, arc_start = np.concatenate(arc_len), np.concatenate(arc_start)
        arc_sweep, arc_disc = np.concatenate(arc_sweep), np.concatenate(arc_disc)
    else:
        arc_u = arc_v = arc_disc = np.zeros(0, dtype=int)
        arc_len = arc_start = arc_sweep = np.zeros(0)

    n = node_xy.shape[0]
    lower = np.asarray(scene.bounds, dtype=float)[:, 0]
    upper = np.asarray(scene.bounds, dtype=float)[:, 1]
    eps = 1e-12 * (1.0 + np.abs(scene.bounds).max())
    node_inside = np.all((node_xy >= lower - eps) & (node_xy <= upper + eps), axis=1)
    arc_inside = np.ones(arc_u.size, dtype=bool)
    for e in range(arc_u.size):
        x0, x1, y0, y1 = _arc_bounding_box(
            centres[arc_disc[e]], radii[arc_disc[e]], arc_start[e], arc_sweep[e]
        )
        arc_inside[e] = (
            x0 >= lower[0] - eps and x1 <= upper[0] + eps and y0 >= lower[1] - eps and y1 <= upper[1] + eps
        )

    # Edge table: segments then arcs; the graph is undirected.
    edge_u = np.concatenate([seg_u, arc_u])
    edge_v = np.concatenate([seg_v, arc_v])
    edge_len = np.concatenate([seg_len, arc_len])
    edge_inside = np.concatenate(
        [node_inside[seg_u] & node_inside[seg_v], arc_inside & node_inside[arc_u] & node_inside[arc_v]]
    )
    n_seg = seg_u.size

    def solve(keep):
        # Zero-length edges (a start on a circle) must survive as explicit
        # entries, so the matrix is built from COO without summing duplicates
        # (each node pair appears once by construction).
        u, v, w = edge_u[keep], edge_v[keep], edge_len[keep]
        graph = coo_matrix(
            (np.concatenate([w, w]), (np.concatenate([u, v]), np.concatenate([v, u]))), shape=(n, n)
        ).tocsr()
        dist, pred = dijkstra(graph, directed=True, indices=0, return_predecessors=True)
        return dist[1], pred

    everything = np.ones(edge_u.size, dtype=bool)
    if barriers is not None:
        barriers = np.asarray(barriers, dtype=float).reshape(-1, 2, 2)
        P, Q = barriers[:, 0], barriers[:, 1]
        everything[:n_seg] = ~_segments_intersect(node_xy[seg_u], node_xy[seg_v], P, Q).any(axis=1)
        if arc_u.size:
            everything[n_seg:] = ~_arcs_intersect(
                centres[arc_disc], radii[arc_disc], arc_start, arc_sweep, P, Q
            ).any(axis=1)
        edge_inside &= everything
    free_length, pred = solve(everything)
    if not np.isfinite(free_length):
        raise NoPathError(
            "no collision-free path from start to goal"
            + (" that crosses none of the barriers" if barriers is not None else "")
        )

    def node_path(pred):
        seq = [1]
        while seq[-1] != 0:
            seq.append(int(pred[seq[-1]]))
        return seq[::-1]

    seq = node_path(pred)
    lookup = {}
    for e in range(edge_u.size):
        lookup[(int(edge_u[e]), int(edge_v[e]))] = (e, +1)
        lookup[(int(edge_v[e]), int(edge_u[e]))] = (e, -1)

    def path_inside(seq):
        return all(edge_inside[lookup[(a, c)][0]] for a, c in zip(seq[:-1], seq[1:]))

    bounds_active = False
    length = float(free_length)
    if respect_bounds and not path_inside(seq):
        bounds_active = True
        length, pred = solve(edge_inside)
        if not np.isfinite(length):
            raise NoPathError(
                "no collision-free path from start to goal inside the workspace bounds: "
                "obstacles crossing the walls close every way through"
            )
        length = float(length)
        seq = node_path(pred)

    # Drawing: tangent segments as they are, arcs as circumscribed polygons.
    points = [node_xy[seq[0]][None, :]]
    for a, c in zip(seq[:-1], seq[1:]):
        e, direction = lookup[(a, c)]
        if e < n_seg:
            points.append(node_xy[c][None, :])
            continue
        k = e - n_seg
        disc = arc_disc[k]
        if direction > 0:
            start_angle, sweep = arc_start[k], arc_sweep[k]
        else:
            start_angle, sweep = arc_start[k] + arc_sweep[k], -arc_sweep[k]
        if sweep == 0:
            continue
        pts = _sample_arc(centres[disc], radii[disc], start_angle, sweep, arc_step)
        pts[-1] = node_xy[c]
        points.append(pts)
    points = np.vstack(points)
    # Junctions only: drop tangent points the path merely passes along an arc.
    is_segment = [lookup[(a, c)][0] < n_seg for a, c in zip(seq[:-1], seq[1:])]
    keep = [0] + [i for i in range(1, len(seq) - 1) if is_segment[i - 1] or is_segment[i]] + [len(seq) - 1]
    nodes = node_xy[[seq[i] for i in keep]]
    points.setflags(write=False)
    nodes.setflags(write=False)
    return ShortestPath(
        length=length,
        points=points,
        nodes=nodes,
        bounds_active=bounds_active,
        unconstrained_length=float(free_length),
    )


def _check_robot_radius(robot_radius) -> float:
    try:
        value = float(robot_radius)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"robot_radius must be a finite number >= 0; got {robot_radius!r}") from exc
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"robot_radius must be a finite number >= 0; got {robot_radius!r}")
    return value


def _check_ends_free(scene: Scene, robot_radius: float) -> None:
    """NoPathError when start or goal is closer than ``robot_radius`` to an obstacle."""
    for label, p in (("start", scene.start), ("goal", scene.goal)):
        point = np.asarray(p, dtype=float)[None, :]
        if not path_collides(point, scene, robot_radius):
            continue
        clearance = scene_clearance(point, scene)
        raise NoPathError(
            f"{label} {tuple(point[0].tolist())} lies inside an obstacle grown by the robot radius "
            f"{robot_radius:g} (its clearance is {clearance:.6g}); no path can leave it"
        )


def shortest_path(
    scene: Scene,
    *,
    robot_radius: float = 0.0,
    respect_bounds: bool = True,
    barriers=None,
    arc_step: float = np.radians(3.0),
) -> ShortestPath:
    """Exact shortest path from start to goal for a round robot among the obstacles.

    Parameters
    ----------
    scene : Scene
        Start, goal, disc and polygon obstacles (which may overlap) and the
        workspace bounds.
    robot_radius : float
        The robot's radius ``>= 0``: the path keeps at least this distance
        from every obstacle.  The workspace walls bound the robot's centre
        (the path itself stays inside ``bounds``); they are not grown.
    respect_bounds : bool
        Keep the path inside the workspace (default).  If False the walls are
        ignored.
    barriers : array_like, shape (w, 2, 2), optional
        Line segments ``((x0, y0), (x1, y1))`` the path may not cross or
        touch; a ray from an obstacle to the wall forces the path round its
        other side (see :func:`homotopy_paths`).
    arc_step : float
        Largest angle (radians) of one polygon edge when drawing an arc.

    Returns
    -------
    ShortestPath
        For ``start == goal``: length 0 and the single point ``[start]``.

    Raises
    ------
    NoPathError
        When no path exists (see :class:`NoPathError`).
    ValueError
        For a bad ``robot_radius``.

    Examples
    --------
    >>> from island_aoa.pathplanning import Scene
    >>> scene = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 0, 1)], bounds=((-5, 5), (-5, 5)))
    >>> round(shortest_path(scene).length, 6)   # 2 sqrt(3) + pi/3
    4.511299
    """
    robot_radius = _check_robot_radius(robot_radius)
    _check_ends_free(scene, robot_radius)
    start = np.asarray(scene.start, dtype=float)
    if np.array_equal(start, scene.goal):
        return _trivial_path(scene, robot_radius)
    if scene.polygons:
        raise NotImplementedError("polygon obstacles in the exact solver are not available yet")
    from .scene import Scene as _Scene

    grown = np.asarray(scene.obstacles, dtype=float).copy()
    grown[:, 2] += robot_radius
    relaxed = object.__new__(_Scene)
    for field, value in (
        ("start", scene.start),
        ("goal", scene.goal),
        ("obstacles", grown),
        ("bounds", scene.bounds),
    ):
        object.__setattr__(relaxed, field, value)
    object.__setattr__(relaxed, "polygons", ())
    object.__setattr__(relaxed, "name", scene.name)
    try:
        result = _disjoint_disc_shortest_path(
            relaxed, respect_bounds=respect_bounds, barriers=barriers, arc_step=arc_step
        )
    except NoPathError:
        raise
    return ShortestPath(
        length=result.length,
        points=result.points,
        nodes=result.nodes,
        bounds_active=result.bounds_active,
        unconstrained_length=result.unconstrained_length,
        signature=winding_signature(result.points, scene),
        robot_radius=robot_radius,
    )


def _trivial_path(scene: Scene, robot_radius: float) -> ShortestPath:
    point = np.asarray(scene.start, dtype=float)[None, :].copy()
    point.setflags(write=False)
    return ShortestPath(
        length=0.0,
        points=point,
        nodes=point,
        bounds_active=False,
        unconstrained_length=0.0,
        signature=winding_signature(point, scene),
        robot_radius=robot_radius,
    )


def homotopy_paths(scene: Scene, *, robot_radius: float = 0.0, max_classes: int = 4) -> list[ShortestPath]:
    """Up to ``max_classes`` shortest paths in distinct homotopy classes, shortest first.

    The first is the optimum (:func:`shortest_path`).  The others are the
    best paths that pass an obstacle near the optimum on its other side:
    for each obstacle the optimum wraps round or passes closely, a barrier
    from the obstacle away through the optimum's side to the wall forbids
    that side, and the shortest path that crosses no barrier is solved.
    Paths are told apart by :attr:`ShortestPath.signature`; duplicates are
    dropped.

    Parameters
    ----------
    scene : Scene
    robot_radius : float
        As for :func:`shortest_path`.
    max_classes : int
        Most paths returned, ``>= 1``.

    Returns
    -------
    list of ShortestPath
        Distinct signatures, increasing length; the first is the optimum.

    Raises
    ------
    NoPathError
        When no path exists at all.

    Examples
    --------
    >>> from island_aoa.pathplanning import Scene
    >>> sc = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 0.2, 1)], bounds=((-5, 5), (-5, 5)))
    >>> [(round(p.length, 4), p.signature) for p in homotopy_paths(sc)]
    [(4.3293, (0,)), (4.7279, (-1,))]
    """
    robot_radius = _check_robot_radius(robot_radius)
    if isinstance(max_classes, bool) or not isinstance(max_classes, (int, np.integer)) or max_classes < 1:
        raise ValueError(f"max_classes must be an integer >= 1; got {max_classes!r}")
    best = shortest_path(scene, robot_radius=robot_radius)
    found = {best.signature: best}
    if best.length == 0 or max_classes == 1:
        return [best]
    for barrier in _flip_barriers(scene, best, robot_radius):
        try:
            other = shortest_path(scene, robot_radius=robot_radius, barriers=barrier)
        except NoPathError:
            continue
        if other.signature not in found or other.length < found[other.signature].length:
            found[other.signature] = other
    ordered = sorted(found.values(), key=lambda p: p.length)
    return ordered[:max_classes]


def _flip_barriers(scene: Scene, best: ShortestPath, robot_radius: float):
    """Barriers that each forbid the side on which ``best`` passes one nearby obstacle."""
    refs = _reference_points(scene)
    if len(refs) == 0:
        return []
    pts = np.asarray(best.points, dtype=float)
    P, Q = pts[:-1], pts[1:]
    span = float(np.max(scene.upper - scene.lower))
    reach = 4.0 * span + float(np.max(np.abs(pts))) + float(np.max(np.abs(refs)))
    sizes = (
        np.concatenate(
            [np.asarray(scene.obstacles, dtype=float)[:, 2]]
            + [
                [float(np.max(np.hypot(*(np.asarray(p) - np.asarray(p).mean(axis=0)).T)))]
                for p in scene.polygons
            ]
        )
        + robot_radius
    )
    d2 = _segment_sq_distances_to_discs(P, Q, np.column_stack([refs, np.zeros(len(refs))]))  # (s, k)
    nearest_seg = np.argmin(d2, axis=0)
    gap = np.sqrt(d2[nearest_seg, np.arange(len(refs))]) - sizes
    near = np.flatnonzero(gap <= np.maximum(0.5 * sizes, 1e-9 * span))
    near = near[np.argsort(gap[near])]
    barriers = []
    for k in near:
        s = nearest_seg[k]
        d = Q[s] - P[s]
        len2 = float(d @ d)
        t = 0.0 if len2 == 0 else float(np.clip((refs[k] - P[s]) @ d / len2, 0.0, 1.0))
        closest = P[s] + t * d
        direction = closest - refs[k]
        norm = float(np.hypot(*direction))
        if norm == 0:
            continue
        barriers.append([[refs[k], refs[k] + reach * direction / norm]])
    return barriers


def shortest_path_length(scene: Scene, *, respect_bounds: bool = True) -> float:
    """Exact length of the shortest collision-free start-goal path of ``scene``.

    See :func:`shortest_path` for the method, the workspace handling and the
    errors raised.

    Examples
    --------
    >>> from island_aoa.pathplanning import Scene
    >>> scene = Scene(start=(0, 0), goal=(3, 4), obstacles=[], bounds=((0, 6), (0, 6)))
    >>> shortest_path_length(scene)
    5.0
    """
    return shortest_path(scene, respect_bounds=respect_bounds).length
