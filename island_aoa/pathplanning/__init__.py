"""Robot path planning among disc and convex-polygon obstacles (section 5 of the APAOA paper).

* :mod:`.scene` -- :class:`Scene` (start, goal, disc and polygon obstacles,
  workspace), JSON round trip, and the built-in ``SCENES``;
* :mod:`.geometry` -- exact collision and clearance tests (the primitives);
* :mod:`.visibility` -- the tangent visibility graph of a round robot;
* :mod:`.exact` -- the exact shortest path, its homotopy classes and the
  narrow passages it threads;
* :mod:`.certify` -- what is proven about a whole spline path (clearance,
  speed, curvature);
* :mod:`.cost` -- the spline-path cost (eqs. 8-11, with a corrected penalty)
  as a vectorised, picklable :class:`~island_aoa.problem.Problem`;
* :mod:`.planner` -- :func:`plan`.

The names are loaded on first use (PEP 562), so ``import
island_aoa.pathplanning.scene`` does not load the optimiser, its backends or
scipy.optimize.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from .certify import PathCertificate
    from .cost import (
        MARGIN_FRACTION,
        PathCost,
        PathEvaluation,
        decode_waypoints,
        encode_waypoints,
        encoding_box,
        evaluate_path,
        path_clearance,
        path_problem,
        spline_basis,
    )
    from .exact import (
        NoPathError,
        ShortestPath,
        homotopy_paths,
        narrow_passages,
        shortest_path,
        shortest_path_length,
    )
    from .geometry import (
        overlapping_obstacles,
        path_collides,
        paths_collision_free,
        polyline_collides,
        polyline_length,
        scene_clearance,
        segment_disc_distances,
        segment_polygon_sq_distances,
        segment_sq_distances,
        segments_hit_discs,
        winding_signature,
    )
    from .planner import plan, resolve_scene
    from .scene import SCENES, Scene, SceneError

#: Where each public name lives.
_HOMES = {
    "PathCertificate": "certify",
    "MARGIN_FRACTION": "cost",
    "PathCost": "cost",
    "PathEvaluation": "cost",
    "decode_waypoints": "cost",
    "encode_waypoints": "cost",
    "encoding_box": "cost",
    "evaluate_path": "cost",
    "path_clearance": "cost",
    "path_problem": "cost",
    "spline_basis": "cost",
    "NoPathError": "exact",
    "ShortestPath": "exact",
    "homotopy_paths": "exact",
    "narrow_passages": "exact",
    "shortest_path": "exact",
    "shortest_path_length": "exact",
    "overlapping_obstacles": "geometry",
    "path_collides": "geometry",
    "paths_collision_free": "geometry",
    "polyline_collides": "geometry",
    "polyline_length": "geometry",
    "scene_clearance": "geometry",
    "segment_disc_distances": "geometry",
    "segment_polygon_sq_distances": "geometry",
    "segment_sq_distances": "geometry",
    "segments_hit_discs": "geometry",
    "winding_signature": "geometry",
    "plan": "planner",
    "resolve_scene": "planner",
    "SCENES": "scene",
    "Scene": "scene",
    "SceneError": "scene",
}

__all__ = [
    "MARGIN_FRACTION",
    "SCENES",
    "NoPathError",
    "PathCertificate",
    "PathCost",
    "PathEvaluation",
    "Scene",
    "SceneError",
    "ShortestPath",
    "decode_waypoints",
    "encode_waypoints",
    "encoding_box",
    "evaluate_path",
    "homotopy_paths",
    "narrow_passages",
    "overlapping_obstacles",
    "path_clearance",
    "path_collides",
    "path_problem",
    "paths_collision_free",
    "plan",
    "polyline_collides",
    "polyline_length",
    "resolve_scene",
    "scene_clearance",
    "segment_disc_distances",
    "segment_polygon_sq_distances",
    "segment_sq_distances",
    "segments_hit_discs",
    "shortest_path",
    "shortest_path_length",
    "spline_basis",
    "winding_signature",
]


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first use."""
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{home}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
