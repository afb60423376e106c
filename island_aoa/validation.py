"""Argument checks shared by the whole package: one rule for each kind of mistake.

A value of the wrong *type* (a string or None where a number goes, a bool
where an integer goes, a float where an integer goes) raises ``TypeError``;
a value of the right type that is not allowed (negative, NaN, infinite, too
large, not one of the choices) raises ``ValueError``.  Every message names the
argument, shows what it got and says what is allowed.

>>> check_int("pop_size", 40, minimum=2)
40
>>> check_real("robot_radius", "x", minimum=0.0)
Traceback (most recent call last):
...
TypeError: robot_radius must be a finite real number >= 0; got 'x' (str)
>>> check_real("target_ratio", float("nan"), minimum=1.0)
Traceback (most recent call last):
...
ValueError: target_ratio must be a finite real number >= 1; got nan
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Collection
from typing import Any

__all__ = ["MAX_COUNT", "check_bool", "check_choice", "check_int", "check_real", "describe"]

#: counters (evaluations, iterations) must fit numpy's int64
MAX_COUNT = 2**63 - 1


def describe(value: Any) -> str:
    """``value`` as a message shows it: its repr (cut to 80 characters) and its type."""
    text = repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} ({type(value).__name__})"


def _bounds_text(minimum: float | None, maximum: float | None, *, positive: bool = False) -> str:
    parts = []
    if positive:
        parts.append("> 0")
    elif minimum is not None:
        parts.append(f">= {minimum:g}" if isinstance(minimum, float) else f">= {minimum}")
    if maximum is not None:
        parts.append(f"<= {maximum:g}" if isinstance(maximum, float) else f"<= {maximum}")
    return " and ".join(parts)


def check_int(
    name: str,
    value: Any,
    *,
    minimum: int | None = None,
    maximum: int | None = None,
    why: str = "",
    integral_float: bool = False,
) -> int:
    """``value`` as an ``int`` within ``[minimum, maximum]``.

    A bool is refused (``True`` is not a count).  With ``integral_float`` a
    float with an integral value (``1e3``) is taken too, as scipy takes it
    for ``maxiter`` and ``maxfev``.  ``why`` is appended to the bound in the
    message when ``maximum`` is exceeded.

    >>> check_int("maxfev", 1e3, minimum=1, integral_float=True)
    1000
    >>> check_int("islands", 2.5, minimum=1)
    Traceback (most recent call last):
    ...
    TypeError: islands must be an integer >= 1; got 2.5 (float)
    """
    allowed = _bounds_text(minimum, maximum)
    need = f"an integer {allowed}".rstrip()
    if isinstance(value, bool):
        raise TypeError(f"{name} must be {need}; got {describe(value)}")
    if isinstance(value, numbers.Integral):
        number = int(value)
    elif integral_float and isinstance(value, numbers.Real) and math.isfinite(float(value)):
        if not float(value).is_integer():
            raise ValueError(f"{name} must be {need}; got {value!r}, which is not a whole number")
        number = int(float(value))
    else:
        raise TypeError(f"{name} must be {need}; got {describe(value)}")
    if minimum is not None and number < minimum:
        raise ValueError(f"{name} must be {need}; got {value!r}")
    if maximum is not None and number > maximum:
        raise ValueError(f"{name} must be an integer <= {maximum}{why}; got {value!r}")
    return number


def check_real(
    name: str,
    value: Any,
    *,
    minimum: float | None = None,
    maximum: float | None = None,
    positive: bool = False,
    finite: bool = True,
) -> float:
    """``value`` as a ``float``: a real number (not a bool), not NaN, within the bounds.

    ``finite`` refuses ±inf as well; ``positive`` asks for ``> 0``.

    >>> check_real("maxtime", 2, positive=True)
    2.0
    >>> check_real("margin", -1.0, minimum=0.0)
    Traceback (most recent call last):
    ...
    ValueError: margin must be a finite real number >= 0; got -1.0
    """
    allowed = _bounds_text(minimum, maximum, positive=positive)
    need = " ".join(p for p in ("a finite" if finite else "a", "real number", allowed) if p)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be {need}; got {describe(value)}")
    number = float(value)
    if math.isnan(number) or (finite and math.isinf(number)):
        raise ValueError(f"{name} must be {need}; got {value!r}")
    if (positive and not number > 0) or (minimum is not None and number < minimum):
        raise ValueError(f"{name} must be {need}; got {value!r}")
    if maximum is not None and number > maximum:
        raise ValueError(f"{name} must be {need}; got {value!r}")
    return number


def check_bool(name: str, value: Any) -> bool:
    """``value`` when it is ``True`` or ``False`` (numpy's bool too); TypeError otherwise.

    >>> check_bool("refine", 1)
    Traceback (most recent call last):
    ...
    TypeError: refine must be True or False; got 1 (int)
    """
    if isinstance(value, bool):
        return value
    if type(value).__name__ == "bool_" and type(value).__module__ == "numpy":
        return bool(value)
    raise TypeError(f"{name} must be True or False; got {describe(value)}")


def check_choice(name: str, value: Any, choices: Collection[Any]) -> Any:
    """``value`` when it is one of ``choices``; TypeError for a wrong type, ValueError otherwise.

    >>> check_choice("seeding", "random", ("homotopy", "random"))
    'random'
    >>> check_choice("seeding", "grid", ("homotopy", "random"))
    Traceback (most recent call last):
    ...
    ValueError: seeding must be one of 'homotopy', 'random'; got 'grid'
    """
    shown = ", ".join(repr(c) for c in choices)
    kinds = {type(c) for c in choices}
    if not any(isinstance(value, k) for k in kinds):
        raise TypeError(f"{name} must be one of {shown}; got {describe(value)}")
    if value not in choices:
        raise ValueError(f"{name} must be one of {shown}; got {value!r}")
    return value
