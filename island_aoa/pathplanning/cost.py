"""The path-planning cost (eqs. 8-11 of the paper, with a corrected penalty).

Decision vector
    ``z`` in ``[0, 1]^(2k)``, laid out ``[x_1 .. x_k, y_1 .. y_k]``; waypoint
    ``j`` is ``lower + z * (upper - lower)`` over the workspace.  The
    normalised encoding makes AOA's step scale ``(UB - LB) * mu + LB`` the
    same for every scene (on a workspace symmetric about 0 it would vanish).

Path
    The cubic spline (scipy's ``CubicSpline``, not-a-knot ends) through
    start, the ``k`` waypoints and goal, over the uniform parameter
    ``t_i = i / (k + 1)``, sampled at ``samples`` equally spaced ``t``.  With
    a fixed parameterisation the sampled points are a linear function of the
    knots, ``points = B @ knots`` with ``B`` of shape ``(samples, k + 2)``, so
    a whole population is one matrix product.

Cost (eq. 11)
    ``L * (1 + omega * (obstacle_penalty + workspace_penalty))`` with ``L`` the
    length of the sampled polyline (eq. 8) and

    * ``obstacle_penalty`` -- for every obstacle, the mean over the polyline's
      segments of ``max(1 - d^2 / r^2, 0)``, ``d`` the exact distance from the
      centre to the *segment*; summed over obstacles.  It grows with depth
      (0 on the boundary, 1 through the centre) and is 0 exactly when the
      polyline is collision-free (same kernel as
      :func:`~island_aoa.pathplanning.geometry.polyline_collides`).  The
      paper's eq. 10 adds ``mean(min(d / r - 1, 0))``, which is negative
      inside an obstacle and so rewards entering it.
    * ``workspace_penalty`` -- the mean over the samples of how far each lies
      outside the workspace, per axis as a fraction of the workspace size.
      The workspace is convex, so a polyline whose points are inside it lies
      inside it: checking the samples is exact.

    The penalty sees the discs grown by ``clearance`` of their radius; a path
    that enters a true disc or leaves the workspace (the exact tests) has its
    cost multiplied by ``INFEASIBLE_FACTOR`` (2), so a violation, however
    slight, never pays: a feasible path wins over any infeasible one less
    than half as long.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from ..problem import Problem
from .geometry import polyline_collides, segment_sq_distances
from .scene import Scene

__all__ = [
    "PathCost",
    "PathEvaluation",
    "decode_waypoints",
    "encode_waypoints",
    "evaluate_path",
    "path_problem",
    "spline_basis",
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
    basis = CubicSpline(knots, np.eye(waypoints + 2), axis=0)(np.linspace(0.0, 1.0, samples))
    # The ends interpolate start and goal; pin them so the path ends exactly there.
    basis[0] = 0.0
    basis[0, 0] = 1.0
    basis[-1] = 0.0
    basis[-1, -1] = 1.0
    return basis


def _bounds_arrays(bounds):
    bounds = np.asarray(bounds, dtype=float)
    if bounds.shape != (2, 2):
        raise ValueError(f"bounds must be ((xmin, xmax), (ymin, ymax)); got shape {bounds.shape}")
    return bounds[:, 0], bounds[:, 1] - bounds[:, 0]


def decode_waypoints(z, bounds) -> np.ndarray:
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


def encode_waypoints(waypoints, bounds) -> np.ndarray:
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


#: Fraction of each radius by which the penalty grows the discs (see PathCost).
DEFAULT_CLEARANCE = 0.01
#: The cost of a path that enters a true disc or leaves the workspace is multiplied by this.
INFEASIBLE_FACTOR = 2.0
#: Margin added around the hull box, as a fraction of its size on each axis.
HULL_MARGIN = 0.05
ENCODINGS = ("hull", "workspace")


def encoding_box(scene: Scene, encoding: str = "hull") -> np.ndarray:
    """The box ``((xmin, xmax), (ymin, ymax))`` that ``z`` in ``[0, 1]^(2k)`` is mapped onto.

    ``"workspace"``: the scene's workspace.  ``"hull"`` (default): the bounding
    box of start, goal and the discs, grown by ``HULL_MARGIN`` of its size on
    each side and cut to the workspace.  The shortest collision-free path lies
    in the convex hull of start, goal and the discs (projecting a path onto
    that convex set shortens it and keeps it out of the open discs), so this
    box holds the exact optimum while ignoring empty workspace: on the Yarpiz
    scene it is about 5.6 x 6.6 instead of 20 x 20, and AOA's step, a
    fraction of the box, is three times finer.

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
        c, r = scene.obstacles[:, :2], scene.obstacles[:, 2:3]
        lo, hi = np.minimum(lo, (c - r).min(axis=0)), np.maximum(hi, (c + r).max(axis=0))
    size = float((hi - lo).max())
    if size <= 0:  # start == goal and no disc: nothing to bound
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
    obstacle_penalty, workspace_penalty : float
    collides : bool
        Exact test: some polyline segment enters an obstacle.
    inside_workspace : bool
        Every sampled point lies in the workspace.
    """

    points: np.ndarray
    waypoints: np.ndarray
    length: float
    cost: float
    obstacle_penalty: float
    workspace_penalty: float
    collides: bool
    inside_workspace: bool

    @property
    def feasible(self) -> bool:
        """Collision-free and inside the workspace."""
        return (not self.collides) and self.inside_workspace


class PathCost:
    """Vectorised, picklable spline-path cost of a scene: ``(n, 2k) -> (n,)``.

    Parameters
    ----------
    scene : Scene
    waypoints : int
        Number ``k`` of intermediate waypoints (default 3); the decision
        vector has ``2k`` entries in ``[0, 1]``.
    samples : int
        Points sampled along the spline, start and goal included (default 100).
    omega : float
        Penalty factor of eq. 11 (default 10, as in the paper).
    clearance : float
        The penalty grows every disc by this fraction of its radius (default
        0.01).  The penalised cost is continuous across a disc's boundary, so
        a minimiser found to finite precision lands a hair inside or outside
        the boundary at random; measured on the built-in scenes, a third of
        the best paths then cut a disc by about 0.1 % of its radius.  Growing
        the discs by 1 % for the penalty only puts that imprecision outside
        the true disc, which the exact collision test checks, at a cost of
        at most about 1 % of the arc lengths.
    encoding : str
        The box that ``z`` is mapped onto: ``"hull"`` or ``"workspace"``
        (see :func:`encoding_box`).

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
        clearance: float = DEFAULT_CLEARANCE,
        encoding: str = "hull",
    ):
        if not isinstance(scene, Scene):
            raise TypeError(f"scene must be a Scene; got {type(scene).__name__}")
        omega = float(omega)
        if not (np.isfinite(omega) and omega >= 0):
            raise ValueError(f"omega must be a finite number >= 0; got {omega!r}")
        clearance = float(clearance)
        if not (np.isfinite(clearance) and 0 <= clearance < 1):
            raise ValueError(f"clearance must be a fraction of the radius in [0, 1); got {clearance!r}")
        self.scene = scene
        self.n_waypoints = int(waypoints)
        self.samples = int(samples)
        self.omega = omega
        self.clearance = clearance
        self.encoding = encoding
        self.box = encoding_box(scene, encoding)
        basis = spline_basis(waypoints, samples)
        self.basis = basis
        m, k = self.samples, self.n_waypoints
        lower, span = _bounds_arrays(self.box)
        inner = basis[:, 1:-1]  # (m, k)
        # All sample coordinates in one product: [X | Y] = Z @ matrix + offset,
        # an (n, 2m) array whose first m columns are x and last m are y.
        matrix = np.zeros((2 * k, 2 * m))
        matrix[:k, :m] = span[0] * inner.T
        matrix[k:, m:] = span[1] * inner.T
        offset = np.concatenate(
            [
                scene.start[a] * basis[:, 0] + scene.goal[a] * basis[:, -1] + lower[a] * inner.sum(axis=1)
                for a in (0, 1)
            ]
        )
        offset[[0, m]] = scene.start  # the ends are start and goal exactly
        offset[[m - 1, 2 * m - 1]] = scene.goal
        self._matrix, self._offset = matrix, offset
        obstacles = scene.obstacles
        self._cx = obstacles[:, 0].copy()
        self._cy = obstacles[:, 1].copy()
        # The penalty sees every disc grown by `clearance` of its radius, so a
        # near-optimal path, which hugs the (grown) boundary, keeps clear of the
        # true disc that the exact collision test checks.
        self._r = obstacles[:, 2] * (1.0 + clearance)
        self._r2 = self._r * self._r
        self._r2_true = obstacles[:, 2] * obstacles[:, 2]
        # Segment midpoints M are linear in z, and so is 2 M.c for every centre
        # c.  The culling test of _terms needs, for every path, obstacle and
        # segment, 2 M.c + r^2 - |c|^2 + 2 r h with h a per-path number: all of
        # it is one product [Z | 1 | h] @ cull_matrix of shape (n, b * (m - 1)).
        s = m - 1
        mid_matrix = 0.5 * (matrix[:, :-1] + matrix[:, 1:])  # (2k, 2m - 1)
        mid_offset = 0.5 * (offset[:-1] + offset[1:])
        centre_sq = self._cx**2 + self._cy**2
        blocks = [
            np.vstack(
                [
                    2 * (cx * mid_matrix[:, :s] + cy * mid_matrix[:, m:]),
                    2 * (cx * mid_offset[:s] + cy * mid_offset[m:]) + (r * r - c2),
                    np.full(s, 2 * r),
                ]
            )
            for cx, cy, r, c2 in zip(self._cx, self._cy, self._r, centre_sq)
        ]
        self._cull_matrix = np.hstack(blocks) if blocks else np.zeros((2 * k + 2, 0))
        self._scale_sq = float((centre_sq + self._r2).max()) if obstacles.size else 0.0
        self._r_min = float(self._r.min()) if obstacles.size else 1.0
        ws_lower, ws_span = scene.lower, scene.upper - scene.lower
        self._lower = ws_lower.copy()
        self._upper = scene.upper.copy()
        self._span = ws_span.copy()
        self._lower_xy = np.repeat(ws_lower, m)
        self._upper_xy = np.repeat(scene.upper, m)
        self._outside_weights = np.repeat(1.0 / (ws_span * m), m)  # mean over samples, per unit span

    @property
    def dim(self) -> int:
        """Length ``2k`` of a decision vector."""
        return 2 * self.n_waypoints

    def __repr__(self) -> str:
        return (
            f"PathCost(scene={self.scene.name!r}, waypoints={self.n_waypoints}, "
            f"samples={self.samples}, omega={self.omega:g}, clearance={self.clearance:g}, "
            f"encoding={self.encoding!r})"
        )

    # ---- encoding -----------------------------------------------------------
    def decode(self, z) -> np.ndarray:
        """Waypoints ``(..., k, 2)`` of decision vectors ``(..., 2k)``."""
        return decode_waypoints(self._check(z, allow_1d=True), self.box)

    def encode(self, waypoints) -> np.ndarray:
        """Decision vectors ``(..., 2k)`` of waypoints ``(..., k, 2)``."""
        return encode_waypoints(waypoints, self.box)

    def _check(self, Z, allow_1d: bool = False) -> np.ndarray:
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

    def sample_paths(self, Z) -> np.ndarray:
        """Sampled paths ``(n, samples, 2)`` of decision vectors ``(n, 2k)``."""
        XY = self._coordinates(self._check(Z))
        m = self.samples
        return np.stack([XY[:, :m], XY[:, m:]], axis=-1)

    def terms(self, Z) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(length, obstacle_penalty, workspace_penalty)``, each ``(n,)``."""
        Z = self._check(Z)
        return self._terms(Z, self._coordinates(Z))[:3]

    def _terms(self, Z: np.ndarray, XY: np.ndarray):
        n = XY.shape[0]
        m = self.samples
        s = m - 1
        b = self._r.size
        # Segment vectors; column s of `step` (y_0 - x_last) is not a segment.
        step = XY[:, 1:] - XY[:, :-1]  # (n, 2m - 1)
        sq = step * step
        len2 = sq[:, :s] + sq[:, m:]
        seg = np.sqrt(len2)
        length = seg.sum(axis=1)

        obstacle_penalty = np.zeros(n)
        collides = np.zeros(n, dtype=bool)
        if b:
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
            lhs = (augmented @ self._cull_matrix).reshape(n, b, s)
            candidates = np.flatnonzero(lhs > rhs[:, None, :])
            if candidates.size:
                row, rest = np.divmod(candidates, b * s)
                obstacle, col = np.divmod(rest, s)
                at = row * (2 * m) + col  # x of P in XY
                at_step = row * (2 * m - 1) + col  # x of Q - P in step
                d2 = segment_sq_distances(
                    XY.take(at),
                    XY.take(at + m),
                    step.take(at_step),
                    step.take(at_step + m),
                    self._cx.take(obstacle),
                    self._cy.take(obstacle),
                )
                r2 = self._r2.take(obstacle)
                # (r^2 - d^2) > 0 exactly when d^2 < r^2: zero penalty <=> no collision.
                depth = np.maximum(r2 - d2, 0.0)
                depth /= r2
                obstacle_penalty = np.bincount(row, weights=depth, minlength=n) / s
                # The exact test against the true discs (the culled pairs are a
                # superset of the pairs that can touch them).
                hit = d2 < self._r2_true.take(obstacle)
                collides = np.bincount(row[hit], minlength=n) > 0

        # At most one of (lower - p, p - upper) is positive; the weighted mean
        # over samples and axes is one matrix-vector product.
        outside = np.maximum(self._lower_xy - XY, XY - self._upper_xy)
        np.maximum(outside, 0.0, out=outside)
        workspace_penalty = outside @ self._outside_weights
        return length, obstacle_penalty, workspace_penalty, collides | (workspace_penalty > 0)

    def __call__(self, Z) -> np.ndarray:
        """Costs ``(n,)`` of decision vectors ``(n, 2k)`` (eq. 11, corrected penalty)."""
        Z = self._check(Z)
        length, obstacle_penalty, workspace_penalty, infeasible = self._terms(Z, self._coordinates(Z))
        return self._cost(length, obstacle_penalty, workspace_penalty, infeasible)

    def _cost(self, length, obstacle_penalty, workspace_penalty, infeasible):
        cost = length * (1.0 + self.omega * (obstacle_penalty + workspace_penalty))
        return np.where(infeasible, INFEASIBLE_FACTOR * cost, cost)

    def path(self, z) -> PathEvaluation:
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
        length, obstacle_penalty, workspace_penalty = (float(v[0]) for v in terms[:3])
        points = np.stack([XY[0, : self.samples], XY[0, self.samples :]], axis=-1)
        inside = bool(np.all((points >= self._lower) & (points <= self._upper)))
        return PathEvaluation(
            points=points,
            waypoints=decode_waypoints(z, self.box),
            length=length,
            cost=cost,
            obstacle_penalty=obstacle_penalty,
            workspace_penalty=workspace_penalty,
            collides=bool(polyline_collides(points, self.scene.obstacles)),
            inside_workspace=inside,
        )


def path_problem(
    scene: Scene,
    waypoints: int = 3,
    samples: int = 100,
    omega: float = 10.0,
    clearance: float = DEFAULT_CLEARANCE,
    encoding: str = "hull",
) -> Problem:
    """The path-planning problem of ``scene`` as a :class:`~island_aoa.problem.Problem`.

    Bounds are ``[0, 1]^(2k)`` (see the module notes for the encoding); the
    function is a :class:`PathCost`, picklable with the standard ``pickle``.
    ``f_min`` is left unset: the exact shortest path
    (:func:`~island_aoa.pathplanning.geometry.shortest_path_length`) is a
    lower bound on the cost of every feasible path, but a k-waypoint spline
    cannot reach it exactly.

    Parameters
    ----------
    scene : Scene
    waypoints, samples, omega
        See :class:`PathCost`.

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
    cost = PathCost(
        scene, waypoints=waypoints, samples=samples, omega=omega, clearance=clearance, encoding=encoding
    )
    return Problem(cost, bounds=(np.zeros(cost.dim), np.ones(cost.dim)), name=f"path-{scene.name}")


def evaluate_path(problem: Problem | PathCost, z) -> PathEvaluation:
    """Decode and evaluate one decision vector of a :func:`path_problem` (or a :class:`PathCost`).

    Returns the sampled path ``(samples, 2)``, the waypoints, the length, the
    cost and the exact collision flag.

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
