"""The tangent visibility graph of a round robot among grown disc and polygon obstacles.

Every obstacle grown by the robot radius ``R`` is described by circles: a
grown disc is the circle ``(c, r + R)``; a grown convex polygon is a circle of
radius ``R`` at each vertex (a point when ``R = 0``) joined by the polygon's
edges pushed out by ``R`` (the outer bitangents of consecutive vertex
circles).  The shortest path in the plane minus the open grown obstacles is a
chain of segments tangent to these circles joined by arcs of them, so the
graph holds

* nodes: start, goal, and the tangent points on the circles (one node per
  point circle);
* segment edges: start-goal, start/goal-to-circle tangents and the outer and
  inner bitangents of every pair of circles, each kept only if it enters no
  open grown obstacle;
* arc edges: between angularly consecutive tangent points on each circle,
  kept only if the arc enters no open grown obstacle (with overlapping
  obstacles, parts of a circle lie inside another obstacle and are cut).

Dropping an arc that is only partly free is exact: where two grown obstacles'
boundaries cross, the free space has a corner of less than 180 degrees, which
a shortest path never touches.

For the collision tests the open grown obstacles are split into *discs*
(the grown discs and the vertex discs of radius ``R``) and *cores* (for each
polygon, the convex hull of its pushed-out edges; the polygon itself when
``R = 0``): a grown polygon is its core together with its vertex discs.  Every
test is exact up to a tolerance ``tol`` of about ``1e-10`` of the scene's
size (a primitive enters an obstacle only if it comes closer than ``r - tol``,
or into the core shrunk by ``tol``), so that segments and arcs that touch an
obstacle by construction are not rejected by rounding.

Memory stays near ``O(b^2)`` for ``b`` circles: the candidate bitangents are
generated and tested in chunks, and each test looks only at the obstacles
registered in a uniform grid near the segment.  A segment is sampled every
``h`` (the grid's cell size) alternately from both ends; at each sample it is
tested exactly against the obstacles whose bounding box, widened by ``h/2``,
meets the sample's cell (which catches every obstacle the segment meets,
since each point of the segment lies within ``h/2`` of a sample); the first
hit ends its tests, so blocked segments, the great majority, cost a few
rounds.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from .geometry import ccw_polygon, segments_intersect, winding_signature

if TYPE_CHECKING:  # pragma: no cover
    from .scene import Scene

_TWO_PI = 2.0 * np.pi
#: Segments ``a + t d`` as four flat arrays ``(ax, ay, dx, dy)``.
_Segments = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
# (item, obstacle) pairs tested in one vectorised step; bounds the working memory.
_PAIR_BUDGET = 1_000_000
# Candidate bitangents generated and tested at once.
_SEGMENT_CHUNK = 400_000
# Tolerance of the collision tests, relative to the scene's size.
_RTOL = 1e-10
# How far the drawn path's tangent points sit outside their circles, relative to the scene's size.
_PUSH = 1e-12


class NoPathError(ValueError):
    """No collision-free path joins start and goal; the message says why.

    Raised by :func:`shortest_path` (and by the planner, which calls it before
    any optimisation) when overlapping obstacles wall the goal or the start in,
    when obstacles crossing the workspace walls seal it, or when the start or
    goal lies inside an obstacle grown by the robot radius.
    """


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


def _offset_hull(V: np.ndarray, R: float) -> np.ndarray:
    """Convex hull of the edges of the ccw polygon ``V`` pushed out by ``R`` (2v vertices, ccw)."""
    E = np.roll(V, -1, axis=0) - V
    n = np.stack([E[:, 1], -E[:, 0]], axis=1) / np.hypot(E[:, 0], E[:, 1])[:, None]  # outward
    n_prev = np.roll(n, 1, axis=0)
    hull = np.empty((2 * len(V), 2))
    hull[0::2] = V + R * n_prev  # end of the pushed-out edge arriving at vertex i
    hull[1::2] = V + R * n  # start of the pushed-out edge leaving vertex i
    return hull


class _Obstacles:
    """The open grown obstacles as discs and convex cores, for exact tests with tolerance ``tol``."""

    def __init__(self, scene: Scene, R: float, tol: float):
        obstacles = np.asarray(scene.obstacles, dtype=float)
        centres = [obstacles[:, :2]]
        radii = [obstacles[:, 2] + R]
        cores = []
        for polygon in scene.polygons:
            V = ccw_polygon(polygon)
            if R > 0:
                centres.append(V)
                radii.append(np.full(len(V), R))
                cores.append(_offset_hull(V, R))
            else:
                cores.append(V)
        self.tol = tol
        self.disc_c = np.vstack(centres)
        self.disc_r = np.concatenate(radii)
        self.n_discs = len(self.disc_r)
        shrunk = np.maximum(self.disc_r - tol, 0.0)
        self.disc_r2 = shrunk * shrunk
        self.disc_x = np.ascontiguousarray(self.disc_c[:, 0])
        self.disc_y = np.ascontiguousarray(self.disc_c[:, 1])
        self.n_cores = len(cores)
        m = max((len(c) for c in cores), default=3)
        # Half-planes n.x < h of each core shrunk by tol; padding edges (n = 0, h = 1) always hold.
        self.core_n = np.zeros((self.n_cores, m, 2))
        self.core_h = np.ones((self.n_cores, m))
        self.core_a = np.zeros((self.n_cores, m, 2))  # shrunk edges a -> b
        self.core_b = np.zeros((self.n_cores, m, 2))
        self.core_real = np.zeros((self.n_cores, m), dtype=bool)
        # Bounding circles of the cores (vertex mean, farthest vertex, a little slack).
        self.core_cx = np.zeros(self.n_cores)
        self.core_cy = np.zeros(self.n_cores)
        self.core_r2 = np.zeros(self.n_cores)
        boxes = [np.column_stack([self.disc_c - self.disc_r[:, None], self.disc_c + self.disc_r[:, None]])]
        for k, V in enumerate(cores):
            v = len(V)
            E = np.roll(V, -1, axis=0) - V
            nrm = np.stack([E[:, 1], -E[:, 0]], axis=1) / np.hypot(E[:, 0], E[:, 1])[:, None]
            h = np.einsum("ij,ij->i", nrm, V) - tol
            # Vertex i of the shrunk core: where shrunk edge lines i - 1 and i meet.
            n0, h0 = np.roll(nrm, 1, axis=0), np.roll(h, 1)
            det = n0[:, 0] * nrm[:, 1] - n0[:, 1] * nrm[:, 0]
            sv = np.stack(
                [(h0 * nrm[:, 1] - h * n0[:, 1]) / det, (n0[:, 0] * h - nrm[:, 0] * h0) / det], axis=1
            )
            self.core_n[k, :v] = nrm
            self.core_h[k, :v] = h
            self.core_a[k, :v] = sv
            self.core_b[k, :v] = np.roll(sv, -1, axis=0)
            self.core_real[k, :v] = True
            mid = V.mean(axis=0)
            self.core_cx[k], self.core_cy[k] = mid
            self.core_r2[k] = (float(np.max(np.hypot(*(V - mid).T))) * (1 + 1e-9) + tol) ** 2
            boxes.append(np.concatenate([V.min(axis=0), V.max(axis=0)])[None, :])
        box = np.vstack(boxes)  # (x0, y0, x1, y1)
        self.boxes = box[:, [0, 2, 1, 3]]  # (x0, x1, y0, y1)

    # ---- segments ------------------------------------------------------
    def segments_hit(self, seg: _Segments, idx: np.ndarray, prim: np.ndarray) -> np.ndarray:
        """Whether segments ``idx`` of ``seg`` enter obstacle primitives ``prim`` (pairwise, 1-D).

        ``seg`` is ``(ax, ay, dx, dy)``, the segments ``a + t d`` as four 1-D arrays;
        each is gathered once per pair (the hot loop of the graph's construction).
        """
        if self.n_cores == 0:
            return self._segments_hit_discs(seg, idx, prim)
        out = np.zeros(prim.shape, dtype=bool)
        is_disc = prim < self.n_discs
        if is_disc.any():
            out[is_disc] = self._segments_hit_discs(seg, idx[is_disc], prim[is_disc])
        if not is_disc.all():
            sel = ~is_disc
            out[sel] = self._segments_hit_cores(seg, idx[sel], prim[sel] - self.n_discs)
        return out

    def _segments_hit_discs(self, seg: _Segments, idx: np.ndarray, k: np.ndarray) -> np.ndarray:
        # The clamped-projection distance of segment_sq_distances, written out on 1-D gathers.
        ax, ay, dx, dy = (v[idx] for v in seg)
        wx = self.disc_x[k] - ax
        wy = self.disc_y[k] - ay
        len2 = dx * dx + dy * dy
        t = (wx * dx + wy * dy) / np.where(len2 > 0, len2, 1.0)
        np.clip(t, 0.0, 1.0, out=t)
        wx -= t * dx
        wy -= t * dy
        return wx * wx + wy * wy < self.disc_r2[k]

    def _segments_hit_cores(self, seg: _Segments, idx: np.ndarray, k: np.ndarray) -> np.ndarray:
        ax, ay, dx, dy = (v[idx] for v in seg)
        # Only segments that reach the core's bounding circle need the half-plane test.
        wx = self.core_cx[k] - ax
        wy = self.core_cy[k] - ay
        len2 = dx * dx + dy * dy
        t = np.clip((wx * dx + wy * dy) / np.where(len2 > 0, len2, 1.0), 0.0, 1.0)
        wx -= t * dx
        wy -= t * dy
        out = wx * wx + wy * wy < self.core_r2[k]
        near = np.flatnonzero(out)
        if not near.size:
            return out
        ax, ay, dx, dy, k = ax[near], ay[near], dx[near], dy[near], k[near]
        n, h = self.core_n[k], self.core_h[k]  # (p, m, 2), (p, m)
        room = h - (n[..., 0] * ax[:, None] + n[..., 1] * ay[:, None])  # need t * rate < room
        rate = n[..., 0] * dx[:, None] + n[..., 1] * dy[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = room / rate
        lo = np.maximum(np.where(rate < 0, t, -np.inf).max(axis=1), 0.0)
        hi = np.minimum(np.where(rate > 0, t, np.inf).min(axis=1), 1.0)
        parallel_out = np.any((rate == 0) & (room <= 0), axis=1)
        out[near] = (lo < hi) & ~parallel_out
        return out

    # ---- arcs ----------------------------------------------------------
    def arcs_hit(
        self, C: np.ndarray, rho: np.ndarray, start: np.ndarray, sweep: np.ndarray, prim: np.ndarray
    ) -> np.ndarray:
        """Whether ccw arcs (centre, radius, start angle, sweep >= 0) enter primitives ``prim``."""
        out = np.zeros(prim.shape, dtype=bool)
        is_disc = prim < self.n_discs
        if is_disc.any():
            k = prim[is_disc]
            c, r, a0, sw = C[is_disc], rho[is_disc], start[is_disc], sweep[is_disc]
            w = self.disc_c[k] - c
            dist = np.hypot(w[:, 0], w[:, 1])
            phi = np.arctan2(w[:, 1], w[:, 0])
            toward = np.mod(phi - a0, _TWO_PI) <= sw
            nearest2 = (dist - r) ** 2
            ends2 = np.minimum(
                r * r + dist * dist - 2 * r * dist * np.cos(phi - a0),
                r * r + dist * dist - 2 * r * dist * np.cos(phi - a0 - sw),
            )
            d2 = np.where(toward, nearest2, np.maximum(ends2, 0.0))
            out[is_disc] = d2 < self.disc_r2[k]
        if not is_disc.all():
            sel = ~is_disc
            k = prim[sel] - self.n_discs
            c, r, a0, sw = C[sel], rho[sel], start[sel], sweep[sel]
            n, h = self.core_n[k], self.core_h[k]
            ends = []
            for ang in (a0, a0 + sw):
                p = c + r[:, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)
                ends.append(np.all(np.einsum("pmi,pi->pm", n, p) < h, axis=1))
            # Or the circle crosses a shrunk edge at an angle inside the arc.
            a, b = self.core_a[k], self.core_b[k]
            d = b - a
            f = a - c[:, None, :]
            qa = np.einsum("pmi,pmi->pm", d, d)
            qb = 2 * np.einsum("pmi,pmi->pm", f, d)
            qc = np.einsum("pmi,pmi->pm", f, f) - (r * r)[:, None]
            disc = qb * qb - 4 * qa * qc
            root = np.sqrt(np.maximum(disc, 0.0))
            cross = np.zeros(disc.shape, dtype=bool)
            ok = self.core_real[k] & (disc >= 0) & (qa > 0)
            with np.errstate(divide="ignore", invalid="ignore"):
                for sign in (-1.0, 1.0):
                    t = (-qb + sign * root) / (2 * qa)
                    px = f[..., 0] + t * d[..., 0]
                    py = f[..., 1] + t * d[..., 1]
                    on_arc = np.mod(np.arctan2(py, px) - a0[:, None], _TWO_PI) <= sw[:, None]
                    cross |= ok & (t >= 0) & (t <= 1) & on_arc
            out[sel] = ends[0] | ends[1] | cross.any(axis=1)
        return out


class _Grid:
    """A uniform grid; each cell lists the obstacles whose box, widened by ``h / 2``, meets it."""

    def __init__(self, boxes: np.ndarray, extra_points: np.ndarray):
        lo = np.minimum(boxes[:, [0, 2]].min(axis=0), extra_points.min(axis=0))
        hi = np.maximum(boxes[:, [1, 3]].max(axis=0), extra_points.max(axis=0))
        extent = float(np.max(hi - lo))
        sizes = np.maximum(boxes[:, 1] - boxes[:, 0], boxes[:, 3] - boxes[:, 2])
        h = max(float(np.median(sizes)), extent / 128.0, 1e-12 * (1.0 + extent))
        shape = np.maximum(np.ceil((hi - lo) / h).astype(int), 1)
        self.lo, self.h, self.shape = lo, h, shape
        ix0 = self._index(boxes[:, 0] - h / 2, 0)
        ix1 = self._index(boxes[:, 1] + h / 2, 0)
        iy0 = self._index(boxes[:, 2] - h / 2, 1)
        iy1 = self._index(boxes[:, 3] + h / 2, 1)
        nx, ny = ix1 - ix0 + 1, iy1 - iy0 + 1
        counts = nx * ny
        owner = np.repeat(np.arange(len(boxes)), counts)
        local = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
        cx = ix0[owner] + local % nx[owner]
        cy = iy0[owner] + local // nx[owner]
        cell = cx * shape[1] + cy
        order = np.argsort(cell, kind="stable")
        self.ids = owner[order]
        self.offsets = np.zeros(shape[0] * shape[1] + 1, dtype=np.int64)
        np.cumsum(np.bincount(cell, minlength=shape[0] * shape[1]), out=self.offsets[1:])

    def _index(self, x: np.ndarray, axis: int) -> np.ndarray:
        i = np.floor((np.asarray(x) - self.lo[axis]) / self.h).astype(np.int64)
        return np.clip(i, 0, self.shape[axis] - 1)

    def cells(self, points: np.ndarray) -> np.ndarray:
        return self._index(points[:, 0], 0) * self.shape[1] + self._index(points[:, 1], 1)


def _blocked(
    grid: _Grid,
    lengths: np.ndarray,
    sample: Callable[[np.ndarray, np.ndarray], np.ndarray],
    test: Callable[[np.ndarray, np.ndarray], np.ndarray],
) -> np.ndarray:
    """Which items (segments or arcs of ``lengths``) enter an obstacle.

    ``sample(idx, s)`` gives the points at arc length ``s`` along items
    ``idx``; ``test(idx, prim)`` the exact pairwise test.  Each round tests
    every live item at one more window of length ``h`` (alternately from its
    two ends) against the obstacles listed in that window's cell.
    """
    h = grid.h
    windows = np.maximum(np.ceil(lengths / h).astype(np.int64), 1)
    hit = np.zeros(lengths.shape, dtype=bool)
    alive = np.arange(lengths.size)
    r = 0
    while alive.size:
        w = windows[alive]
        alive = alive[r < w]
        if not alive.size:
            break
        w = windows[alive]
        k = np.where(r % 2 == 0, r // 2, w - 1 - r // 2)
        s = np.minimum((k + 0.5) * h, lengths[alive])
        cells = grid.cells(sample(alive, s))
        counts = grid.offsets[cells + 1] - grid.offsets[cells]
        has = counts > 0
        alive_c, cells, counts = alive[has], cells[has], counts[has]
        ends = np.cumsum(counts)
        bounds = np.searchsorted(
            ends, np.arange(_PAIR_BUDGET, int(ends[-1]) if ends.size else 0, _PAIR_BUDGET)
        )
        for part in np.split(np.arange(alive_c.size), np.unique(bounds)):
            if not part.size:
                continue
            cnt = counts[part]
            item = np.repeat(alive_c[part], cnt)
            first = np.repeat(grid.offsets[cells[part]] - (np.cumsum(cnt) - cnt), cnt)
            prim = grid.ids[first + np.arange(cnt.sum())]
            hits = test(item, prim)
            hit[item[hits]] = True
        alive = alive[~hit[alive]]
        r += 1
    return hit


class TangentGraph:
    """The tangent visibility graph of one scene and robot radius, built once, solved many times.

    Parameters
    ----------
    scene : Scene
    robot_radius : float
        ``>= 0``; the obstacles are grown by it, the walls are not.
    """

    def __init__(self, scene: Scene, robot_radius: float = 0.0) -> None:
        self.scene = scene
        self.robot_radius = float(robot_radius)
        start = np.asarray(scene.start, dtype=float)
        goal = np.asarray(scene.goal, dtype=float)
        bounds = np.asarray(scene.bounds, dtype=float)
        self._circles(scene, self.robot_radius, np.vstack([start, goal, bounds.T]))
        segments = self._visible_segments(start, goal)
        seg_u, seg_v, node_circle, node_angle, first_real = self._nodes(segments, start, goal)
        arcs = self._free_arcs(node_circle, node_angle, first_real)
        self._edge_table(seg_u, seg_v, segments[4], node_circle, arcs)
        self._workspace_flags(bounds)

    def _circles(self, scene: Scene, R: float, extra_points: np.ndarray) -> None:
        """The circles of the grown obstacles, the tolerance, the exact tests and the grid over them."""
        obstacles = np.asarray(scene.obstacles, dtype=float)
        circle_c = [obstacles[:, :2]]
        circle_r = [obstacles[:, 2] + R]
        for polygon in scene.polygons:
            V = ccw_polygon(polygon)
            circle_c.append(V)
            circle_r.append(np.full(len(V), R))
        cc = np.vstack(circle_c)
        cr = np.concatenate(circle_r)
        scale = max(
            1.0,
            float(np.abs(extra_points).max()),
            float(np.abs(cc).max()) if cc.size else 0.0,
            float(cr.max()) if cr.size else 0.0,
        )
        self.tol = _RTOL * scale
        self.scale = scale
        self.circle_c, self.circle_r = cc, cr
        self.obstacles = _Obstacles(scene, R, self.tol)
        self.has_obstacles = self.obstacles.n_discs + self.obstacles.n_cores > 0
        self.grid = _Grid(self.obstacles.boxes, extra_points) if self.has_obstacles else None

    def _visible_segments(self, start: np.ndarray, goal: np.ndarray) -> tuple[np.ndarray, ...]:
        """The free segments as end slots ``(ci, ai, cj, aj, length)``: circle -1 is start, -2 goal."""
        cc, cr = self.circle_c, self.circle_r
        nc = len(cr)
        parts: list[tuple[np.ndarray, ...]] = []

        def keep(ci: Any, ai: Any, cj: Any, aj: Any) -> None:
            ci, ai, cj, aj = (np.asarray(x).ravel() for x in (ci, ai, cj, aj))
            A = self._slot_xy(ci, ai, start, goal)
            B = self._slot_xy(cj, aj, start, goal)
            ok = ~self._segments_blocked(A, B)
            D = B[ok] - A[ok]
            parts.append((ci[ok], ai[ok], cj[ok], aj[ok], np.hypot(D[:, 0], D[:, 1])))

        keep([-1], [0.0], [-2], [0.0])
        if nc:
            for label, p in ((-1, start), (-2, goal)):
                v = p - cc
                dist = np.hypot(v[:, 0], v[:, 1])
                base = np.arctan2(v[:, 1], v[:, 0])
                half = np.arccos(np.clip(cr / np.where(dist > 0, dist, 1.0), -1.0, 1.0))
                point = cr == 0
                two = np.flatnonzero(~point)
                one = np.flatnonzero(point)
                ci = np.concatenate([two, two, one])
                ai = np.concatenate([base[two] + half[two], base[two] - half[two], np.zeros(one.size)])
                keep(np.full(ci.size, label), np.zeros(ci.size), ci, ai)
            for i, j in _pair_blocks(nc):
                self._bitangents(i, j, keep)
        return tuple(np.concatenate(c) for c in zip(*parts, strict=True))

    def _bitangents(self, i: np.ndarray, j: np.ndarray, keep: Callable[..., None]) -> None:
        """The outer and inner bitangents of circle pairs ``(i, j)``, each handed to ``keep``."""
        cc, cr = self.circle_c, self.circle_r
        delta = cc[j] - cc[i]
        dist = np.hypot(delta[:, 0], delta[:, 1])
        base = np.arctan2(delta[:, 1], delta[:, 0])
        ri, rj = cr[i], cr[j]
        zero = (ri == 0) | (rj == 0)
        with np.errstate(invalid="ignore", divide="ignore"):
            outer_ok = dist > np.abs(ri - rj)
            inner_ok = (dist > ri + rj) & ~zero  # with a point circle inner == outer
            outer = np.arccos(np.clip((ri - rj) / dist, -1.0, 1.0))
            inner = np.arccos(np.clip((ri + rj) / dist, -1.0, 1.0))
        # Outer: the same normal n at both ends; inner: opposite normals.
        for ok, ang_i, ang_j in (
            (outer_ok, base + outer, base + outer),
            (outer_ok & ~((ri == 0) & (rj == 0)), base - outer, base - outer),
            (inner_ok, base + inner, base + inner + np.pi),
            (inner_ok, base - inner, base - inner + np.pi),
        ):
            keep(i[ok], ang_i[ok], j[ok], ang_j[ok])

    def _nodes(
        self, segments: tuple[np.ndarray, ...], start: np.ndarray, goal: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int]:
        """Nodes: start 0, goal 1, one per point circle, one per tangent slot on a real circle.

        Sets ``node_xy`` and ``n_nodes``; returns the segments' end nodes, each
        node's circle and angle, and the first node on a real circle.
        """
        seg_ci, seg_ai, seg_cj, seg_aj, seg_len = segments
        cc, cr = self.circle_c, self.circle_r
        slot_c = np.concatenate([seg_ci, seg_cj])
        slot_a = np.mod(np.concatenate([seg_ai, seg_aj]), _TWO_PI)
        slot_node = np.empty(slot_c.size, dtype=np.int64)
        slot_node[slot_c == -1] = 0
        slot_node[slot_c == -2] = 1
        on_circle = slot_c >= 0
        is_point = np.zeros(slot_c.size, dtype=bool)
        is_point[on_circle] = cr[slot_c[on_circle]] == 0
        point_circles = np.unique(slot_c[is_point])
        slot_node[is_point] = 2 + np.searchsorted(point_circles, slot_c[is_point])
        real = np.flatnonzero(on_circle & ~is_point)
        first_real = 2 + point_circles.size
        # Sort the real slots by (circle, angle): consecutive ones are joined by arcs.
        order = real[np.lexsort((slot_a[real], slot_c[real]))]
        slot_node[order] = first_real + np.arange(order.size)
        n = first_real + order.size
        node_xy = np.empty((n, 2))
        node_xy[0], node_xy[1] = start, goal
        node_xy[2:first_real] = cc[point_circles]
        node_circle = np.full(n, -1, dtype=np.int64)
        node_angle = np.zeros(n)
        node_circle[2:first_real] = point_circles
        node_circle[first_real:] = slot_c[order]
        node_angle[first_real:] = slot_a[order]
        node_xy[first_real:] = self._slot_xy(slot_c[order], slot_a[order], start, goal)
        self.n_nodes, self.node_xy = n, node_xy
        m = seg_len.size
        return slot_node[:m], slot_node[m:], node_circle, node_angle, first_real

    def _free_arcs(
        self, node_circle: np.ndarray, node_angle: np.ndarray, first_real: int
    ) -> tuple[np.ndarray, ...]:
        """Free arcs ``(u, v, circle, start, sweep, radius)`` between consecutive nodes of each real circle."""
        ids = np.arange(first_real, self.n_nodes)
        circ = node_circle[ids]
        if ids.size:
            new_circle = np.r_[True, circ[1:] != circ[:-1]]
            group_start = np.maximum.accumulate(np.where(new_circle, np.arange(ids.size), 0))
            last = np.r_[circ[1:] != circ[:-1], True]
            nxt = np.where(last, group_start, np.arange(ids.size) + 1)
            size = np.bincount(np.cumsum(new_circle) - 1)[np.cumsum(new_circle) - 1]
            has_arc = size >= 2
            arc_u = ids[has_arc]
            arc_v = ids[nxt[has_arc]]
        else:
            arc_u = arc_v = np.zeros(0, dtype=np.int64)
        arc_circle = node_circle[arc_u]
        arc_start = node_angle[arc_u]
        arc_sweep = np.mod(node_angle[arc_v] - arc_start, _TWO_PI)
        arc_rho = self.circle_r[arc_circle] if arc_circle.size else np.zeros(0)
        if arc_u.size and self.has_obstacles:
            arc_ok = ~self._arcs_blocked(self.circle_c[arc_circle], arc_rho, arc_start, arc_sweep)
        else:
            arc_ok = np.ones(arc_u.size, dtype=bool)
        return tuple(a[arc_ok] for a in (arc_u, arc_v, arc_circle, arc_start, arc_sweep, arc_rho))

    def _edge_table(
        self,
        seg_u: np.ndarray,
        seg_v: np.ndarray,
        seg_len: np.ndarray,
        node_circle: np.ndarray,
        arcs: tuple[np.ndarray, ...],
    ) -> None:
        """The edge table (segments, then arcs) and the nodes as drawn."""
        cc, cr = self.circle_c, self.circle_r
        arc_u, arc_v, arc_circle, arc_start, arc_sweep, arc_rho = arcs
        # Drawn copies of the nodes, pushed off their circles by a hair so that rounding
        # cannot put the drawn polyline inside the obstacle it is tangent to.
        self.drawn_xy = self.node_xy.copy()
        lift = node_circle >= 0
        lift[lift] = cr[node_circle[lift]] > 0
        k = node_circle[lift]
        outward = self.node_xy[lift] - cc[k]
        self.drawn_xy[lift] = cc[k] + outward * ((cr[k] + _PUSH * self.scale) / cr[k])[:, None]
        self.n_seg = seg_u.size
        self.edge_u = np.concatenate([seg_u, arc_u])
        self.edge_v = np.concatenate([seg_v, arc_v])
        self.edge_len = np.concatenate([seg_len, arc_rho * arc_sweep])
        self.arc_circle, self.arc_start, self.arc_sweep = arc_circle, arc_start, arc_sweep
        self.arc_rho = arc_rho

    def _workspace_flags(self, bounds: np.ndarray) -> None:
        """Which edges lie inside the workspace: both end nodes, and the arc's bounding box."""
        lower, upper = bounds[:, 0], bounds[:, 1]
        eps = 1e-12 * self.scale
        node_inside = np.all((self.node_xy >= lower - eps) & (self.node_xy <= upper + eps), axis=1)
        arc_circle = self.arc_circle
        x0, x1, y0, y1 = _arc_boxes(
            self.circle_c[arc_circle] if arc_circle.size else np.zeros((0, 2)),
            self.arc_rho,
            self.arc_start,
            self.arc_sweep,
        )
        arc_inside = (
            (x0 >= lower[0] - eps) & (x1 <= upper[0] + eps) & (y0 >= lower[1] - eps) & (y1 <= upper[1] + eps)
        )
        self.edge_inside = np.concatenate([np.ones(self.n_seg, dtype=bool), arc_inside])
        self.edge_inside &= node_inside[self.edge_u] & node_inside[self.edge_v]

    # ---- geometry helpers ----------------------------------------------
    def _slot_xy(
        self, circle: np.ndarray, angle: np.ndarray, start: np.ndarray, goal: np.ndarray
    ) -> np.ndarray:
        c = circle >= 0
        if c.all():  # bitangents: no start or goal slot
            r = self.circle_r[circle]
            out = self.circle_c[circle].copy()
            out[:, 0] += r * np.cos(angle)
            out[:, 1] += r * np.sin(angle)
            return out
        out = np.empty((circle.size, 2))
        out[circle == -1] = start
        out[circle == -2] = goal
        k = circle[c]
        out[c] = self.circle_c[k] + self.circle_r[k][:, None] * np.stack(
            [np.cos(angle[c]), np.sin(angle[c])], axis=1
        )
        return out

    def _segments_blocked(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        if self.grid is None or not A.shape[0]:
            return np.zeros(A.shape[0], dtype=bool)
        D = B - A
        L = np.hypot(D[:, 0], D[:, 1])
        unit = D / np.where(L > 0, L, 1.0)[:, None]
        ax, ay, dx, dy = (np.ascontiguousarray(v) for v in (A[:, 0], A[:, 1], D[:, 0], D[:, 1]))
        seg: _Segments = (ax, ay, dx, dy)

        def sample(idx: np.ndarray, s: np.ndarray) -> np.ndarray:
            return A[idx] + s[:, None] * unit[idx]

        def test(idx: np.ndarray, prim: np.ndarray) -> np.ndarray:
            return self.obstacles.segments_hit(seg, idx, prim)

        return _blocked(self.grid, L, sample, test)

    def _arcs_blocked(
        self, C: np.ndarray, rho: np.ndarray, start: np.ndarray, sweep: np.ndarray
    ) -> np.ndarray:
        assert self.grid is not None

        def sample(idx: np.ndarray, s: np.ndarray) -> np.ndarray:
            ang = start[idx] + s / rho[idx]
            return C[idx] + rho[idx][:, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)

        def test(idx: np.ndarray, prim: np.ndarray) -> np.ndarray:
            return self.obstacles.arcs_hit(C[idx], rho[idx], start[idx], sweep[idx], prim)

        return _blocked(self.grid, rho * sweep, sample, test)

    # ---- solving -------------------------------------------------------
    def _barrier_free(self, barriers: np.ndarray | None) -> np.ndarray:
        """Mask of the edges that cross or touch none of the barrier segments."""
        free = np.ones(self.edge_u.size, dtype=bool)
        if barriers is None:
            return free
        barriers = np.asarray(barriers, dtype=float).reshape(-1, 2, 2)
        if not barriers.size:
            return free
        P, Q = barriers[:, 0], barriers[:, 1]
        xy = self.node_xy
        s = self.n_seg
        free[:s] = ~segments_intersect(xy[self.edge_u[:s]], xy[self.edge_v[:s]], P, Q).any(axis=1)
        if self.edge_u.size > s:
            free[s:] = ~_arcs_intersect(
                self.circle_c[self.arc_circle],
                self.circle_r[self.arc_circle],
                self.arc_start,
                self.arc_sweep,
                P,
                Q,
            ).any(axis=1)
        return free

    def _dijkstra(self, keep: np.ndarray) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        n = self.n_nodes
        u, v, w = self.edge_u[keep], self.edge_v[keep], self.edge_len[keep]
        eid = np.flatnonzero(keep)
        a, b = np.minimum(u, v), np.maximum(u, v)
        # One edge per node pair, the shortest (two arcs can join the same pair).
        order = np.lexsort((w, b, a))
        key = a[order] * n + b[order]
        first = np.r_[True, key[1:] != key[:-1]]
        order = order[first]
        a, b, w, eid, key = a[order], b[order], w[order], eid[order], key[first]
        # Zero-length edges (a start on a circle, arcs at a shared tangent point)
        # stay explicit entries: csgraph treats stored zeros of a sparse matrix as edges.
        graph = csr_matrix(
            (np.concatenate([w, w]), (np.concatenate([a, b]), np.concatenate([b, a]))), shape=(n, n)
        )
        dist, pred = dijkstra(graph, directed=True, indices=0, return_predecessors=True)
        return float(dist[1]), pred, key, eid

    @staticmethod
    def _node_path(pred: np.ndarray) -> list[int]:
        seq = [1]
        while seq[-1] != 0:
            seq.append(int(pred[seq[-1]]))
        return seq[::-1]

    def solve(
        self,
        *,
        respect_bounds: bool = True,
        barriers: np.ndarray | None = None,
        arc_step: float = np.radians(3.0),
    ) -> ShortestPath:
        """The shortest path on the graph (see :func:`~island_aoa.pathplanning.exact.shortest_path`)."""
        R = self.robot_radius
        allowed = self._barrier_free(barriers)
        crossing = " that crosses none of the barriers" if barriers is not None else ""
        free_length, pred, key, eid = self._dijkstra(allowed)
        if not np.isfinite(free_length):
            grown = f" grown by the robot radius {R:g}" if R > 0 else ""
            raise NoPathError(
                f"no collision-free path from start to goal{crossing}: the obstacles{grown} "
                f"(overlapping ones join into walls) enclose the start or the goal"
            )
        seq = self._node_path(pred)
        edges = self._path_edges(seq, key, eid)
        bounds_active = False
        length = free_length
        if respect_bounds and not np.all(self.edge_inside[edges]):
            bounds_active = True
            length, pred, key, eid = self._dijkstra(allowed & self.edge_inside)
            if not np.isfinite(length):
                raise NoPathError(
                    f"no collision-free path from start to goal{crossing} inside the workspace bounds: "
                    f"obstacles crossing the walls close every way through"
                )
            seq = self._node_path(pred)
            edges = self._path_edges(seq, key, eid)
        return self._assemble(seq, edges, length, free_length, bounds_active, arc_step)

    def _path_edges(self, seq: list[int], key: np.ndarray, eid: np.ndarray) -> np.ndarray:
        nodes = np.asarray(seq)
        a = np.minimum(nodes[:-1], nodes[1:])
        b = np.maximum(nodes[:-1], nodes[1:])
        return eid[np.searchsorted(key, a * self.n_nodes + b)]

    def _assemble(
        self,
        seq: list[int],
        edges: np.ndarray,
        length: float,
        free_length: float,
        bounds_active: bool,
        arc_step: float,
    ) -> ShortestPath:
        xy = self.drawn_xy
        points = [xy[seq[0]][None, :]]
        is_segment = edges < self.n_seg
        for a, c, e in zip(seq[:-1], seq[1:], edges, strict=False):
            if e < self.n_seg:
                points.append(xy[c][None, :])
                continue
            k = e - self.n_seg
            circle = self.arc_circle[k]
            if self.edge_u[e] == a:
                start_angle, sweep = self.arc_start[k], self.arc_sweep[k]
            else:
                start_angle, sweep = self.arc_start[k] + self.arc_sweep[k], -self.arc_sweep[k]
            if sweep == 0:
                continue
            lifted = self.circle_r[circle] + _PUSH * self.scale
            pts = _sample_arc(self.circle_c[circle], lifted, start_angle, sweep, arc_step)
            pts[-1] = xy[c]
            points.append(pts)
        drawn = _drop_repeats(np.vstack(points), 1e-12 * self.scale)
        junctions = (
            [0] + [i for i in range(1, len(seq) - 1) if is_segment[i - 1] or is_segment[i]] + [len(seq) - 1]
        )
        nodes = _drop_repeats(self.node_xy[[seq[i] for i in junctions]], 1e-12 * self.scale)
        drawn.setflags(write=False)
        nodes.setflags(write=False)
        return ShortestPath(
            length=float(length),
            points=drawn,
            nodes=nodes,
            bounds_active=bounds_active,
            unconstrained_length=float(free_length),
            signature=winding_signature(drawn, self.scene),
            robot_radius=self.robot_radius,
        )


def _pair_blocks(nc: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Circle pairs ``i < j`` in blocks of rows of at most about ``_SEGMENT_CHUNK / 4`` pairs, one at a time."""
    row = 0
    while row < nc - 1:
        stop = row + 1
        count = nc - 1 - row
        while stop < nc - 1 and count + (nc - 1 - stop) <= _SEGMENT_CHUNK // 4:
            count += nc - 1 - stop
            stop += 1
        i = np.repeat(np.arange(row, stop), nc - 1 - np.arange(row, stop))
        j = np.concatenate([np.arange(a + 1, nc) for a in range(row, stop)])
        yield i, j
        row = stop


def _drop_repeats(points: np.ndarray, eps: float) -> np.ndarray:
    """``points`` without those within ``eps`` of their predecessor (zero-length tangents); ends kept exact."""
    step = np.hypot(*np.diff(points, axis=0).T)
    out = points[np.r_[True, step > eps]].copy()
    out[-1] = points[-1]
    return out


def _arc_boxes(
    C: np.ndarray, rho: np.ndarray, start: np.ndarray, sweep: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Axis-aligned bounding boxes ``(x0, x1, y0, y1)`` of ccw arcs (sweep >= 0)."""
    end = start + sweep
    xs = [np.cos(start), np.cos(end)]
    ys = [np.sin(start), np.sin(end)]
    for k, (ux, uy) in enumerate([(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (0.0, -1.0)]):
        reached = np.mod(k * np.pi / 2 - start, _TWO_PI) <= sweep
        xs.append(np.where(reached, ux, xs[0]))
        ys.append(np.where(reached, uy, ys[0]))
    X = np.stack(xs)
    Y = np.stack(ys)
    cx = C[:, 0] if len(C) else np.zeros(0)
    cy = C[:, 1] if len(C) else np.zeros(0)
    return (
        cx + rho * X.min(axis=0),
        cx + rho * X.max(axis=0),
        cy + rho * Y.min(axis=0),
        cy + rho * Y.max(axis=0),
    )


def _sample_arc(
    centre: np.ndarray, radius: float, start_angle: float, sweep: float, max_step: float
) -> np.ndarray:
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


def _arcs_intersect(
    centres: np.ndarray, radii: np.ndarray, start: np.ndarray, sweep: np.ndarray, P: np.ndarray, Q: np.ndarray
) -> np.ndarray:
    """``(E, w)``: counter-clockwise arcs (sweep >= 0) meet segments ``P[j] Q[j]``."""
    d = (Q - P)[None, :, :]
    f = P[None, :, :] - centres[:, None, :]
    a = np.einsum("...i,...i->...", d, d)
    b = 2 * np.einsum("...i,...i->...", f, d)
    c = np.einsum("...i,...i->...", f, f) - radii[:, None] ** 2
    disc = b * b - 4 * a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    hit = np.zeros(disc.shape, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for sign in (-1.0, 1.0):
            t = (-b + sign * root) / (2 * a)
            point = f + t[..., None] * d
            angle = np.arctan2(point[..., 1], point[..., 0])
            on_arc = np.mod(angle - start[:, None], _TWO_PI) <= sweep[:, None]
            hit |= (disc >= 0) & (t >= 0) & (t <= 1) & on_arc
    return hit
