"""OMPL's optimal planners on our scenes, with an exact validator, for the comparison with ``plan``.

Each run: a 2-D ``RealVectorStateSpace`` over the workspace, a state
validity check (the point keeps ``robot_radius`` from every obstacle, exact)
and a motion validator that sweeps the robot's disc along the whole segment
against the true obstacles (:func:`~island_aoa.pathplanning.path_collides`,
exact), so no returned path cuts a corner; OMPL's standard discrete motion
validator would check the segment at a resolution only.  The objective is
the path length; the planner runs for a wall-clock budget, then
``PathSimplifier.partialShortcutPath`` and ``simplifyMax`` shorten the path
(this OMPL release has no ``shortcutPath``), and ``smoothBSpline`` gives the
smooth variant.  Every output is judged again by the same exact clearance
test as ``plan``'s (:func:`~island_aoa.pathplanning.scene_clearance` of the
polyline), and its curvature is the largest Menger curvature of three
consecutive vertices (a polyline's corners have no finite curvature: the
raw outputs report ``inf``).

OMPL's random streams are seeded once per process (``RNG.setSeed``), so a
run's seed does not reproduce it: the planners run for wall time anyway.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from island_aoa.pathplanning import Scene, scene_clearance

__all__ = ["OMPL_PLANNERS", "ExactChecker", "menger_curvature", "ompl_available", "run_ompl"]

#: The planners compared: OMPL's class names.
OMPL_PLANNERS = ("RRTstar", "InformedRRTstar", "BITstar")
_SEEDED = [False]


def ompl_available() -> bool:
    """Whether the ``ompl`` package (the experiments extra) can be imported."""
    try:
        import ompl.geometric  # noqa: F401
    except ImportError:
        return False
    return True


def menger_curvature(points: np.ndarray) -> float:
    """The largest curvature of the circle through three consecutive vertices of a polyline.

    ``4 * area / (a b c)``; 0 for fewer than three vertices.

    Examples
    --------
    >>> t = np.linspace(0, np.pi, 50)
    >>> round(menger_curvature(2 * np.stack([np.cos(t), np.sin(t)], axis=1)), 6)   # a circle of radius 2
    0.5
    """
    p = np.asarray(points, dtype=float)
    if len(p) < 3:
        return 0.0
    a, b, c = p[:-2], p[1:-1], p[2:]
    ab, bc, ca = np.hypot(*(b - a).T), np.hypot(*(c - b).T), np.hypot(*(a - c).T)
    cross = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    denominator = ab * bc * ca
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.where(denominator > 0, 2.0 * cross / denominator, 0.0)
    return float(kappa.max())


class ExactChecker:
    """Exact point and segment tests of a robot of radius ``robot_radius``, fast enough for callbacks.

    Discs: the squared segment-centre distance against ``(r + R)^2``; convex
    polygons: the signed segment-polygon distance of the cost's kernel
    (exact outside, negative inside), all polygons in one padded stack.  A
    segment is free when it comes no closer than ``R`` (open obstacles, as
    :func:`~island_aoa.pathplanning.path_collides`).
    """

    def __init__(self, scene: Scene, robot_radius: float) -> None:
        from island_aoa.pathplanning.cost import PreparedPolygon, _PolygonStack

        self.radius = float(robot_radius)
        discs = np.asarray(scene.obstacles, dtype=float).reshape(-1, 3)
        self.cx, self.cy = discs[:, 0].copy(), discs[:, 1].copy()
        self.r2 = (discs[:, 2] + self.radius) ** 2
        polygons = [PreparedPolygon(np.asarray(v, dtype=float)) for v in scene.polygons]
        self.stack = _PolygonStack(polygons)
        self.n_polygons = len(polygons)
        # Circumscribed discs, grown: a segment that misses one cannot come within R of its polygon.
        self.px = np.array([poly.centre[0] for poly in polygons])
        self.py = np.array([poly.centre[1] for poly in polygons])
        self.p_r2 = (np.array([poly.radius for poly in polygons]) + self.radius) ** 2 * (1 + 1e-9)

    def segment_free(self, p: np.ndarray, q: np.ndarray) -> bool:
        """The segment ``p q`` keeps at least the robot radius from every obstacle."""
        from island_aoa.pathplanning.cost import _segment_polygons_signed
        from island_aoa.pathplanning.geometry import segment_sq_distances

        d = q - p
        if self.r2.size:
            d2 = segment_sq_distances(p[0], p[1], d[0], d[1], self.cx, self.cy)
            if np.any(d2 < self.r2):
                return False
        if self.n_polygons:
            near = np.flatnonzero(segment_sq_distances(p[0], p[1], d[0], d[1], self.px, self.py) < self.p_r2)
            if not near.size:
                return True
            k = near.size
            st = self.stack
            signed = _segment_polygons_signed(
                np.full(k, p[0]),
                np.full(k, p[1]),
                np.full(k, d[0]),
                np.full(k, d[1]),
                st.vertices[near],
                st.edges[near],
                st.normals[near],
                st.offsets[near],
            )
            if np.any(signed < self.radius):
                return False
        return True


def _states(path: Any) -> np.ndarray:
    return np.array([[path.getState(i)[0], path.getState(i)[1]] for i in range(path.getStateCount())])


def _judge(points: np.ndarray, scene: Scene, robot_radius: float) -> dict[str, Any]:
    clearance = float(scene_clearance(points, scene))
    inside = bool(np.all((points >= scene.lower) & (points <= scene.upper)))
    return {
        "length": float(np.hypot(*np.diff(points, axis=0).T).sum()),
        "min_clearance": clearance,
        "collision_free": bool(clearance >= robot_radius) and inside,
        "vertices": len(points),
    }


def run_ompl(
    scene: Scene, planner: str, budget: float, robot_radius: float = 0.0, seed: int = 0
) -> dict[str, Any]:
    """Plan with one OMPL planner for ``budget`` seconds; the simplified and the smoothed path, judged exactly.

    Returns a dict: ``solved``, ``solve_seconds``, ``simplify_seconds``,
    ``smooth_seconds``, and for ``"simplified"`` and ``"smoothed"`` the
    length, exact clearance, collision-freeness, vertex count and (for the
    smoothed one) the Menger curvature.
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    if not _SEEDED[0]:  # OMPL takes one seed per process, before any planner exists
        ou.RNG.setSeed(int(seed) + 1)
        _SEEDED[0] = True
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    for axis in (0, 1):
        bounds.setLow(axis, float(scene.lower[axis]))
        bounds.setHigh(axis, float(scene.upper[axis]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)

    checker = ExactChecker(scene, robot_radius)

    def valid(state: Any) -> bool:
        point = np.array([state[0], state[1]])
        return checker.segment_free(point, point)

    class ExactMotion(ob.MotionValidator):  # type: ignore[misc]
        """The robot's disc swept along the whole segment, tested exactly."""

        def checkMotion(self, s1: Any, s2: Any, *rest: Any) -> bool:
            return checker.segment_free(np.array([s1[0], s1[1]]), np.array([s2[0], s2[1]]))

    si.setStateValidityChecker(valid)
    validator = ExactMotion(si)
    si.setMotionValidator(validator)
    si.setup()
    setup = og.SimpleSetup(si)
    start, goal = space.allocState(), space.allocState()
    for axis in (0, 1):
        start[axis], goal[axis] = float(scene.start[axis]), float(scene.goal[axis])
    setup.setStartAndGoalStates(start, goal)
    setup.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    setup.setPlanner(getattr(og, planner)(si))
    t0 = time.perf_counter()
    setup.solve(float(budget))
    solve_seconds = time.perf_counter() - t0
    out: dict[str, Any] = {"planner": planner, "budget": float(budget), "solve_seconds": solve_seconds}
    if not setup.haveExactSolutionPath():
        return {**out, "solved": False}
    path = setup.getSolutionPath()
    simplifier = og.PathSimplifier(si)
    t1 = time.perf_counter()
    simplifier.partialShortcutPath(path)
    simplifier.simplifyMax(path)
    out["simplify_seconds"] = time.perf_counter() - t1
    simplified = _states(path)
    t2 = time.perf_counter()
    simplifier.smoothBSpline(path)
    out["smooth_seconds"] = time.perf_counter() - t2
    smoothed = _states(path)
    out["simplified"] = {**_judge(simplified, scene, robot_radius), "max_curvature": float("inf")}
    out["smoothed"] = {**_judge(smoothed, scene, robot_radius), "max_curvature": menger_curvature(smoothed)}
    return {**out, "solved": True}
