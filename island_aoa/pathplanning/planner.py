"""``plan``: the robot path-planning application (section 5 of the paper).

A scene becomes a :func:`~island_aoa.pathplanning.cost.path_problem`, any
method of :data:`~island_aoa.METHODS` minimises it through
:func:`~island_aoa.minimize`, and the result carries the sampled path, its
exact collision status and its length as a ratio to the exact shortest path.
"""

from __future__ import annotations

import time
from typing import Any

from scipy.optimize import OptimizeResult

from ..optimize import minimize
from .cost import DEFAULT_CLEARANCE, evaluate_path, path_problem
from .geometry import shortest_path
from .scene import SCENES, Scene

__all__ = ["plan", "resolve_scene"]


def resolve_scene(scene: Scene | str) -> Scene:
    """A :class:`Scene`, or the built-in scene of that name."""
    if isinstance(scene, Scene):
        return scene
    if isinstance(scene, str) and scene in SCENES:
        return SCENES[scene]
    raise ValueError(f"scene must be a Scene or one of {', '.join(sorted(SCENES))}; got {scene!r}")


def plan(
    scene: Scene | str,
    method: str = "apaoa",
    waypoints: int = 3,
    seed: Any = None,
    workers: Any = 1,
    *,
    samples: int = 100,
    omega: float = 10.0,
    clearance: float = DEFAULT_CLEARANCE,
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
    waypoints : int
        Number ``k`` of intermediate waypoints (decision variables: ``2k``).
    seed, workers
        As for :func:`~island_aoa.minimize`.
    samples, omega, clearance, encoding
        Points sampled along the spline, the penalty factor of eq. 11, the
        clearance the penalty keeps from each disc (a fraction of its
        radius) and the box the waypoints are encoded over; see
        :class:`~island_aoa.pathplanning.cost.PathCost`.
    **minimize_options
        Passed to :func:`~island_aoa.minimize` (``pop_size``, ``maxiter``,
        ``islands``, ``migration_interval``, ``callback``, ...).

    Returns
    -------
    OptimizeResult
        ``points`` (the sampled path, start to goal), ``waypoints``,
        ``length``, ``collision_free`` (exact segment-disc test of the
        polyline), ``inside_workspace``, ``optimum`` (the exact shortest
        length), ``ratio`` (``length / optimum``), ``optimal_points``,
        ``cost``, ``history``, ``nfev``, ``nit``, ``x`` (the decision
        vector), ``success``, ``message``, ``seconds``.
        ``success`` is False when the best path found collides or leaves
        the workspace.

    Examples
    --------
    >>> from island_aoa.pathplanning import plan
    >>> res = plan("yarpiz3", seed=1, maxiter=200)
    >>> res.collision_free, res.points.shape, res.ratio < 1.1
    (True, (100, 2), True)
    """
    scene = resolve_scene(scene)
    problem = path_problem(
        scene, waypoints=waypoints, samples=samples, omega=omega, clearance=clearance, encoding=encoding
    )
    best_possible = shortest_path(scene)
    start = time.perf_counter()
    res = minimize(problem, method=method, seed=seed, workers=workers, **minimize_options)
    seconds = time.perf_counter() - start
    path = evaluate_path(problem, res.x)
    feasible = path.feasible
    if not feasible:
        message = "The best path found collides with an obstacle or leaves the workspace."
    else:
        message = res.message
    return OptimizeResult(
        x=res.x,
        points=path.points,
        waypoints=path.waypoints,
        length=path.length,
        collision_free=not path.collides,
        inside_workspace=path.inside_workspace,
        optimum=best_possible.length,
        ratio=path.length / best_possible.length,
        optimal_points=best_possible.points,
        cost=path.cost,
        fun=res.fun,
        history=res.history,
        nfev=res.nfev,
        nit=res.nit,
        success=bool(res.fun < float("inf") and feasible),  # ran its iterations and found a feasible path
        message=message,
        method=method,
        scene=scene,
        seconds=seconds,
    )
