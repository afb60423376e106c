"""``plan``: the robot path-planning application (section 5 of the paper).

Two ways to plan, chosen by ``seeding``:

``"homotopy"`` (the default)
    The exact shortest paths of a few distinct homotopy classes (which side
    of each obstacle the path passes) are computed on the tangent graph;
    for each waypoint count ``k`` (5, 7 and 9 by default) the spline's
    waypoints are fitted to each of them by least squares on arc-length
    samples, each fit is made feasible (pushed away from the obstacles by a
    growing distance until the exact test passes), the chosen method
    refines them on the island model -- one island per class, seeded with
    its fit and small perturbations, migration letting the best class win
    -- and a bounded quasi-Newton polish on the same cost finishes.  The best
    path over ``k`` is returned.  A random population rarely samples the
    basin of the optimum's class; this is what makes the planner work on
    scenes it has never seen.
``"random"``
    The paper's experiment: the method alone, from a random population.

The result carries the sampled path, its exact clearance from the true
obstacles, the spline's largest curvature and its length as a ratio to the
exact shortest path.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import OptimizeResult

from ..backends import IslandPool
from ..backends.processes import resolve_workers
from ..methods import METHODS
from ..optimize import minimize, seed_sequence
from ..threads import blas_threads_limited
from ..validation import check_bool, check_choice, check_int, check_real, describe
from . import exact, geometry
from .certify import PathCertificate
from .cost import PathCost, PathEvaluation, PreparedPolygon
from .exact import NoPathError, ShortestPath
from .geometry import scene_clearance
from .gradient import value_and_gradient
from .scene import SCENES, Frame, Scene, normalised

__all__ = ["DEFAULT_WAYPOINTS", "SEEDINGS", "NoPathError", "plan", "resolve_scene"]

#: Waypoint counts tried by homotopy seeding; the best path over them is returned.
DEFAULT_WAYPOINTS = (5, 7, 9)
#: Waypoints of the random (paper) seeding.
PAPER_WAYPOINTS = 3
SEEDINGS = ("homotopy", "random")
#: Homotopy classes seeded by default (at most).
DEFAULT_CLASSES = 4
#: Homotopy seeding skips the remaining waypoint counts once a path is within this ratio of the optimum.
DEFAULT_TARGET_RATIO = 1.002
#: Members per island of the homotopy refinement, and its iterations.
REFINE_ISLAND_SIZE = 10
REFINE_MAXITER = 20
#: Standard deviation of the perturbations around a seed, in the decision space [0, 1]^(2k).
SEED_SPREAD = 0.005
#: Largest move of one coordinate in the polish's steepest-descent steps (decision space [0, 1]).
FIRST_STEP = 0.02
#: Iterations of the quasi-Newton polish.
POLISH_MAXITER = 200
#: The planner's copy of a scene in its unit frame is rounded to multiples of this (see ``normalised``).
UNIT_QUANTUM = 2.0**-40


def resolve_scene(scene: Scene | str) -> Scene:
    """A :class:`Scene`, or the built-in scene of that name."""
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, str) and scene in SCENES:
        return SCENES[scene]
    raise ValueError(f"scene must be a Scene or one of {', '.join(sorted(SCENES))}; got {scene!r}")


# ---- geometry: the exact optimum, the homotopy classes, the clearance --------------


def homotopy_candidates(scene: Scene, robot_radius: float = 0.0, max_classes: int = DEFAULT_CLASSES) -> list:
    """Exact shortest paths of up to ``max_classes`` distinct homotopy classes, shortest first.

    :func:`~island_aoa.pathplanning.exact.homotopy_paths`, among the
    obstacles grown by ``robot_radius``.
    """
    return list(exact.homotopy_paths(scene, robot_radius=robot_radius, max_classes=max_classes))


def class_margin(scene: Scene, candidate: ShortestPath, robot_radius: float, margin: float) -> float:
    """The penalty margin for one homotopy class: ``margin``, or less where the class threads a narrow passage.

    The penalty grows every obstacle by ``margin`` beyond ``robot_radius``,
    so it closes a passage narrower than twice that (or, beside a wall,
    than ``margin``) and no path of the class could cost less than an
    infeasible one.  Where the class's exact path goes through such a
    passage (:func:`~island_aoa.pathplanning.exact.narrow_passages`),
    the margin is cut to a quarter of the passage's width (half of it
    beside a wall), which leaves half the passage open.
    """
    if len(candidate.points) < 2 or margin == 0:
        return margin
    pair, wall = exact.narrow_passages(candidate.points, scene, robot_radius, below=4.0 * margin)
    return float(min(margin, 0.25 * pair, 0.5 * wall))


def _rank(evaluation: PathEvaluation) -> tuple[int, float]:
    """Order of paths: feasible ones by length, then infeasible ones by cost."""
    return (0, evaluation.length) if evaluation.feasible else (1, evaluation.cost)


# ---- seeds: fit the spline to a polyline, then make it feasible ---------------------


def _arc_length_samples(points: np.ndarray, samples: int) -> np.ndarray:
    """``samples`` points equally spaced in arc length along a polyline (its ends included)."""
    points = np.asarray(points, dtype=float)
    steps = np.hypot(*np.diff(points, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    if s[-1] == 0:
        return np.repeat(points[:1], samples, axis=0)
    u = np.linspace(0.0, s[-1], samples)
    return np.stack([np.interp(u, s, points[:, 0]), np.interp(u, s, points[:, 1])], axis=1)


def _push_out(targets: np.ndarray, cost: PathCost, distance: float) -> np.ndarray:
    """Move target points ``(..., m, 2)`` to at least ``distance`` beyond every grown obstacle's boundary."""
    out = np.array(targets, dtype=float)
    scene = cost.scene
    grow = cost.robot_radius + distance
    for _ in range(3):  # overlapping obstacles can push a point into each other
        for cx, cy, r in scene.obstacles:
            v = out - (cx, cy)
            d = np.hypot(v[..., 0], v[..., 1])
            inside = d < r + grow
            if inside.any():
                safe = np.where(d > 0, d, 1.0)
                scale = np.where(d > 0, (r + grow) / safe, 1.0)
                moved = (cx, cy) + v * scale[..., None]
                out = np.where(inside[..., None], moved, out)
        for poly in cost._polygons:
            out = _push_out_of_polygon(out, poly, grow)
        # Keep off the walls too: the spline overshoots its targets a little.
        inset = np.minimum(distance, 0.25 * (scene.upper - scene.lower))
        out = np.clip(out, scene.lower + inset, scene.upper - inset)
    return out


def _push_out_of_polygon(points: np.ndarray, poly: PreparedPolygon, grow: float) -> np.ndarray:
    V, E = poly.vertices, poly.edges
    flat = points.reshape(-1, 2)
    px, py = flat[:, 0:1], flat[:, 1:2]
    len2 = (E * E).sum(axis=1)
    t = np.clip(((px - V[:, 0]) * E[:, 0] + (py - V[:, 1]) * E[:, 1]) / len2, 0.0, 1.0)
    qx, qy = V[:, 0] + t * E[:, 0], V[:, 1] + t * E[:, 1]
    dist = np.hypot(px - qx, py - qy)
    nearest = np.argmin(dist, axis=1)
    rows = np.arange(flat.shape[0])
    q = np.stack([qx[rows, nearest], qy[rows, nearest]], axis=1)
    inside = (poly.normals @ flat.T - poly.offsets[:, None]).max(axis=0) < 0
    # Outward direction: away from the boundary point, or the nearest edge's normal from inside.
    away = flat - q
    norm = np.hypot(away[:, 0], away[:, 1])
    direction = np.where(
        (inside | (norm == 0))[:, None], poly.normals[nearest], away / np.where(norm > 0, norm, 1.0)[:, None]
    )
    signed = np.where(inside, -dist[rows, nearest], dist[rows, nearest])
    moved = q + direction * grow
    return np.where((signed < grow)[:, None], moved, flat).reshape(points.shape)


def fit_waypoints(cost: PathCost, targets: np.ndarray) -> np.ndarray:
    """Decision vectors ``(..., 2k)`` whose splines fit ``targets`` ``(..., samples, 2)`` in least squares.

    The sampled spline is ``B @ knots`` (:func:`~island_aoa.pathplanning.cost.spline_basis`)
    with start and goal fixed, so the waypoints solve one linear least-squares
    problem; the result is clipped to the decision box ``[0, 1]^(2k)``.
    """
    B = cost.basis
    start, goal = cost.scene.start, cost.scene.goal
    rhs = np.asarray(targets, dtype=float) - B[:, :1] * start - B[:, -1:] * goal
    inner = B[1:-1, 1:-1]  # the pinned end rows carry no information
    W = np.linalg.pinv(inner) @ rhs[..., 1:-1, :]  # (..., k, 2)
    return np.clip(cost.encode(W), 0.0, 1.0)


def push_distances(cost: PathCost) -> np.ndarray:
    """How far :func:`feasible_seed` pushes a candidate's samples beyond the grown obstacles.

    The first steps follow the class's margin (which is small where the
    class threads a narrow passage); the larger ones a thousandth of the
    encoding box, so they reach as far whatever the margin.
    """
    unit = max(cost.margin, 1e-3 * float((cost.box[:, 1] - cost.box[:, 0]).max()))
    return np.concatenate([[0.0, cost.margin, 2.0 * cost.margin], unit * 2.0 ** np.arange(2, 9)])


def feasible_seed(
    cost: PathCost, polyline: np.ndarray, signature: Sequence[int] | None = None
) -> tuple[np.ndarray, int]:
    """The fitted seed of one candidate polyline, pushed out until it is feasible.

    The candidate's arc-length samples are moved to a growing distance
    beyond the grown obstacles (``push_distances``: 0, 1 and 2 margins, then
    4, 8, ... 256 thousandths of the encoding box, in one vectorised batch)
    and each is fitted.  Returned, with the number of
    cost evaluations spent: the cheapest feasible fit that stays in the
    candidate's homotopy class (``signature``, when given); else the
    cheapest fit in the class, infeasible, for the polish to repair (a
    class through a gap too narrow for the pushes); else the unpushed fit.
    """
    targets = _arc_length_samples(polyline, cost.samples)
    distances = push_distances(cost)
    stack = np.stack([_push_out(targets, cost, d) for d in distances])
    Z = fit_waypoints(cost, stack)
    values = cost(Z)
    in_class = np.ones(len(Z), dtype=bool)
    if signature is not None:
        paths = cost.sample_paths(Z)
        in_class = np.array([geometry.winding_signature(p, cost.scene) == tuple(signature) for p in paths])
    if not in_class.any():
        return Z[0], len(Z)
    feasible = values == cost.terms(Z)[0] * (1 + cost.omega * (cost.terms(Z)[1] + cost.terms(Z)[2]))
    pool = np.flatnonzero(in_class & feasible)
    if not pool.size:
        pool = np.flatnonzero(in_class)
    return Z[pool[np.argmin(values[pool])]], len(Z)


# ---- refinement: the island model seeded by class, then a local polish -------------


def _refine(
    cost: PathCost,
    seeds: list[np.ndarray],
    method: str,
    rng_seed: np.random.SeedSequence,
    workers: Any,
    options: dict[str, Any],
) -> OptimizeResult:
    """The method on one island per class, each started around its seed; returns minimize's result."""
    n_classes = len(seeds)
    island_size = int(options.pop("island_size", REFINE_ISLAND_SIZE))
    options.setdefault("islands", n_classes)
    options.setdefault("pop_size", island_size * options["islands"])
    options.setdefault("maxiter", REFINE_MAXITER)
    islands = options["islands"]
    n = options["pop_size"] // islands
    init_seq, run_seq = rng_seed.spawn(2)
    rng = np.random.default_rng(init_seq)
    rows = []
    for i in range(islands):
        centre = seeds[i % n_classes]
        around = centre + SEED_SPREAD * rng.standard_normal((n - 1, centre.size))
        rows.append(np.vstack([centre, np.clip(around, 0.0, 1.0)]))
    init = np.vstack(rows)
    bounds = [(0.0, 1.0)] * cost.dim
    if isinstance(workers, numbers.Integral) and workers > islands:
        workers = islands
    return minimize(
        cost, bounds, method=method, vectorized="rows", seed=run_seq, workers=workers, init=init, **options
    )


def _box_lbfgs(
    values: Callable[[np.ndarray], np.ndarray],
    x0: np.ndarray,
    maxiter: int,
    memory: int = 10,
    ftol: float = 1e-12,
    gradient: Callable[[np.ndarray], tuple[float, np.ndarray]] | None = None,
) -> tuple[np.ndarray, int]:
    """Projected L-BFGS on the box ``[0, 1]^d`` with a batched backtracking line search.

    ``values(X)`` returns the costs of the rows of ``X``; ``gradient(x)``, when
    given, the value and the gradient at one point (the analytic gradient of
    :mod:`~island_aoa.pathplanning.gradient`).  Without it every gradient is a
    central difference whose ``2d + 1`` points go in one call.  The
    backtracking step sizes of a line search go in one call, so an iteration
    costs one or two vectorised calls.  Written in numpy on purpose: scipy's
    L-BFGS-B and SLSQP spend most of their time in small BLAS calls, which
    OpenBLAS threads slowed up to forty-fold on a loaded two-core machine.
    """
    d = x0.size
    h = 1e-7
    stencil = np.vstack([np.zeros(d), h * np.eye(d), -h * np.eye(d)])
    trial_steps = 0.5 ** np.arange(1, 31)
    calls = [0]

    def evaluate(x: np.ndarray) -> tuple[float, np.ndarray]:
        if gradient is not None:
            calls[0] += 1
            return gradient(x)
        v = values(x + stencil)
        calls[0] += len(stencil)
        return float(v[0]), (v[1 : d + 1] - v[d + 1 :]) / (2 * h)

    x = np.clip(np.asarray(x0, dtype=float), 0.0, 1.0)
    f, g = evaluate(x)
    S: list[np.ndarray] = []
    Y: list[np.ndarray] = []
    quiet = 0
    for _ in range(maxiter):
        # Variables held at a bound by the gradient do not move.
        free = ~(((x <= 0.0) & (g > 0)) | ((x >= 1.0) & (g < 0)))
        q = np.where(free, g, 0.0)
        alphas = []
        for s_, y_ in zip(reversed(S), reversed(Y), strict=False):
            a = (s_ @ q) / (y_ @ s_)
            alphas.append(a)
            q = q - a * y_
        if S:
            q *= (S[-1] @ Y[-1]) / (Y[-1] @ Y[-1])
        for (s_, y_), a in zip(zip(S, Y, strict=False), reversed(alphas), strict=False):
            q = q + (a - (y_ @ q) / (y_ @ s_)) * s_
        direction = np.where(free, -q, 0.0)
        if not S or g @ direction >= 0:  # steepest descent (memory reset), its first step bounded
            direction, S, Y = np.where(free, -g, 0.0), [], []
            largest = float(np.abs(direction).max())
            if largest > FIRST_STEP:
                direction *= FIRST_STEP / largest
        if not np.any(direction):
            break
        x_new = np.clip(x + direction, 0.0, 1.0)
        f_new, g_new = evaluate(x_new)
        if not f_new <= f + 1e-4 * (g @ (x_new - x)):
            trials = np.clip(x + trial_steps[:, None] * direction, 0.0, 1.0)
            tv = values(trials)
            calls[0] += len(trials)
            ok = np.flatnonzero(tv <= f + 1e-4 * ((trials - x) @ g))
            if not ok.size:
                break
            x_new = trials[ok[0]]
            f_new, g_new = evaluate(x_new)
        s_, y_ = x_new - x, g_new - g
        if s_ @ y_ > 1e-16 * (y_ @ y_):
            S.append(s_)
            Y.append(y_)
            if len(S) > memory:
                S.pop(0)
                Y.pop(0)
        quiet = quiet + 1 if f - f_new <= ftol * max(1.0, abs(f)) else 0
        x, f, g = x_new, f_new, g_new
        if quiet >= 3:
            break
    return x, calls[0]


def polish(cost: PathCost, z: np.ndarray, maxiter: int = POLISH_MAXITER) -> tuple[np.ndarray, int]:
    """A bounded quasi-Newton polish from ``z`` on the cost without its infeasibility step.

    Returns ``(z, nfev)``.  The step (the factor on an infeasible path) has
    no gradient and only breaks line searches, so the polish sees
    ``infeasible_factor = 1``.  Where the penalised minimum still cuts an
    obstacle (a sharp corner of a polygon or of overlapping obstacles can
    be worth cutting at ``omega = 10``), the polish goes on from there with
    ``omega`` ten and a hundred times larger.  The result is the best of the
    stages by the full cost.
    """
    nfev = 0
    best, best_value = np.asarray(z, dtype=float), float(cost(np.asarray(z, dtype=float)[None, :])[0])
    current = best
    for factor in (1.0, 10.0, 100.0):
        smooth = cost.replace(omega=cost.omega * factor, infeasible_factor=1.0)
        analytic = functools.partial(value_and_gradient, smooth) if smooth.max_curvature is None else None
        current, spent = _box_lbfgs(smooth, current, maxiter, gradient=analytic)
        evaluation = cost.path(current)
        nfev += spent + 1
        if evaluation.cost < best_value:
            best, best_value = current, evaluation.cost
        if evaluation.feasible:
            break
    return best, nfev


# ---- certificate and repair ----------------------------------------------------------

#: Candidates certified per waypoint count before the best uncertified one is kept.
CERTIFY_TRIES = 3
#: Repairs of a candidate whose certificate fails (a denser, wider penalty, then a polish).
REPAIRS = 2


@dataclass(frozen=True)
class _Run:
    """The path chosen for one waypoint count, with what is proven about it."""

    k: int
    z: np.ndarray
    evaluation: PathEvaluation
    certificate: PathCertificate
    history: np.ndarray
    nit: int
    message: str


def _certified_ok(certificate: PathCertificate, cost: PathCost) -> bool:
    """Proven clear of the grown obstacles, inside the workspace, cusp-free and within the curvature limit."""
    curvature_ok = cost.max_curvature is None or certificate.max_curvature <= cost.max_curvature
    return (
        certificate.collision_free(cost.robot_radius)
        and certificate.inside_workspace
        and certificate.cusp_free
        and curvature_ok
    )


def _repair(
    cost: PathCost, class_cost: PathCost, z: np.ndarray, certificate: PathCertificate, judge: Scene
) -> tuple[np.ndarray, PathCertificate, int]:
    """Polish again where the whole spline is not proven free: twice the samples, the margin widened.

    The penalty is exact for the sampled polyline; between samples the
    spline can dip by about ``kappa l^2 / 8`` toward an obstacle.  Doubling
    the samples cuts that four-fold, and the margin grows by twice the
    shortfall the certificate measured.  Returns ``(z, certificate, nfev)``.
    """
    nfev = 0
    for _ in range(REPAIRS):
        shortfall = max(cost.robot_radius - certificate.min_clearance, 0.0)
        wider = class_cost.replace(
            margin=class_cost.margin + 2.0 * shortfall, samples=min(2 * class_cost.samples, 800)
        )
        z, spent = polish(wider, z)
        nfev += spent
        certificate = cost.certificate(z, judge)
        if _certified_ok(certificate, cost):
            break
        class_cost = wider
    return z, certificate, nfev


def _choose_certified(
    cost: PathCost, candidates: list[tuple[np.ndarray, PathEvaluation, PathCost]], judge: Scene
) -> tuple[np.ndarray, PathEvaluation, PathCertificate, int]:
    """The best candidate (by :func:`_rank`) whose whole spline is proven feasible, repairing if needed.

    Up to ``CERTIFY_TRIES`` candidates are certified in order, and one whose
    samples are feasible but whose whole spline is not is repaired; if none is
    proven feasible, the first, as it was.  Returns ``(z, evaluation,
    certificate, nfev)``.
    """
    ordered = sorted(candidates, key=lambda c: _rank(c[1]))
    nfev = 0
    first: tuple[np.ndarray, PathEvaluation, PathCertificate] | None = None
    for z, evaluation, class_cost in ordered[:CERTIFY_TRIES]:
        certificate = cost.certificate(z, judge)
        if not _certified_ok(certificate, cost):
            if first is None:
                first = (z, evaluation, certificate)
            if not evaluation.feasible:
                # Its samples already collide: a cut, not a dip between samples, which
                # denser samples and a wider margin do not mend (measured on the walls
                # of the narrow family).
                continue
            z, certificate, spent = _repair(cost, class_cost, z, certificate, judge)
            nfev += spent
            evaluation = cost.path(z)
        if _certified_ok(certificate, cost):
            return z, evaluation, certificate, nfev
    if first is None:  # no candidate at all cannot happen: every class gives a seed
        z, evaluation, _ = ordered[0]
        first = (z, evaluation, cost.certificate(z, judge))
    return (*first, nfev)


# ---- plan ---------------------------------------------------------------------------


def _check_waypoints(waypoints: int | Sequence[int] | None, seeding: str) -> tuple[int, ...]:
    if waypoints is None:
        return DEFAULT_WAYPOINTS if seeding == "homotopy" else (PAPER_WAYPOINTS,)
    if isinstance(waypoints, numbers.Integral) and not isinstance(waypoints, bool):
        return (check_int("waypoints", waypoints, minimum=1),)
    if isinstance(waypoints, (str, bytes)) or not isinstance(waypoints, Sequence) or not waypoints:
        raise TypeError(
            f"waypoints must be an integer >= 1 or a non-empty sequence of them; got {describe(waypoints)}"
        )
    return tuple(check_int("waypoints", k, minimum=1) for k in waypoints)


def _optional_real(name: str, value: Any, **bounds: Any) -> float | None:
    return None if value is None else check_real(name, value, **bounds)


def plan(
    scene: Scene | str,
    method: str = "apaoa",
    waypoints: int | Sequence[int] | None = None,
    seed: Any = None,
    workers: Any = 1,
    *,
    seeding: str = "homotopy",
    refine: bool = True,
    robot_radius: float = 0.0,
    margin: float | None = None,
    max_curvature: float | None = None,
    classes: int = DEFAULT_CLASSES,
    target_ratio: float = DEFAULT_TARGET_RATIO,
    samples: int = 100,
    omega: float = 10.0,
    encoding: str = "hull",
    **minimize_options: Any,
) -> OptimizeResult:
    """Plan a spline path from ``scene.start`` to ``scene.goal`` that is proven collision-free.

    Parameters
    ----------
    scene : Scene or str
        A scene, or the name of a built-in one (``SCENES``).
    method : str
        Any method of ``island_aoa.METHODS`` ("apaoa", "aoa", "pso", "ga", "aco").
    waypoints : int or sequence of int, optional
        Waypoint counts ``k`` to try (decision variables: ``2k``); the best
        path over them is returned.  Default ``(5, 7, 9)`` with homotopy
        seeding, ``3`` (the paper's) with random seeding.
    seed, workers
        As for :func:`~island_aoa.minimize`.  The same seed gives the same
        path for every worker count.
    seeding : {"homotopy", "random"}
        ``"homotopy"`` (default): seed from the exact shortest paths of up
        to ``classes`` homotopy classes, refine, polish (see the module
        notes).  ``"random"``: the method alone from a random population
        (pop 40, 500 iterations unless given), the paper's experiment.
    refine : bool
        With homotopy seeding, run the method on the seeded islands before
        the polish (default True); False gives seeding plus polish alone.
    robot_radius : float
        Absolute distance every point of the path keeps from every
        obstacle (default 0).
    margin : float, optional
        Extra absolute distance the penalty keeps (default 0.01 % of the
        encoding box's larger side); see
        :class:`~island_aoa.pathplanning.cost.PathCost`.
    max_curvature : float, optional
        Enforce a limit on the spline's curvature through the cost.
    classes : int
        Homotopy classes seeded (at most; default 4).
    target_ratio : float
        With homotopy seeding the waypoint counts are tried in order, and the
        rest are skipped once a path proven feasible is no longer than
        ``target_ratio`` times the exact optimum (a lower bound on every
        path's length, so the others could gain at most that much).  Default
        1.002; 1 tries every count.
    samples, omega, encoding
        Points sampled along the spline, the penalty factor of eq. 11 and
        the box the waypoints are encoded over; see
        :class:`~island_aoa.pathplanning.cost.PathCost`.
    **minimize_options
        Passed to :func:`~island_aoa.minimize` (``pop_size``, ``maxiter``,
        ``islands``, ``migration_interval``, ``callback``, ...).  With
        homotopy seeding the defaults are one island per class of
        ``REFINE_ISLAND_SIZE`` members and ``REFINE_MAXITER`` iterations.

    Returns
    -------
    OptimizeResult
        ``points`` (the spline sampled at ``samples`` parameters, start to
        goal), ``pieces`` (the spline's cubic Bezier control points, ``(k +
        1, 4, 2)``: the path itself), ``waypoints``, ``length`` (the
        spline's arc length), ``collision_free`` (proven over the whole
        spline: its certified clearance from the true obstacles is at least
        ``robot_radius``), ``min_clearance`` (that certified lower bound)
        and ``clearance_upper`` (the clearance of a point of the curve; the
        truth lies between), ``min_speed_ratio`` (a proven lower bound on
        the speed along the parameter over its mean) and ``cusp_free``
        (it is at least ``SPEED_FLOOR``), ``max_curvature`` (of the
        spline), ``inside_workspace`` (the whole spline), ``optimum`` (the
        exact shortest length among the obstacles grown by
        ``robot_radius``), ``ratio`` (``length / optimum``),
        ``optimal_points``, ``cost``, ``history``, ``nfev``, ``nit``, ``x``
        (the decision vector), ``n_waypoints``, ``class_lengths`` (the
        seeded classes' exact optima), ``success``, ``message``,
        ``seconds``.  ``success`` is True exactly when the path is proven
        collision-free, inside the workspace, cusp-free and (with a limit)
        within ``max_curvature``.  When start equals goal the path is that
        point, of length 0 and ratio 1, and nothing is optimised.

    Raises
    ------
    NoPathError
        (A ValueError.) No collision-free path exists, raised by the exact
        solver before any optimisation.
    ValueError, TypeError
        For a bad argument, naming it, before any work.

    Examples
    --------
    >>> from island_aoa.pathplanning import plan
    >>> res = plan("yarpiz3", seed=1)
    >>> res.collision_free, res.cusp_free, res.points.shape, res.ratio < 1.01
    (True, True, (100, 2), True)
    """
    t0 = time.perf_counter()
    scene = resolve_scene(scene)
    if not isinstance(method, str):
        raise TypeError(f"method must be one of {', '.join(sorted(METHODS))}; got {describe(method)}")
    check_choice("method", method.lower(), tuple(sorted(METHODS)))
    seeding = check_choice("seeding", seeding, SEEDINGS)
    ks = _check_waypoints(waypoints, seeding)
    settings = _Settings(
        method=method,
        ks=ks,
        seeding=seeding,
        refine=check_bool("refine", refine),
        robot_radius=check_real("robot_radius", robot_radius, minimum=0.0),
        classes=check_int("classes", classes, minimum=1),
        target_ratio=check_real("target_ratio", target_ratio, minimum=1.0),
        minimize_options=minimize_options,
        judge=scene,
    )
    margin = _optional_real("margin", margin, minimum=0.0)
    max_curvature = _optional_real("max_curvature", max_curvature, positive=True)
    # Plan in the scene's unit frame (every tolerance relative), on a copy rounded to UNIT_QUANTUM so
    # that a scaled copy of a scene plans the same; certify against the unrounded unit scene.
    unit, frame = normalised(scene, quantum=UNIT_QUANTUM)
    judge = normalised(scene)[0] if not frame.identity else scene
    # Rounded up: a path proven to keep the rounded radius keeps the true one.
    robot_radius_unit = math.ceil(settings.robot_radius / frame.scale / UNIT_QUANTUM) * UNIT_QUANTUM
    unit_settings = dataclasses.replace(settings, robot_radius=robot_radius_unit, judge=judge)
    costs = {
        k: PathCost(
            unit,
            waypoints=k,
            samples=samples,
            omega=omega,
            robot_radius=robot_radius_unit,
            margin=None if margin is None else round(margin / frame.scale / UNIT_QUANTUM) * UNIT_QUANTUM,
            encoding=encoding,
            max_curvature=None if max_curvature is None else _rounded(max_curvature * frame.scale),
        )
        for k in ks
    }
    # The classes' search builds the tangent graph once; its first path is the optimum.  Either
    # raises NoPathError before any optimisation.
    candidates: list[ShortestPath] = []
    if seeding == "homotopy":
        candidates = homotopy_candidates(unit, robot_radius_unit, settings.classes)
        best_possible = candidates[0]
    else:
        best_possible = exact.shortest_path(unit, robot_radius=robot_radius_unit)
    unit_settings = dataclasses.replace(unit_settings, candidates=tuple(candidates))
    seed_seq = seed_sequence(seed)
    if np.array_equal(scene.start, scene.goal):
        result = _point_result(unit, costs[ks[0]], best_possible, method, seeding, t0)
        return _in_scene_frame(result, scene, frame, settings.robot_radius)
    pool = _start_pool(workers, settings)
    try:
        # Thousands of small products: one BLAS thread (see island_aoa.threads).
        with blas_threads_limited(1):
            runs, nfev, class_lengths = _plan(
                unit, unit_settings, costs, best_possible, seed_seq, pool or workers
            )
            result = _result(unit, unit_settings, costs, best_possible, runs, nfev, class_lengths, t0)
    finally:
        if pool is not None:
            pool.close()
    return _in_scene_frame(result, scene, frame, settings.robot_radius)


def _rounded(value: float) -> float:
    """``value`` to 12 significant digits, so that scaled copies of a scene get the same number."""
    return float(f"{value:.12g}")


def _in_scene_frame(
    result: OptimizeResult, scene: Scene, frame: Frame, robot_radius: float
) -> OptimizeResult:
    """A result planned in ``frame``'s unit coordinates, in the scene's own.

    Points, lengths and clearances scale by ``frame.scale``, curvatures by
    its inverse; the decision vector, ratios and the speed ratio do not
    change (the encoding box scales with the scene).
    """
    s = frame.scale
    for name in ("points", "pieces", "waypoints", "optimal_points"):
        result[name] = frame.from_unit(result[name])
    for name in ("length", "optimum", "min_clearance", "clearance_upper", "cost", "fun", "margin"):
        result[name] = float(result[name]) * s
    result["history"] = np.asarray(result["history"]) * s
    result["class_lengths"] = [float(v) * s for v in result["class_lengths"]]
    result["max_curvature"] = float(result["max_curvature"]) / s
    # The rounded unit copy puts the ends within UNIT_QUANTUM of the scene's; they are the scene's.
    if np.array_equal(scene.start, scene.goal):
        for name in ("points", "pieces", "waypoints", "optimal_points"):
            result[name][...] = scene.start
    for name in ("points", "optimal_points"):
        result[name][0], result[name][-1] = scene.start, scene.goal
    result["pieces"][0, 0], result["pieces"][-1, -1] = scene.start, scene.goal
    result["robot_radius"] = robot_radius
    result["scene"] = scene
    return result


def _start_pool(workers: Any, settings: _Settings) -> IslandPool | None:
    """One worker pool for every waypoint count (closed by the caller), or None for in-process runs."""
    if not isinstance(workers, numbers.Integral) or isinstance(workers, bool) or workers == 1:
        return None
    if "islands" in settings.minimize_options:
        wanted = int(settings.minimize_options["islands"])
    elif settings.seeding == "random":
        wanted = METHODS[settings.method.lower()].islands
    else:
        wanted = settings.classes
    count = resolve_workers(workers, wanted)
    return IslandPool(count) if count > 1 else None


@dataclass(frozen=True)
class _Settings:
    """The checked settings of one :func:`plan` call."""

    method: str
    ks: tuple[int, ...]
    seeding: str
    refine: bool
    robot_radius: float
    classes: int
    target_ratio: float
    minimize_options: dict[str, Any]
    #: The scene every certificate is taken against: the user's scene in the unit frame, not rounded.
    judge: Scene
    #: The homotopy classes' exact paths, shortest first (homotopy seeding).
    candidates: tuple[ShortestPath, ...] = ()


def _plan(
    scene: Scene,
    settings: _Settings,
    costs: dict[int, PathCost],
    best_possible: ShortestPath,
    seed_seq: np.random.SeedSequence,
    workers: Any,
) -> tuple[list[_Run], int, list[float]]:
    """The run of every waypoint count tried, the evaluations spent and the classes' exact optima."""
    children = seed_seq.spawn(len(settings.ks))
    if settings.seeding == "random":
        runs = [
            _plan_random(costs[k], settings, child, workers)
            for k, child in zip(settings.ks, children, strict=True)
        ]
        return [run for run, _ in runs], sum(n for _, n in runs), []
    candidates = list(settings.candidates)
    class_lengths = [float(c.length) for c in candidates]
    default_margin = costs[settings.ks[0]].margin
    margins = [class_margin(scene, c, settings.robot_radius, default_margin) for c in candidates]
    out: list[_Run] = []
    total = 0
    best_length = np.inf
    for k, child in zip(settings.ks, children, strict=True):
        run, nfev = _plan_homotopy(costs[k], candidates, margins, settings, child, workers, best_length)
        total += nfev
        if run is None:  # every class was skipped: none could beat the paths found
            continue
        out.append(run)
        if _certified_ok(run.certificate, costs[k]):
            best_length = min(best_length, run.certificate.length)
        if best_length <= settings.target_ratio * best_possible.length:
            break  # no other waypoint count could gain more than target_ratio
    return out, total, class_lengths


def _plan_random(
    cost: PathCost, settings: _Settings, child: np.random.SeedSequence, workers: Any
) -> tuple[_Run, int]:
    """The paper's experiment for one waypoint count: the method alone from a random population."""
    options = {"pop_size": 40, "maxiter": 500, **settings.minimize_options}
    res = minimize(
        cost,
        [(0.0, 1.0)] * cost.dim,
        method=settings.method,
        vectorized="rows",
        seed=child,
        workers=workers,
        **options,
    )
    run = _Run(
        cost.n_waypoints,
        res.x,
        cost.path(res.x),
        cost.certificate(res.x, settings.judge),
        res.history,
        res.nit,
        res.message,
    )
    return run, int(res.nfev)


def _plan_homotopy(
    cost: PathCost,
    candidates: list[ShortestPath],
    margins: list[float],
    settings: _Settings,
    child: np.random.SeedSequence,
    workers: Any,
    best_length: float,
) -> tuple[_Run | None, int]:
    """Seed every class, refine, polish and certify for one waypoint count."""
    class_costs = [cost if m == cost.margin else cost.replace(margin=m) for m in margins]
    nfev = 0
    seeds = []
    for cand, class_cost in zip(candidates, class_costs, strict=True):
        z, spent = feasible_seed(class_cost, np.asarray(cand.points), cand.signature)
        seeds.append(z)
        nfev += spent
    starts, start_costs = list(seeds), list(class_costs)
    history = np.array([float(np.min(cost(np.array(seeds))))])
    nit, message = 0, "seeded from the homotopy classes and polished"
    if settings.refine:
        res = _refine(cost, seeds, settings.method, child, workers, dict(settings.minimize_options))
        starts, start_costs = [res.x, *starts], [cost, *start_costs]
        history, nfev, nit = res.history, nfev + res.nfev, res.nit
        message = f"seeded from the homotopy classes, refined by {settings.method} and polished"
    # A path of a class is never shorter than the class's exact optimum, so
    # a class whose optimum is not below the best length found is skipped.
    lower_bounds = [0.0] * (len(starts) - len(seeds)) + [float(c.length) for c in candidates]
    values = cost(np.array(starts))
    nfev += len(starts)
    found: list[tuple[np.ndarray, PathEvaluation, PathCost]] = []
    for i in np.argsort(values, kind="stable"):
        if lower_bounds[i] >= best_length:
            continue
        polished, spent = polish(start_costs[i], starts[i])
        nfev += spent + 2
        for z in (starts[i], polished):
            evaluation = cost.path(z)
            found.append((z, evaluation, start_costs[i]))
            if evaluation.feasible:
                best_length = min(best_length, evaluation.length)
    if not found:
        return None, nfev
    z, evaluation, certificate, spent = _choose_certified(cost, found, settings.judge)
    return _Run(cost.n_waypoints, z, evaluation, certificate, history, nit, message), nfev + spent


def _result(
    scene: Scene,
    settings: _Settings,
    costs: dict[int, PathCost],
    best_possible: ShortestPath,
    runs: list[_Run],
    nfev: int,
    class_lengths: list[float],
    t0: float,
) -> OptimizeResult:
    """The best run over the waypoint counts, proven feasible first, then by length or cost."""

    def order(run: _Run) -> tuple[int, float]:
        if _certified_ok(run.certificate, costs[run.k]):
            return (0, run.certificate.length)
        return (1, *_rank(run.evaluation)[1:])

    run = min(runs, key=order)
    cost, path, certificate = costs[run.k], run.evaluation, run.certificate
    collision_free = certificate.collision_free(settings.robot_radius)
    feasible = _certified_ok(certificate, cost)
    message = run.message
    if not feasible:
        message = (
            "The best path found is not proven collision-free, inside the workspace, cusp-free "
            "and within the curvature limit."
        )
    return OptimizeResult(
        x=np.asarray(run.z),
        points=path.points,
        pieces=cost.pieces(run.z),
        waypoints=path.waypoints,
        n_waypoints=run.k,
        length=certificate.length,
        collision_free=collision_free,
        min_clearance=certificate.min_clearance,
        clearance_upper=certificate.clearance_upper,
        min_speed_ratio=certificate.min_speed_ratio,
        cusp_free=certificate.cusp_free,
        max_curvature=certificate.max_curvature,
        inside_workspace=certificate.inside_workspace,
        optimum=best_possible.length,
        ratio=certificate.length / best_possible.length,
        optimal_points=np.asarray(best_possible.points),
        class_lengths=class_lengths,
        cost=path.cost,
        fun=path.cost,
        history=np.asarray(run.history),
        nfev=int(nfev),
        nit=int(run.nit),
        success=bool(feasible),
        message=message,
        method=settings.method,
        seeding=settings.seeding,
        refine=settings.refine if settings.seeding == "homotopy" else True,
        robot_radius=settings.robot_radius,
        margin=cost.margin,
        scene=scene,
        seconds=time.perf_counter() - t0,
    )


def _point_result(
    scene: Scene, cost: PathCost, best_possible: ShortestPath, method: str, seeding: str, t0: float
) -> OptimizeResult:
    """Start == goal: the path is that point, length 0, ratio 1; nothing to optimise."""
    points = np.repeat(scene.start[None, :], cost.samples, axis=0)
    clearance = float(scene_clearance(points, scene))
    free = bool(clearance >= cost.robot_radius)
    return OptimizeResult(
        x=cost.encode(np.repeat(scene.start[None, :], cost.n_waypoints, axis=0)),
        points=points,
        pieces=np.repeat(scene.start[None, None, :], 4, axis=1),
        waypoints=np.repeat(scene.start[None, :], cost.n_waypoints, axis=0),
        n_waypoints=cost.n_waypoints,
        length=0.0,
        collision_free=free,
        min_clearance=clearance,
        clearance_upper=clearance,
        min_speed_ratio=1.0,
        cusp_free=True,
        max_curvature=0.0,
        inside_workspace=True,
        optimum=float(best_possible.length),
        ratio=1.0,
        optimal_points=np.asarray(best_possible.points),
        class_lengths=[0.0],
        cost=0.0,
        fun=0.0,
        history=np.zeros(0),
        nfev=0,
        nit=0,
        success=free,
        message="start equals goal: the path is that point",
        method=method,
        seeding=seeding,
        refine=False,
        robot_radius=cost.robot_radius,
        margin=cost.margin,
        scene=scene,
        seconds=time.perf_counter() - t0,
    )
