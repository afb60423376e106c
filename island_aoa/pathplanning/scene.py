"""Planning scenes: start, goal, disc and convex-polygon obstacles, a rectangular workspace.

A scene is immutable (its arrays are read-only), validated on construction,
and round-trips through a plain dict and a JSON file::

    {"name": "yarpiz3", "start": [0, 0], "goal": [4, 6],
     "bounds": [[-10, 10], [-10, 10]],
     "obstacles": [[1.5, 4.5, 1.5], [4.0, 3.0, 1.0], [1.2, 1.5, 0.8]],
     "polygons": [[[6, 6], [8, 6], [7, 8]]]}

Obstacles are open discs ``(cx, cy, r)`` and open convex polygons (vertex
lists, stored counter-clockwise; the ``"polygons"`` key is optional).  The
workspace is the closed box ``((xmin, xmax), (ymin, ymax))``, so a start or
goal on its edge is allowed.  Obstacles may overlap each other.

Files are untrusted: :meth:`Scene.load` answers every malformed file (missing,
too large, not UTF-8, not JSON, NaN literals, absurd numbers, wrong types)
with a :class:`SceneError` whose message starts with the file name.
"""

from __future__ import annotations

import json
import math
import os
import stat
import sys
import unicodedata
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..atomic import write_text

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_NAME_LENGTH",
    "SCENES",
    "Frame",
    "Scene",
    "SceneError",
    "as_obstacles",
    "normalised",
    "overlapping_obstacles",
    "unit_frame",
]

_FIELDS = ("start", "goal", "obstacles", "bounds")
_OPTIONAL_FIELDS = ("polygons", "name")

#: Largest scene file :meth:`Scene.load` reads, in bytes (checked before reading).
MAX_FILE_BYTES = 10 * 1024 * 1024
#: Longest allowed scene name, in characters.
MAX_NAME_LENGTH = 200
# Relative tolerance under which three consecutive polygon vertices count as collinear.
_COLLINEAR_RTOL = 1e-12


def as_obstacles(obstacles: ArrayLike) -> np.ndarray:
    """``obstacles`` as a float array ``(b, 3)``, one ``(cx, cy, r)`` row per disc, or a ValueError."""
    arr = np.asarray(obstacles, dtype=float)
    if arr.ndim == 1 and arr.size == 0:
        arr = arr.reshape(0, 3)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(
            f"obstacles must have shape (b, 3), one (cx, cy, r) row per disc; got shape {arr.shape}"
        )
    return arr


def overlapping_obstacles(obstacles: ArrayLike) -> list[tuple[int, int]]:
    """Pairs ``(i, j)``, ``i < j``, of discs that overlap or touch (centre distance <= r_i + r_j).

    Examples
    --------
    >>> overlapping_obstacles([[0, 0, 1], [1.5, 0, 1], [5, 5, 1]])
    [(0, 1)]
    """
    obstacles = as_obstacles(obstacles)
    c, r = obstacles[:, :2], obstacles[:, 2]
    gap = np.hypot(*(c[:, None, :] - c[None, :, :]).transpose(2, 0, 1)) - (r[:, None] + r[None, :])
    i, j = np.nonzero(np.triu(gap <= 0, k=1))
    return [(int(a), int(b)) for a, b in zip(i, j, strict=False)]


class SceneError(ValueError):
    """A scene, its dict or its file is invalid; the message names the field."""


def _short(value: Any, limit: int = 120) -> str:
    """``repr(value)``, cut to ``limit`` characters (values may come from untrusted files)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 5] + " ...]"


def _numeric_array(value: Any, field_name: str, shape: tuple, shape_text: str) -> np.ndarray:
    """``value`` as a float array of ``shape`` (``-1`` = any length), or a SceneError naming the field."""
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError, RecursionError) as exc:  # ragged or absurd nesting
        raise SceneError(f"scene field {field_name!r} must be {shape_text}; got {_short(value)}") from exc
    if raw.dtype.kind not in "iuf" and not (raw.size == 0 and raw.dtype.kind in "fO"):
        raise SceneError(f"scene field {field_name!r} must be {shape_text} of numbers; got {_short(value)}")
    arr = raw.astype(float)
    if arr.size == 0 and len(shape) == 2 and shape[0] == -1:
        arr = arr.reshape(0, shape[1])
    if arr.ndim != len(shape) or any(s not in (-1, n) for s, n in zip(shape, arr.shape, strict=False)):
        raise SceneError(
            f"scene field {field_name!r} must be {shape_text}; got shape {arr.shape}: {_short(value)}"
        )
    if not np.all(np.isfinite(arr)):
        raise SceneError(f"scene field {field_name!r} must be finite; got {_short(value)}")
    return arr


def _polygon(value: Any, k: int) -> np.ndarray:
    """Polygon ``k`` as a counter-clockwise ``(v, 2)`` float array, or a SceneError naming it."""
    field_name = f"polygons[{k}]"
    if isinstance(value, (str, bytes, Mapping)) or not hasattr(value, "__len__"):
        raise SceneError(
            f"scene field 'polygons': polygon {k} must be a list of [x, y] vertices; got {_short(value)}"
        )
    arr = _numeric_array(value, field_name, (-1, 2), "a list of [x, y] vertices")
    v = arr.shape[0]
    if v < 3:
        raise SceneError(f"scene field 'polygons': polygon {k} has {v} vertices; a polygon needs at least 3")
    area2 = float(np.sum(arr[:, 0] * np.roll(arr[:, 1], -1) - np.roll(arr[:, 0], -1) * arr[:, 1]))
    if area2 < 0:
        arr = arr[::-1].copy()
    edges = np.roll(arr, -1, axis=0) - arr  # edge i runs from vertex i to vertex i + 1
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    repeated = np.flatnonzero(lengths == 0)
    if repeated.size:
        i = int(repeated[0])
        raise SceneError(
            f"scene field 'polygons': polygon {k} repeats vertex {_fmt(arr[i])} "
            f"(consecutive vertices must differ)"
        )
    prev = np.roll(edges, 1, axis=0)  # edge arriving at vertex i
    turn = prev[:, 0] * edges[:, 1] - prev[:, 1] * edges[:, 0]
    flat = np.flatnonzero(np.abs(turn) <= _COLLINEAR_RTOL * np.roll(lengths, 1) * lengths)
    if flat.size:
        i = int(flat[0])
        raise SceneError(
            f"scene field 'polygons': polygon {k} is degenerate at vertex {_fmt(arr[i])}: "
            f"it is collinear with its neighbours (a convex polygon needs a strict turn at every vertex)"
        )
    # Convex: every turn to the left and the edge directions wind round exactly once
    # (a pentagram turns left at every vertex but winds twice).
    winding = float(np.sum(np.arctan2(turn, np.sum(prev * edges, axis=1))))
    if np.any(turn < 0) or not math.isclose(winding, 2 * math.pi, rel_tol=1e-9):
        i = int(np.flatnonzero(turn < 0)[0]) if np.any(turn < 0) else 0
        raise SceneError(
            f"scene field 'polygons': polygon {k} is not convex (at vertex {_fmt(arr[i])}); "
            f"split a non-convex obstacle into convex polygons, which may overlap"
        )
    arr.setflags(write=False)
    return arr


def _inside_polygon(p: np.ndarray, polygon: np.ndarray) -> bool:
    """Whether ``p`` lies strictly inside the counter-clockwise convex ``polygon``."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    w = p - polygon
    return bool(np.all(edges[:, 0] * w[:, 1] - edges[:, 1] * w[:, 0] > 0))


def _check_name(name: Any) -> None:
    if not isinstance(name, str):
        raise SceneError(f"scene field 'name' must be a string; got {_short(name)}")
    if not name or len(name) > MAX_NAME_LENGTH:
        raise SceneError(f"scene field 'name' must have 1 to {MAX_NAME_LENGTH} characters; got {len(name)}")
    bad = [c for c in name if unicodedata.category(c) in ("Cc", "Cs", "Zl", "Zp")]
    if bad:
        raise SceneError(
            f"scene field 'name' must not contain control characters; got {bad[0]!r} in {name[:60]!r}"
        )


def _fmt(point: Any) -> str:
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
    polygons : sequence of array_like, each shape (v, 2)
        Convex polygon obstacles, one vertex list ``[(x, y), ...]`` each, in
        either orientation (stored counter-clockwise), ``v >= 3``, every
        vertex a strict turn.  Default: none.
    name : str
        Short name used in messages, tables and output file names: 1 to
        ``MAX_NAME_LENGTH`` characters, no control characters.

    Obstacles (discs and polygons) may overlap each other.

    Raises
    ------
    SceneError
        Naming the field: a wrong shape or type, a non-positive radius, a
        polygon with too few, repeated or collinear vertices or not convex
        (saying which polygon), empty bounds, a bad name, or a start/goal
        outside the workspace or inside an obstacle (saying which).

    Examples
    --------
    >>> scene = Scene(start=(0, 0), goal=(4, 6), obstacles=[(2, 3, 1)], bounds=((0, 6), (0, 6)),
    ...               polygons=[[(4, 1), (5, 1), (5, 2)]])
    >>> scene.radii
    array([1.])
    >>> scene.polygons[0].tolist()
    [[4.0, 1.0], [5.0, 1.0], [5.0, 2.0]]
    >>> Scene.from_dict(scene.to_dict()) == scene
    True
    """

    start: np.ndarray
    goal: np.ndarray
    obstacles: np.ndarray
    bounds: np.ndarray
    polygons: Sequence[Any] = ()
    name: str = "scene"

    def __post_init__(self) -> None:
        start = _numeric_array(self.start, "start", (2,), "a point [x, y]")
        goal = _numeric_array(self.goal, "goal", (2,), "a point [x, y]")
        obstacles = _numeric_array(self.obstacles, "obstacles", (-1, 3), "a list of [cx, cy, r] triples")
        bounds = _numeric_array(self.bounds, "bounds", (2, 2), "[[xmin, xmax], [ymin, ymax]]")
        raw_polygons = self.polygons
        if isinstance(raw_polygons, (str, bytes, Mapping)):
            raise SceneError(
                f"scene field 'polygons' must be a list of polygons (lists of [x, y] vertices); "
                f"got {type(raw_polygons).__name__}"
            )
        try:
            raw_list = list(raw_polygons)
        except TypeError as exc:
            raise SceneError(
                f"scene field 'polygons' must be a list of polygons; got {type(raw_polygons).__name__}"
            ) from exc
        polygons = tuple(_polygon(value, k) for k, value in enumerate(raw_list))
        _check_name(self.name)
        for axis, (low, high) in zip("xy", bounds, strict=True):
            if not low < high:
                raise SceneError(
                    f"scene field 'bounds': {axis}min must be < {axis}max; got [{low:g}, {high:g}]"
                )
            if not math.isfinite(float(high) - float(low)):
                raise SceneError(
                    f"scene field 'bounds': the workspace's {axis} span {axis}max - {axis}min must be a "
                    f"finite number (at most {sys.float_info.max:.4g}); got [{low:g}, {high:g}]"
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
            for k, polygon in enumerate(polygons):
                if _inside_polygon(p, polygon):
                    raise SceneError(
                        f"scene field {label!r}: {_fmt(p)} lies inside polygon {k} "
                        f"(vertices {', '.join(_fmt(v) for v in polygon)})"
                    )
        for name, arr in (("start", start), ("goal", goal), ("obstacles", obstacles), ("bounds", bounds)):
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "polygons", polygons)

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
            and len(self.polygons) == len(other.polygons)
            and all(np.array_equal(a, b) for a, b in zip(self.polygons, other.polygons, strict=False))
        )

    __hash__ = None  # type: ignore[assignment]  # holds arrays

    # ---- dict and JSON ------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-Python dict (lists of floats) accepted by :meth:`from_dict`.

        The ``"polygons"`` key is present only when the scene has polygons, so
        a disc-only scene writes the same file as before polygons existed.
        """
        data = {
            "name": self.name,
            "start": self.start.tolist(),
            "goal": self.goal.tolist(),
            "bounds": self.bounds.tolist(),
            "obstacles": self.obstacles.tolist(),
        }
        if self.polygons:
            data["polygons"] = [polygon.tolist() for polygon in self.polygons]
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Scene:
        """Build and validate a scene from a dict with keys start, goal, obstacles, bounds (polygons, name optional).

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
        unknown = sorted(str(k) for k in set(data) - set(_FIELDS) - set(_OPTIONAL_FIELDS))
        if unknown:
            raise SceneError(
                f"scene has unknown field {unknown[0][:60]!r} (allowed: {', '.join(_FIELDS + _OPTIONAL_FIELDS)})"
            )
        polygons = data.get("polygons", [])
        if not isinstance(polygons, list):
            raise SceneError(
                f"scene field 'polygons' must be a list of polygons (lists of [x, y] vertices); "
                f"got {type(polygons).__name__}"
            )
        return cls(
            start=data["start"],
            goal=data["goal"],
            obstacles=data["obstacles"],
            bounds=data["bounds"],
            polygons=polygons,
            name=data.get("name", "scene"),
        )

    @classmethod
    def load(cls, path: str | os.PathLike) -> Scene:
        """Read a scene from a JSON file (untrusted input).

        Raises
        ------
        SceneError
            Its message starts with the file name, then says what is wrong:
            the file cannot be read (missing, a directory, no permission), is
            larger than ``MAX_FILE_BYTES`` (checked before reading it), is not
            UTF-8, is not JSON (with line and column), nests too deeply,
            holds a number too long to convert or a ``NaN``/``Infinity``
            literal, or is not a valid scene (with the field).

        Examples
        --------
        >>> import tempfile, pathlib
        >>> folder = pathlib.Path(tempfile.mkdtemp())
        >>> _ = (folder / "bad.json").write_text('{"start": [0, NaN]}')
        >>> try:
        ...     Scene.load(folder / "bad.json")
        ... except SceneError as exc:
        ...     print(str(exc).split(": ", 1)[1])
        invalid JSON: the literal NaN is not allowed (numbers must be finite)
        """
        path = Path(path)
        try:
            # A FIFO or device would block or never end: only regular files are read.
            if not stat.S_ISREG(os.stat(path).st_mode):
                raise SceneError(f"{path}: cannot read the scene file: not a regular file")
            with open(path, "rb") as handle:
                size = os.fstat(handle.fileno()).st_size
                if size > MAX_FILE_BYTES:
                    raise SceneError(
                        f"{path}: file is {size} bytes; a scene file may hold at most {MAX_FILE_BYTES}"
                    )
                raw = handle.read(MAX_FILE_BYTES + 1)
        except OSError as exc:
            raise SceneError(f"{path}: cannot read the scene file: {exc.strerror or exc}") from exc
        if len(raw) > MAX_FILE_BYTES:  # grew while being read, or not a regular file
            raise SceneError(
                f"{path}: file is larger than {MAX_FILE_BYTES} bytes, the most a scene file may hold"
            )
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise SceneError(f"{path}: not UTF-8 text (invalid byte at offset {exc.start})") from exc
        try:
            data = json.loads(text, parse_constant=_refuse_constant)
        except json.JSONDecodeError as exc:
            raise SceneError(
                f"{path}: invalid JSON at line {exc.lineno}, column {exc.colno}: {exc.msg}"
            ) from exc
        except _ConstantError as exc:
            raise SceneError(f"{path}: invalid JSON: {exc}") from exc
        except RecursionError as exc:
            raise SceneError(f"{path}: invalid JSON: nested too deeply") from exc
        except ValueError as exc:  # an integer beyond the int conversion limit
            reason = "a number has too many digits" if "digits" in str(exc) else str(exc)[:200]
            raise SceneError(f"{path}: invalid JSON: {reason}") from exc
        try:
            return cls.from_dict(data)
        except SceneError as exc:
            raise SceneError(f"{path}: {exc}") from exc
        except RecursionError as exc:
            raise SceneError(f"{path}: invalid scene: nested too deeply") from exc

    def save(self, path: str | os.PathLike) -> None:
        """Write the scene as JSON, atomically.

        The text goes to a temporary file in the same directory, which is then
        renamed over ``path`` with ``os.replace``; a reader never sees a
        half-written file, and a failed write leaves any old file untouched.
        """
        write_text(path, json.dumps(self.to_dict(), indent=2) + "\n")


@dataclass(frozen=True)
class Frame:
    """A translation and a scale: ``unit = (x - offset) / scale``.

    :func:`unit_frame` centres the workspace at the origin and scales its
    larger side to 1, which makes every tolerance of the geometry and the
    planner relative to the scene: a scene and its copy scaled by any
    factor have the same unit scene, up to rounding.
    """

    offset: np.ndarray
    scale: float

    def to_unit(self, points: Any) -> np.ndarray:
        """Points ``(..., 2)`` in the unit frame."""
        return (np.asarray(points, dtype=float) - self.offset) / self.scale

    def from_unit(self, points: Any) -> np.ndarray:
        """Points ``(..., 2)`` of the unit frame back in the scene's coordinates."""
        return np.asarray(points, dtype=float) * self.scale + self.offset

    @property
    def identity(self) -> bool:
        """Whether the frame changes nothing (scale 1, no offset)."""
        return self.scale == 1.0 and not np.any(self.offset)


def unit_frame(scene: Scene) -> Frame:
    """The frame that centres ``scene``'s workspace at 0 with its larger side 1.

    Examples
    --------
    >>> frame = unit_frame(SCENES["yarpiz3"])
    >>> frame.offset.tolist(), frame.scale
    ([0.0, 0.0], 20.0)
    """
    lower, upper = scene.lower, scene.upper
    centre = 0.5 * lower + 0.5 * upper  # no overflow for a span near the largest float
    return Frame(offset=centre, scale=float(np.max(upper - lower)))


def normalised(scene: Scene, quantum: float | None = None) -> tuple[Scene, Frame]:
    """``scene`` in its :func:`unit_frame`, and the frame; ``scene`` itself when that frame is the identity.

    With ``quantum`` every unit coordinate and radius is rounded to a
    multiple of it, so that a scene and its copy scaled by any factor give
    the same unit scene bit for bit (their unit coordinates differ by
    rounding, about ``1e-16``, far below the quantum) unless a coordinate
    lies within that rounding of a rounding boundary.  A scene whose start
    or goal touches an obstacle exactly could land a hair inside it; such a
    scene is kept in its own coordinates (the identity frame).
    """
    frame = unit_frame(scene)
    if frame.identity and quantum is None:
        return scene, frame

    def unit(values: np.ndarray) -> np.ndarray:
        return values if quantum is None else np.round(values / quantum) * quantum

    obstacles = np.asarray(scene.obstacles, dtype=float).reshape(-1, 3)
    try:
        moved = Scene(
            start=unit(frame.to_unit(scene.start)),
            goal=unit(frame.to_unit(scene.goal)),
            obstacles=np.column_stack(
                [unit(frame.to_unit(obstacles[:, :2])), unit(obstacles[:, 2] / frame.scale)]
            ),
            bounds=unit(frame.to_unit(np.asarray(scene.bounds).T)).T,
            polygons=[unit(frame.to_unit(p)) for p in scene.polygons],
            name=scene.name,
        )
    except SceneError:
        return scene, Frame(offset=np.zeros(2), scale=1.0)
    return moved, frame


class _ConstantError(ValueError):
    pass


def _refuse_constant(literal: str) -> Any:
    raise _ConstantError(f"the literal {literal} is not allowed (numbers must be finite)")


def _scene(
    name: str,
    obstacles: Any,
    bounds: Any = ((0.0, 6.0), (0.0, 6.0)),
    start: Any = (0.0, 0.0),
    goal: Any = (4.0, 6.0),
) -> Scene:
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
