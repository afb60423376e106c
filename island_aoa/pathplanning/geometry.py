"""Exact planar geometry for disc and convex-polygon obstacles: the primitives.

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

The exact solvers built on these (the shortest path, its homotopy classes,
the narrow passages) are in :mod:`~island_aoa.pathplanning.exact`, over the
tangent visibility graph of :mod:`~island_aoa.pathplanning.visibility`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from ..validation import check_real
from .scene import as_obstacles, overlapping_obstacles

if TYPE_CHECKING:  # pragma: no cover
    from .scene import Scene

__all__ = [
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
    "winding_signature",
]


_TWO_PI = 2.0 * np.pi


def segment_sq_distances(
    px: ArrayLike, py: ArrayLike, dx: ArrayLike, dy: ArrayLike, cx: ArrayLike, cy: ArrayLike
) -> np.ndarray:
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


def segment_sq_distances_to_discs(P: ArrayLike, Q: ArrayLike, obstacles: np.ndarray) -> np.ndarray:
    """``(..., b)`` squared distances from every disc centre to segments ``P -> Q`` ``(..., 2)``."""
    P = np.asarray(P, dtype=float)[..., None, :]
    Q = np.asarray(Q, dtype=float)[..., None, :]
    d = Q - P
    return segment_sq_distances(P[..., 0], P[..., 1], d[..., 0], d[..., 1], obstacles[:, 0], obstacles[:, 1])


def segment_disc_distances(P: ArrayLike, Q: ArrayLike, centres: ArrayLike) -> np.ndarray:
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
    return np.sqrt(segment_sq_distances_to_discs(P, Q, centres))


def segments_hit_discs(P: ArrayLike, Q: ArrayLike, obstacles: ArrayLike, tol: float = 0.0) -> np.ndarray:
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
    obstacles = as_obstacles(obstacles)
    d2 = segment_sq_distances_to_discs(P, Q, obstacles)
    radii = obstacles[:, 2]
    if tol == 0:
        return d2 < radii * radii
    return np.sqrt(d2) < radii - tol


def polyline_collides(points: ArrayLike, obstacles: ArrayLike, tol: float = 0.0) -> np.ndarray | bool:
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


def paths_collision_free(points: ArrayLike, obstacles: ArrayLike, tol: float = 0.0) -> np.ndarray:
    """For a stack of polylines ``(n, m, 2)``, the ``(n,)`` mask of collision-free ones.

    Examples
    --------
    >>> paths = [[[0, 0], [4, 0]], [[0, 0.5], [4, 0.5]]]
    >>> paths_collision_free(paths, [[2, 1, 1]])
    array([ True, False])
    """
    return np.logical_not(polyline_collides(points, obstacles, tol))


def polyline_length(points: ArrayLike) -> np.ndarray | float:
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


# --------------------------------------------------------------------------
# Convex polygons: distances, penetration, clearance
# --------------------------------------------------------------------------


def ccw_polygon(polygon: ArrayLike) -> np.ndarray:
    V = np.asarray(polygon, dtype=float)
    if V.ndim != 2 or V.shape[1] != 2 or V.shape[0] < 3:
        raise ValueError(f"polygon must have shape (v, 2) with v >= 3; got shape {V.shape}")
    area2 = np.sum(V[:, 0] * np.roll(V[:, 1], -1) - np.roll(V[:, 0], -1) * V[:, 1])
    return V[::-1] if area2 < 0 else V


def _segment_ends(P: ArrayLike, Q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    P = np.asarray(P, dtype=float)
    Q = np.asarray(Q, dtype=float)
    P, Q = np.broadcast_arrays(P, Q)
    if P.shape[-1:] != (2,):
        raise ValueError(f"segment end points must have shape (..., 2); got shape {P.shape}")
    return P, Q


def _clip_to_polygon(P: np.ndarray, D: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def segment_polygon_sq_distances(P: ArrayLike, Q: ArrayLike, polygon: ArrayLike) -> np.ndarray:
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
    V = ccw_polygon(polygon)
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


def _segment_polygon_depths(P: np.ndarray, Q: np.ndarray, V: np.ndarray) -> np.ndarray:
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


def _polyline_segments(points: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    points = np.asarray(points, dtype=float)
    if points.ndim < 2 or points.shape[-1] != 2 or points.shape[-2] < 1:
        raise ValueError(f"points must have shape (..., m, 2) with m >= 1; got shape {points.shape}")
    if points.shape[-2] == 1:
        return points, points
    return points[..., :-1, :], points[..., 1:, :]


def _obstacle_gaps(
    P: np.ndarray, Q: np.ndarray, scene: Scene, robot_radius: float
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per obstacle: (gap, collides) of the segments, reduced over the segment axis.

    ``gap`` is the signed clearance (distance to the true shape, negative
    inside); ``collides`` is the exact test ``gap < robot_radius`` done on
    squared distances where possible, as :func:`segments_hit_discs` does.
    """
    gaps: list[np.ndarray] = []
    hits: list[np.ndarray] = []
    obstacles = np.asarray(scene.obstacles, dtype=float)
    if len(obstacles):
        d2 = segment_sq_distances_to_discs(P, Q, obstacles)  # (..., s, b)
        gaps.append((np.sqrt(d2) - obstacles[:, 2]).min(axis=-2))
        grown = obstacles[:, 2] + robot_radius
        hits.append(np.asarray((d2 < grown * grown).any(axis=-2)))
    for polygon in scene.polygons:
        V = ccw_polygon(polygon)
        d2 = segment_polygon_sq_distances(P, Q, V)
        depth = _segment_polygon_depths(P, Q, V)
        gap = np.where(depth > 0, -depth, np.sqrt(d2)).min(axis=-1)
        gaps.append(gap[..., None])
        hit = np.asarray(depth > 0 if robot_radius == 0 else d2 < robot_radius * robot_radius)
        hits.append(np.asarray(hit.any(axis=-1))[..., None])
    return gaps, hits


def scene_clearance(points: ArrayLike, scene: Scene) -> np.ndarray | float:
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
    check_scene(scene)
    P, Q = _polyline_segments(points)
    gaps, _ = _obstacle_gaps(P, Q, scene, 0.0)
    if not gaps:
        out = np.full(P.shape[:-2], np.inf)
    else:
        out = np.concatenate(gaps, axis=-1).min(axis=-1)
    return float(out) if np.ndim(out) == 0 else out


def path_collides(
    points: ArrayLike, scene: Scene, robot_radius: float = 0.0, tol: float = 0.0
) -> np.ndarray | bool:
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
    check_scene(scene)
    robot_radius = check_real("robot_radius", robot_radius, minimum=0.0)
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


def reference_points(scene: Scene) -> np.ndarray:
    """One interior point per obstacle (disc centres, then polygon vertex means)."""
    refs = [np.asarray(scene.obstacles, dtype=float)[:, :2]]
    refs += [np.asarray(p, dtype=float).mean(axis=0)[None, :] for p in scene.polygons]
    return np.vstack(refs) if refs else np.zeros((0, 2))


def winding_signature(points: ArrayLike, scene: Scene) -> tuple[int, ...]:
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
    refs = reference_points(scene)
    if len(refs) == 0:
        return ()
    start, goal = points[0], points[-1]

    def sweep(polyline: np.ndarray) -> np.ndarray:
        v = polyline[None, :, :] - refs[:, None, :]  # (k, m, 2)
        a, b = v[:, :-1], v[:, 1:]
        cross = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
        dot = np.sum(a * b, axis=-1)
        return np.arctan2(cross, dot).sum(axis=-1)

    path_sweep = sweep(points) if len(points) > 1 else np.zeros(len(refs))
    chord_sweep = sweep(np.stack([start, goal]))
    # A chord through c sweeps +/- pi; arctan2 gives +pi for cross == 0, dot < 0 ("just right of c").
    return tuple(int(w) for w in np.rint((path_sweep - chord_sweep) / _TWO_PI))


def _cross2(ax: np.ndarray, ay: np.ndarray, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
    return ax * by - ay * bx


def segments_intersect(A: np.ndarray, B: np.ndarray, P: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """``(E, w)``: closed segments ``A[e] B[e]`` and ``P[j] Q[j]`` share a point."""
    A, B = A[:, None, :], B[:, None, :]
    P, Q = P[None, :, :], Q[None, :, :]

    def orient(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.sign(
            _cross2(
                a[..., 0] - o[..., 0], a[..., 1] - o[..., 1], b[..., 0] - o[..., 0], b[..., 1] - o[..., 1]
            )
        )

    def within(
        o: np.ndarray, a: np.ndarray, b: np.ndarray
    ) -> np.ndarray:  # b collinear with o-a: inside its bounding box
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


def check_scene(scene: object) -> None:
    from .scene import Scene as _Scene

    if not isinstance(scene, _Scene):
        raise TypeError(f"scene must be a Scene; got {type(scene).__name__}")


def __getattr__(name: str) -> Any:
    """A missing name: the exact solvers' old home says where they are now (nothing here imports them)."""
    raise AttributeError(
        f"module {__name__!r} has no attribute {name!r}; the exact solvers (shortest_path, homotopy_paths, "
        f"narrow_passages, NoPathError, ...) moved to island_aoa.pathplanning.exact (also importable from "
        f"island_aoa.pathplanning)"
    )
