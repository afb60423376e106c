"""Figures of a planned path (the paper's Figures 8-9): scene, path, optimum, convergence."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ..atomic import atomic_path

__all__ = ["plot_plan", "save_figure"]


def save_figure(fig, path: str | os.PathLike, **kwargs) -> Path:
    """Save ``fig`` atomically: to a temporary file beside ``path``, then rename it.

    A reader never sees a half-written file, and an error leaves any earlier
    file at ``path`` untouched.
    """
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **kwargs)
    return Path(path)


def plot_plan(result, title: str | None = None):
    """A figure with the scene, the planned path, its waypoints and the exact optimal path
    (left), and the convergence curve of the cost (right). Returns the matplotlib figure."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    scene = result.scene
    fig, (ax, conv) = plt.subplots(1, 2, figsize=(11, 5), gridspec_kw={"width_ratios": [1.1, 1]})
    for cx, cy, r in scene.obstacles:
        ax.add_patch(Circle((cx, cy), r, facecolor="0.75", edgecolor="0.35", lw=1))
    ax.plot(
        *result.optimal_points.T,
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
    lo, hi = (
        np.min(np.vstack([result.points, result.optimal_points]), axis=0),
        np.max(np.vstack([result.points, result.optimal_points]), axis=0),
    )
    (xmin, xmax), (ymin, ymax) = scene.bounds
    pad = 0.05 * max(hi - lo)
    ax.set_xlim(max(xmin, lo[0] - pad - 1), min(xmax, hi[0] + pad + 1))
    ax.set_ylim(max(ymin, lo[1] - pad - 1), min(ymax, hi[1] + pad + 1))
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=8, frameon=False)
    ax.set_title(title or f"{scene.name}: {len(scene.obstacles)} obstacles")

    iterations = np.arange(1, len(result.history) + 1)
    conv.plot(iterations, result.history, color="tab:blue", label=f"{result.method} best cost")
    conv.axhline(result.optimum, color="tab:green", ls="--", label="exact optimum length")
    conv.set_xlabel("iteration")
    conv.set_ylabel("best cost so far")
    finite = result.history[np.isfinite(result.history)]
    if finite.size and finite.max() / max(result.optimum, 1e-12) > 3:
        conv.set_yscale("log")
    conv.grid(alpha=0.3)
    conv.legend(fontsize=8)
    conv.set_title("convergence")
    fig.tight_layout()
    return fig
