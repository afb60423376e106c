"""A fingerprint of an objective: what a checkpoint is matched to, beyond the function's name.

Two lambdas share the name ``<lambda>``; a checkpoint written for one must not
be resumed with the other.  :func:`fingerprint` hashes what a function *is*:
its bytecode, constants and names (nested functions and comprehensions
included), its defaults, the values its closure holds, the parts of a
``functools.partial``, the state of a callable object (or what its
``__fingerprint__()`` returns: a :class:`~island_aoa.Problem` gives its
function, bounds and flags, not its generator's state), and the extra
``args``, down to numbers, strings and arrays (by their bytes).  Mutable containers (lists, dicts, sets) count by their type only: a call
counter or a cache held in a closure changes while the objective runs and
is not what the objective is.  Globals the function reads are not part of
it (a module-level constant changed between two runs goes unnoticed), nor
is code it calls.

Where a part cannot be hashed (an open file, a socket, a C extension object
without state), :func:`fingerprint` returns None and says why; the caller then
matches by name only, and the user can pass ``checkpoint_key=`` to name the
objective explicitly.
"""

from __future__ import annotations

import functools
import hashlib
import types
from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["Unfingerprintable", "fingerprint"]

#: how deep the walk goes through nested values before it gives up
_MAX_DEPTH = 12


class Unfingerprintable(Exception):
    """Raised inside the walk when a part of the objective cannot be hashed (the reason is the message)."""


def fingerprint(fun: Any, args: tuple = ()) -> tuple[str | None, str]:
    """``(hex digest, "")`` of ``fun`` with ``args``, or ``(None, reason)`` when a part cannot be hashed.

    Examples
    --------
    >>> a, _ = fingerprint(lambda x: sum(x**2))
    >>> b, _ = fingerprint(lambda x: -sum(x**2))
    >>> a == fingerprint(lambda x: sum(x**2))[0], a == b
    (True, False)
    >>> import threading
    >>> fingerprint(lambda x, lock=threading.Lock(): 0.0)[0] is None
    True
    """
    digest = hashlib.sha256()
    try:
        _feed(digest, ("objective", fun, "args", args), _MAX_DEPTH, {})
    except Unfingerprintable as exc:
        return None, str(exc)
    return digest.hexdigest(), ""


def _feed(digest: Any, value: Any, depth: int, seen: dict[int, Any]) -> None:
    """Feed a canonical encoding of ``value`` into ``digest``."""
    if depth < 0:
        raise Unfingerprintable("it nests deeper than the fingerprint follows")
    kind = type(value)
    digest.update(f"<{kind.__module__}.{kind.__qualname__}>".encode())
    if value is None or isinstance(value, bool | int | float | complex | str | bytes):
        digest.update(repr(value).encode())
        return
    if isinstance(value, np.generic):
        digest.update(value.dtype.str.encode() + repr(value.item()).encode())
        return
    if isinstance(value, np.random.Generator | np.random.BitGenerator):
        generator = value.bit_generator if isinstance(value, np.random.Generator) else value
        _feed(digest, _frozen(generator.state), depth - 1, seen)
        return
    if isinstance(value, np.random.SeedSequence):
        _feed(
            digest,
            (value.entropy, value.spawn_key, value.pool_size, value.n_children_spawned),
            depth - 1,
            seen,
        )
        return
    if isinstance(value, np.ndarray):
        if value.dtype.hasobject:
            _feed(digest, value.tolist(), depth - 1, seen)
            return
        digest.update(f"{value.dtype.str}{value.shape}".encode())
        digest.update(np.ascontiguousarray(value).tobytes())
        return
    if id(value) in seen:  # a cycle, or a part met before: its place is enough
        digest.update(b"<seen>")
        return
    seen[id(value)] = value  # held, so that no later temporary can take its id
    _feed_container(digest, value, depth, seen)


def _feed_container(digest: Any, value: Any, depth: int, seen: dict[int, Any]) -> None:
    if isinstance(value, tuple | frozenset):
        items = sorted(value, key=repr) if isinstance(value, frozenset) else value
        for item in items:
            _feed(digest, item, depth - 1, seen)
        return
    if isinstance(value, list | dict | set | bytearray):
        # mutable state (a call counter, a cache, a log) changes while the objective runs: only its
        # type is part of what the objective is
        return
    if isinstance(value, types.MappingProxyType):
        for key in sorted(value, key=repr):
            _feed(digest, key, depth - 1, seen)
            _feed(digest, value[key], depth - 1, seen)
        return
    if isinstance(value, types.CodeType):
        _feed_code(digest, value, depth, seen)
        return
    if isinstance(value, types.FunctionType):
        _feed_function(digest, value, depth, seen)
        return
    _feed_callable(digest, value, depth, seen)


def _feed_code(digest: Any, code: types.CodeType, depth: int, seen: dict[int, Any]) -> None:
    digest.update(code.co_code)
    _feed(digest, (code.co_names, code.co_varnames, code.co_freevars), depth - 1, seen)
    _feed(digest, code.co_consts, depth - 1, seen)  # nested code objects among them


def _feed_function(digest: Any, fun: types.FunctionType, depth: int, seen: dict[int, Any]) -> None:
    digest.update(fun.__qualname__.encode())
    _feed_code(digest, fun.__code__, depth, seen)
    _feed(digest, (fun.__defaults__, fun.__kwdefaults__), depth - 1, seen)
    for cell in fun.__closure__ or ():
        try:
            contents = cell.cell_contents
        except ValueError:  # an empty cell
            contents = "<empty cell>"
        _feed(digest, contents, depth - 1, seen)


def _feed_callable(digest: Any, value: Any, depth: int, seen: dict[int, Any]) -> None:
    hook = getattr(value, "__fingerprint__", None)
    if callable(hook):  # an object that says what identifies it (a Problem, the package's adapters)
        _feed(digest, hook(), depth - 1, seen)
        return
    if isinstance(value, functools.partial):
        _feed(digest, (value.func, value.args, value.keywords), depth - 1, seen)
        return
    if isinstance(value, types.MethodType):
        _feed(digest, (value.__func__, value.__self__), depth - 1, seen)
        return
    if isinstance(value, types.BuiltinFunctionType | types.ModuleType | type) or _is_ufunc(value):
        name = getattr(value, "__qualname__", getattr(value, "__name__", None))
        if name is None:
            raise Unfingerprintable(f"{value!r} has no name to identify it by")
        digest.update(f"{getattr(value, '__module__', '')}.{name}".encode())
        return
    state = _state(value)
    if state is None:
        raise Unfingerprintable(f"a {type(value).__qualname__} holds no state the fingerprint can read")
    call: Callable[..., Any] | None = getattr(type(value), "__call__", None)  # noqa: B004 (its code)
    if isinstance(call, types.FunctionType):
        _feed_function(digest, call, depth - 1, seen)
    _feed(digest, _frozen(state), depth - 1, seen)


def _frozen(value: Any) -> Any:
    """A dict (nested ones too) as a sorted tuple of its items: a value that identifies, not state."""
    if isinstance(value, dict):
        return tuple((key, _frozen(value[key])) for key in sorted(value, key=repr))
    return value


def _is_ufunc(value: Any) -> bool:
    return isinstance(value, np.ufunc)


def _state(value: Any) -> Any:
    """What identifies an object: its ``__dict__`` and slots, or None if it has neither."""
    state: dict[str, Any] = {}
    if hasattr(value, "__dict__"):
        state.update(vars(value))
    for cls in type(value).__mro__:
        for slot in getattr(cls, "__slots__", ()):
            if hasattr(value, slot):
                state[slot] = getattr(value, slot)
    if not state and not hasattr(value, "__dict__"):
        return None
    return state
