"""Exact planar geometry for disc and convex-polygon obstacles: collisions, clearance, shortest paths.

Conventions used throughout the package:

* an obstacle is an *open* disc ``(cx, cy, r)`` or an *open* convex polygon:
  a point or segment at distance exactly ``r`` from a centre, or on a
  polygon's boundary (tangency), does **not** collide;
* a path is a polyline, an array of points of shape ``(..., m, 2)``, and it
  collides when one of its ``m - 1`` segments comes closer than ``r`` to a
  centre or enters a polygon -- the exact segment distance, not just the
  distance of the points (computed as ``d^2 < r^2``, see
  :func:`segment_sq_distances`);
* a robot of radius ``R`` collides when it comes closer than ``R`` to an
  obstacle (:func:`path_collides`); the workspace walls bound its centre.

The exact optimum (:func:`shortest_path`, built by
:mod:`~island_aoa.pathplanning.visibility`) is the shortest path among the
obstacles grown by ``R``, overlapping or not, found on the tangent
visibility graph with Dijkstra; :func:`homotopy_paths` gives the best path of
several homotopy classes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from .scene import Scene

__all__ = [
    "NoPathError",
    "ShortestPath",
    "homotopy_paths",
    "narrow_passages",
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
    out = np.asarray(hits.any(axis=(-1, -2)))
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
        hit = np.asarray(depth > 0 if robot_radius == 0 else d2 < robot_radius * robot_radius)
        hits.append(np.asarray(hit.any(axis=-1))[..., None])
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
    _check_scene(scene)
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
    _check_scene(scene)
    robot_radius = _check_robot_radius(robot_radius)
    P, Q = _polyline_segments(points)
    if tol == 0:
        _, hits = _obstacle_gaps(P, Q, scene, robot_radius)
        if not hits:
            out = np.zeros(P.shape[:-2], dtype=bool)
        else:
            out = np.asarray(np.concatenate(hits, axis=-1).any(axis=-1))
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
# Narrow passages: where obstacles come close to each other or to a wall
# --------------------------------------------------------------------------


def _closest_on_polygon(points: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For points ``(p, 2)``: the nearest boundary point of the ccw polygon ``V``, its distance, and inside."""
    E = np.roll(V, -1, axis=0) - V
    W = points[:, None, :] - V  # (p, v, 2)
    t = np.clip(np.einsum("pvk,vk->pv", W, E) / np.einsum("vk,vk->v", E, E), 0.0, 1.0)
    Q = V + t[..., None] * E  # (p, v, 2)
    d = np.hypot(*(points[:, None, :] - Q).transpose(2, 0, 1))
    k = np.argmin(d, axis=1)
    rows = np.arange(len(points))
    inside = (E[:, 0] * W[..., 1] - E[:, 1] * W[..., 0] > 0).all(axis=1)
    return Q[rows, k], d[rows, k], inside


def _shapes(scene: Scene) -> tuple[np.ndarray, np.ndarray, list]:
    """Reference points, bounding radii and shapes (``("disc", c, r)`` or ``("polygon", V)``) of the obstacles."""
    shapes: list = [("disc", np.array(o[:2], dtype=float), float(o[2])) for o in scene.obstacles]
    shapes += [("polygon", _ccw_polygon(p)) for p in scene.polygons]
    refs = _reference_points(scene)
    radii = np.array(
        [s[2] if s[0] == "disc" else float(np.max(np.hypot(*(s[1] - ref).T))) for s, ref in zip(shapes, refs)]
    )
    return refs, radii, shapes


def _nearest_pair(a, b) -> tuple[float, np.ndarray, np.ndarray]:
    """``(distance, p, q)``: the nearest points ``p`` of shape ``a`` and ``q`` of ``b``; distance 0 if they meet."""
    if a[0] == "polygon" and b[0] == "disc":
        d, q, p = _nearest_pair(b, a)
        return d, p, q
    if a[0] == "disc":
        c, r = a[1], a[2]
        if b[0] == "disc":
            v = b[1] - c
            dist = float(np.hypot(*v))
            u = v / dist if dist > 0 else np.array([1.0, 0.0])
            return max(dist - r - b[2], 0.0), c + r * u, b[1] - b[2] * u
        near, far, inside = _closest_on_polygon(c[None, :], b[1])
        if inside[0] or far[0] <= r:
            return 0.0, c, c
        return float(far[0] - r), c + r * (near[0] - c) / far[0], near[0]
    A, B = a[1], b[1]
    qa, da, ina = _closest_on_polygon(B, A)  # B's vertices to A
    qb, db, inb = _closest_on_polygon(A, B)  # A's vertices to B
    edges = segment_polygon_sq_distances(A, np.roll(A, -1, axis=0), B)
    if ina.any() or inb.any() or float(edges.min()) == 0.0:
        return 0.0, A[0], A[0]
    i, j = int(np.argmin(da)), int(np.argmin(db))
    if da[i] <= db[j]:
        return float(da[i]), qa[i], B[i]
    return float(db[j]), A[j], qb[j]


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


def narrow_passages(
    points, scene: Scene, robot_radius: float = 0.0, below: float = np.inf
) -> tuple[float, float]:
    """The narrowest passages a polyline goes through: between two obstacles, and between one and a wall.

    A passage between two obstacles grown by ``robot_radius`` is as wide as
    the distance between them, ``s`` (the room the robot's centre has); the
    polyline goes through it when it crosses the bridge "reference point of
    one -> its nearest point -> the other's nearest point -> the other's
    reference point" (all of it inside the two obstacles except the
    passage, since they are convex).  Passages between a grown obstacle and
    a workspace wall are measured the same way, the bridge going on through
    the wall.  Only passages narrower than
    ``below`` are looked at (near pairs are found with a k-d tree).

    Parameters
    ----------
    points : array_like, shape (m, 2)
        The polyline, ``m >= 2``.
    scene : Scene
    robot_radius : float
    below : float
        Ignore passages at least this wide.

    Returns
    -------
    (float, float)
        The narrowest obstacle-obstacle and obstacle-wall passages crossed,
        ``inf`` where none narrower than ``below`` is crossed.

    Examples
    --------
    >>> from island_aoa.pathplanning import Scene
    >>> sc = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 1.05, 1), (2, -1.05, 1)],
    ...            bounds=((-1, 5), (-3, 3)))
    >>> [round(w, 6) for w in narrow_passages([(0, 0), (4, 0)], sc, below=1.0)]
    [0.1, inf]
    >>> [round(w, 6) for w in narrow_passages([(0, 0), (2, 2.5), (4, 0)], sc, below=1.0)]
    [inf, 0.95]
    """
    from scipy.spatial import cKDTree

    _check_scene(scene)
    robot_radius = _check_robot_radius(robot_radius)
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise ValueError(f"points must have shape (m, 2) with m >= 2; got shape {pts.shape}")
    refs, radii, shapes = _shapes(scene)
    P, Q = pts[:-1], pts[1:]
    bridges: list[tuple[str, float, np.ndarray]] = []
    if len(shapes) > 1:
        reach = 2.0 * float(radii.max()) + 2.0 * robot_radius + below
        tree = cKDTree(refs)
        pairs = tree.query_pairs(reach if np.isfinite(reach) else np.inf, output_type="ndarray")
        if len(pairs):
            centre_gap = np.hypot(*(refs[pairs[:, 0]] - refs[pairs[:, 1]]).T)
            pairs = pairs[centre_gap - radii[pairs[:, 0]] - radii[pairs[:, 1]] - 2.0 * robot_radius < below]
        for i, j in pairs:
            d, p, q = _nearest_pair(shapes[i], shapes[j])
            width = d - 2.0 * robot_radius
            if d > 0 and 0.0 <= width < below:
                bridges.append(("pair", width, np.array([refs[i], p, q, refs[j]])))
    lower, upper = np.asarray(scene.lower, dtype=float), np.asarray(scene.upper, dtype=float)
    span = float(np.max(upper - lower))
    # Each true shape's extent (b, 2): its least and greatest x and y.
    discs = np.asarray(scene.obstacles, dtype=float).reshape(-1, 3)
    polygons = [shape[1] for shape in shapes if shape[0] == "polygon"]
    least = np.vstack([discs[:, :2] - discs[:, 2:], *(V.min(axis=0) for V in polygons)])
    most = np.vstack([discs[:, :2] + discs[:, 2:], *(V.max(axis=0) for V in polygons)])
    for extent, wall, gap in ((least, lower, least - lower), (most, upper, upper - most)):
        width = gap - robot_radius
        inside = (extent >= lower) & (extent <= upper)
        for k, axis in np.argwhere(inside & (width >= 0.0) & (width < below)):
            shape = shapes[k]
            if shape[0] == "disc":
                touch = refs[k].copy()
            else:
                column = shape[1][:, axis]
                touch = shape[1][np.argmin(column) if wall is lower else np.argmax(column)].copy()
            touch[axis] = extent[k, axis]
            foot = touch.copy()
            # On through the wall: the drawn path may poke past it by a hair where it runs along it.
            foot[axis] = wall[axis] + (span if wall is upper else -span)
            bridges.append(("wall", float(width[k, axis]), np.array([refs[k], touch, foot])))
    narrowest = {"pair": np.inf, "wall": np.inf}
    for kind, width, line in bridges:
        if width < narrowest[kind] and _segments_intersect(P, Q, line[:-1], line[1:]).any():
            narrowest[kind] = float(width)
    return narrowest["pair"], narrowest["wall"]


# --------------------------------------------------------------------------
# Exact shortest path: the tangent visibility graph
# --------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ShortestPath:
    """The exact shortest collision-free path of a scene (for a robot of some radius).

    Attributes
    ----------
    length : float
        Exact length: tangent segments plus exact arc lengths; 0 when start == goal.
    points : ndarray, shape (m, 2)
        The path as a polyline for drawing: tangent segments, with every arc
        drawn as a circumscribed polygon whose edges touch the circle, so the
        polyline keeps at least ``robot_radius`` from every obstacle and is
        slightly longer than ``length``.  ``[start]`` when start == goal.
    nodes : ndarray, shape (p, 2)
        Start, the tangent points where the path switches between a
        segment and an arc (or turns at a polygon vertex), in order, and goal.
    bounds_active : bool
        True if the shortest path among the obstacles alone leaves the workspace,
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


def _check_scene(scene) -> None:
    from .scene import Scene as _Scene

    if not isinstance(scene, _Scene):
        raise TypeError(f"scene must be a Scene; got {type(scene).__name__}")


def _check_barriers(barriers):
    if barriers is None:
        return None
    try:
        arr = np.asarray(barriers, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            "barriers must be an array of segments ((x0, y0), (x1, y1)), shape (w, 2, 2)"
        ) from exc
    if arr.size == 0:
        return np.zeros((0, 2, 2))
    if arr.ndim not in (2, 3) or arr.shape[-2:] != (2, 2) or not np.all(np.isfinite(arr)):
        raise ValueError(
            f"barriers must be finite segments ((x0, y0), (x1, y1)), shape (w, 2, 2); got shape {arr.shape}"
        )
    return arr.reshape(-1, 2, 2)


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
    _check_scene(scene)
    robot_radius = _check_robot_radius(robot_radius)
    barriers = _check_barriers(barriers)
    if not (isinstance(arc_step, (int, float, np.floating, np.integer)) and 0 < arc_step <= np.pi):
        raise ValueError(f"arc_step must be an angle in (0, pi] radians; got {arc_step!r}")
    _check_ends_free(scene, robot_radius)
    if np.array_equal(scene.start, scene.goal):
        return _trivial_path(scene, robot_radius)
    from .visibility import TangentGraph

    graph = TangentGraph(scene, robot_radius)
    return graph.solve(respect_bounds=bool(respect_bounds), barriers=barriers, arc_step=float(arc_step))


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

    The first is the optimum (:func:`shortest_path`).  The others come from a
    best-first search over *barriers*: for a path found and each obstacle it
    wraps round or passes closely, a ray from the obstacle's reference point
    through the path's nearest point out beyond the walls forbids the side
    the path took, and the shortest path crossing none of the accumulated
    rays is solved (on the same tangent graph, built once).  A barrier only
    removes paths, so a child is never shorter than its parent; the search
    pops the shortest path first and stops once ``max_classes`` classes are
    known and no open path is shorter than the longest of them, or after a
    budget of ``8 * max_classes + 8`` solves.  If that finds fewer than
    ``max_classes`` classes, the search runs again with barriers at every
    obstacle, near or not.  Classes are told apart by
    :attr:`ShortestPath.signature` (the winding number round every
    obstacle); for each signature the shortest path found is kept.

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
        Distinct signatures, by increasing length; the first is the optimum.
        Fewer than ``max_classes`` when the search finds no more (a scene
        without obstacles has one class).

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
    import heapq

    _check_scene(scene)
    robot_radius = _check_robot_radius(robot_radius)
    if isinstance(max_classes, bool) or not isinstance(max_classes, (int, np.integer)) or max_classes < 1:
        raise ValueError(f"max_classes must be an integer >= 1; got {max_classes!r}")
    _check_ends_free(scene, robot_radius)
    if np.array_equal(scene.start, scene.goal):
        return [_trivial_path(scene, robot_radius)]
    from .visibility import TangentGraph

    graph = TangentGraph(scene, robot_radius)
    best = graph.solve()
    found = {best.signature: best}
    if max_classes == 1:
        return [best]
    # First the obstacles near each path; if that finds too few classes, every obstacle.
    for every_obstacle in (False, True):
        if len(found) >= max_classes:
            break
        budget = 8 * max_classes + 8
        tried: set[tuple] = set()
        queue: list[tuple[float, int, ShortestPath, list]] = [(best.length, 0, best, [])]
        counter = 1
        while queue and budget > 0:
            length, _, path, barriers = heapq.heappop(queue)
            if (
                len(found) >= max_classes
                and length >= sorted(p.length for p in found.values())[max_classes - 1]
            ):
                break
            for key, ray in _side_barriers(scene, path, robot_radius, every_obstacle):
                combo = tuple(sorted(set(k for k, _ in barriers) | {key}))
                if combo in tried or budget <= 0:
                    continue
                tried.add(combo)
                budget -= 1
                new_barriers = barriers + [(key, ray)]
                try:
                    other = graph.solve(barriers=np.array([r for _, r in new_barriers]))
                except NoPathError:
                    continue
                if other.signature not in found or other.length < found[other.signature].length:
                    found[other.signature] = other
                heapq.heappush(queue, (other.length, counter, other, new_barriers))
                counter += 1
    ordered = sorted(found.values(), key=lambda p: p.length)
    return ordered[:max_classes]


def _side_barriers(scene: Scene, path: ShortestPath, robot_radius: float, every_obstacle: bool = False):
    """``(key, ray)`` pairs, nearest obstacle first: each ray forbids the side ``path`` passes one obstacle.

    The obstacles are those ``path`` wraps round or passes within half their
    size, or all of them with ``every_obstacle``.

    The key ``(obstacle, side)`` names the ray by the obstacle and the side
    of the start-goal line it points to, so a search does not add the same
    barrier twice.
    """
    refs = _reference_points(scene)
    if len(refs) == 0:
        return []
    pts = np.asarray(path.points, dtype=float)
    if len(pts) < 2:
        return []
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
    near = (
        np.arange(len(refs))
        if every_obstacle
        else np.flatnonzero(gap <= np.maximum(0.5 * sizes, 1e-9 * span))
    )
    near = near[np.argsort(gap[near], kind="stable")]
    chord = np.asarray(scene.goal, dtype=float) - np.asarray(scene.start, dtype=float)
    out = []
    for k in near:
        s = nearest_seg[k]
        d = Q[s] - P[s]
        len2 = float(d @ d)
        t = 0.0 if len2 == 0 else float(np.clip((refs[k] - P[s]) @ d / len2, 0.0, 1.0))
        direction = P[s] + t * d - refs[k]
        norm = float(np.hypot(*direction))
        if norm == 0:
            continue
        side = int(np.sign(chord[0] * direction[1] - chord[1] * direction[0]))
        out.append(((int(k), side), [refs[k], refs[k] + reach * direction / norm]))
    return out


def shortest_path_length(scene: Scene, *, robot_radius: float = 0.0, respect_bounds: bool = True) -> float:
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
    return shortest_path(scene, robot_radius=robot_radius, respect_bounds=respect_bounds).length
