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

__all__ = [
    "FAMILIES",
    "FAMILY_ROBOT_RADIUS",
    "family_scene",
    "family_scenes",
    "random_scene",
    "random_scenes",
]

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


# ---- the four families of the planner comparison ------------------------------------

#: Scene families of the comparison with OMPL: how each is drawn is in :func:`family_scene`.
FAMILIES = ("simple", "mixed", "dense", "narrow")
#: The robot radius every family scene must admit a path for (and the corridors are sized by).
FAMILY_ROBOT_RADIUS = 0.2


def _slit_pair(gen: np.random.Generator, centre: np.ndarray, direction: np.ndarray) -> list[np.ndarray]:
    """Two convex polygons side by side across ``direction`` with a slit of 1-10 mm between them."""
    normal = np.array([-direction[1], direction[0]])
    gap = gen.uniform(0.001, 0.01)
    length, depth = gen.uniform(0.8, 1.6), gen.uniform(0.3, 0.8)
    out = []
    for side in (-1.0, 1.0):
        near = centre + side * 0.5 * gap * normal
        far = near + side * length * normal
        tilt = gen.uniform(-0.1, 0.1) * depth
        quad = np.array(
            [
                near - 0.5 * depth * direction,
                near + 0.5 * depth * direction,
                far + (0.5 * depth + tilt) * direction,
                far - (0.5 * depth - tilt) * direction,
            ]
        )
        out.append(quad)
    return out


def _corridor_walls(gen: np.random.Generator, robot_radius: float) -> list[np.ndarray]:
    """One or two walls across the workspace, each with 1-3 doors 1.5-3 robot diameters wide."""
    walls = []
    xs = [gen.uniform(3.5, 6.5)] if gen.random() < 0.5 else sorted(gen.uniform(2.5, 7.5, 2))
    if len(xs) == 2 and xs[1] - xs[0] < 1.5:
        xs = [xs[0]]
    for x in xs:
        thickness = gen.uniform(0.2, 0.6)
        doors = int(gen.integers(1, 4))
        widths = gen.uniform(1.5, 3.0, doors) * 2 * robot_radius
        centres = np.sort(gen.uniform(1.0, 9.0, doors))
        edges = [-0.5]
        for c, w in zip(centres, widths, strict=True):
            edges += [c - 0.5 * w, c + 0.5 * w]
        edges.append(10.5)
        for lo, hi in zip(edges[0::2], edges[1::2], strict=True):
            if hi - lo > 0.05:
                walls.append(np.array([[x, lo], [x + thickness, lo], [x + thickness, hi], [x, hi]]))
    return walls


def family_scene(family: str, rng, *, name: str | None = None, max_tries: int = 1000) -> Scene:
    """One random scene of a family, in a 10 x 10 workspace, start near the left edge, goal near the right.

    * ``simple``: 3-10 disjoint obstacles (a quarter convex polygons), radius 0.3-1.2;
    * ``mixed``: 4-10 discs and convex polygons (half of each) that may overlap, and on
      half of the scenes a pair of polygons across the start-goal line with a slit of
      1-10 mm between them;
    * ``dense``: 15-40 obstacles of radius 0.2-0.6, overlapping freely;
    * ``narrow``: one or two walls across the workspace with 1-3 doors each, 1.5-3
      robot diameters wide (``FAMILY_ROBOT_RADIUS``), and 0-4 discs.

    Every scene blocks the straight line and admits a path for a robot of
    radius ``FAMILY_ROBOT_RADIUS`` (checked with the exact solver).

    Examples
    --------
    >>> [len(family_scene(f, 0).polygons) > 0 for f in ("mixed", "narrow")]
    [True, True]
    """
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {', '.join(FAMILIES)}; got {family!r}")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    radius = FAMILY_ROBOT_RADIUS
    if family == "simple":
        return random_scene(gen, polygon_share=0.25, overlaps=False, robot_radius=radius, name=name or family)
    if family == "dense":
        return random_scene(
            gen,
            obstacles=(15, 40),
            radius=(0.2, 0.6),
            polygon_share=0.25,
            robot_radius=radius,
            name=name or family,
        )
    for _ in range(max_tries):
        start = np.array([gen.uniform(0.3, 1.2), gen.uniform(0.5, 9.5)])
        goal = np.array([gen.uniform(8.8, 9.7), gen.uniform(0.5, 9.5)])
        direction = (goal - start) / np.hypot(*(goal - start))
        normal = np.array([-direction[1], direction[0]])
        discs: list[np.ndarray] = []
        polygons: list[np.ndarray] = []
        if family == "mixed":
            for i in range(int(gen.integers(4, 11))):
                size = gen.uniform(0.3, 1.2)
                along = gen.uniform(0.3, 0.7) if i == 0 else gen.uniform(0.15, 0.85)
                offset = gen.normal(0.0, 0.15) if i == 0 else gen.normal(0.0, 1.8)
                centre = start + along * (goal - start) + offset * normal
                if gen.random() < 0.5:
                    polygons.append(_convex_polygon(gen, centre, size))
                else:
                    discs.append(np.array([*centre, size]))
            if gen.random() < 0.5:
                centre = start + gen.uniform(0.3, 0.7) * (goal - start)
                polygons += _slit_pair(gen, centre, direction)
        else:
            polygons += _corridor_walls(gen, radius)
            for _disc in range(int(gen.integers(0, 5))):
                centre = np.array([gen.uniform(2.0, 8.0), gen.uniform(0.5, 9.5)])
                discs.append(np.array([*centre, gen.uniform(0.3, 0.8)]))
        try:
            scene = Scene(
                start=start,
                goal=goal,
                obstacles=np.array(discs).reshape(-1, 3),
                bounds=BOUNDS,
                polygons=[p.tolist() for p in polygons],
                name=name or family,
            )
        except ValueError:  # start or goal inside an obstacle, or a degenerate polygon
            continue
        ends = np.array([[start], [goal]])
        if np.any(path_collides(ends, scene, 0.3)) or not path_collides(np.array([start, goal]), scene):
            continue
        try:
            shortest_path(scene, robot_radius=radius)
        except NoPathError:
            continue
        return scene
    raise RuntimeError(f"no valid {family} scene in {max_tries} draws")


def family_scenes(seed: int, count: int) -> dict[str, list[Scene]]:
    """``count`` scenes of every family from one seed (family ``f``'s scene ``i``: child ``i`` of its stream).

    Examples
    --------
    >>> {f: [s.name for s in scenes] for f, scenes in family_scenes(3, 1).items()}["dense"]
    ['dense3-0']
    """
    out = {}
    for family, child in zip(FAMILIES, np.random.SeedSequence(seed).spawn(len(FAMILIES)), strict=True):
        out[family] = [
            family_scene(family, np.random.default_rng(c), name=f"{family}{seed}-{i}")
            for i, c in enumerate(child.spawn(count))
        ]
    return out
