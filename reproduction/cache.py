"""One file per finished experiment cell, so that a long reproduction resumes.

A *cell* is one seeded run: a method with its settings, a benchmark function,
a dimension, a budget and a seed (:class:`Cell`).  Its result is written to
``<root>/<method>/<function>-<dim>D-s<seed>-<hash>.json`` through a temporary
file and :func:`os.replace`, so a file is either complete or absent; an
interrupted reproduction loses at most the cells that were running.  The hash
is taken over every field of the cell, so changing any setting (population,
iterations, islands, shift, ...) makes a new cell instead of reusing an old
result.

The files are untrusted input: they are only ever parsed as JSON (never
unpickled), and a file that cannot be used, whether unreadable, not UTF-8,
truncated, not a JSON object, without a ``result``, with a result of the
wrong shape (see :func:`check_result`), or holding another cell, is reported
with a :class:`CacheWarning` naming it and treated as missing, so the cell is
computed again and the file replaced.  Files of an older :data:`CACHE_FORMAT`
are ignored silently.  :func:`read_jsonl` reads an append-only log (the
reproduction's invocations) the same way, line by line, skipping a partial or
malformed line with a warning.

>>> import tempfile
>>> cache = CellCache(tempfile.mkdtemp())
>>> cell = Cell("island_aoa", "AOA", "F1", 30, seed=1000, options=(("method", "aoa"),))
>>> cache.get(cell) is None
True
>>> cache.put(cell, {"fun": 0.5, "nfev": 20040, "history": [0.9, 0.5], "seconds": 1.5})
>>> cache.get(cell)["fun"]
0.5
"""

from __future__ import annotations

import hashlib
import json
import math
import numbers
import os
import re
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from island_aoa.atomic import write_json

__all__ = [
    "CACHE_FORMAT",
    "CacheWarning",
    "Cell",
    "CellCache",
    "append_jsonl",
    "check_result",
    "read_jsonl",
    "write_json_atomic",
]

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
        shift vector (see :func:`reproduction.tables.shift_vector`).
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


class CacheWarning(UserWarning):
    """A cache file or log line could not be used: it is named, skipped, and its work done again."""


def _number(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_result(result: Any) -> str | None:
    """What is wrong with a stored result record, or None if it can be used.

    A record is a JSON object with ``fun`` (a number, not NaN), ``nfev`` (an
    integer >= 0), ``history`` (a list of numbers; NaN marks a point before
    the run's first value) and ``seconds`` (a finite number >= 0); if present,
    ``cpu_seconds`` is a number or null and ``x`` a list of numbers or null.

    >>> check_result({"fun": 1.0, "nfev": 10, "history": [2.0, 1.0], "seconds": 0.1}) is None
    True
    >>> check_result({"fun": "1.0", "nfev": 10, "history": [], "seconds": 0.1})
    "'fun' is '1.0', not a number"
    """
    if not isinstance(result, dict):
        return f"the result is a {type(result).__name__}, not an object"
    for key in ("fun", "nfev", "history", "seconds"):
        if key not in result:
            return f"the result has no {key!r}"
    fun, nfev, history, seconds = (result[k] for k in ("fun", "nfev", "history", "seconds"))
    if not _number(fun):
        return f"'fun' is {fun!r}, not a number"
    if math.isnan(fun):
        return "'fun' is NaN"
    if isinstance(nfev, bool) or not isinstance(nfev, numbers.Integral) or nfev < 0:
        return f"'nfev' is {nfev!r}, not an integer >= 0"
    if not isinstance(history, list) or not all(_number(v) for v in history):
        return "'history' is not a list of numbers"
    if not _number(seconds) or not math.isfinite(seconds) or seconds < 0:
        return f"'seconds' is {seconds!r}, not a finite number >= 0"
    cpu = result.get("cpu_seconds")
    if cpu is not None and (not _number(cpu) or math.isnan(cpu)):
        return f"'cpu_seconds' is {cpu!r}, not a number or null"
    x = result.get("x")
    if x is not None and (not isinstance(x, list) or not all(_number(v) and math.isfinite(v) for v in x)):
        return "'x' is not a list of finite numbers or null"
    return None


def _parse(raw: bytes) -> Any:
    """JSON from bytes, strictly UTF-8 (``ValueError`` saying what is wrong otherwise)."""
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ValueError(f"not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})") from None


def _warn(path: os.PathLike | str, problem: str, then: str) -> None:
    warnings.warn(f"{path}: {problem}; {then}", CacheWarning, stacklevel=3)


def read_jsonl(path: str | os.PathLike) -> list[dict[str, Any]]:
    """The JSON objects of an append-only log, one a line; a missing file is an empty log.

    A line that is not a JSON object (a partial line left by an interrupted
    write, say) is skipped with a :class:`CacheWarning` naming the file and line.
    """
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        return []
    except OSError as exc:
        _warn(path, f"cannot be read ({exc.strerror or exc})", "its records are left out")
        return []
    records = []
    for number, line in enumerate(raw.split(b"\n"), start=1):
        if not line.strip():
            continue
        try:
            record = _parse(line)
        except ValueError as exc:
            _warn(path, f"line {number} is {exc}", "it is skipped")
            continue
        if not isinstance(record, dict):
            _warn(path, f"line {number} is a JSON {type(record).__name__}, not an object", "it is skipped")
            continue
        records.append(record)
    return records


def append_jsonl(path: str | os.PathLike, record: Mapping[str, Any]) -> None:
    """Append ``record`` as one line to the log at ``path`` (synced; after a partial last line,
    on a line of its own)."""
    line = json.dumps(dict(record)) + "\n"
    os.makedirs(os.path.dirname(os.fspath(path)) or ".", exist_ok=True)
    with open(path, "ab+") as fh:
        if fh.tell() > 0:
            fh.seek(-1, os.SEEK_END)
            if fh.read(1) != b"\n":
                line = "\n" + line
        fh.write(line.encode())
        fh.flush()
        os.fsync(fh.fileno())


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
        """The stored result of ``cell``, or ``None`` if it has not finished.

        A file that cannot be used gives ``None`` and a :class:`CacheWarning`
        naming it (see the module docstring), so the cell is computed again.
        """
        path = self.path(cell)
        try:
            raw = path.read_bytes()
        except FileNotFoundError:
            return None
        except OSError as exc:
            _warn(path, f"cannot be read ({exc.strerror or exc})", "the cell is computed again")
            return None
        try:
            stored = _parse(raw)
        except ValueError as exc:
            _warn(path, f"is {exc}", "the cell is computed again")
            return None
        if not isinstance(stored, dict):
            _warn(path, f"holds a JSON {type(stored).__name__}, not an object", "the cell is computed again")
            return None
        if stored.get("format") != CACHE_FORMAT:
            return None  # written by another version of the harness: ignored, as documented
        if stored.get("cell") != cell.as_dict():
            _warn(path, "holds another cell than its name says", "the cell is computed again")
            return None
        if "result" not in stored:
            _warn(path, "has no 'result'", "the cell is computed again")
            return None
        problem = check_result(stored["result"])
        if problem is not None:
            _warn(path, problem, "the cell is computed again")
            return None
        return stored["result"]

    def put(self, cell: Cell, result: Mapping[str, Any]) -> None:
        """Store ``cell``'s result (atomically); ``ValueError`` if it is not a valid record."""
        problem = check_result(dict(result))
        if problem is not None:
            raise ValueError(f"the result of {cell} cannot be stored: {problem}")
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
