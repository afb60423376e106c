"""The exact solvers: the shortest path of a round robot, its homotopy classes, the narrow passages.

:func:`shortest_path` is the shortest path among the obstacles grown by the
robot radius ``R``, overlapping or not, found on the tangent visibility
graph (:mod:`~island_aoa.pathplanning.visibility`) with Dijkstra;
:func:`homotopy_paths` gives the best path of several homotopy classes;
:func:`narrow_passages` measures the narrowest passages a path threads.
They sit above the primitives of :mod:`~island_aoa.pathplanning.geometry`.
"""

from __future__ import annotations

import heapq
from typing import TYPE_CHECKING, Any

import numpy as np

from ..validation import check_int, check_real
from .geometry import (
    ccw_polygon,
    check_scene,
    path_collides,
    reference_points,
    scene_clearance,
    segment_polygon_sq_distances,
    segment_sq_distances_to_discs,
    segments_intersect,
    winding_signature,
)
from .scene import Frame, normalised
from .visibility import NoPathError, ShortestPath, TangentGraph

if TYPE_CHECKING:  # pragma: no cover
    from .scene import Scene

#: Rounding forgiven when the start or goal touches a grown obstacle, relative to the workspace.
ENDS_ROUNDING = 1e-12

__all__ = [
    "NoPathError",
    "ShortestPath",
    "homotopy_paths",
    "narrow_passages",
    "shortest_path",
    "shortest_path_length",
]


def _check_barriers(barriers: Any) -> np.ndarray | None:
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


def _check_ends_free(scene: Scene, robot_radius: float, frame: Frame | None = None) -> None:
    """NoPathError when start or goal is closer than ``robot_radius`` to an obstacle.

    ``scene`` and ``robot_radius`` may be in a unit frame; the message is in
    the coordinates ``frame`` maps back to.
    """
    scale = 1.0 if frame is None else frame.scale
    # An end that touches a grown obstacle is allowed; moving the scene to its unit frame can
    # round one a hair inside, so the test forgives ENDS_ROUNDING of the workspace's size.
    allowance = ENDS_ROUNDING * float(np.max(scene.upper - scene.lower))
    for label, p in (("start", scene.start), ("goal", scene.goal)):
        point = np.asarray(p, dtype=float)[None, :]
        if not path_collides(point, scene, robot_radius, tol=allowance):
            continue
        clearance = scene_clearance(point, scene) * scale
        shown = point[0] if frame is None else frame.from_unit(point[0])
        raise NoPathError(
            f"{label} {tuple(shown.tolist())} lies inside an obstacle grown by the robot radius "
            f"{robot_radius * scale:g} (its clearance is {clearance:.6g}); no path can leave it"
        )


def _from_unit(path: ShortestPath, frame: Frame, robot_radius: float) -> ShortestPath:
    """A path found in ``frame``'s unit coordinates, in the scene's own."""
    if frame.identity:
        return path
    points, nodes = frame.from_unit(path.points), frame.from_unit(path.nodes)
    points.setflags(write=False)
    nodes.setflags(write=False)
    return ShortestPath(
        length=path.length * frame.scale,
        points=points,
        nodes=nodes,
        bounds_active=path.bounds_active,
        unconstrained_length=path.unconstrained_length * frame.scale,
        signature=path.signature,
        robot_radius=robot_radius,
    )


def shortest_path(
    scene: Scene,
    *,
    robot_radius: float = 0.0,
    respect_bounds: bool = True,
    barriers: Any = None,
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
    check_scene(scene)
    robot_radius = check_real("robot_radius", robot_radius, minimum=0.0)
    barriers = _check_barriers(barriers)
    if not (isinstance(arc_step, (int, float, np.floating, np.integer)) and 0 < arc_step <= np.pi):
        raise ValueError(f"arc_step must be an angle in (0, pi] radians; got {arc_step!r}")
    # Every tolerance of the graph is relative: solve in the unit frame, answer in the scene's.
    unit, frame = normalised(scene)
    unit_radius = robot_radius / frame.scale
    _check_ends_free(unit, unit_radius, frame)
    if np.array_equal(scene.start, scene.goal):
        return _trivial_path(scene, robot_radius)
    if barriers is not None and not frame.identity:
        barriers = frame.to_unit(barriers)
    graph = TangentGraph(unit, unit_radius)
    path = graph.solve(respect_bounds=bool(respect_bounds), barriers=barriers, arc_step=float(arc_step))
    return _from_unit(path, frame, robot_radius)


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
    check_scene(scene)
    robot_radius = check_real("robot_radius", robot_radius, minimum=0.0)
    max_classes = check_int("max_classes", max_classes, minimum=1)
    unit, frame = normalised(scene)
    unit_radius = robot_radius / frame.scale
    _check_ends_free(unit, unit_radius, frame)
    if np.array_equal(scene.start, scene.goal):
        return [_trivial_path(scene, robot_radius)]
    return [_from_unit(p, frame, robot_radius) for p in _homotopy_search(unit, unit_radius, max_classes)]


def _homotopy_search(scene: Scene, robot_radius: float, max_classes: int) -> list[ShortestPath]:
    """:func:`homotopy_paths` on a scene already in its unit frame."""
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


def _side_barriers(
    scene: Scene, path: ShortestPath, robot_radius: float, every_obstacle: bool = False
) -> list[tuple[tuple[int, int], list[np.ndarray]]]:
    """``(key, ray)`` pairs, nearest obstacle first: each ray forbids the side ``path`` passes one obstacle.

    The obstacles are those ``path`` wraps round or passes within half their
    size, or all of them with ``every_obstacle``.

    The key ``(obstacle, side)`` names the ray by the obstacle and the side
    of the start-goal line it points to, so a search does not add the same
    barrier twice.
    """
    refs = reference_points(scene)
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
    d2 = segment_sq_distances_to_discs(P, Q, np.column_stack([refs, np.zeros(len(refs))]))  # (s, k)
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
    shapes += [("polygon", ccw_polygon(p)) for p in scene.polygons]
    refs = reference_points(scene)
    radii = np.array(
        [
            s[2] if s[0] == "disc" else float(np.max(np.hypot(*(s[1] - ref).T)))
            for s, ref in zip(shapes, refs, strict=False)
        ]
    )
    return refs, radii, shapes


def _nearest_pair(a: tuple, b: tuple) -> tuple[float, np.ndarray, np.ndarray]:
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


def narrow_passages(
    points: Any, scene: Scene, robot_radius: float = 0.0, below: float = np.inf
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

    check_scene(scene)
    robot_radius = check_real("robot_radius", robot_radius, minimum=0.0)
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
        if width < narrowest[kind] and segments_intersect(P, Q, line[:-1], line[1:]).any():
            narrowest[kind] = float(width)
    return narrowest["pair"], narrowest["wall"]
