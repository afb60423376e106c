"""One file per finished experiment cell, so that a long reproduction resumes.

A *cell* is one seeded run: a method with its settings, a benchmark function,
a dimension, a budget and a seed (:class:`Cell`).  Its result is written to
``<root>/<method>/<function>-<dim>D-s<seed>-<hash>.json`` through a temporary
file and :func:`os.replace`, so a file is either complete or absent; an
interrupted reproduction loses at most the cells that were running.  The hash
is taken over every field of the cell, so changing any setting (population,
iterations, islands, shift, ...) makes a new cell instead of reusing an old
result.  Reading a file checks that it holds the cell that was asked for.

>>> import tempfile
>>> cache = CellCache(tempfile.mkdtemp())
>>> cell = Cell("island_aoa", "AOA", "F1", 30, seed=1000, options=(("method", "aoa"),))
>>> cache.get(cell) is None
True
>>> cache.put(cell, {"fun": 0.5, "nfev": 20040})
>>> cache.get(cell)["fun"]
0.5
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from island_aoa.atomic import write_json

__all__ = ["CACHE_FORMAT", "Cell", "CellCache", "write_json_atomic"]

#: Bumped when the content of a cell's result changes meaning; old files are then ignored.
CACHE_FORMAT = 1


@dataclass(frozen=True)
class Cell:
    """One seeded run of one method on one benchmark.

    Parameters
    ----------
    runner : str
        Who runs it: ``"island_aoa"`` (our :func:`~island_aoa.minimize`),
        ``"scipy_de"``, ``"cma"``, ``"pygmo"`` or ``"mealpy"``.
    method : str
        The label of the method in the tables (``"APAOA"``, ``"CMA-ES"``, ...).
    function : str
        Benchmark name, ``"F1"`` ... ``"F18"``.
    dim : int
        Dimension.
    seed : int
        The run's seed.
    pop_size, maxiter : int
        Population and iterations; the evaluation budget is
        ``pop_size * (maxiter + 1)`` unless the runner says otherwise.
    options : tuple of (str, value) pairs
        Runner-specific settings, sorted by name (JSON-serialisable values).
    shift_seed : int or None
        ``None`` for the benchmark as defined; otherwise the seed of the
        shift vector (see :func:`benchmarks.tables.shift_vector`).
    """

    runner: str
    method: str
    function: str
    dim: int
    seed: int
    pop_size: int = 40
    maxiter: int = 500
    options: tuple[tuple[str, Any], ...] = field(default=())
    shift_seed: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "options", tuple(sorted((str(k), v) for k, v in self.options)))

    @property
    def option(self) -> dict[str, Any]:
        """The options as a dict."""
        return dict(self.options)

    def as_dict(self) -> dict[str, Any]:
        """The cell as plain JSON-ready data (options as a list of pairs)."""
        data = asdict(self)
        data["options"] = [list(pair) for pair in self.options]
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Cell:
        data = dict(data)
        data["options"] = tuple(tuple(pair) for pair in data.get("options", ()))
        return cls(**data)

    def key(self) -> str:
        """A stable hash of every field."""
        text = json.dumps(self.as_dict(), sort_keys=True, allow_nan=False)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", text).strip("_") or "x"


def write_json_atomic(path: str | os.PathLike, data: Any) -> None:
    """Write ``data`` as compact JSON to ``path`` atomically (NaN and inf allowed)."""
    write_json(path, data, indent=None, allow_nan=True, separators=(",", ":"))


class CellCache:
    """Results of finished cells, one JSON file each, under ``root``.

    Parameters
    ----------
    root : path-like
        The cache directory; created on the first write.
    """

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)

    def path(self, cell: Cell) -> Path:
        """Where ``cell``'s result lives."""
        shift = "" if cell.shift_seed is None else f"-shift{cell.shift_seed}"
        name = f"{_slug(cell.function)}-{cell.dim}D{shift}-s{cell.seed}-{cell.key()}.json"
        return self.root / "cells" / _slug(cell.method) / name

    def get(self, cell: Cell) -> dict[str, Any] | None:
        """The stored result of ``cell``, or ``None`` if it has not finished."""
        try:
            stored = json.loads(self.path(cell).read_text())
        except (OSError, ValueError):
            return None
        if stored.get("format") != CACHE_FORMAT or stored.get("cell") != cell.as_dict():
            return None
        return stored["result"]

    def put(self, cell: Cell, result: Mapping[str, Any]) -> None:
        """Store ``cell``'s result (atomically)."""
        write_json_atomic(
            self.path(cell), {"format": CACHE_FORMAT, "cell": cell.as_dict(), "result": dict(result)}
        )

    def missing(self, cells: Iterable[Cell]) -> list[Cell]:
        """The cells of ``cells`` that have no stored result, in order, without repeats."""
        seen: set[Cell] = set()
        out = []
        for cell in cells:
            if cell not in seen and self.get(cell) is None:
                out.append(cell)
            seen.add(cell)
        return out
