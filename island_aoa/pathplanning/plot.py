"""Figures of a planned path (the paper's Figures 8-9): scene, path, optimum, convergence.

matplotlib is imported only when a figure is drawn, so planning never needs it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..atomic import atomic_path

if TYPE_CHECKING:  # pragma: no cover
    from .scene import Scene

__all__ = ["draw_scene", "escape_mathtext", "plot_plan", "save_figure"]


def escape_mathtext(text: str) -> str:
    r"""``text`` with every ``$`` escaped, so matplotlib shows it as typed instead of parsing mathtext.

    Examples
    --------
    >>> escape_mathtext("$x^$")
    '\\$x^\\$'
    """
    return str(text).replace("\\", "\\\\").replace("$", r"\$")


def save_figure(fig: Any, path: str | os.PathLike, **kwargs: Any) -> Path:
    """Save ``fig`` atomically: to a temporary file beside ``path``, then rename it.

    A reader never sees a half-written file, and an error leaves any earlier
    file at ``path`` untouched.
    """
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **kwargs)
    return Path(path)


def draw_scene(ax: Any, scene: Scene, robot_radius: float = 0.0) -> None:
    """Draw the scene's discs and polygons on ``ax``.

    When ``robot_radius > 0``, the obstacles grown by it are drawn lightly behind them
    (discs of radius ``r + robot_radius``, polygons as rounded polygons).
    """
    from matplotlib.patches import Circle, Polygon

    polygons = [np.asarray(p, dtype=float) for p in getattr(scene, "polygons", ())]
    if robot_radius > 0:
        grown = {"facecolor": "0.93", "edgecolor": "0.7", "lw": 0.6, "ls": "--", "zorder": 0}
        for cx, cy, r in scene.obstacles:
            ax.add_patch(Circle((cx, cy), r + robot_radius, **grown))
        for vertices in polygons:
            # The rounded polygon: a disc at every vertex and the edges pushed out.
            for x, y in vertices:
                ax.add_patch(Circle((x, y), robot_radius, **{**grown, "ls": "-", "lw": 0}))
            ax.add_patch(Polygon(_offset_polygon(vertices, robot_radius), closed=True, **grown))
    for cx, cy, r in scene.obstacles:
        ax.add_patch(Circle((cx, cy), r, facecolor="0.75", edgecolor="0.35", lw=1, zorder=1))
    for vertices in polygons:
        ax.add_patch(Polygon(vertices, closed=True, facecolor="0.75", edgecolor="0.35", lw=1, zorder=1))


def _offset_polygon(vertices: np.ndarray, distance: float) -> np.ndarray:
    """The outline of a counter-clockwise convex polygon grown by ``distance`` (arcs as short chords)."""
    points = []
    v = len(vertices)
    for i in range(v):
        prev_edge = vertices[i] - vertices[i - 1]
        next_edge = vertices[(i + 1) % v] - vertices[i]
        a0 = np.arctan2(-prev_edge[0], prev_edge[1])  # outward normal of the edge arriving
        a1 = np.arctan2(-next_edge[0], next_edge[1])
        if a1 < a0:
            a1 += 2 * np.pi
        angles = np.linspace(a0, a1, 8)
        points.append(vertices[i] + distance * np.stack([np.cos(angles), np.sin(angles)], axis=1))
    return np.vstack(points)


def plot_plan(result: Any, title: str | None = None) -> Any:
    """A figure of a plan: the scene, the path, its waypoints and the exact optimum; the cost's curve.

    The left panel shows the scene, the planned path, its waypoints and the exact
    optimal path; the right one the convergence curve of the cost.  Returns the
    matplotlib figure.

    Polygons are drawn as well as discs and, when the plan kept a robot radius,
    the grown obstacles lightly behind them.  The scene name in the title is
    escaped, so ``$`` or ``^`` in a name cannot break the figure.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    scene = result.scene
    robot_radius = float(getattr(result, "robot_radius", 0.0))
    fig, (ax, conv) = plt.subplots(1, 2, figsize=(11, 5), gridspec_kw={"width_ratios": [1.1, 1]})
    draw_scene(ax, scene, robot_radius)
    ax.plot(
        *np.asarray(result.optimal_points).T,
        color="tab:green",
        lw=1.5,
        ls="--",
        label=f"exact optimum ({result.optimum:.4f})",
    )
    status = "collision-free" if result.collision_free else "COLLIDES"
    ax.plot(
        *result.points.T,
        color="tab:blue",
        lw=2,
        label=f"{result.method} path ({result.length:.4f}, {result.ratio:.4f}x, {status})",
    )
    ax.plot(*result.waypoints.T, "o", color="tab:orange", ms=6, label="waypoints")
    ax.plot(*scene.start, "ks", ms=8, label="start")
    ax.plot(*scene.goal, "k*", ms=12, label="goal")
    shown = [result.points, np.asarray(result.optimal_points)]
    if len(scene.obstacles):
        c, r = scene.obstacles[:, :2], scene.obstacles[:, 2:3] + robot_radius
        shown += [c - r, c + r]
    shown += [np.asarray(p, dtype=float) for p in getattr(scene, "polygons", ())]
    allpts = np.vstack(shown)
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    (xmin, xmax), (ymin, ymax) = scene.bounds
    pad = 0.05 * max(float(max(hi - lo)), 1e-9)
    ax.set_xlim(max(xmin, lo[0] - pad), min(xmax, hi[0] + pad))
    ax.set_ylim(max(ymin, lo[1] - pad), min(ymax, hi[1] + pad))
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8, frameon=False)
    n_shapes = len(scene.obstacles) + len(getattr(scene, "polygons", ()))
    ax.set_title(escape_mathtext(title if title is not None else f"{scene.name}: {n_shapes} obstacles"))

    history = np.asarray(result.history, dtype=float)
    if history.size:
        iterations = np.arange(1, len(history) + 1)
        conv.plot(iterations, history, color="tab:blue", label=f"{result.method} best cost")
    conv.axhline(result.optimum, color="tab:green", ls="--", label="exact optimum length")
    conv.axhline(result.length, color="tab:blue", ls=":", label="returned path (after the polish)")
    conv.set_xlabel("iteration")
    conv.set_ylabel("best cost so far")
    finite = history[np.isfinite(history)]
    if finite.size and finite.max() / max(result.optimum, 1e-12) > 3:
        conv.set_yscale("log")
    conv.grid(alpha=0.3)
    conv.legend(fontsize=8)
    conv.set_title("convergence")
    fig.tight_layout()
    return fig
