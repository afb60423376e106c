"""Convergence figures like the paper's Figures 3-6, from the cached histories.

Each panel is one function: for every method, the median over runs of the
best-so-far error ``f - f_min`` against the number of evaluations, with the
inter-quartile band.  The y axis is logarithmic; errors at or below
:data:`ERROR_FLOOR` (an exact hit of the optimum, or a noisy F7 value below
its noise-free minimum) are drawn at the floor, which the panel marks.

>>> import numpy as np, tempfile, os
>>> grid = 40 * (np.arange(1, 11) + 1)
>>> curves = {"A": {"F1": (grid, np.tile(np.logspace(3, -3, 10), (5, 1)))}}
>>> path = os.path.join(tempfile.mkdtemp(), "f.png")
>>> convergence_figure(curves, ["F1"], {"F1": 0.0}, path, "demo")
>>> os.path.getsize(path) > 0
True
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence

import numpy as np

__all__ = ["ERROR_FLOOR", "convergence_figure"]

#: Errors below this are drawn at it.
ERROR_FLOOR = 1e-30

_STYLES = ["-", "--", "-.", ":"]


def convergence_figure(
    curves: Mapping[str, Mapping[str, tuple[np.ndarray, np.ndarray]]],
    functions: Sequence[str],
    f_min: Mapping[str, float],
    path: str | os.PathLike,
    title: str,
    *,
    columns: int = 4,
    band: Sequence[str] | None = None,
) -> None:
    """Write one PNG of convergence panels, one per function.

    Parameters
    ----------
    curves : mapping
        ``curves[method][function] = (nfev, histories)``: the evaluation
        counts ``(k,)`` and the best-so-far values ``(runs, k)`` (NaN where a
        run has no value yet).
    functions : sequence of str
        The panels, in order.
    f_min : mapping
        The known minimum of each function; the error ``f - f_min`` is drawn.
    path : path-like
        The PNG to write.
    title : str
        The figure's title.
    columns : int
        Panels per row.
    band : sequence of str, optional
        The methods that get an inter-quartile band (default: all).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = list(curves)
    rows = math.ceil(len(functions) / columns)
    cols = min(columns, len(functions))
    fig, axes = plt.subplots(rows, cols, figsize=(max(4.2 * cols, 10.0), 3.2 * rows + 0.6), squeeze=False)
    cmap = plt.get_cmap("tab10")  # ten colours; beyond ten, the line style changes
    handles = {}
    # the grid may have more panels than functions (the last row's spares are turned off below)
    for ax, name in zip(axes.flat, functions, strict=False):
        floor_hit = False
        for i, method in enumerate(methods):
            if name not in curves[method]:
                continue
            nfev, hist = curves[method][name]
            err = np.asarray(hist, dtype=float) - f_min[name]
            floor_hit |= bool(np.any(err[np.isfinite(err)] <= ERROR_FLOOR))
            err = np.where(np.isnan(err), np.nan, np.maximum(err, ERROR_FLOOR))
            with np.errstate(all="ignore"), _quiet_nan():
                q25, q50, q75 = np.nanpercentile(err, [25, 50, 75], axis=0)
            color = cmap(i % cmap.N)
            (line,) = ax.plot(nfev, q50, _STYLES[(i // 10) % len(_STYLES)], color=color, lw=1.3, label=method)
            if band is None or method in band:
                ax.fill_between(nfev, q25, q75, color=color, alpha=0.15, lw=0)
            handles[method] = line
        ax.set_yscale("log")
        ax.set_title(name + (f"  (floor {ERROR_FLOOR:g})" if floor_hit else ""), fontsize=10)
        ax.set_xlabel("evaluations", fontsize=8)
        ax.set_ylabel("best error  f - f_min", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(True, which="major", alpha=0.3)
    for ax in list(axes.flat)[len(functions) :]:
        ax.axis("off")
    fig.legend(
        list(handles.values()),
        list(handles),
        loc="lower center",
        ncol=min(len(handles), 6),
        fontsize=8,
        frameon=False,
    )
    fig.suptitle(title, fontsize=11)
    legend_rows = math.ceil(len(handles) / 6)
    fig.tight_layout(rect=(0, 0.035 * legend_rows + 0.02 / rows, 1, 0.97))
    fig.savefig(path, dpi=90)
    plt.close(fig)


class _quiet_nan:
    """Silence numpy's 'All-NaN slice' warning for columns no run has reached."""

    def __enter__(self):
        import warnings

        self._ctx = warnings.catch_warnings()
        self._ctx.__enter__()
        warnings.simplefilter("ignore", RuntimeWarning)

    def __exit__(self, *exc):
        return self._ctx.__exit__(*exc)
