"""Robot path planning among disc and convex-polygon obstacles (section 5 of the APAOA paper).

* :mod:`.scene` -- :class:`Scene` (start, goal, disc and polygon obstacles,
  workspace), JSON round trip, and the built-in ``SCENES``;
* :mod:`.geometry` -- exact collision and clearance tests, the exact shortest
  path of a round robot (tangent visibility graph) and its homotopy classes;
* :mod:`.cost` -- the spline-path cost (eqs. 8-11, with a corrected penalty)
  as a vectorised, picklable :class:`~island_aoa.problem.Problem`.
"""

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
from .geometry import (
    NoPathError,
    ShortestPath,
    homotopy_paths,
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
    shortest_path,
    shortest_path_length,
    winding_signature,
)
from .planner import plan, resolve_scene
from .scene import SCENES, Scene, SceneError

__all__ = [
    "MARGIN_FRACTION",
    "SCENES",
    "NoPathError",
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
