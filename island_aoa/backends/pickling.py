"""Pickling a run for other processes, the same way for every backend.

:func:`dumps_run` pickles the problem and the strategy with dill
(``recurse=True``: lambdas, closures and functions of ``__main__`` travel by
value, with only the globals they use) in the calling process, before any
process or task is started, and raises :class:`ObjectiveNotPicklable` naming
the innermost part that does not pickle.  :func:`exception_classes` lists the
exception classes a run refers to, so that an exception raised remotely can be
re-raised here as the caller's own class.
"""

from __future__ import annotations

import functools
import types
from typing import Any

import dill

__all__ = ["ObjectiveNotPicklable", "dumps_run", "exception_classes", "loads_run"]

#: how many items of a container the searches below look at, and how deep
_MAX_PARTS = 100
_MAX_DEPTH = 8


class ObjectiveNotPicklable(TypeError):
    """The objective (or the strategy) cannot be pickled to send it to other processes.

    ``part`` names the innermost unpicklable part (``"fun (<lambda>) (closure
    variable 'sock')"``) and ``part_type`` its type.
    """

    def __init__(self, message: str, part: str = "", part_type: str = "") -> None:
        super().__init__(message)
        self.part, self.part_type = part, part_type


def _parts(obj: Any) -> list[tuple[str, Any]]:
    """(label, part) pairs of what pickling ``obj`` by value pickles."""
    if isinstance(obj, types.MethodType):
        return [(".__self__", obj.__self__), (".__func__", obj.__func__)]
    if isinstance(obj, functools.partial):
        return [(".func", obj.func), (".args", obj.args), (".keywords", obj.keywords)]
    if isinstance(obj, types.FunctionType):
        parts: list[tuple[str, Any]] = []
        for name, cell in zip(obj.__code__.co_freevars, obj.__closure__ or (), strict=True):
            try:
                parts.append((f" (closure variable {name!r})", cell.cell_contents))
            except ValueError:  # an empty cell
                pass
        try:
            used = dill.detect.globalvars(obj, recurse=False)
        except Exception:
            used = {}
        parts += [(f" (global {name!r})", value) for name, value in used.items()]
        return parts + [(f" (default {i})", v) for i, v in enumerate(obj.__defaults__ or ())]
    if isinstance(obj, (tuple, list)):
        return [(f"[{i}]", v) for i, v in zip(range(_MAX_PARTS), obj, strict=False)]
    if isinstance(obj, dict):
        return [(f"[{k!r}]", v) for k, v in list(obj.items())[:_MAX_PARTS]]
    state = getattr(obj, "__dict__", None)
    if isinstance(state, dict) and not isinstance(obj, (type, types.ModuleType)):
        return [(f".{k}", v) for k, v in state.items()]
    return []


def _unpicklable(obj: Any, label: str, depth: int = _MAX_DEPTH) -> tuple[str, Any, Exception] | None:
    """The innermost part of ``obj`` that dill cannot pickle, as (label, part, error)."""
    try:
        dill.dumps(obj, recurse=True)
        return None
    except Exception as exc:
        error = exc
    for sub, part in _parts(obj) if depth else ():
        found = None if part is obj else _unpicklable(part, label + sub, depth - 1)
        if found is not None:
            return found
    return label, obj, error


def dumps_run(problem: Any, strategy: Any, where: str = "other processes") -> bytes:
    """``(problem, strategy)`` as the bytes sent to ``where``; :class:`ObjectiveNotPicklable` if they do not pickle.

    >>> import numpy as np
    >>> from island_aoa import AOA, Problem
    >>> problem = Problem(lambda X: (X**2).sum(axis=1), (np.zeros(2), np.ones(2)))
    >>> type(loads_run(dumps_run(problem, AOA()))[1]).__name__
    'AOA'
    """
    try:
        return dill.dumps((problem, strategy), recurse=True)
    except Exception as exc:
        found = _unpicklable(problem, "problem") or _unpicklable(strategy, "strategy")
        label, part, error = found or ("the problem and strategy", (problem, strategy), exc)
        function = getattr(problem, "function", None)
        fun_name = getattr(getattr(function, "fun", function), "__qualname__", "the objective")
        label = label.replace("problem.function.fun", f"fun ({fun_name})")
        t = type(part)
        part_type = t.__qualname__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__qualname__}"
        raise ObjectiveNotPicklable(
            f"cannot send the run to {where}: {label} is a {part_type}, which cannot be pickled "
            f"({type(error).__name__}: {error}). An objective run elsewhere must be picklable with dill; "
            f"create such a resource inside the objective, or use workers=1 to run in this process.",
            part=label,
            part_type=part_type,
        ) from exc


def loads_run(payload: bytes) -> tuple[Any, Any]:
    """The ``(problem, strategy)`` of :func:`dumps_run`."""
    return dill.loads(payload)


def exception_classes(obj: Any, depth: int = 6, seen: set[int] | None = None) -> list[type]:
    """The exception classes ``obj`` refers to (through closures, globals and attributes)."""
    seen = set() if seen is None else seen
    if id(obj) in seen or depth < 0 or isinstance(obj, types.ModuleType):
        return []
    seen.add(id(obj))
    if isinstance(obj, type):
        return [obj] if issubclass(obj, BaseException) else []
    return [cls for _, part in _parts(obj) for cls in exception_classes(part, depth - 1, seen)]
