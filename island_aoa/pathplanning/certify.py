"""What can be proven about a returned spline path: its clearance, its speed and its curvature.

The path of a decision vector is a cubic spline in the parameter ``t`` in
``[0, 1]`` (see :mod:`~island_aoa.pathplanning.cost`); each of its ``k + 1``
pieces is a cubic Bezier curve whose four control points are linear in the
knots.  A Bezier curve lies in the convex hull of its control points, and
that hull lies within ``e`` of the chord ``P0 P3``, ``e`` the larger distance
of ``P1`` and ``P2`` from the chord (the distance to a segment is convex, so
its largest value over the hull is at a vertex).  So

    clearance(curve) >= clearance(chord) - e,

with the chord's clearance the exact segment clearance of
:func:`~island_aoa.pathplanning.geometry.scene_clearance`.  The curve's
points ``P0`` and ``P3`` give an upper bound.  :func:`certified_clearance`
splits (de Casteljau, at ``u = 1/2``) every piece whose lower bound could
still be the least, until the least lower bound is within ``tol`` of the
least upper bound: ``e`` falls four-fold with each split.  The lower bound
less a rounding allowance is a proof: a path whose certified clearance is
at least the robot radius keeps that distance everywhere, not only at
samples.

Speed: the derivative of a piece is a quadratic whose derivative (the
second derivative of the path) is linear in ``t``, so between two
parameters ``delta`` apart the speed cannot fall by more than ``max |p''| *
delta / 2`` below the smaller sampled speed.  :func:`certified_speed`
returns that lower bound on ``min |p'(t)|``; the mean speed over ``t`` in
``[0, 1]`` is the curve's length.  A path whose speed falls below
``SPEED_FLOOR`` of its mean has a cusp or a hook and is not a success.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .geometry import scene_clearance, segment_sq_distances

if TYPE_CHECKING:  # pragma: no cover
    from .scene import Scene

__all__ = [
    "SPEED_FLOOR",
    "PathCertificate",
    "bezier_matrix",
    "bezier_pieces",
    "certified_clearance",
    "certified_speed",
    "certify",
    "spline_extent",
    "spline_length",
    "spline_max_curvature",
]

#: A path's speed along its parameter must stay at least this fraction of its mean (no cusp, no hook).
SPEED_FLOOR = 0.05
#: Samples per spline piece for the speed bound and the curvature.
PIECE_SAMPLES = 256
#: Rounding allowance of a certified distance, relative to the scene's scale.
ROUNDING = 1e-12
#: Most pieces a clearance certificate splits into before it settles for its lower bound.
MAX_PIECES = 200_000


def bezier_matrix(waypoints: int) -> np.ndarray:
    """``M`` of shape ``(k + 1, 4, k + 2)``: piece ``i``'s Bezier control points are ``M[i] @ knots``.

    The spline is scipy's ``CubicSpline`` (not-a-knot) through the ``k + 2``
    knots at ``t_i = i / (k + 1)``, as in
    :func:`~island_aoa.pathplanning.cost.spline_basis`.

    Examples
    --------
    >>> M = bezier_matrix(1)
    >>> M.shape, bool(np.allclose(M.sum(axis=2), 1.0))   # control points are affine in the knots
    ((2, 4, 3), True)
    """
    k = int(waypoints)
    knots = np.linspace(0.0, 1.0, k + 2)
    from scipy.interpolate import CubicSpline  # scipy.interpolate loads scipy.optimize: on first use

    c = CubicSpline(knots, np.eye(k + 2), axis=0).c  # (4, k + 1, k + 2): a s^3 + b s^2 + c s + d
    h = 1.0 / (k + 1)
    a, b, c1, d = c[0] * h**3, c[1] * h**2, c[2] * h, c[3]
    return np.stack([d, d + c1 / 3.0, d + 2.0 * c1 / 3.0 + b / 3.0, d + c1 + b + a], axis=1)


def bezier_pieces(knots: np.ndarray) -> np.ndarray:
    """Control points ``(k + 1, 4, 2)`` of the spline through ``knots`` ``(k + 2, 2)`` (start, waypoints, goal)."""
    knots = np.asarray(knots, dtype=float)
    return np.einsum("ipj,jc->ipc", bezier_matrix(len(knots) - 2), knots)


def _split(P: np.ndarray) -> np.ndarray:
    """De Casteljau at ``u = 1/2``: ``(n, 4, 2)`` -> ``(2n, 4, 2)``, halves in order."""
    p01, p12, p23 = 0.5 * (P[:, 0] + P[:, 1]), 0.5 * (P[:, 1] + P[:, 2]), 0.5 * (P[:, 2] + P[:, 3])
    a, b = 0.5 * (p01 + p12), 0.5 * (p12 + p23)
    m = 0.5 * (a + b)
    left = np.stack([P[:, 0], p01, a, m], axis=1)
    right = np.stack([m, b, p23, P[:, 3]], axis=1)
    return np.stack([left, right], axis=1).reshape(-1, 4, 2)


def _flatness(P: np.ndarray) -> np.ndarray:
    """Largest distance of the inner control points from the chord ``P0 P3`` (bounds the hull's)."""
    d = P[:, 3] - P[:, 0]
    e2 = np.maximum(
        segment_sq_distances(P[:, 0, 0], P[:, 0, 1], d[:, 0], d[:, 1], P[:, 1, 0], P[:, 1, 1]),
        segment_sq_distances(P[:, 0, 0], P[:, 0, 1], d[:, 0], d[:, 1], P[:, 2, 0], P[:, 2, 1]),
    )
    return np.sqrt(e2)


def _scale(scene: Scene, pieces: np.ndarray) -> float:
    extent = [np.abs(scene.bounds).max(), np.abs(pieces).max()]
    if scene.obstacles.size:
        extent.append(np.abs(scene.obstacles).max())
    extent += [np.abs(p).max() for p in scene.polygons]
    return float(max(extent))


def certified_clearance(pieces: np.ndarray, scene: Scene, *, tol: float | None = None) -> tuple[float, float]:
    """``(lower, upper)`` bounds on the least clearance of Bezier pieces ``(n, 4, 2)`` from the true obstacles.

    ``lower`` is a proof (the hull bound less a rounding allowance of
    ``ROUNDING`` times the scene's scale); ``upper`` is the clearance of a
    point on the curve.  They are within ``tol`` (default ``1e-9`` of the
    scene's scale) of each other unless ``MAX_PIECES`` were split first.
    ``inf`` for a scene without obstacles.

    Examples
    --------
    >>> from island_aoa.pathplanning import Scene
    >>> scene = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 1.5, 1)], bounds=((-1, 5), (-1, 3)))
    >>> line = np.array([[[0, 0], [4 / 3, 0], [8 / 3, 0], [4, 0]]], dtype=float)
    >>> [round(v, 9) for v in certified_clearance(line, scene)]
    [0.5, 0.5]
    """
    P = np.asarray(pieces, dtype=float).reshape(-1, 4, 2)
    if not scene.obstacles.size and not scene.polygons:
        return np.inf, np.inf
    scale = _scale(scene, P)
    tol = 1e-9 * scale if tol is None else float(tol)
    allowance = ROUNDING * scale
    ends = np.concatenate([P[:, 0], P[-1:, 3]])
    upper = float(np.min(scene_clearance(ends[:, None, :], scene)))
    settled = np.inf  # least lower bound of the pieces set aside
    seen = len(P)
    while len(P):
        chord = scene_clearance(P[:, [0, 3]], scene)
        lower = np.asarray(chord) - _flatness(P) - allowance
        mids = 0.125 * (P[:, 0] + 3 * P[:, 1] + 3 * P[:, 2] + P[:, 3])  # the curve at u = 1/2
        upper = min(upper, float(np.min(scene_clearance(mids[:, None, :], scene))))
        open_ = lower < upper - tol
        if open_.any() and seen + 2 * int(open_.sum()) > MAX_PIECES:
            settled = min(settled, float(lower.min()))
            break
        if (~open_).any():
            settled = min(settled, float(lower[~open_].min()))
        P = _split(P[open_])
        seen += len(P)
    return min(settled, upper), upper


def _derivative_samples(pieces: np.ndarray, samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First and second derivatives in ``t`` at ``samples`` parameters of each piece, and the step in ``t``."""
    n = len(pieces)
    u = np.linspace(0.0, 1.0, samples)
    # Bezier derivatives in u, then in t = (i + u) / n: d/dt = n d/du.
    D1 = 3.0 * np.diff(pieces, axis=1)  # (n, 3, 2): the hodograph's control points
    D2 = 2.0 * np.diff(D1, axis=1)  # (n, 2, 2)
    b1 = np.stack([(1 - u) ** 2, 2 * (1 - u) * u, u**2], axis=1)  # (s, 3)
    b2 = np.stack([1 - u, u], axis=1)
    first = n * np.einsum("sj,ijc->isc", b1, D1)
    second = n * n * np.einsum("sj,ijc->isc", b2, D2)
    return first, second, np.full(n, 1.0 / (n * (samples - 1)))


def certified_speed(pieces: np.ndarray, samples: int = PIECE_SAMPLES) -> float:
    """A lower bound on ``min |p'(t)|`` over the spline's parameter ``t`` in ``[0, 1]``.

    Between two sampled parameters ``delta`` apart the speed falls at most
    ``max |p''| * delta / 2`` below the smaller sample (``p''`` is linear in
    ``t`` on a piece, so its largest norm is at a piece's end).
    """
    first, second, step = _derivative_samples(np.asarray(pieces, dtype=float), samples)
    speed = np.hypot(first[..., 0], first[..., 1])
    lipschitz = np.hypot(second[:, [0, -1], 0], second[:, [0, -1], 1]).max(axis=1)
    pair_min = np.minimum(speed[:, :-1], speed[:, 1:]).min(axis=1)
    return float(max((pair_min - 0.5 * lipschitz * step).min(), 0.0))


def spline_max_curvature(pieces: np.ndarray, samples: int = PIECE_SAMPLES) -> float:
    """The spline's largest curvature: ``samples`` per piece, the largest refined by golden sections.

    ``inf`` where the speed vanishes (a cusp).
    """
    P = np.asarray(pieces, dtype=float)
    first, second, _ = _derivative_samples(P, samples)
    kappa = _kappa(first, second)
    if not np.all(np.isfinite(kappa)):
        return np.inf
    n = len(P)
    best = float(kappa.max())
    i, j = np.unravel_index(np.argmax(kappa), kappa.shape)
    du = 1.0 / (samples - 1)
    a, b = max(0.0, (j - 1) * du), min(1.0, (j + 1) * du)
    golden = 0.5 * (np.sqrt(5.0) - 1.0)
    for _ in range(40):  # the bracket shrinks to 1e-8 of its width
        c, d = b - golden * (b - a), a + golden * (b - a)
        kc, kd = (_piece_kappa(P[i], u, n) for u in (c, d))
        if kc > kd:
            b = d
        else:
            a = c
        best = max(best, kc, kd)
    return best


def _piece_kappa(piece: np.ndarray, u: float, n: int) -> float:
    D1, D2 = 3.0 * np.diff(piece, axis=0), None
    D2 = 2.0 * np.diff(D1, axis=0)
    first = n * ((1 - u) ** 2 * D1[0] + 2 * (1 - u) * u * D1[1] + u**2 * D1[2])
    second = n * n * ((1 - u) * D2[0] + u * D2[1])
    return float(_kappa(first[None, None], second[None, None])[0, 0])


def _kappa(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    speed2 = first[..., 0] ** 2 + first[..., 1] ** 2
    cross = np.abs(first[..., 0] * second[..., 1] - first[..., 1] * second[..., 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = cross / (speed2 * np.sqrt(speed2))
    return np.where(speed2 > 0, kappa, np.inf)


def spline_length(pieces: np.ndarray, parts: int = 32, nodes: int = 16) -> float:
    """The spline's arc length: composite Gauss-Legendre, ``parts`` intervals of ``nodes`` nodes per piece.

    The speed is smooth wherever it does not nearly vanish, and there the
    composite rule converges fast; near a cusp (not a success anyway) the
    error is about the speed's smallest value times the interval.
    """
    x, w = np.polynomial.legendre.leggauss(nodes)
    u = ((np.arange(parts)[:, None] + 0.5 * (x + 1.0)) / parts).ravel()
    weights = np.tile(0.5 * w / parts, parts)
    P = np.asarray(pieces, dtype=float)
    D1 = 3.0 * np.diff(P, axis=1)
    b1 = np.stack([(1 - u) ** 2, 2 * (1 - u) * u, u**2], axis=1)
    first = np.einsum("sj,ijc->isc", b1, D1)
    return float((np.hypot(first[..., 0], first[..., 1]) @ weights).sum())


def spline_extent(pieces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The least and greatest ``(x, y)`` over the whole spline: each coordinate's extremes, exactly.

    On a piece a coordinate is a cubic in ``u``; its extremes are at the
    ends or where its derivative, a quadratic, vanishes inside ``[0, 1]``.
    """
    P = np.asarray(pieces, dtype=float)
    D1 = 3.0 * np.diff(P, axis=1)  # (n, 3, 2): the derivative's Bernstein coefficients
    # In the power basis: D(u) = a u^2 + b u + c.
    a = D1[:, 0] - 2.0 * D1[:, 1] + D1[:, 2]
    b = 2.0 * (D1[:, 1] - D1[:, 0])
    c = D1[:, 0]
    disc = b * b - 4.0 * a * c
    root = np.sqrt(np.maximum(disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        quadratic = np.stack([(-b - root) / (2.0 * a), (-b + root) / (2.0 * a)], axis=1)
        linear = np.where(b != 0, -c / b, np.nan)
    roots = np.where((a != 0)[:, None, :], quadratic, linear[:, None, :])
    roots = np.where((disc >= 0)[:, None, :] & (roots > 0) & (roots < 1), roots, 0.0)  # (n, 2, 2)
    u = np.concatenate([np.zeros((len(P), 1, 2)), np.ones((len(P), 1, 2)), roots], axis=1)  # (n, 4, 2)
    w = np.stack([(1 - u) ** 3, 3 * (1 - u) ** 2 * u, 3 * (1 - u) * u**2, u**3], axis=-1)  # (n, 4, 2, 4)
    values = np.einsum("nrcj,njc->nrc", w, P)
    return values.min(axis=(0, 1)), values.max(axis=(0, 1))


@dataclass(frozen=True)
class PathCertificate:
    """What is proven about one spline path.

    Attributes
    ----------
    min_clearance : float
        A proven lower bound on the least distance from the curve to the
        true obstacles (within ``1e-9`` of the scene's scale of the truth).
    clearance_upper : float
        The clearance of a point on the curve: the truth lies between.
    length : float
        The curve's arc length.
    min_speed_ratio : float
        A proven lower bound on the least speed along the parameter, over
        the mean speed (the length).
    max_curvature : float
        The curve's largest curvature.
    inside_workspace : bool
        The whole curve lies in the workspace (its exact extent, with a
        rounding allowance of ``ROUNDING`` of the scene's scale).
    """

    min_clearance: float
    clearance_upper: float
    length: float
    min_speed_ratio: float
    max_curvature: float
    inside_workspace: bool

    def collision_free(self, robot_radius: float) -> bool:
        """Proven to keep at least ``robot_radius`` from every obstacle."""
        return bool(self.min_clearance >= robot_radius)

    @property
    def cusp_free(self) -> bool:
        """The speed provably stays at least ``SPEED_FLOOR`` of its mean."""
        return bool(self.min_speed_ratio >= SPEED_FLOOR)


def certify(pieces: np.ndarray, scene: Scene) -> PathCertificate:
    """The :class:`PathCertificate` of a spline given by its Bezier pieces ``(n, 4, 2)``."""
    P = np.asarray(pieces, dtype=float)
    lower, upper = certified_clearance(P, scene)
    length = spline_length(P)
    speed = certified_speed(P)
    low, high = spline_extent(P)
    allowance = ROUNDING * _scale(scene, P)
    inside = bool(np.all(low >= scene.lower - allowance) and np.all(high <= scene.upper + allowance))
    return PathCertificate(
        inside_workspace=inside,
        min_clearance=lower,
        clearance_upper=upper,
        length=length,
        min_speed_ratio=speed / length if length > 0 else 1.0,
        max_curvature=spline_max_curvature(P),
    )
