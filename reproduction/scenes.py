"""Seeded random planning scenes for the planner's generalisation study.

``random_scene(seed)`` draws a scene in a 10 x 10 workspace: start near the
left edge, goal near the right one, 3-10 obstacles -- discs of radius
0.3-1.2 and (with ``polygon_share``) convex polygons of a similar size --
placed round the start-goal line so that several ways through compete.
Overlaps are allowed.  A scene is kept only when the straight start-goal
segment is blocked, start and goal keep ``end_clearance`` from every
obstacle, and a path exists for a robot of radius ``robot_radius`` (checked
with the exact solver); otherwise the next draw of the same stream is tried.
"""

from __future__ import annotations

import numpy as np

from island_aoa.pathplanning import NoPathError, Scene, path_collides, shortest_path

__all__ = ["random_scene", "random_scenes"]

BOUNDS = ((0.0, 10.0), (0.0, 10.0))


def _convex_polygon(rng: np.random.Generator, centre: np.ndarray, size: float) -> np.ndarray:
    """A convex polygon of 3-6 vertices on a circle of radius ``size`` about ``centre`` (counter-clockwise)."""
    while True:
        v = int(rng.integers(3, 7))
        angles = np.sort(rng.uniform(0.0, 2 * np.pi, v))
        gaps = np.diff(np.concatenate([angles, [angles[0] + 2 * np.pi]]))
        if gaps.max() < np.pi * 0.9 and gaps.min() > 0.3:  # the centre inside, no sliver edges
            return centre + size * np.stack([np.cos(angles), np.sin(angles)], axis=1)


def random_scene(
    rng,
    *,
    obstacles: tuple[int, int] = (3, 10),
    radius: tuple[float, float] = (0.3, 1.2),
    polygon_share: float = 0.25,
    overlaps: bool = True,
    robot_radius: float = 0.1,
    end_clearance: float = 0.3,
    name: str | None = None,
    max_tries: int = 1000,
) -> Scene:
    """One random scene; ``rng`` is a seed or a ``numpy.random.Generator``.

    Parameters
    ----------
    rng : int, SeedSequence or Generator
    obstacles : (int, int)
        Smallest and largest obstacle count (both included).
    radius : (float, float)
        Range of the disc radii; polygons have circumradius in the same range.
    polygon_share : float
        Probability that an obstacle is a convex polygon.
    overlaps : bool
        Allow obstacles to overlap (else they keep ``2 robot_radius + 0.05`` apart, so the
        grown obstacles are disjoint too).
    robot_radius : float
        A path must exist for a robot of this radius.
    end_clearance : float
        Least distance from start and goal to every obstacle (at least ``robot_radius``).
    name : str, optional
        The scene's name (default ``"random"``).

    Examples
    --------
    >>> scene = random_scene(0, polygon_share=0.0)
    >>> 3 <= len(scene.obstacles) <= 10, scene.bounds.tolist()
    (True, [[0.0, 10.0], [0.0, 10.0]])
    """
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    for _ in range(max_tries):
        start = np.array([gen.uniform(0.3, 1.5), gen.uniform(0.5, 9.5)])
        goal = np.array([gen.uniform(8.5, 9.7), gen.uniform(0.5, 9.5)])
        n = int(gen.integers(obstacles[0], obstacles[1] + 1))
        discs, polygons, shapes = [], [], []
        direction = (goal - start) / np.hypot(*(goal - start))
        normal = np.array([-direction[1], direction[0]])
        for i in range(n):
            for _attempt in range(50):
                size = gen.uniform(*radius)
                # The first obstacle sits on the line; the others spread round it.
                along = gen.uniform(0.3, 0.7) if i == 0 else gen.uniform(0.15, 0.85)
                offset = gen.normal(0.0, 0.15) if i == 0 else gen.normal(0.0, 1.8)
                centre = start + along * (goal - start) + offset * normal
                if not overlaps and any(
                    np.hypot(*(centre - c)) - size - r < 2 * robot_radius + 0.05 for _, _, c, r in shapes
                ):
                    continue  # another place for this obstacle
                if gen.random() < polygon_share:
                    shapes.append(("polygon", _convex_polygon(gen, centre, size), centre, size))
                else:
                    shapes.append(("disc", np.array([*centre, size]), centre, size))
                break
        for kind, shape, _, _ in shapes:
            (discs if kind == "disc" else polygons).append(shape)
        try:
            scene = Scene(
                start=start,
                goal=goal,
                obstacles=np.array(discs).reshape(-1, 3),
                bounds=BOUNDS,
                polygons=[p.tolist() for p in polygons],
                name=name or "random",
            )
        except ValueError:  # start or goal inside an obstacle
            continue
        ends = np.array([[start], [goal]])
        if np.any(path_collides(ends, scene, max(end_clearance, robot_radius))):
            continue
        if not path_collides(np.array([start, goal]), scene):
            continue  # the straight line is free: nothing to plan
        try:
            shortest_path(scene, robot_radius=robot_radius)
        except NoPathError:
            continue
        return scene
    raise RuntimeError(f"no valid scene in {max_tries} draws; loosen the settings")


def random_scenes(seed: int, count: int, prefix: str = "random", **options) -> list[Scene]:
    """``count`` scenes from one seed (scene ``i`` from the ``i``-th child of ``SeedSequence(seed)``).

    Examples
    --------
    >>> [s.name for s in random_scenes(1, 2, polygon_share=0.0)]
    ['random1-0', 'random1-1']
    """
    children = np.random.SeedSequence(seed).spawn(count)
    return [
        random_scene(np.random.default_rng(c), name=f"{prefix}{seed}-{i}", **options)
        for i, c in enumerate(children)
    ]
