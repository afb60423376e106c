"""Planning scenes: start, goal, circular obstacles and a rectangular workspace.

A scene is immutable (its arrays are read-only), validated on construction,
and round-trips through a plain dict and a JSON file::

    {"name": "yarpiz3", "start": [0, 0], "goal": [4, 6],
     "bounds": [[-10, 10], [-10, 10]],
     "obstacles": [[1.5, 4.5, 1.5], [4.0, 3.0, 1.0], [1.2, 1.5, 0.8]]}

Obstacles are open discs ``(cx, cy, r)``; the workspace is the closed box
``((xmin, xmax), (ymin, ymax))``, so a start or goal on its edge is allowed.
Overlapping obstacles are allowed in a scene; only the exact optimum
(:func:`island_aoa.pathplanning.geometry.shortest_path`) needs disjoint discs.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import write_text

__all__ = ["SCENES", "Scene", "SceneError"]

_FIELDS = ("start", "goal", "obstacles", "bounds")
_OPTIONAL_FIELDS = ("name",)


class SceneError(ValueError):
    """A scene, its dict or its file is invalid; the message names the field."""


def _numeric_array(value: Any, field_name: str, shape: tuple, shape_text: str) -> np.ndarray:
    """``value`` as a float array of ``shape`` (``-1`` = any length), or a SceneError naming the field."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise SceneError(f"scene field {field_name!r} must be {shape_text}; got {value!r}") from exc
    if raw.dtype.kind not in "iuf" and not (raw.size == 0 and raw.dtype.kind in "fO"):
        raise SceneError(f"scene field {field_name!r} must be {shape_text} of numbers; got {value!r}")
    arr = raw.astype(float)
    if arr.size == 0 and len(shape) == 2 and shape[0] == -1:
        arr = arr.reshape(0, shape[1])
    if arr.ndim != len(shape) or any(s not in (-1, n) for s, n in zip(shape, arr.shape)):
        raise SceneError(f"scene field {field_name!r} must be {shape_text}; got shape {arr.shape}: {value!r}")
    if not np.all(np.isfinite(arr)):
        raise SceneError(f"scene field {field_name!r} must be finite; got {value!r}")
    return arr


def _fmt(point) -> str:
    return "(" + ", ".join(f"{float(v):g}" for v in point) + ")"


@dataclass(frozen=True, eq=False)
class Scene:
    """A path-planning scene.

    Parameters
    ----------
    start, goal : array_like, shape (2,)
        End points of the path; each must lie in the workspace (its edge
        included) and outside every obstacle.
    obstacles : array_like, shape (b, 3)
        One ``(cx, cy, r)`` row per circular obstacle, ``r > 0``; ``b`` may be 0.
    bounds : array_like, shape (2, 2)
        The workspace ``((xmin, xmax), (ymin, ymax))``.
    name : str
        Short name used in messages and tables.

    Raises
    ------
    SceneError
        Naming the field: a wrong shape or type, a non-positive radius, empty
        bounds, or a start/goal outside the workspace or inside an obstacle
        (saying which obstacle).

    Examples
    --------
    >>> scene = Scene(start=(0, 0), goal=(4, 6), obstacles=[(2, 3, 1)], bounds=((0, 6), (0, 6)))
    >>> scene.radii
    array([1.])
    >>> Scene.from_dict(scene.to_dict()) == scene
    True
    """

    start: np.ndarray
    goal: np.ndarray
    obstacles: np.ndarray
    bounds: np.ndarray
    name: str = "scene"

    def __post_init__(self) -> None:
        start = _numeric_array(self.start, "start", (2,), "a point [x, y]")
        goal = _numeric_array(self.goal, "goal", (2,), "a point [x, y]")
        obstacles = _numeric_array(self.obstacles, "obstacles", (-1, 3), "a list of [cx, cy, r] triples")
        bounds = _numeric_array(self.bounds, "bounds", (2, 2), "[[xmin, xmax], [ymin, ymax]]")
        if not isinstance(self.name, str):
            raise SceneError(f"scene field 'name' must be a string; got {self.name!r}")
        for axis, (low, high) in zip("xy", bounds):
            if not low < high:
                raise SceneError(
                    f"scene field 'bounds': {axis}min must be < {axis}max; got [{low:g}, {high:g}]"
                )
        bad = np.flatnonzero(obstacles[:, 2] <= 0)
        if bad.size:
            k = int(bad[0])
            raise SceneError(
                f"scene field 'obstacles': obstacle {k} has non-positive radius "
                f"{obstacles[k, 2]:g} (centre {_fmt(obstacles[k, :2])}); radii must be > 0"
            )
        for label, p in (("start", start), ("goal", goal)):
            if np.any(p < bounds[:, 0]) or np.any(p > bounds[:, 1]):
                raise SceneError(
                    f"scene field {label!r}: {_fmt(p)} lies outside the workspace bounds "
                    f"x in [{bounds[0, 0]:g}, {bounds[0, 1]:g}], y in [{bounds[1, 0]:g}, {bounds[1, 1]:g}]"
                )
            dist = np.hypot(*(p - obstacles[:, :2]).T) if len(obstacles) else np.zeros(0)
            inside = np.flatnonzero(dist < obstacles[:, 2])
            if inside.size:
                k = int(inside[0])
                raise SceneError(
                    f"scene field {label!r}: {_fmt(p)} lies inside obstacle {k} "
                    f"(centre {_fmt(obstacles[k, :2])}, radius {obstacles[k, 2]:g})"
                )
        for name, arr in (("start", start), ("goal", goal), ("obstacles", obstacles), ("bounds", bounds)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    # ---- derived quantities -------------------------------------------------
    @property
    def centres(self) -> np.ndarray:
        """Obstacle centres, shape (b, 2)."""
        return self.obstacles[:, :2]

    @property
    def radii(self) -> np.ndarray:
        """Obstacle radii, shape (b,)."""
        return self.obstacles[:, 2]

    @property
    def lower(self) -> np.ndarray:
        """``(xmin, ymin)``."""
        return self.bounds[:, 0]

    @property
    def upper(self) -> np.ndarray:
        """``(xmax, ymax)``."""
        return self.bounds[:, 1]

    @property
    def straight_length(self) -> float:
        """Length of the straight segment start -> goal (eq. 7 of the paper)."""
        return float(np.hypot(*(self.goal - self.start)))

    def overlapping_obstacles(self) -> list[tuple[int, int]]:
        """Pairs ``(i, j)`` of obstacles that overlap or touch; empty for disjoint discs."""
        from .geometry import overlapping_obstacles

        return overlapping_obstacles(self.obstacles)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Scene):
            return NotImplemented
        return (
            self.name == other.name
            and np.array_equal(self.start, other.start)
            and np.array_equal(self.goal, other.goal)
            and np.array_equal(self.obstacles, other.obstacles)
            and np.array_equal(self.bounds, other.bounds)
        )

    __hash__ = None  # type: ignore[assignment]  # holds arrays

    # ---- dict and JSON ------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-Python dict (lists of floats) accepted by :meth:`from_dict`."""
        return {
            "name": self.name,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "bounds": self.bounds.tolist(),
            "obstacles": self.obstacles.tolist(),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scene:
        """Build and validate a scene from a dict with keys start, goal, obstacles, bounds (name optional).

        Raises
        ------
        SceneError
            For a missing or unknown key, or a field of the wrong type or shape.

        Examples
        --------
        >>> Scene.from_dict({"start": [0, 0], "goal": [1, 1], "obstacles": [],
        ...                  "bounds": [[0, 1], [0, 1]]}).straight_length
        1.4142135623730951
        """
        if not isinstance(data, Mapping):
            raise SceneError(f"a scene must be a dict (JSON object); got {type(data).__name__}")
        missing = [k for k in _FIELDS if k not in data]
        if missing:
            raise SceneError(
                f"scene is missing required field {missing[0]!r} (a scene needs {', '.join(_FIELDS)})"
            )
        unknown = sorted(set(data) - set(_FIELDS) - set(_OPTIONAL_FIELDS))
        if unknown:
            raise SceneError(
                f"scene has unknown field {unknown[0]!r} (allowed: {', '.join(_FIELDS + _OPTIONAL_FIELDS)})"
            )
        return cls(
            start=data["start"],
            goal=data["goal"],
            obstacles=data["obstacles"],
            bounds=data["bounds"],
            name=data.get("name", "scene"),
        )

    @classmethod
    def load(cls, path: str | os.PathLike) -> Scene:
        """Read a scene from a JSON file.

        Raises
        ------
        SceneError
            Naming the file: invalid JSON (with line and column) or an invalid
            scene (with the field).
        """
        path = Path(path)
        text = path.read_text(encoding="utf-8")
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise SceneError(
                f"{path}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
            ) from exc
        try:
            return cls.from_dict(data)
        except SceneError as exc:
            raise SceneError(f"{path}: {exc}") from exc

    def save(self, path: str | os.PathLike) -> None:
        """Write the scene as JSON, atomically.

        The text goes to a temporary file in the same directory, which is then
        renamed over ``path`` with ``os.replace``; a reader never sees a
        half-written file, and a failed write leaves any old file untouched.
        """
        write_text(path, json.dumps(self.to_dict(), indent=2) + "\n")


def _scene(name, obstacles, bounds=((0.0, 6.0), (0.0, 6.0)), start=(0.0, 0.0), goal=(4.0, 6.0)) -> Scene:
    return Scene(start=start, goal=goal, obstacles=obstacles, bounds=bounds, name=name)


# paper4: a large disc (0) across the upper half of the start-goal line and
# three smaller ones.  The three best ways -- west of disc 0; east of discs 1
# and 0; between disc 1 and disc 0 -- are within 0.7 % of each other.
_PAPER4_OBSTACLES = [
    (2.93, 4.46, 1.00),
    (1.94, 2.00, 0.51),
    (0.59, 4.02, 0.47),
    (4.38, 0.61, 0.49),
]

#: Built-in scenes.  The paper (section 5.2) uses a 6 x 6 workspace, start
#: (0, 0), goal (4, 6) and 4 or 7 obstacles but does not publish them; paper4
#: and paper7 are our own layouts (see docs/pathplanning-notes.md); paper7
#: adds three discs to paper4, which lengthen the optimum and leave four ways
#: through within 0.6 % of each other.  yarpiz3 is the three-obstacle scene
#: of the widely used Yarpiz path-planning demo.
SCENES: dict[str, Scene] = {
    "paper4": _scene("paper4", _PAPER4_OBSTACLES),
    "paper7": _scene(
        "paper7",
        _PAPER4_OBSTACLES
        + [
            (4.01, 2.22, 0.45),
            (2.97, 0.78, 0.43),
            (0.71, 1.52, 0.30),
        ],
    ),
    "yarpiz3": _scene(
        "yarpiz3", [(1.5, 4.5, 1.5), (4.0, 3.0, 1.0), (1.2, 1.5, 0.8)], bounds=((-10.0, 10.0), (-10.0, 10.0))
    ),
}
