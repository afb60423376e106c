"""Checkpoint files: a run's whole state as arrays plus a JSON header, never a pickle.

A checkpoint is an ``.npz`` archive (written atomically through
:mod:`island_aoa.atomic`) read back with ``allow_pickle=False``: loading one
cannot execute code.  It holds

- ``header``: UTF-8 JSON with the format name and version, the run's
  settings (to refuse resuming under other ones), the coordinator's state
  (iteration, status, its generator's ``bit_generator.state``) and each
  island generator's ``bit_generator.state``;
- the islands' arrays (``population``, ``fitness``, ``best_ever_x``, ``best_ever_f``,
  ``nfev``, and every array a strategy keeps in ``IslandStack.extra`` as
  ``extra.<name>``) and the run's ``history``.

The objective is not stored: it is bound again when the file is loaded.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from .atomic import write_bytes
from .island import IslandStack

__all__ = ["FORMAT", "VERSION", "CheckpointError", "read_checkpoint", "stack_from_arrays", "write_checkpoint"]

FORMAT = "island_aoa.checkpoint"
#: 2: the settings are RunSettings' saved fields (pop_size, vectorized among them)
VERSION = 2

#: the bit generators a checkpoint may name (a plain dict: no name reaches getattr)
BIT_GENERATORS: dict[str, Any] = {
    "PCG64": np.random.PCG64,
    "PCG64DXSM": np.random.PCG64DXSM,
    "Philox": np.random.Philox,
    "SFC64": np.random.SFC64,
    "MT19937": np.random.MT19937,
}


class CheckpointError(ValueError):
    """A checkpoint file that cannot be read, or that belongs to another run."""


def write_checkpoint(path: str | os.PathLike, header: dict, arrays: dict[str, np.ndarray]) -> Path:
    """Write ``header`` (after the format and version) and ``arrays`` to ``path`` atomically (an ``.npz`` archive)."""
    header = {"format": FORMAT, "version": VERSION, **header}
    payload = {"header": np.frombuffer(json.dumps(header).encode("utf-8"), dtype=np.uint8)}
    for name, value in arrays.items():
        value = np.asarray(value)
        if value.dtype == object:
            raise TypeError(f"checkpoint array {name!r} has dtype object; only numeric arrays are stored")
        payload[name] = value
    buffer = io.BytesIO()
    savez: Any = np.savez
    savez(buffer, **payload)
    return write_bytes(path, buffer.getvalue())


def read_checkpoint(path: str | os.PathLike) -> tuple[dict, dict[str, np.ndarray]]:
    """The ``(header, arrays)`` of the checkpoint at ``path``; CheckpointError naming it if malformed."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except FileNotFoundError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise CheckpointError(
            f"{path} is not a readable island_aoa checkpoint ({type(exc).__name__}: {exc})"
        ) from None
    header_bytes = arrays.pop("header", None)
    if header_bytes is None or header_bytes.dtype != np.uint8 or header_bytes.ndim != 1:
        raise CheckpointError(f"{path} is not an island_aoa checkpoint: it has no header")
    try:
        header = json.loads(header_bytes.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(f"{path}: the checkpoint's header is not valid JSON ({exc})") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise CheckpointError(f"{path} is not an island_aoa checkpoint (no {FORMAT!r} header)")
    if header.get("version") != VERSION:
        raise CheckpointError(
            f"{path} is a checkpoint of format version {header.get('version')!r}; this version reads {VERSION}"
        )
    return header, arrays


def generator_state(rng: np.random.Generator) -> dict:
    """A generator's ``bit_generator.state`` (JSON-compatible: names and integers)."""
    return _plain(rng.bit_generator.state)


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return {"__array__": value.dtype.str, "values": value.tolist()}
    if isinstance(value, np.integer):
        return int(value)
    return value


def _unplain(value: Any) -> Any:
    if isinstance(value, dict):
        if set(value) == {"__array__", "values"}:
            return np.asarray(value["values"], dtype=np.dtype(value["__array__"]))
        return {k: _unplain(v) for k, v in value.items()}
    return value


def generator_from_state(state: Any, path: Path, what: str) -> np.random.Generator:
    """A Generator with ``bit_generator.state = state``; CheckpointError naming ``path`` if invalid."""
    if not isinstance(state, dict) or state.get("bit_generator") not in BIT_GENERATORS:
        raise CheckpointError(f"{path}: {what} has no known bit generator state")
    try:
        bit_generator = BIT_GENERATORS[state["bit_generator"]]()
        bit_generator.state = _unplain(state)
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        raise CheckpointError(f"{path}: {what} is not a valid generator state ({exc})") from None
    return np.random.Generator(bit_generator)


def stack_arrays(stack: IslandStack) -> tuple[dict, dict[str, np.ndarray]]:
    """``(header part, arrays)`` of an island stack."""
    header = {
        "ids": list(stack.ids),
        "iteration": int(stack.iteration),
        "maxiter": int(stack.maxiter),
        "rngs": [generator_state(r) for r in stack.rngs],
        "extra": sorted(stack.extra),
    }
    arrays = {
        "population": stack.population,
        "fitness": stack.fitness,
        "best_ever_x": stack.best_ever_x,
        "best_ever_f": stack.best_ever_f,
        "nfev": np.asarray(stack.nfev, dtype=np.int64),
    }
    for name, value in stack.extra.items():
        arrays[f"extra.{name}"] = np.asarray(value)
    return header, arrays


def stack_from_arrays(
    header: Any, arrays: dict[str, np.ndarray], path: Path, shape: tuple[int, int, int], bounds: tuple
) -> IslandStack:
    """The island stack saved by :func:`stack_arrays`, every part checked against ``shape`` = (I, n, d)."""
    islands, n, d = shape
    if not isinstance(header, dict):
        raise CheckpointError(f"{path}: the checkpoint holds no island state")
    expected = {
        "population": ((islands, n, d), "f"),
        "fitness": ((islands, n), "f"),
        "best_ever_x": ((islands, d), "f"),
        "best_ever_f": ((islands,), "f"),
        "nfev": ((islands,), "i"),
    }
    for name, (want, kind) in expected.items():
        value = arrays.get(name)
        if value is None or value.shape != want or value.dtype.kind != kind:
            got = "missing" if value is None else f"shape {value.shape}, dtype {value.dtype}"
            raise CheckpointError(f"{path}: the array {name!r} should have shape {want}; it is {got}")
    ids, rngs, extra_names = header.get("ids"), header.get("rngs"), header.get("extra")
    if ids != list(range(islands)):
        raise CheckpointError(f"{path}: the islands saved are {ids!r}; expected 0 .. {islands - 1}")
    if not isinstance(rngs, list) or len(rngs) != islands:
        raise CheckpointError(f"{path}: expected {islands} island generator states")
    if not isinstance(extra_names, list) or not all(isinstance(k, str) for k in extra_names):
        raise CheckpointError(f"{path}: the list of strategy arrays ('extra') is malformed")
    extra = {}
    for name in extra_names:
        value = arrays.get(f"extra.{name}")
        if value is None or value.ndim == 0 or value.shape[0] != islands or value.dtype.kind not in "fiub":
            raise CheckpointError(f"{path}: the strategy array {name!r} is missing or malformed")
        extra[name] = value.copy()
    iteration, maxiter = header.get("iteration"), header.get("maxiter")
    if not (isinstance(iteration, int) and isinstance(maxiter, int) and 0 <= iteration <= maxiter):
        raise CheckpointError(f"{path}: the islands' iteration {iteration!r} is malformed")
    return IslandStack(
        ids=tuple(ids),
        population=arrays["population"].astype(float),
        fitness=arrays["fitness"].astype(float),
        best_ever_x=arrays["best_ever_x"].astype(float),
        best_ever_f=arrays["best_ever_f"].astype(float),
        nfev=arrays["nfev"].astype(np.int64),
        rngs=[generator_from_state(s, path, f"island {i}'s generator") for i, s in enumerate(rngs)],
        iteration=iteration,
        maxiter=maxiter,
        lower=bounds[0],
        upper=bounds[1],
        extra=extra,
    )


def state_checksum(header: dict, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 of a checkpoint's header (but its ``checksum``) and arrays: a file changed after writing fails it."""
    digest = hashlib.sha256()
    digest.update(json.dumps({k: v for k, v in header.items() if k != "checksum"}, sort_keys=True).encode())
    for name in sorted(arrays):
        value = np.ascontiguousarray(arrays[name])
        digest.update(f"{name}:{value.dtype.str}:{value.shape}".encode())
        digest.update(value.tobytes())
    return digest.hexdigest()


def check_checksum(header: dict, arrays: dict[str, np.ndarray], path: Path) -> None:
    """CheckpointError naming ``path`` unless its checksum matches what it holds."""
    saved = header.get("checksum")
    if not isinstance(saved, str):
        raise CheckpointError(f"{path}: the checkpoint has no checksum")
    header_part = {k: v for k, v in header.items() if k not in ("format", "version")}
    if state_checksum(header_part, arrays) != saved:
        raise CheckpointError(
            f"{path} was changed after it was written (its checksum does not match what it holds); "
            "it cannot be resumed"
        )


def implausible_state(stack: IslandStack, history: np.ndarray, island_size: int) -> str:
    """Why ``stack`` and ``history`` cannot be a run's state ('' when they can): the invariants every step keeps."""
    lower, upper = stack.lower, stack.upper
    for name, x in (("population", stack.population), ("best_ever_x", stack.best_ever_x)):
        if not np.isfinite(x).all():
            return f"{name} holds a value that is not finite"
        if ((x < lower) | (x > upper)).any():
            return f"{name} holds a point outside the bounds"
    for name, f in (("fitness", stack.fitness), ("best_ever_f", stack.best_ever_f)):
        if np.isnan(f).any():
            return f"{name} holds NaN (NaN is stored as +inf)"
    if (stack.best_ever_f > stack.fitness.min(axis=1)).any():
        return "an island's best ever value is worse than one of its members"
    if (stack.nfev != island_size * (stack.iteration + 1)).any():
        return f"an island's evaluation count is not {island_size} x (iterations + 1)"
    if np.isnan(history).any() or (np.diff(history) > 0).any():
        return "the best-so-far history is not a non-increasing series of numbers"
    if history.size and history[-1] != stack.best_ever_f.min():
        return "the history's last value is not the best value the islands hold"
    for name, value in stack.extra.items():
        if value.dtype.kind == "f" and not np.isfinite(value).all():
            return f"the strategy array {name!r} holds a value that is not finite"
    return ""
