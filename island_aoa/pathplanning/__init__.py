"""Robot path planning among circular obstacles (section 5 of the APAOA paper).

* :mod:`.scene` -- :class:`Scene` (start, goal, disc obstacles, workspace),
  JSON round trip, and the built-in ``SCENES``;
* :mod:`.geometry` -- exact segment/disc collision tests and the exact
  shortest path (tangent visibility graph);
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
    ShortestPath,
    overlapping_obstacles,
    paths_collision_free,
    polyline_collides,
    polyline_length,
    segment_disc_distances,
    segment_sq_distances,
    segments_hit_discs,
    shortest_path,
    shortest_path_length,
)
from .planner import plan, resolve_scene
from .scene import SCENES, Scene, SceneError

__all__ = [
    "MARGIN_FRACTION",
    "SCENES",
    "PathCost",
    "PathEvaluation",
    "Scene",
    "SceneError",
    "ShortestPath",
    "decode_waypoints",
    "encode_waypoints",
    "encoding_box",
    "evaluate_path",
    "overlapping_obstacles",
    "path_problem",
    "path_clearance",
    "paths_collision_free",
    "plan",
    "polyline_collides",
    "polyline_length",
    "resolve_scene",
    "segment_disc_distances",
    "segment_sq_distances",
    "segments_hit_discs",
    "shortest_path",
    "shortest_path_length",
    "spline_basis",
]
