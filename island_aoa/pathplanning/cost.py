"""The path-planning cost (eqs. 8-11 of the paper, with a corrected penalty).

Decision vector
    ``z`` in ``[0, 1]^(2k)``, laid out ``[x_1 .. x_k, y_1 .. y_k]``; waypoint
    ``j`` is ``lower + z * (upper - lower)`` over the encoding box.  The
    normalised encoding makes AOA's step scale ``(UB - LB) * mu + LB`` the
    same for every scene (on a workspace symmetric about 0 it would vanish).

Path
    The cubic spline (scipy's ``CubicSpline``, not-a-knot ends) through
    start, the ``k`` waypoints and goal, over the uniform parameter
    ``t_i = i / (k + 1)``, sampled at ``samples`` equally spaced ``t``.  With
    a fixed parameterisation the sampled points are a linear function of the
    knots, ``points = B @ knots`` with ``B`` of shape ``(samples, k + 2)``, so
    a whole population is one matrix product.  So are the spline's first and
    second derivatives, which give its analytic curvature.

Cost (eq. 11)
    ``L * (1 + omega * (obstacle_penalty + workspace_penalty + speed_penalty + curvature_penalty))``
    with ``L`` the length of the sampled polyline (eq. 8) and

    * ``obstacle_penalty`` -- the obstacles are grown by ``robot_radius +
      margin`` (absolute distances).  For every disc, the mean over the
      polyline's segments of ``max(1 - d^2 / R^2, 0)``, ``d`` the exact
      distance from the centre to the *segment* and ``R`` the grown radius;
      for every convex polygon, the mean of ``2 max(R_g - s, 0) / (rho + R_g)``
      with ``s`` the signed distance from the segment to the polygon
      (negative inside: minus the depth of the chord's midpoint), ``R_g =
      robot_radius + margin`` and ``rho`` the polygon's circumradius (the
      same slope at the boundary as the disc term).  Summed over obstacles,
      so overlapping obstacles simply add.  The paper's eq. 10 adds
      ``mean(min(d / r - 1, 0))``, which is negative inside an obstacle and
      so rewards entering it.
    * ``workspace_penalty`` -- the mean over the samples of how far each lies
      outside the workspace, per axis as a fraction of the workspace size.
      The workspace is convex, so a polyline whose points are inside it lies
      inside it: checking the samples is exact.
    * ``speed_penalty`` -- the mean over the samples of ``max(SPEED_SOFT -
      v / L, 0) / SPEED_SOFT``, ``v`` the spline's speed along its parameter
      (its mean over ``t`` is the curve's length): zero unless the speed
      collapses somewhere, as it does where the spline forms a hook or a
      cusp;
    * ``curvature_penalty`` -- only with ``max_curvature``: the mean over the
      curvature samples of ``max(kappa / kappa_pen - 1, 0)``, ``kappa_pen``
      the limit less ``CURVATURE_MARGIN``.

    A path that comes closer than ``robot_radius`` to a true obstacle, leaves
    the workspace or (with a limit) exceeds ``max_curvature`` on the
    curvature samples -- the exact tests -- has its cost multiplied by
    ``INFEASIBLE_FACTOR`` (2), so a violation, however slight, never pays.
    The margin is what keeps a converged path, which hugs the boundary of
    the penalised (grown) obstacles to finite precision, outside the
    obstacles grown by ``robot_radius`` that the exact test checks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..problem import Problem
from ..validation import check_choice, check_int, check_real
from .certify import PathCertificate, bezier_matrix, certify
from .geometry import segment_sq_distances
from .scene import Scene

__all__ = [
    "CURVATURE_MARGIN",
    "INFEASIBLE_FACTOR",
    "MARGIN_FRACTION",
    "PathCost",
    "PathEvaluation",
    "decode_waypoints",
    "encode_waypoints",
    "evaluate_path",
    "path_clearance",
    "path_problem",
    "spline_basis",
    "spline_curvature_bases",
]


def spline_basis(waypoints: int, samples: int) -> np.ndarray:
    """Matrix ``B`` mapping the ``k + 2`` knots to the sampled spline points.

    The spline through knots ``q_0 .. q_(k+1)`` (start, waypoints, goal) at
    parameters ``t_i = i / (k + 1)``, evaluated at ``samples`` equally spaced
    parameters in ``[0, 1]``, is ``B @ q``.  Interpolation is linear in the
    data, so ``B`` is the spline of the identity matrix.

    Parameters
    ----------
    waypoints : int
        Number ``k >= 1`` of intermediate waypoints.
    samples : int
        Number ``m >= 2`` of sampled points, start and goal included.

    Returns
    -------
    ndarray, shape (samples, waypoints + 2)
        Rows sum to 1; the first row is ``e_0`` and the last ``e_(k+1)``.

    Examples
    --------
    >>> B = spline_basis(1, 3)     # one waypoint: a parabola
    >>> B
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])
    """
    if not isinstance(waypoints, (int, np.integer)) or waypoints < 1:
        raise ValueError(f"waypoints must be an integer >= 1; got {waypoints!r}")
    if not isinstance(samples, (int, np.integer)) or samples < 2:
        raise ValueError(f"samples must be an integer >= 2; got {samples!r}")
    knots = np.linspace(0.0, 1.0, waypoints + 2)
    from scipy.interpolate import CubicSpline  # scipy.interpolate loads scipy.optimize: on first use

    basis = CubicSpline(knots, np.eye(waypoints + 2), axis=0)(np.linspace(0.0, 1.0, samples))
    # The ends interpolate start and goal; pin them so the path ends exactly there.
    basis[0] = 0.0
    basis[0, 0] = 1.0
    basis[-1] = 0.0
    basis[-1, -1] = 1.0
    return basis


def _bounds_arrays(bounds: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    bounds = np.asarray(bounds, dtype=float)
    if bounds.shape != (2, 2):
        raise ValueError(f"bounds must be ((xmin, xmax), (ymin, ymax)); got shape {bounds.shape}")
    return bounds[:, 0], bounds[:, 1] - bounds[:, 0]


def decode_waypoints(z: ArrayLike, bounds: ArrayLike) -> np.ndarray:
    """Waypoints ``(..., k, 2)`` of decision vectors ``z`` ``(..., 2k)`` laid out ``[x_1..x_k, y_1..y_k]``.

    Waypoint ``j`` is ``lower + z * (upper - lower)``; ``z`` outside
    ``[0, 1]`` maps outside the workspace (no clipping).

    Examples
    --------
    >>> decode_waypoints([0.5, 0.25, 1.0, 0.0], ((0, 6), (-1, 1)))
    array([[ 3. ,  1. ],
           [ 1.5, -1. ]])
    """
    z = np.asarray(z, dtype=float)
    if z.ndim < 1 or z.shape[-1] % 2 or z.shape[-1] == 0:
        raise ValueError(f"z must have an even, non-zero last dimension 2k; got shape {z.shape}")
    lower, span = _bounds_arrays(bounds)
    k = z.shape[-1] // 2
    return np.stack([lower[0] + z[..., :k] * span[0], lower[1] + z[..., k:] * span[1]], axis=-1)


def encode_waypoints(waypoints: ArrayLike, bounds: ArrayLike) -> np.ndarray:
    """Decision vectors ``(..., 2k)`` of waypoints ``(..., k, 2)``; the inverse of :func:`decode_waypoints`.

    Examples
    --------
    >>> encode_waypoints([[3.0, 1.0], [1.5, -1.0]], ((0, 6), (-1, 1)))
    array([0.5 , 0.25, 1.  , 0.  ])
    """
    w = np.asarray(waypoints, dtype=float)
    if w.ndim < 2 or w.shape[-1] != 2:
        raise ValueError(f"waypoints must have shape (..., k, 2); got shape {w.shape}")
    lower, span = _bounds_arrays(bounds)
    return np.concatenate([(w[..., 0] - lower[0]) / span[0], (w[..., 1] - lower[1]) / span[1]], axis=-1)


#: The penalty grows every obstacle by ``robot_radius`` plus this fraction of
#: the encoding box's larger side (an absolute distance once the scene is
#: given: about 0.0007 on the 6 x 6 scenes); see PathCost's ``margin``.
MARGIN_FRACTION = 1e-4
#: The cost of an infeasible path (see the module notes) is multiplied by this.
INFEASIBLE_FACTOR = 2.0
#: The curvature penalty starts this fraction below ``max_curvature``.
CURVATURE_MARGIN = 0.01
#: The speed penalty starts where the spline's speed along its parameter falls below this fraction of its mean.
SPEED_SOFT = 0.1
#: Margin added around the hull box, as a fraction of its size on each axis.
HULL_MARGIN = 0.05
ENCODINGS = ("hull", "workspace")


def spline_curvature_bases(waypoints: int, samples: int) -> tuple[np.ndarray, np.ndarray]:
    """Matrices ``(B1, B2)`` mapping the ``k + 2`` knots to the spline's first and second derivatives.

    The derivatives are with respect to the spline parameter ``t in [0, 1]``
    at ``samples`` equally spaced parameters; the curvature of the path at
    each is ``|x' y'' - y' x''| / (x'^2 + y'^2)^(3/2)`` with ``(x', y') = B1 @
    knots`` and ``(x'', y'') = B2 @ knots``.

    Examples
    --------
    >>> B1, B2 = spline_curvature_bases(1, 5)
    >>> B1.shape, bool(abs(B1.sum(axis=1)).max() < 1e-12)   # constants have zero derivative
    ((5, 3), True)
    """
    if not isinstance(waypoints, (int, np.integer)) or waypoints < 1:
        raise ValueError(f"waypoints must be an integer >= 1; got {waypoints!r}")
    if not isinstance(samples, (int, np.integer)) or samples < 2:
        raise ValueError(f"samples must be an integer >= 2; got {samples!r}")
    knots = np.linspace(0.0, 1.0, waypoints + 2)
    from scipy.interpolate import CubicSpline  # scipy.interpolate loads scipy.optimize: on first use

    spline = CubicSpline(knots, np.eye(waypoints + 2), axis=0)
    t = np.linspace(0.0, 1.0, samples)
    return spline(t, 1), spline(t, 2)


def _curvature(d1x: np.ndarray, d1y: np.ndarray, d2x: np.ndarray, d2y: np.ndarray) -> np.ndarray:
    speed2 = d1x * d1x + d1y * d1y
    cross = np.abs(d1x * d2y - d1y * d2x)
    # A stationary point of the parameterisation (a cusp) has unbounded curvature.
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = cross / (speed2 * np.sqrt(speed2))
    return np.where(speed2 > 0, kappa, np.inf)


def _scene_polygons(scene: Scene) -> list[np.ndarray]:
    """The scene's convex polygons as (v, 2) counter-clockwise arrays (none for a disc-only scene)."""
    return [np.asarray(p, dtype=float) for p in getattr(scene, "polygons", ())]


class PreparedPolygon:
    """A convex counter-clockwise polygon with what the distance kernels need, precomputed."""

    def __init__(self, vertices: np.ndarray):
        self.vertices = vertices
        self.edges = np.roll(vertices, -1, axis=0) - vertices
        lengths = np.hypot(self.edges[:, 0], self.edges[:, 1])
        # Outward unit normals of a counter-clockwise polygon: the edge turned clockwise.
        self.normals = np.stack([self.edges[:, 1], -self.edges[:, 0]], axis=1) / lengths[:, None]
        self.offsets = np.einsum("ij,ij->i", self.normals, vertices)
        self.centre = vertices.mean(axis=0)
        self.radius = float(np.hypot(*(vertices - self.centre).T).max())


class _PolygonStack:
    """Several convex polygons padded to one vertex count, for kernels that take one polygon per row.

    A polygon with fewer vertices repeats its first vertex, edge, normal and
    offset: a repeated edge changes no minimum or maximum over edges, so the
    padded polygon gives the kernels exactly the numbers the polygon does.
    """

    def __init__(self, polygons: list[PreparedPolygon]):
        m = max((len(p.vertices) for p in polygons), default=3)

        def padded(values: list[np.ndarray]) -> np.ndarray:
            return np.stack([np.concatenate([v, np.repeat(v[:1], m - len(v), axis=0)]) for v in values])

        if polygons:
            self.vertices = padded([p.vertices for p in polygons])  # (P, m, 2)
            self.edges = padded([p.edges for p in polygons])
            self.normals = padded([p.normals for p in polygons])
            self.offsets = padded([p.offsets for p in polygons])  # (P, m)
        else:
            self.vertices = self.edges = self.normals = np.zeros((0, m, 2))
            self.offsets = np.zeros((0, m))
        self.radius = np.array([p.radius for p in polygons])


def _segment_polygon_signed(
    px: np.ndarray, py: np.ndarray, dx: np.ndarray, dy: np.ndarray, poly: PreparedPolygon
) -> np.ndarray:
    """Signed distance from segments ``p + t d`` (flat arrays) to a convex polygon.

    Outside: the exact Euclidean distance.  A segment that crosses the
    interior: minus the depth of its chord's midpoint (its distance to the
    boundary), so the value falls continuously below 0 as the segment goes
    deeper.  A segment that only touches the boundary gets 0.
    """
    return _segment_polygons_signed(
        px, py, dx, dy, poly.vertices[None], poly.edges[None], poly.normals[None], poly.offsets[None]
    )


def _segment_polygons_signed(
    px: ArrayLike,
    py: ArrayLike,
    dx: ArrayLike,
    dy: ArrayLike,
    V: np.ndarray,
    E: np.ndarray,
    N: np.ndarray,
    C: np.ndarray,
) -> np.ndarray:
    """:func:`_segment_polygon_signed` with one polygon per segment.

    ``V``, ``E``, ``N`` ``(c, m, 2)`` and ``C`` ``(c, m)`` are the vertices,
    edges, outward unit normals and offsets of segment ``i``'s polygon
    (``c`` is the number of segments, or 1 for one polygon for all).
    """
    px, py, dx, dy = (np.asarray(a, dtype=float)[:, None] for a in (px, py, dx, dy))
    vx, vy, ex, ey = V[..., 0], V[..., 1], E[..., 0], E[..., 1]
    d2 = np.minimum(
        segment_sq_distances(vx, vy, ex, ey, px, py),
        segment_sq_distances(vx, vy, ex, ey, px + dx, py + dy),
    ).min(axis=1)
    d2 = np.minimum(d2, segment_sq_distances(px, py, dx, dy, vx, vy).min(axis=1))
    # Cyrus-Beck clipping against the half-planes n.x <= c.
    nx, ny = N[..., 0], N[..., 1]
    num = C - (nx * px + ny * py)  # (N, v): >= 0 where p is inside the half-plane
    den = nx * dx + ny * dy
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = num / den
    t0 = np.where(den < 0, ratio, -np.inf).max(axis=1, initial=0.0)
    t1 = np.where(den > 0, ratio, np.inf).min(axis=1, initial=1.0)
    parallel_out = ((den == 0) & (num < 0)).any(axis=1)
    crosses = (t0 <= t1) & ~parallel_out
    tm = 0.5 * (t0 + t1)
    mx, my = px[:, 0] + tm * dx[:, 0], py[:, 0] + tm * dy[:, 0]
    depth = np.maximum(-(nx * mx[:, None] + ny * my[:, None] - C).max(axis=1), 0.0)
    return np.where(crosses, -depth, np.sqrt(d2))


def path_clearance(points: ArrayLike, scene: Scene) -> float:
    """Smallest distance from a polyline ``(m, 2)`` to the scene's true obstacles (negative inside).

    For a disc it is ``d - r`` with ``d`` the exact segment-centre distance;
    for a convex polygon the signed segment-polygon distance (minus the
    depth of the deepest chord midpoint when a segment crosses it).  A scene
    without obstacles gives ``inf``.

    Examples
    --------
    >>> from island_aoa.pathplanning import Scene
    >>> scene = Scene(start=(0, 0), goal=(4, 0), obstacles=[(2, 1.5, 1)], bounds=((-1, 5), (-1, 3)))
    >>> round(path_clearance([[0, 0], [4, 0]], scene), 12)
    0.5
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(points) == 1:
        points = np.vstack([points, points])
    P, D = points[:-1], np.diff(points, axis=0)
    best = np.inf
    obstacles = np.asarray(scene.obstacles, dtype=float)
    if obstacles.size:
        d2 = segment_sq_distances(
            P[:, 0:1], P[:, 1:2], D[:, 0:1], D[:, 1:2], obstacles[:, 0], obstacles[:, 1]
        )
        best = min(best, float((np.sqrt(d2) - obstacles[:, 2]).min()))
    for vertices in _scene_polygons(scene):
        signed = _segment_polygon_signed(P[:, 0], P[:, 1], D[:, 0], D[:, 1], PreparedPolygon(vertices))
        best = min(best, float(signed.min()))
    return best


def default_margin(box: ArrayLike) -> float:
    """The default safety margin of a scene: ``MARGIN_FRACTION`` of the encoding box's larger side."""
    box = np.asarray(box, dtype=float)
    return MARGIN_FRACTION * float((box[:, 1] - box[:, 0]).max())


def encoding_box(scene: Scene, encoding: str = "hull", robot_radius: float = 0.0) -> np.ndarray:
    """The box ``((xmin, xmax), (ymin, ymax))`` that ``z`` in ``[0, 1]^(2k)`` is mapped onto.

    ``"workspace"``: the scene's workspace.  ``"hull"`` (default): the bounding
    box of start, goal and the obstacles grown by ``robot_radius``, grown by
    ``HULL_MARGIN`` of its size on each side and cut to the workspace.  The
    shortest collision-free path lies in the convex hull of start, goal and
    the (grown) obstacles (projecting a path onto that convex set shortens
    it and keeps it out of them), so this box holds the exact optimum while
    ignoring empty workspace: on the Yarpiz scene it is about 5.6 x 6.6
    instead of 20 x 20, and AOA's step, a fraction of the box, is three
    times finer.

    Examples
    --------
    >>> from island_aoa.pathplanning import SCENES
    >>> encoding_box(SCENES["yarpiz3"]).round(2)
    array([[-0.3,  5.3],
           [-0.3,  6.3]])
    """
    if encoding == "workspace":
        return np.asarray(scene.bounds, dtype=float)
    if encoding != "hull":
        raise ValueError(f"encoding must be one of {', '.join(ENCODINGS)}; got {encoding!r}")
    points = np.vstack([scene.start, scene.goal])
    lo, hi = points.min(axis=0), points.max(axis=0)
    if scene.obstacles.size:
        c, r = scene.obstacles[:, :2], scene.obstacles[:, 2:3] + robot_radius
        lo, hi = np.minimum(lo, (c - r).min(axis=0)), np.maximum(hi, (c + r).max(axis=0))
    for vertices in _scene_polygons(scene):
        lo = np.minimum(lo, vertices.min(axis=0) - robot_radius)
        hi = np.maximum(hi, vertices.max(axis=0) + robot_radius)
    size = float((hi - lo).max())
    if size <= 0:  # start == goal and no obstacle: nothing to bound
        return np.asarray(scene.bounds, dtype=float)
    pad = HULL_MARGIN * size  # the same on both axes, so neither can be flat
    lo = np.maximum(lo - pad, scene.lower)
    hi = np.minimum(hi + pad, scene.upper)
    return np.stack([lo, hi], axis=1)


@dataclass(frozen=True, eq=False)
class PathEvaluation:
    """One decision vector, decoded and evaluated.

    Attributes
    ----------
    points : ndarray, shape (samples, 2)
        The sampled spline path, start and goal included.
    waypoints : ndarray, shape (k, 2)
    length : float
        Length of the sampled polyline.
    cost : float
        The penalised cost that the optimiser minimises.
    obstacle_penalty, workspace_penalty, curvature_penalty : float
    collides : bool
        Exact test: some polyline segment comes closer than ``robot_radius``
        to a true obstacle (enters it, for ``robot_radius = 0``).
    inside_workspace : bool
        Every sampled point lies in the workspace.
    min_clearance : float
        Exact smallest distance from the polyline to the true obstacles.
    max_curvature : float
        Largest analytic curvature of the spline, sampled finely.
    curvature_ok : bool
        True without a curvature limit; with one, the cost's curvature
        samples keep to it.
    speed_penalty : float
        Where the speed along the parameter falls below ``SPEED_SOFT`` of
        its mean (a hook or a cusp forming).
    """

    points: np.ndarray
    waypoints: np.ndarray
    length: float
    cost: float
    obstacle_penalty: float
    workspace_penalty: float
    curvature_penalty: float
    collides: bool
    inside_workspace: bool
    min_clearance: float
    max_curvature: float
    curvature_ok: bool
    speed_penalty: float = 0.0

    @property
    def feasible(self) -> bool:
        """Clear of the grown obstacles, inside the workspace and within the curvature limit."""
        return (not self.collides) and self.inside_workspace and self.curvature_ok


#: Parameters at which the reported curvature is sampled.
CURVATURE_REPORT_SAMPLES = 2001


class PathCost:
    """Vectorised, picklable spline-path cost of a scene: ``(n, 2k) -> (n,)``.

    Parameters
    ----------
    scene : Scene
        Discs and, where the scene has them, convex polygons; obstacles may
        overlap.
    waypoints : int
        Number ``k`` of intermediate waypoints (default 3); the decision
        vector has ``2k`` entries in ``[0, 1]``.
    samples : int
        Points sampled along the spline, start and goal included (default 100).
    omega : float
        Penalty factor of eq. 11 (default 10, as in the paper).
    robot_radius : float
        Absolute distance the path must keep from every obstacle (default 0):
        the exact test sees discs grown by it and polygons grown into
        rounded polygons.
    margin : float, optional
        Absolute safety distance added to ``robot_radius`` for the penalty
        only (default ``MARGIN_FRACTION`` (0.01 %) of the encoding box's larger
        side, about 0.0007 on the 6 x 6 scenes).  The penalised cost is continuous
        across an obstacle's boundary, so a minimiser found to finite
        precision lands a hair inside or outside the boundary at random; the
        margin puts that imprecision outside the obstacles that the exact
        test checks, at a cost of about ``margin`` times the angle the path
        turns round obstacles.
    encoding : str
        The box that ``z`` is mapped onto: ``"hull"`` or ``"workspace"``
        (see :func:`encoding_box`).
    max_curvature : float, optional
        A limit on the spline's curvature, enforced through the cost (see
        the module notes); None (default) for none.
    infeasible_factor : float
        Multiplier of an infeasible path's cost (default 2).  A local
        gradient-based polish uses 1: a step has no gradient, it only
        breaks line searches.

    Examples
    --------
    >>> import numpy as np
    >>> from island_aoa.pathplanning import SCENES
    >>> cost = PathCost(SCENES["yarpiz3"])
    >>> rng = np.random.default_rng(0)
    >>> cost(rng.random((4, 6))).shape
    (4,)
    """

    def __init__(
        self,
        scene: Scene,
        waypoints: int = 3,
        samples: int = 100,
        omega: float = 10.0,
        robot_radius: float = 0.0,
        margin: float | None = None,
        encoding: str = "hull",
        max_curvature: float | None = None,
        infeasible_factor: float = INFEASIBLE_FACTOR,
    ):
        if not isinstance(scene, Scene):
            raise TypeError(f"scene must be a Scene; got {type(scene).__name__}")
        waypoints = check_int("waypoints", waypoints, minimum=1)
        samples = check_int("samples", samples, minimum=2)
        omega = check_real("omega", omega, minimum=0.0)
        robot_radius = check_real("robot_radius", robot_radius, minimum=0.0)
        if max_curvature is not None:
            max_curvature = check_real("max_curvature", max_curvature, positive=True)
        infeasible_factor = check_real("infeasible_factor", infeasible_factor, minimum=1.0)
        encoding = check_choice("encoding", encoding, ENCODINGS)
        self.scene = scene
        self.n_waypoints = waypoints
        self.samples = samples
        self.omega = omega
        self.robot_radius = robot_radius
        self.encoding = encoding
        self.box = encoding_box(scene, encoding, robot_radius)
        self.margin = (
            default_margin(self.box) if margin is None else check_real("margin", margin, minimum=0.0)
        )
        self.max_curvature = max_curvature
        self.infeasible_factor = infeasible_factor
        basis = spline_basis(waypoints, samples)
        self.basis = basis
        m, k = self.samples, self.n_waypoints
        lower, span = _bounds_arrays(self.box)
        self._box_lower, self._box_span = lower, span
        inner = basis[:, 1:-1]  # (m, k)
        self._matrix, self._offset = self._linear_map(basis, pin_ends=True)
        matrix, offset = self._matrix, self._offset
        if max_curvature is not None:
            # Curvature samples: twice as fine as the path, start and goal included.
            B1, B2 = spline_curvature_bases(k, 2 * m - 1)
            self._d1 = self._linear_map(B1, pin_ends=False)
            self._d2 = self._linear_map(B2, pin_ends=False)
        # The speed along the parameter at the samples, for the speed penalty.
        self._speed_map = self._linear_map(spline_curvature_bases(k, m)[0], pin_ends=False)
        # Bezier control points of the spline's pieces, for the certificate.
        self._bezier = bezier_matrix(k)
        obstacles = scene.obstacles
        self._cx = obstacles[:, 0].copy()
        self._cy = obstacles[:, 1].copy()
        grow = robot_radius + self.margin
        # The penalty sees every disc grown by robot_radius + margin; the exact
        # test sees it grown by robot_radius alone.
        self._r = obstacles[:, 2] + grow
        self._r2 = self._r * self._r
        self._r2_true = (obstacles[:, 2] + robot_radius) ** 2
        self._polygons = [PreparedPolygon(v) for v in _scene_polygons(scene)]
        self._polygon_stack = _PolygonStack(self._polygons)
        # Segment midpoints M are linear in z, and so is 2 M.c for every centre
        # c.  The culling test of _terms needs, for every path, obstacle and
        # segment, 2 M.c + r^2 - |c|^2 + 2 r h with h a per-path number: all of
        # it is one product [Z | 1 | h] @ cull_matrix of shape (n, b * (m - 1)).
        # Polygons enter it as their circumscribed disc, grown by robot_radius + margin.
        s = m - 1
        mid_matrix = 0.5 * (matrix[:, :-1] + matrix[:, 1:])  # (2k, 2m - 1)
        mid_offset = 0.5 * (offset[:-1] + offset[1:])
        cull_x = np.concatenate([self._cx, [p.centre[0] for p in self._polygons]])
        cull_y = np.concatenate([self._cy, [p.centre[1] for p in self._polygons]])
        cull_r = np.concatenate([self._r, [p.radius + grow for p in self._polygons]])
        centre_sq = cull_x**2 + cull_y**2
        blocks = [
            np.vstack(
                [
                    2 * (cx * mid_matrix[:, :s] + cy * mid_matrix[:, m:]),
                    2 * (cx * mid_offset[:s] + cy * mid_offset[m:]) + (r * r - c2),
                    np.full(s, 2 * r),
                ]
            )
            for cx, cy, r, c2 in zip(cull_x, cull_y, cull_r, centre_sq, strict=False)
        ]
        self._n_cull = len(blocks)
        self._cull_matrix = np.hstack(blocks) if blocks else np.zeros((2 * k + 2, 0))
        self._scale_sq = float((centre_sq + cull_r**2).max()) if blocks else 0.0
        self._r_min = float(cull_r.min()) if blocks else 1.0
        del inner
        ws_lower, ws_span = scene.lower, scene.upper - scene.lower
        self._lower = ws_lower.copy()
        self._upper = scene.upper.copy()
        self._span = ws_span.copy()
        self._lower_xy = np.repeat(ws_lower, m)
        self._upper_xy = np.repeat(scene.upper, m)
        self._outside_weights = np.repeat(1.0 / (ws_span * m), m)  # mean over samples, per unit span

    def _linear_map(self, basis: np.ndarray, pin_ends: bool) -> tuple[np.ndarray, np.ndarray]:
        """``(matrix, offset)`` with ``[X | Y] = Z @ matrix + offset`` for the rows of ``basis``."""
        m, k = basis.shape[0], self.n_waypoints
        lower, span = self._box_lower, self._box_span
        inner = basis[:, 1:-1]
        matrix = np.zeros((2 * k, 2 * m))
        matrix[:k, :m] = span[0] * inner.T
        matrix[k:, m:] = span[1] * inner.T
        offset = np.concatenate(
            [
                self.scene.start[a] * basis[:, 0]
                + self.scene.goal[a] * basis[:, -1]
                + lower[a] * inner.sum(axis=1)
                for a in (0, 1)
            ]
        )
        if pin_ends:  # the ends are start and goal exactly
            offset[[0, m]] = self.scene.start
            offset[[m - 1, 2 * m - 1]] = self.scene.goal
        return matrix, offset

    def replace(self, **changes: Any) -> PathCost:
        """A cost of the same scene with the same settings but ``changes`` (keyword arguments of the class).

        Examples
        --------
        >>> from island_aoa.pathplanning import SCENES
        >>> cost = PathCost(SCENES["paper4"], waypoints=5)
        >>> other = cost.replace(margin=0.0, omega=100.0)
        >>> other.n_waypoints, other.margin, other.omega
        (5, 0.0, 100.0)
        """
        settings = {
            "waypoints": self.n_waypoints,
            "samples": self.samples,
            "omega": self.omega,
            "robot_radius": self.robot_radius,
            "margin": self.margin,
            "encoding": self.encoding,
            "max_curvature": self.max_curvature,
            "infeasible_factor": self.infeasible_factor,
        }
        unknown = sorted(set(changes) - set(settings))
        if unknown:
            raise TypeError(
                f"PathCost.replace() got unknown settings {unknown}; known: {', '.join(settings)}"
            )
        return PathCost(self.scene, **{**settings, **changes})

    @property
    def dim(self) -> int:
        """Length ``2k`` of a decision vector."""
        return 2 * self.n_waypoints

    def __repr__(self) -> str:
        return (
            f"PathCost(scene={self.scene.name!r}, waypoints={self.n_waypoints}, "
            f"samples={self.samples}, omega={self.omega:g}, robot_radius={self.robot_radius:g}, "
            f"margin={self.margin:g}, encoding={self.encoding!r}, max_curvature={self.max_curvature!r})"
        )

    # ---- encoding -----------------------------------------------------------
    def decode(self, z: ArrayLike) -> np.ndarray:
        """Waypoints ``(..., k, 2)`` of decision vectors ``(..., 2k)``."""
        return decode_waypoints(self._check(z, allow_1d=True), self.box)

    def encode(self, waypoints: ArrayLike) -> np.ndarray:
        """Decision vectors ``(..., 2k)`` of waypoints ``(..., k, 2)``."""
        return encode_waypoints(waypoints, self.box)

    def _check(self, Z: ArrayLike, allow_1d: bool = False) -> np.ndarray:
        Z = np.asarray(Z, dtype=float)
        if (Z.ndim != 2 and not (allow_1d and Z.ndim == 1)) or Z.shape[-1] != self.dim:
            want = f"(n, {self.dim})" + (f" or ({self.dim},)" if allow_1d else "")
            raise ValueError(
                f"decision vectors must have shape {want} for {self.n_waypoints} "
                f"waypoints; got shape {Z.shape}"
            )
        return Z

    # ---- paths and cost -----------------------------------------------------
    def _coordinates(self, Z: np.ndarray) -> np.ndarray:
        XY = Z @ self._matrix
        XY += self._offset
        return XY

    def sample_paths(self, Z: ArrayLike) -> np.ndarray:
        """Sampled paths ``(n, samples, 2)`` of decision vectors ``(n, 2k)``."""
        XY = self._coordinates(self._check(Z))
        m = self.samples
        return np.stack([XY[:, :m], XY[:, m:]], axis=-1)

    def curvatures(self, Z: ArrayLike, samples: int | None = None) -> np.ndarray:
        """Analytic curvature ``(n, samples)`` of the splines of ``Z`` ``(n, 2k)`` at equally spaced parameters.

        ``samples`` defaults to the cost's curvature samples (``2 * samples -
        1``); the returned path's ``max_curvature`` uses
        ``CURVATURE_REPORT_SAMPLES``.
        """
        Z = self._check(Z)
        if samples is None and self.max_curvature is not None:
            d1, d2 = self._d1, self._d2
        else:
            B1, B2 = spline_curvature_bases(self.n_waypoints, samples or 2 * self.samples - 1)
            d1, d2 = self._linear_map(B1, pin_ends=False), self._linear_map(B2, pin_ends=False)
        D1 = Z @ d1[0] + d1[1]
        D2 = Z @ d2[0] + d2[1]
        q = D1.shape[1] // 2
        return _curvature(D1[:, :q], D1[:, q:], D2[:, :q], D2[:, q:])

    def terms(self, Z: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(length, obstacle_penalty, workspace_penalty)``, each ``(n,)``."""
        Z = self._check(Z)
        length, obstacle, workspace = self._terms(Z, self._coordinates(Z))[:3]
        return length, obstacle, workspace

    def penalties(self, Z: ArrayLike) -> dict[str, np.ndarray]:
        """Every term of the cost of ``Z`` ``(n, 2k)``, each ``(n,)``, and the exact infeasibility flag.

        Keys: ``length``, ``obstacle``, ``workspace``, ``curvature``,
        ``speed`` and ``infeasible``; the cost is ``length * (1 + omega *
        (obstacle + workspace + curvature + speed))``, times
        ``infeasible_factor`` where ``infeasible``.
        """
        Z = self._check(Z)
        names = ("length", "obstacle", "workspace", "curvature", "speed", "infeasible")
        return dict(zip(names, self._terms(Z, self._coordinates(Z)), strict=True))

    def _terms(self, Z: np.ndarray, XY: np.ndarray) -> tuple[np.ndarray, ...]:
        n = XY.shape[0]
        m = self.samples
        s = m - 1
        # Segment vectors; column s of `step` (y_0 - x_last) is not a segment.
        step = XY[:, 1:] - XY[:, :-1]  # (n, 2m - 1)
        sq = step * step
        len2 = sq[:, :s] + sq[:, m:]
        seg = np.sqrt(len2)
        length = seg.sum(axis=1)

        obstacle_penalty, collides = self._obstacle_terms(Z, XY, step, len2)

        # At most one of (lower - p, p - upper) is positive; the weighted mean
        # over samples and axes is one matrix-vector product.
        outside = np.maximum(self._lower_xy - XY, XY - self._upper_xy)
        np.maximum(outside, 0.0, out=outside)
        workspace_penalty = outside @ self._outside_weights
        # A hook or cusp is where the speed along the parameter collapses; the
        # mean speed over t in [0, 1] is the curve's length (about the polyline's).
        speed_xy = Z @ self._speed_map[0] + self._speed_map[1]
        speed = np.hypot(speed_xy[:, :m], speed_xy[:, m:])
        slow = SPEED_SOFT - speed / np.maximum(length, np.finfo(float).tiny)[:, None]
        speed_penalty = np.maximum(slow, 0.0).mean(axis=1) / SPEED_SOFT
        curvature_penalty = np.zeros(n)
        infeasible = collides | (workspace_penalty > 0)
        if self.max_curvature is not None:
            kappa = self.curvatures(Z)
            limit = self.max_curvature
            soft = limit * (1.0 - CURVATURE_MARGIN)
            over = np.minimum(np.maximum(kappa / soft - 1.0, 0.0), 1e6)  # a cusp counts, but finitely
            curvature_penalty = over.mean(axis=1)
            infeasible |= ~(kappa <= limit).all(axis=1)
        return length, obstacle_penalty, workspace_penalty, curvature_penalty, speed_penalty, infeasible

    def _obstacle_terms(
        self, Z: np.ndarray, XY: np.ndarray, step: np.ndarray, len2: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The obstacle penalty of every path, and whether it comes closer than the robot radius to one."""
        n = XY.shape[0]
        m = self.samples
        s = m - 1
        b = self._r.size
        obstacle_penalty = np.zeros(n)
        collides = np.zeros(n, dtype=bool)
        if self._n_cull:
            # Cull the (segment, obstacle) pairs that cannot touch.  A segment
            # lies within l/2 <= h of its midpoint M (h: half the path's longest
            # segment), so |M - c| >= r + h means no contact; a pair is kept when
            #     2 M.c + r^2 - |c|^2 + 2 r h  >  |M|^2 - h^2 - margin,
            # the left side from one matrix product.  The margin, worth a radius
            # increase delta far above the rounding error of either side, makes
            # the test conservative: a dropped pair is certainly clear.
            half = 0.5 * np.sqrt(len2.max(axis=1))  # h, (n,)
            mid = XY[:, :-1] + XY[:, 1:]  # 2 M
            mid *= mid
            mid_sq = mid[:, :s] + mid[:, m:]
            mid_sq *= 0.25  # |M|^2, (n, s)
            h_max = float(half.max())
            scale_sq = 2.0 * float(np.abs(XY).max()) ** 2 + h_max * h_max + self._scale_sq
            delta = 1e-9 * scale_sq / self._r_min
            rhs = mid_sq - (half * (half + 2 * delta) + delta * (2 * self._r_min + delta))[:, None]
            augmented = np.empty((n, Z.shape[1] + 2))
            augmented[:, :-2] = Z
            augmented[:, -2] = 1.0
            augmented[:, -1] = half
            lhs = (augmented @ self._cull_matrix).reshape(n, self._n_cull, s)
            candidates = np.flatnonzero(lhs > rhs[:, None, :])
            if candidates.size:
                row, rest = np.divmod(candidates, self._n_cull * s)
                obstacle, col = np.divmod(rest, s)
                at = row * (2 * m) + col  # x of P in XY
                at_step = row * (2 * m - 1) + col  # x of Q - P in step
                px, py = XY.take(at), XY.take(at + m)
                dx, dy = step.take(at_step), step.take(at_step + m)
                is_disc = obstacle < b
                if is_disc.any():
                    o = obstacle[is_disc]
                    r_ = row[is_disc]
                    d2 = segment_sq_distances(
                        px[is_disc], py[is_disc], dx[is_disc], dy[is_disc], self._cx.take(o), self._cy.take(o)
                    )
                    r2 = self._r2.take(o)
                    # (r^2 - d^2) > 0 exactly when d^2 < r^2: zero penalty <=> clear of the grown disc.
                    depth = np.maximum(r2 - d2, 0.0)
                    depth /= r2
                    obstacle_penalty += np.bincount(r_, weights=depth, minlength=n) / s
                    # The exact test against the discs grown by robot_radius (the
                    # culled pairs are a superset of the pairs that can touch them).
                    hit = d2 < self._r2_true.take(o)
                    collides |= np.bincount(r_[hit], minlength=n) > 0
                sel = np.flatnonzero(~is_disc)
                if sel.size:
                    # A segment whose two ends lie beyond one edge's line by grow or more
                    # is at least that far from the polygon (the half-plane holds it):
                    # it adds nothing, and the exact kernel need not see it.
                    grow = self.robot_radius + self.margin
                    polys = self._polygon_stack
                    j = obstacle[sel] - b
                    N, c = polys.normals[j], polys.offsets[j]
                    nx, ny = N[..., 0], N[..., 1]
                    beyond_p = nx * px[sel, None] + ny * py[sel, None] - c
                    beyond_q = beyond_p + nx * dx[sel, None] + ny * dy[sel, None]
                    keep = np.minimum(beyond_p, beyond_q).max(axis=1) < grow
                    if keep.any():
                        sel, j = sel[keep], j[keep]
                        r_ = row[sel]
                        signed = _segment_polygons_signed(
                            px[sel],
                            py[sel],
                            dx[sel],
                            dy[sel],
                            polys.vertices[j],
                            polys.edges[j],
                            N[keep],
                            c[keep],
                        )
                        depth = np.maximum(grow - signed, 0.0) * (2.0 / (polys.radius[j] + grow))
                        obstacle_penalty += np.bincount(r_, weights=depth, minlength=n) / s
                        hit = signed < self.robot_radius
                        collides |= np.bincount(r_[hit], minlength=n) > 0
        return obstacle_penalty, collides

    def __call__(self, Z: ArrayLike) -> np.ndarray:
        """Costs ``(n,)`` of decision vectors ``(n, 2k)`` (eq. 11, corrected penalty)."""
        Z = self._check(Z)
        return self._cost(*self._terms(Z, self._coordinates(Z)))

    def _cost(
        self,
        length: np.ndarray,
        obstacle_penalty: np.ndarray,
        workspace_penalty: np.ndarray,
        curvature_penalty: np.ndarray,
        speed_penalty: np.ndarray,
        infeasible: np.ndarray,
    ) -> np.ndarray:
        penalty = obstacle_penalty + workspace_penalty + curvature_penalty + speed_penalty
        cost = length * (1.0 + self.omega * penalty)
        return np.where(infeasible, self.infeasible_factor * cost, cost)

    def pieces(self, z: ArrayLike) -> np.ndarray:
        """Bezier control points ``(k + 1, 4, 2)`` of the spline of one decision vector ``(2k,)``."""
        z = self._check(z, allow_1d=True)
        knots = np.vstack([self.scene.start, decode_waypoints(z, self.box), self.scene.goal])
        return np.einsum("ipj,jc->ipc", self._bezier, knots)

    def certificate(self, z: ArrayLike, scene: Scene | None = None) -> PathCertificate:
        """What is proven about the whole spline of ``z``: clearance, speed, length, curvature.

        Against ``scene`` (default the cost's own; the planner passes the
        exact unit-frame copy of the user's scene when it optimises on a
        rounded one).  See :mod:`~island_aoa.pathplanning.certify`.
        """
        return certify(self.pieces(z), self.scene if scene is None else scene)

    def path(self, z: ArrayLike) -> PathEvaluation:
        """Decode and evaluate one decision vector ``(2k,)``.

        Examples
        --------
        >>> from island_aoa.pathplanning import SCENES
        >>> cost = PathCost(SCENES["yarpiz3"])
        >>> result = cost.path(cost.encode([[2.5, 0.5], [5.5, 1.8], [5.3, 4.5]]))
        >>> result.points.shape, result.collides, round(result.length, 3) == round(result.cost, 3)
        ((100, 2), False, True)
        """
        z = self._check(z, allow_1d=True)
        if z.ndim != 1:
            raise ValueError(f"path() takes one decision vector of shape ({self.dim},); got shape {z.shape}")
        Z = z[None, :]
        XY = self._coordinates(Z)
        terms = self._terms(Z, XY)
        cost = float(self._cost(*terms)[0])
        length, obstacle_penalty, workspace_penalty, curvature_penalty, speed_penalty = (
            float(v[0]) for v in terms[:5]
        )
        points = np.stack([XY[0, : self.samples], XY[0, self.samples :]], axis=-1)
        inside = bool(np.all((points >= self._lower) & (points <= self._upper)))
        clearance = path_clearance(points, self.scene)
        kappa = self.curvatures(Z, CURVATURE_REPORT_SAMPLES)[0]
        curvature_ok = True
        if self.max_curvature is not None:
            curvature_ok = bool(np.all(self.curvatures(Z)[0] <= self.max_curvature))
        return PathEvaluation(
            points=points,
            waypoints=decode_waypoints(z, self.box),
            length=length,
            cost=cost,
            obstacle_penalty=obstacle_penalty,
            workspace_penalty=workspace_penalty,
            curvature_penalty=curvature_penalty,
            speed_penalty=speed_penalty,
            collides=bool(clearance < self.robot_radius),
            inside_workspace=inside,
            min_clearance=clearance,
            max_curvature=float(kappa.max()),
            curvature_ok=curvature_ok,
        )


def path_problem(scene: Scene, **options: Any) -> Problem:
    """The path-planning problem of ``scene`` as a :class:`~island_aoa.problem.Problem`.

    Bounds are ``[0, 1]^(2k)`` (see the module notes for the encoding); the
    function is a :class:`PathCost`, picklable with the standard ``pickle``.
    ``f_min`` is left unset: the exact shortest path
    (:func:`~island_aoa.pathplanning.exact.shortest_path_length`) is a
    lower bound on the cost of every feasible path, but a k-waypoint spline
    cannot reach it exactly.

    Parameters
    ----------
    scene : Scene
    **options
        Those of :class:`PathCost` (``waypoints``, ``samples``, ``omega``,
        ``robot_radius``, ``margin``, ``encoding``, ``max_curvature``, ...).

    Examples
    --------
    >>> import numpy as np
    >>> from island_aoa.pathplanning import SCENES
    >>> problem = path_problem(SCENES["paper4"])
    >>> problem.dim, problem.name
    (6, 'path-paper4')
    >>> problem.evaluate(np.full((2, 6), 0.5)).shape
    (2,)
    """
    cost = PathCost(scene, **options)
    return Problem(cost, bounds=(np.zeros(cost.dim), np.ones(cost.dim)), name=f"path-{scene.name}")


def evaluate_path(problem: Problem | PathCost, z: ArrayLike) -> PathEvaluation:
    """Decode and evaluate one decision vector of a :func:`path_problem` (or a :class:`PathCost`).

    Returns the sampled path ``(samples, 2)``, the waypoints, the length, the
    cost, the exact collision flag, the clearance and the curvature.

    Examples
    --------
    >>> import numpy as np
    >>> from island_aoa.pathplanning import SCENES
    >>> problem = path_problem(SCENES["yarpiz3"])
    >>> evaluate_path(problem, np.full(6, 0.5)).points.shape
    (100, 2)
    """
    cost = problem.function if isinstance(problem, Problem) else problem
    if not isinstance(cost, PathCost):
        raise TypeError(f"expected a path_problem() Problem or a PathCost; got {type(cost).__name__}")
    return cost.path(z)
