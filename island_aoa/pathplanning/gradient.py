"""The analytic gradient of the path cost of one decision vector, for the polish.

The cost (see :mod:`~island_aoa.pathplanning.cost`) is ``L (1 + omega P)``
with ``L`` the sampled polyline's length and ``P`` the obstacle, workspace
and speed penalties; the samples are ``XY = z M + offset`` and the speeds
``V = z S + offset'``, both linear in ``z``, so

    d cost / dz = M (d cost / dXY) + S (d cost / dV).

Every term is a composition of a squared segment distance, a clamp and a
sum, whose derivatives are exact almost everywhere (the clamped projection
parameter of a distance does not move its value to first order: the
envelope theorem).  Inside a polygon the signed distance is that of the
clipped chord's midpoint, whose clipping parameters move with the ends;
their derivatives are included.  The infeasibility step (a jump) has no
gradient: the polish uses ``infeasible_factor = 1``.  A curvature limit is
not covered (the polish falls back to finite differences).
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import ArrayLike

from .cost import SPEED_SOFT, PathCost

__all__ = ["value_and_gradient"]


def value_and_gradient(cost: PathCost, z: ArrayLike) -> tuple[float, np.ndarray]:
    """``(cost, gradient)`` of one decision vector ``(2k,)``, ignoring the infeasibility step.

    The value is the cost's own (``cost(z[None])`` with ``infeasible_factor = 1``);
    a curvature limit is not covered (ValueError).
    """
    if cost.max_curvature is not None:
        raise ValueError("the analytic gradient does not cover a curvature limit")
    z = cost._check(z, allow_1d=True)
    m = cost.samples
    xy = z @ cost._matrix + cost._offset
    X = np.stack([xy[:m], xy[m:]], axis=1)  # (m, 2)
    P, D = X[:-1], np.diff(X, axis=0)
    seg = np.hypot(D[:, 0], D[:, 1])
    length = float(seg.sum())
    unit = D / np.where(seg > 0, seg, 1.0)[:, None]
    d_length = np.zeros((m, 2))
    d_length[:-1] -= unit
    d_length[1:] += unit

    penalty_x = np.zeros((m, 2))  # d (penalty) / dX
    obstacle = _discs(cost, P, D, penalty_x) + _polygons(cost, P, D, penalty_x)
    outside = np.maximum(cost._lower_xy - xy, xy - cost._upper_xy)
    workspace = float(np.maximum(outside, 0.0) @ cost._outside_weights)
    sign = np.where(cost._lower_xy - xy > 0, -1.0, np.where(xy - cost._upper_xy > 0, 1.0, 0.0))
    penalty_xy = np.concatenate([penalty_x[:, 0], penalty_x[:, 1]]) + sign * cost._outside_weights

    # The speed penalty: mean over the samples of max(soft - v / L, 0) / soft.
    S, s_offset = cost._speed_map
    vxy = z @ S + s_offset
    v = np.hypot(vxy[:m], vxy[m:])
    safe_length = max(length, np.finfo(float).tiny)
    active = SPEED_SOFT - v / safe_length > 0
    speed = float(np.where(active, SPEED_SOFT - v / safe_length, 0.0).sum() / (m * SPEED_SOFT))
    coefficient = active / (m * SPEED_SOFT)
    direction = np.where(v > 0, 1.0 / np.where(v > 0, v, 1.0), 0.0)
    d_speed_v = -coefficient * direction / safe_length
    d_speed_vxy = np.concatenate([d_speed_v * vxy[:m], d_speed_v * vxy[m:]])
    d_speed_length = float((coefficient * v).sum()) / safe_length**2

    omega = cost.omega
    total = obstacle + workspace + speed
    value = length * (1.0 + omega * total)
    d_length_xy = np.concatenate([d_length[:, 0], d_length[:, 1]])
    d_xy = (1.0 + omega * total + length * omega * d_speed_length) * d_length_xy + length * omega * penalty_xy
    gradient = cost._matrix @ d_xy + S @ (length * omega * d_speed_vxy)
    return float(value), gradient


def _disc_pairs(cost: PathCost, P: np.ndarray, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(segment, disc)`` pairs that can touch: a k-d tree of the centres, queried round each midpoint.

    A segment lies within half its length of its midpoint, so a disc whose
    centre is farther than its grown radius plus that is clear of it.
    """
    from scipy.spatial import cKDTree

    tree = cost.__dict__.get("_disc_tree")
    if tree is None:
        tree = cKDTree(np.stack([cost._cx, cost._cy], axis=1))
        cost.__dict__["_disc_tree"] = tree
    half = 0.5 * np.sqrt(np.einsum("jk,jk->j", D, D))
    reach = (half + float(cost._r.max())) * (1 + 1e-9) + 1e-12
    found = tree.query_ball_point(P + 0.5 * D, reach)
    counts = np.fromiter(map(len, found), dtype=np.intp, count=len(found))
    total = int(counts.sum())
    discs = np.fromiter(itertools.chain.from_iterable(found), dtype=np.intp, count=total)
    return np.repeat(np.arange(len(P)), counts), discs


def _discs(cost: PathCost, P: np.ndarray, D: np.ndarray, out: np.ndarray) -> float:
    """The discs' penalty ``sum_o mean_j max(1 - d^2 / r^2, 0)``; its gradient is added to ``out``."""
    if not cost._r.size:
        return 0.0
    s = len(P)
    row, disc = _disc_pairs(cost, P, D)
    if not row.size:
        return 0.0
    c = np.stack([cost._cx[disc], cost._cy[disc]], axis=1)  # (pairs, 2)
    r2 = cost._r2[disc]
    p, d = P[row], D[row]
    len2 = np.einsum("jk,jk->j", d, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.einsum("jk,jk->j", c - p, d) / len2
    t = np.where(len2 > 0, np.clip(t, 0.0, 1.0), 0.0)
    near = p + t[:, None] * d - c  # X - c
    d2 = np.einsum("jk,jk->j", near, near)
    active = d2 < r2
    value = float(np.where(active, (r2 - d2) / r2, 0.0).sum() / s)
    g = np.where(active, -2.0 / (r2 * s), 0.0)[:, None] * near
    np.add.at(out, row, (1.0 - t)[:, None] * g)
    np.add.at(out, row + 1, t[:, None] * g)
    return value


def _polygons(cost: PathCost, P: np.ndarray, D: np.ndarray, out: np.ndarray) -> float:
    """The polygons' penalty ``sum mean 2 max(g - s, 0) / (rho + g)``; its gradient is added to ``out``.

    Only the (segment, polygon) pairs within the polygon's circumscribed disc
    grown by ``g`` can contribute; they go through the exact kernel together,
    each with its own (padded) polygon.
    """
    polys = cost._polygons
    if not polys:
        return 0.0
    s_count = len(P)
    grow = cost.robot_radius + cost.margin
    stack = cost._polygon_stack
    centres = np.array([poly.centre for poly in polys])
    reach = stack.radius + grow
    len2 = np.einsum("jk,jk->j", D, D)
    W = centres[None, :, :] - P[:, None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.einsum("jpk,jk->jp", W, D) / len2[:, None]
    t = np.where(len2[:, None] > 0, np.clip(t, 0.0, 1.0), 0.0)
    near = P[:, None, :] + t[..., None] * D[:, None, :] - centres[None]
    # A hair of slack: a dropped pair is certainly clear of the grown polygon.
    row, poly_index = np.nonzero(np.einsum("jpk,jpk->jp", near, near) < (reach * (1 + 1e-9)) ** 2)
    if not row.size:
        return 0.0
    signed, dP, dQ = _signed_with_gradient(
        P[row],
        P[row] + D[row],
        stack.vertices[poly_index],
        stack.edges[poly_index],
        stack.normals[poly_index],
        stack.offsets[poly_index],
    )
    active = grow - signed > 0
    weight = 2.0 / (stack.radius[poly_index] + grow) / s_count
    value = float(np.where(active, (grow - signed) * weight, 0.0).sum())
    coefficient = np.where(active, -weight, 0.0)[:, None]
    np.add.at(out, row, coefficient * dP)
    np.add.at(out, row + 1, coefficient * dQ)
    return value


def _point_to_edges(p: np.ndarray, V: np.ndarray, E: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Squared distances ``(c, v)`` from points ``p`` ``(c, 2)`` to their polygon's edges, and ``p - nearest``."""
    len2 = np.einsum("cvk,cvk->cv", E, E)
    t = np.clip(np.einsum("cvk,cvk->cv", p[:, None, :] - V, E) / len2, 0.0, 1.0)
    diff = p[:, None, :] - (V + t[..., None] * E)
    return np.einsum("cvk,cvk->cv", diff, diff), diff


def _signed_with_gradient(
    P: np.ndarray, Q: np.ndarray, V: np.ndarray, E: np.ndarray, N: np.ndarray, C: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The cost's signed segment-polygon distance and its gradient in ``P``, ``Q``, one polygon per row.

    The same numbers as ``cost._segment_polygons_signed``: ``V``, ``E``,
    ``N`` ``(c, v, 2)`` and ``C`` ``(c, v)`` are row ``i``'s polygon.
    """
    s = len(P)
    rows = np.arange(s)
    D = Q - P
    # Outside: the least of ends-to-edges and vertices-to-segment, and the gradient of the winner.
    d2p, diff_p = _point_to_edges(P, V, E)
    d2q, diff_q = _point_to_edges(Q, V, E)
    len2 = np.einsum("sk,sk->s", D, D)
    with np.errstate(divide="ignore", invalid="ignore"):
        tv = np.einsum("svk,sk->sv", V - P[:, None, :], D) / len2[:, None]
    tv = np.where(len2[:, None] > 0, np.clip(tv, 0.0, 1.0), 0.0)
    diff_v = P[:, None, :] + tv[..., None] * D[:, None, :] - V  # X - v
    d2v = np.einsum("svk,svk->sv", diff_v, diff_v)
    stacked = np.concatenate([d2p, d2q, d2v], axis=1)  # (s, 3v)
    k = np.argmin(stacked, axis=1)
    nv = V.shape[1]
    d2 = stacked[rows, k]
    dist = np.sqrt(d2)
    inv = np.where(dist > 0, 1.0 / np.where(dist > 0, dist, 1.0), 0.0)[:, None]
    gP = np.zeros((s, 2))
    gQ = np.zeros((s, 2))
    which, edge = np.divmod(k, nv)
    sel = which == 0
    gP[sel] = diff_p[rows[sel], edge[sel]] * inv[sel]
    sel = which == 1
    gQ[sel] = diff_q[rows[sel], edge[sel]] * inv[sel]
    sel = which == 2
    dv = diff_v[rows[sel], edge[sel]] * inv[sel]
    t_sel = tv[rows[sel], edge[sel]][:, None]
    gP[sel] = (1.0 - t_sel) * dv
    gQ[sel] = t_sel * dv
    # Crossing: Cyrus-Beck clipping against n.x <= c, minus the depth of the chord's midpoint.
    num = C - np.einsum("svk,sk->sv", N, P)
    den = np.einsum("svk,sk->sv", N, D)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = num / den
    enter = np.where(den < 0, ratio, -np.inf)
    leave = np.where(den > 0, ratio, np.inf)
    a = np.argmax(enter, axis=1)
    b = np.argmin(leave, axis=1)
    t0 = np.maximum(enter[rows, a], 0.0)
    t1 = np.minimum(leave[rows, b], 1.0)
    parallel_out = ((den == 0) & (num < 0)).any(axis=1)
    crosses = (t0 <= t1) & ~parallel_out
    signed = dist
    if crosses.any():
        tm = 0.5 * (t0 + t1)
        mid = P + tm[:, None] * D
        heights = np.einsum("svk,sk->sv", N, mid) - C  # < 0 inside every half-plane
        e = np.argmax(heights, axis=1)
        top = heights[rows, e]
        g = np.where((top < 0)[:, None], N[rows, e], 0.0)  # d signed / d mid
        gd = np.einsum("sk,sk->s", g, D)[:, None]
        inner_P = np.zeros((s, 2))
        inner_Q = np.zeros((s, 2))
        for t_end, edge_index, moving in ((t0, a, enter[rows, a] > 0), (t1, b, leave[rows, b] < 1)):
            n = N[rows, edge_index]
            nu, de = num[rows, edge_index][:, None], den[rows, edge_index][:, None]
            with np.errstate(divide="ignore", invalid="ignore"):
                dt_dP = np.where(moving[:, None], n * (nu - de) / de**2, 0.0)
                dt_dQ = np.where(moving[:, None], -nu * n / de**2, 0.0)
            # The end A = (1 - t) P + t Q of the clipped chord; mid = (A + B) / 2.
            inner_P += 0.5 * ((1.0 - t_end)[:, None] * g + gd * dt_dP)
            inner_Q += 0.5 * (t_end[:, None] * g + gd * dt_dQ)
        signed = np.where(crosses, np.minimum(top, 0.0), dist)
        gP = np.where(crosses[:, None], inner_P, gP)
        gQ = np.where(crosses[:, None], inner_Q, gQ)
    return signed, gP, gQ
