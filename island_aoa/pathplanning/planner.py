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

import numbers
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import OptimizeResult

from ..backends import IslandPool
from ..backends.processes import resolve_workers
from ..methods import METHODS
from ..optimize import minimize, seed_sequence
from ..threads import blas_threads_limited
from . import geometry
from .cost import PathCost
from .geometry import NoPathError
from .scene import SCENES, Scene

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
REFINE_MAXITER = 60
#: Standard deviation of the perturbations around a seed, in the decision space [0, 1]^(2k).
SEED_SPREAD = 0.005
#: Largest move of one coordinate in the polish's steepest-descent steps (decision space [0, 1]).
FIRST_STEP = 0.02
#: Iterations of the quasi-Newton polish.
POLISH_MAXITER = 200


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

    :func:`~island_aoa.pathplanning.geometry.homotopy_paths`, among the
    obstacles grown by ``robot_radius``.
    """
    return list(geometry.homotopy_paths(scene, robot_radius=robot_radius, max_classes=max_classes))


def class_margin(scene: Scene, candidate, robot_radius: float, margin: float) -> float:
    """The penalty margin for one homotopy class: ``margin``, or less where the class threads a narrow passage.

    The penalty grows every obstacle by ``margin`` beyond ``robot_radius``,
    so it closes a passage narrower than twice that (or, beside a wall,
    than ``margin``) and no path of the class could cost less than an
    infeasible one.  Where the class's exact path goes through such a
    passage (:func:`~island_aoa.pathplanning.geometry.narrow_passages`),
    the margin is cut to a quarter of the passage's width (half of it
    beside a wall), which leaves half the passage open.
    """
    if len(candidate.points) < 2 or margin == 0:
        return margin
    pair, wall = geometry.narrow_passages(candidate.points, scene, robot_radius, below=4.0 * margin)
    return float(min(margin, 0.25 * pair, 0.5 * wall))


def _rank(evaluation) -> tuple[int, float]:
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


def _push_out_of_polygon(points: np.ndarray, poly, grow: float) -> np.ndarray:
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


def feasible_seed(cost: PathCost, polyline: np.ndarray, signature=None) -> tuple[np.ndarray, int]:
    """The fitted seed of one candidate polyline, pushed out until it is feasible.

    The candidate's arc-length samples are moved to a growing distance
    beyond the grown obstacles (0, then 1, 2, 4, ... 256 margins, in one
    vectorised batch) and each is fitted.  Returned, with the number of
    cost evaluations spent: the cheapest feasible fit that stays in the
    candidate's homotopy class (``signature``, when given); else the
    cheapest fit in the class, infeasible, for the polish to repair (a
    class through a gap too narrow for the pushes); else the unpushed fit.
    """
    targets = _arc_length_samples(polyline, cost.samples)
    distances = cost.margin * np.concatenate([[0.0], 2.0 ** np.arange(9)])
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


def _refine(cost, seeds, method, rng_seed, workers, options):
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


def _box_lbfgs(values, x0: np.ndarray, maxiter: int, memory: int = 10, ftol: float = 1e-12):
    """Projected L-BFGS on the box ``[0, 1]^d`` with a batched backtracking line search.

    ``values(X)`` returns the costs of the rows of ``X``.  Every gradient is a
    central difference whose ``2d + 1`` points go in one call, and the
    backtracking step sizes of a line search in another, so an iteration
    costs one or two vectorised calls.  Written in numpy on purpose: scipy's
    L-BFGS-B and SLSQP spend most of their time in small BLAS calls, which
    OpenBLAS threads slowed up to forty-fold on a loaded two-core machine.
    """
    d = x0.size
    h = 1e-7
    stencil = np.vstack([np.zeros(d), h * np.eye(d), -h * np.eye(d)])
    trial_steps = 0.5 ** np.arange(1, 31)
    calls = [0]

    def value_and_gradient(x):
        v = values(x + stencil)
        calls[0] += len(stencil)
        return float(v[0]), (v[1 : d + 1] - v[d + 1 :]) / (2 * h)

    x = np.clip(np.asarray(x0, dtype=float), 0.0, 1.0)
    f, g = value_and_gradient(x)
    S: list[np.ndarray] = []
    Y: list[np.ndarray] = []
    quiet = 0
    for _ in range(maxiter):
        # Variables held at a bound by the gradient do not move.
        free = ~(((x <= 0.0) & (g > 0)) | ((x >= 1.0) & (g < 0)))
        q = np.where(free, g, 0.0)
        alphas = []
        for s_, y_ in zip(reversed(S), reversed(Y)):
            a = (s_ @ q) / (y_ @ s_)
            alphas.append(a)
            q = q - a * y_
        if S:
            q *= (S[-1] @ Y[-1]) / (Y[-1] @ Y[-1])
        for (s_, y_), a in zip(zip(S, Y), reversed(alphas)):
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
        f_new, g_new = value_and_gradient(x_new)
        if not f_new <= f + 1e-4 * (g @ (x_new - x)):
            trials = np.clip(x + trial_steps[:, None] * direction, 0.0, 1.0)
            tv = values(trials)
            calls[0] += len(trials)
            ok = np.flatnonzero(tv <= f + 1e-4 * ((trials - x) @ g))
            if not ok.size:
                break
            x_new = trials[ok[0]]
            f_new, g_new = value_and_gradient(x_new)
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
        current, spent = _box_lbfgs(smooth, current, maxiter)
        evaluation = cost.path(current)
        nfev += spent + 1
        if evaluation.cost < best_value:
            best, best_value = current, evaluation.cost
        if evaluation.feasible:
            break
    return best, nfev


# ---- plan ---------------------------------------------------------------------------


def _check_waypoints(waypoints, seeding: str) -> tuple[int, ...]:
    if waypoints is None:
        return DEFAULT_WAYPOINTS if seeding == "homotopy" else (PAPER_WAYPOINTS,)
    values = (waypoints,) if isinstance(waypoints, numbers.Integral) else tuple(waypoints)
    if not values or any(isinstance(k, bool) or not isinstance(k, numbers.Integral) or k < 1 for k in values):
        raise ValueError(
            f"waypoints must be an integer >= 1 or a non-empty sequence of them; got {waypoints!r}"
        )
    return tuple(int(k) for k in values)


def _check_number(name: str, value, *, minimum: float = 0.0, allow_none: bool = False, positive=False):
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not np.isfinite(float(value)):
        raise TypeError(f"{name} must be a finite number; got {value!r}")
    if value < minimum or (positive and value <= 0):
        raise ValueError(f"{name} must be {'> 0' if positive else f'>= {minimum:g}'}; got {value!r}")
    return float(value)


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
    """Plan a collision-free spline path from ``scene.start`` to ``scene.goal``.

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
        Extra absolute distance the penalty keeps (default 0.1 % of the
        encoding box's larger side); see
        :class:`~island_aoa.pathplanning.cost.PathCost`.
    max_curvature : float, optional
        Enforce a limit on the spline's curvature through the cost.
    classes : int
        Homotopy classes seeded (at most; default 4).
    target_ratio : float
        With homotopy seeding the waypoint counts are tried in order, and the
        rest are skipped once a collision-free path is no longer than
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
        ``points`` (the sampled path, start to goal), ``waypoints``,
        ``length``, ``collision_free`` (the exact clearance from the true
        obstacles is at least ``robot_radius``), ``min_clearance`` (that
        clearance), ``max_curvature`` (of the spline, sampled finely),
        ``inside_workspace``, ``optimum`` (the exact shortest length among
        the obstacles grown by ``robot_radius``), ``ratio`` (``length /
        optimum``), ``optimal_points``, ``cost``, ``history``, ``nfev``,
        ``nit``, ``x`` (the decision vector), ``n_waypoints``,
        ``class_lengths`` (the seeded classes' exact optima), ``success``,
        ``message``, ``seconds``.  ``success`` is False when the path found
        is not clear of the obstacles, leaves the workspace or breaks the
        curvature limit.  When start equals goal the path is that point,
        of length 0 and ratio 1, and nothing is optimised.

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
    >>> res.collision_free, res.points.shape, res.ratio < 1.01
    (True, (100, 2), True)
    """
    t0 = time.perf_counter()
    scene = resolve_scene(scene)
    if not isinstance(method, str) or method.lower() not in METHODS:
        raise ValueError(f"unknown method {method!r}; known methods: {', '.join(sorted(METHODS))}")
    if seeding not in SEEDINGS:
        raise ValueError(f"seeding must be one of {', '.join(SEEDINGS)}; got {seeding!r}")
    ks = _check_waypoints(waypoints, seeding)
    robot_radius = _check_number("robot_radius", robot_radius)
    margin = _check_number("margin", margin, allow_none=True)
    max_curvature = _check_number("max_curvature", max_curvature, allow_none=True, positive=True)
    if isinstance(classes, bool) or not isinstance(classes, numbers.Integral) or classes < 1:
        raise ValueError(f"classes must be an integer >= 1; got {classes!r}")
    target_ratio = _check_number("target_ratio", target_ratio, minimum=1.0)
    costs = {
        k: PathCost(
            scene,
            waypoints=k,
            samples=samples,
            omega=omega,
            robot_radius=robot_radius,
            margin=margin,
            encoding=encoding,
            max_curvature=max_curvature,
        )
        for k in ks
    }
    # NoPathError before any optimisation.
    best_possible = geometry.shortest_path(scene, robot_radius=robot_radius)
    seed_seq = seed_sequence(seed)
    if np.array_equal(scene.start, scene.goal):
        return _point_result(scene, costs[ks[0]], best_possible, method, seeding, t0)

    # Worker processes are started once for every waypoint count (and closed after).
    pool = None
    if isinstance(workers, numbers.Integral) and not isinstance(workers, bool) and workers != 1:
        if "islands" in minimize_options:
            wanted = int(minimize_options["islands"])
        else:
            wanted = METHODS[method.lower()].islands if seeding == "random" else classes
        count = resolve_workers(workers, wanted)
        if count > 1:
            pool = IslandPool(count)
            workers = pool
    try:
        settings = _Settings(
            method=method,
            ks=ks,
            seeding=seeding,
            refine=bool(refine),
            robot_radius=robot_radius,
            classes=int(classes),
            target_ratio=target_ratio,
            minimize_options=minimize_options,
        )
        # Thousands of small products: one BLAS thread (see island_aoa.threads).
        with blas_threads_limited(1):
            return _plan(scene, settings, costs, best_possible, seed_seq, workers, t0)
    finally:
        if pool is not None:
            pool.close()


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
    minimize_options: dict


def _plan(scene, settings: _Settings, costs, best_possible, seed_seq, workers, t0) -> OptimizeResult:
    method, ks, seeding, refine = settings.method, settings.ks, settings.seeding, settings.refine
    robot_radius, minimize_options = settings.robot_radius, settings.minimize_options
    runs = []  # (k, z, its evaluation, history, nit, message) per waypoint count
    total_nfev = 0
    class_lengths: list[float] = []
    if seeding == "random":
        for k, child in zip(ks, seed_seq.spawn(len(ks))):
            cost = costs[k]
            options = {"pop_size": 40, "maxiter": 500, **minimize_options}
            res = minimize(
                cost,
                [(0.0, 1.0)] * cost.dim,
                method=method,
                vectorized="rows",
                seed=child,
                workers=workers,
                **options,
            )
            runs.append((k, res.x, cost.path(res.x), res.history, res.nit, res.message))
            total_nfev += res.nfev
    else:
        candidates = homotopy_candidates(scene, robot_radius, settings.classes)
        class_lengths = [float(c.length) for c in candidates]
        default_margin = costs[ks[0]].margin
        margins = [class_margin(scene, c, robot_radius, default_margin) for c in candidates]
        best_length = np.inf
        for k, child in zip(ks, seed_seq.spawn(len(ks))):
            cost = costs[k]
            class_costs = [cost if m == cost.margin else cost.replace(margin=m) for m in margins]
            nfev = 0
            seeds = []
            for cand, class_cost in zip(candidates, class_costs):
                z, spent = feasible_seed(class_cost, np.asarray(cand.points), cand.signature)
                seeds.append(z)
                nfev += spent
            starts, start_costs = list(seeds), list(class_costs)
            history = np.array([float(np.min(cost(np.array(seeds))))])
            nit, message = 0, "seeded from the homotopy classes and polished"
            if refine:
                res = _refine(cost, seeds, method, child, workers, dict(minimize_options))
                starts, start_costs = [res.x, *starts], [cost, *start_costs]
                history, nfev, nit = res.history, nfev + res.nfev, res.nit
                message = f"seeded from the homotopy classes, refined by {method} and polished"
            # A path of a class is never shorter than the class's exact optimum, so
            # a class whose optimum is not below the best length found is skipped.
            bounds_ = [0.0] * (len(starts) - len(seeds)) + class_lengths
            values = cost(np.array(starts))
            nfev += len(starts)
            best: tuple | None = None  # (z, its evaluation)
            for i in np.argsort(values, kind="stable"):
                if bounds_[i] >= best_length:
                    continue
                polished, spent = polish(start_costs[i], starts[i])
                nfev += spent + 2
                for cand_z in (starts[i], polished):
                    evaluation = cost.path(cand_z)
                    if best is None or _rank(evaluation) < _rank(best[1]):
                        best = (cand_z, evaluation)
                    if evaluation.feasible:
                        best_length = min(best_length, evaluation.length)
            total_nfev += nfev
            if best is not None:  # None: every class was skipped, none could beat the paths found
                runs.append((k, *best, history, nit, message))
            if best_length <= settings.target_ratio * best_possible.length:
                break  # no other waypoint count could gain more than target_ratio

    # The best over k: the shortest feasible path, else the least cost.
    k, x, path, history, nit, message = min(runs, key=lambda run: _rank(run[2]))
    cost = costs[k]
    clearance = float(geometry.scene_clearance(path.points, scene))
    collision_free = not geometry.path_collides(path.points, scene, robot_radius)
    feasible = collision_free and path.inside_workspace and path.curvature_ok
    if not feasible:
        message = "The best path found collides, leaves the workspace or breaks the curvature limit."
    return OptimizeResult(
        x=np.asarray(x),
        points=path.points,
        waypoints=path.waypoints,
        n_waypoints=k,
        length=path.length,
        collision_free=collision_free,
        min_clearance=clearance,
        max_curvature=path.max_curvature,
        inside_workspace=path.inside_workspace,
        optimum=best_possible.length,
        ratio=path.length / best_possible.length,
        optimal_points=np.asarray(best_possible.points),
        class_lengths=class_lengths,
        cost=path.cost,
        fun=path.cost,
        history=np.asarray(history),
        nfev=int(total_nfev),
        nit=int(nit),
        success=bool(feasible),
        message=message,
        method=method,
        seeding=seeding,
        refine=bool(refine) if seeding == "homotopy" else True,
        robot_radius=robot_radius,
        margin=cost.margin,
        scene=scene,
        seconds=time.perf_counter() - t0,
    )


def _point_result(scene, cost, best_possible, method, seeding, t0) -> OptimizeResult:
    """Start == goal: the path is that point, length 0, ratio 1; nothing to optimise."""
    points = np.repeat(scene.start[None, :], cost.samples, axis=0)
    clearance = float(geometry.scene_clearance(points, scene))
    return OptimizeResult(
        x=cost.encode(np.repeat(scene.start[None, :], cost.n_waypoints, axis=0)),
        points=points,
        waypoints=np.repeat(scene.start[None, :], cost.n_waypoints, axis=0),
        n_waypoints=cost.n_waypoints,
        length=0.0,
        collision_free=bool(clearance >= cost.robot_radius),
        min_clearance=clearance,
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
        success=bool(clearance >= cost.robot_radius),
        message="start equals goal: the path is that point",
        method=method,
        seeding=seeding,
        refine=False,
        robot_radius=cost.robot_radius,
        margin=cost.margin,
        scene=scene,
        seconds=time.perf_counter() - t0,
    )
