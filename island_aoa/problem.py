"""A minimisation problem: box bounds plus a vectorised ``evaluate(X) -> f``.

Every optimiser in the package talks to a :class:`Problem`; a plain scalar
function of a 1-D array is adapted once, at the edge, by :func:`as_problem`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "LAYOUTS",
    "Problem",
    "ScalarObjective",
    "VectorObjective",
    "as_problem",
    "check_bounds",
    "check_lower_upper",
    "objective_name",
    "real_values",
    "scalar_value",
]


def check_bounds(bounds: Any, name: str = "bounds") -> tuple[np.ndarray, np.ndarray]:
    """Validate scipy-style box bounds and return them as ``(lower, upper)``.

    Accepts a sequence of ``(low, high)`` pairs, one per dimension (scipy's
    convention), or a ``scipy.optimize.Bounds`` object.
    """
    if hasattr(bounds, "lb") and hasattr(bounds, "ub"):  # scipy.optimize.Bounds
        return check_lower_upper(bounds.lb, bounds.ub, name)
    try:
        arr = np.asarray(bounds, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{name} must be a sequence of (low, high) pairs of numbers, one per dimension; got {bounds!r}"
        ) from exc
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] == 0:
        raise ValueError(
            f"{name} must have shape (d, 2): one (low, high) pair per dimension; got shape {arr.shape}"
        )
    return check_lower_upper(arr[:, 0], arr[:, 1], name)


def check_lower_upper(lower: Any, upper: Any, name: str = "bounds") -> tuple[np.ndarray, np.ndarray]:
    """Validate a ``(lower, upper)`` pair of 1-D arrays and return read-only copies.

    ``lower[j] == upper[j]`` holds coordinate ``j`` at that value (scipy's way
    to fix a parameter); every strategy keeps its points within the bounds,
    so it is never moved.  A width ``upper - lower`` or a sum ``upper + lower``
    that overflows a float is refused: the strategies compute both.
    """
    lower = np.array(lower, dtype=float, ndmin=1)
    upper = np.array(upper, dtype=float, ndmin=1)
    if lower.shape != upper.shape or lower.ndim != 1 or lower.size == 0:
        raise ValueError(
            f"{name}: lower and upper must be 1-D arrays of the same, non-zero length; "
            f"got shapes {lower.shape} and {upper.shape}"
        )
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        raise ValueError(f"{name} must be finite; got lower={lower}, upper={upper}")
    bad = np.flatnonzero(lower > upper)
    if bad.size:
        j = int(bad[0])
        raise ValueError(
            f"{name}: every lower bound must be <= its upper bound (equal holds that coordinate fixed); "
            f"dimension {j} has lower={float(lower[j])!r} > upper={float(upper[j])!r}"
        )
    with np.errstate(over="ignore"):
        unbounded = ~(np.isfinite(upper - lower) & np.isfinite(upper + lower))
    if unbounded.any():
        j = int(np.flatnonzero(unbounded)[0])
        raise ValueError(
            f"{name}: dimension {j} spans [{float(lower[j])!r}, {float(upper[j])!r}], whose width or midpoint "
            f"is beyond a 64-bit float (about 1.8e308); use bounds whose width and sum are finite"
        )
    lower.setflags(write=False)
    upper.setflags(write=False)
    return lower, upper


@dataclass(frozen=True, eq=False)
class Problem:
    """A box-bounded minimisation problem with a vectorised objective.

    Parameters
    ----------
    function : callable
        ``function(X)`` on an ``(n, d)`` array returns the ``(n,)`` objective
        values; if ``noisy`` it is called as ``function(X, rng)`` with a
        ``numpy.random.Generator``.
    bounds : tuple of arrays
        ``(lower, upper)``, each of length ``d``.
    name : str
        Short name used in messages and tables.
    f_min : float, optional
        The known global minimum, where it is known.
    x_min : ndarray, optional
        A known global minimiser, where it is known.
    noisy : bool
        The objective draws random numbers; they come from the generator passed
        to :meth:`evaluate`, or from the problem's own default generator.
    rowwise : bool
        Each row's value depends on that row alone, bit for bit, whatever the
        other rows and however many there are (a reduction along the last axis
        of a C-ordered array has this property; every built-in benchmark but the
        noisy F7 declares it).  The islands' blocks are then evaluated in one
        call instead of one call per island, with the same values.  False by
        default; a noisy problem cannot be rowwise, since each island's noise
        comes from that island's own generator.

    Examples
    --------
    >>> import numpy as np
    >>> p = Problem(lambda X: (X ** 2).sum(axis=1), bounds=([-1, -1], [1, 1]))
    >>> p.evaluate(np.array([[0.5, 0.5], [0.0, 1.0]]))
    array([0.5, 1. ])
    """

    function: Callable[..., np.ndarray]
    bounds: tuple[np.ndarray, np.ndarray]
    name: str = "problem"
    f_min: float | None = None
    x_min: np.ndarray | None = None
    noisy: bool = False
    default_seed: int = 0
    rowwise: bool = False
    _default_rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.rowwise, bool):
            raise TypeError(f"rowwise must be True or False; got {self.rowwise!r}")
        if self.rowwise and self.noisy:
            raise ValueError(
                "rowwise=True needs a noise-free objective: a noisy problem draws its noise from each "
                "island's own generator, so its islands are evaluated one by one (use rowwise=False)"
            )
        object.__setattr__(self, "bounds", check_lower_upper(*self.bounds))
        if self.x_min is not None:
            x_min = np.asarray(self.x_min, dtype=float)
            x_min.setflags(write=False)
            object.__setattr__(self, "x_min", x_min)
        object.__setattr__(self, "_default_rng", np.random.default_rng(self.default_seed))

    def __fingerprint__(self) -> tuple:
        """What identifies the problem for a checkpoint (:mod:`island_aoa.fingerprint`): not its generator's state."""
        flags = (self.name, self.f_min, self.x_min, self.noisy, self.default_seed, self.rowwise)
        return (self.function, self.bounds, flags)

    @property
    def dim(self) -> int:
        """Number of decision variables."""
        return int(self.bounds[0].size)

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds, shape ``(d,)``."""
        return self.bounds[0]

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds, shape ``(d,)``."""
        return self.bounds[1]

    def evaluate(self, X: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """Objective values of the rows of ``X`` (shape ``(n, d)``), shape ``(n,)``.

        ``rng`` feeds a noisy objective; it is ignored otherwise.  Without it a
        noisy problem draws from its own generator, never the global one.
        """
        X = np.asarray(X, dtype=float)
        if self.noisy:
            value = self.function(X, self._default_rng if rng is None else rng)
        else:
            value = self.function(X)
        if isinstance(value, np.ndarray) and value.dtype.kind in "fiub":
            return value
        return real_values(value, f"the objective {self.name!r}")


#: the layouts of a vectorised objective: scipy's ``(d, S)`` (one point per
#: column, ``vectorized=True``) and ``(n, d)`` (one point per row, ``vectorized="rows"``)
LAYOUTS = {True: "columns", "columns": "columns", "rows": "rows"}


def real_values(value: Any, what: str) -> np.ndarray:
    """``value`` as a float array of shape ``(n,)``, or a TypeError naming ``what``.

    Only real numbers pass: None, strings, complex numbers and other objects
    are refused (numpy would turn None into NaN and drop an imaginary part).
    """
    out = np.asarray(value) if not isinstance(value, str | bytes) else None
    if out is None or out.dtype.kind not in "fiub":
        if isinstance(value, np.ndarray) and value.dtype != object:
            shown = f"an array of dtype {value.dtype}"
        elif out is None or out.ndim == 0:
            if out is not None and isinstance(value, numbers.Integral):
                raise OverflowError(
                    f"{what} returned {_shown_int(value)}, beyond the range of a 64-bit float"
                )
            shown = f"{value!r} (type {type(value).__name__})"
        else:
            wrong = [v for v in out.ravel() if not _is_real(v)][:1]
            if not wrong and out.size:  # real numbers only, yet no float array: an integer too large
                huge = max(out.ravel(), key=lambda v: abs(int(v)) if isinstance(v, numbers.Integral) else 0)
                raise OverflowError(f"{what} returned {_shown_int(huge)}, beyond the range of a 64-bit float")
            bad = wrong[0] if wrong else None
            shown = f"an array of dtype {out.dtype} holding {bad!r} (type {type(bad).__name__})"
        raise TypeError(f"{what} must return real numbers; it returned {shown}")
    return out.astype(float, copy=False)


#: the types almost every objective returns: one ``type(v) in`` test takes them
_PLAIN_NUMBERS = frozenset({float, int, np.float64})
#: those of them that need no conversion to be stored as a float
_PLAIN_FLOATS = frozenset({float, np.float64})


def _is_real(v: Any) -> bool:
    if type(v) in _PLAIN_NUMBERS:
        return True
    return isinstance(v, numbers.Real | np.floating | np.integer) and not isinstance(v, np.complexfloating)


class ScalarObjective:
    """A scalar function of a 1-D array, evaluated row by row (picklable).

    ``fun(x, *args)`` is called on each row of ``X`` (a view, no copy) and
    its value checked at once to be one real number (:func:`scalar_value`),
    the common ``float`` / ``numpy.float64`` answers by a single type test,
    so a bad value stops the run at the call that returned it.
    """

    def __init__(self, fun: Callable[..., Any], args: tuple = (), name: str = "fun") -> None:
        self.fun = fun
        self.args = args
        self.name = name

    def __fingerprint__(self) -> tuple:
        """What identifies the objective for a checkpoint: the function and its extra arguments."""
        return (self.fun, self.args)

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """The values of the rows of ``X`` ``(n, d)``, shape ``(n,)``.

        An exception from ``fun`` (or from the check of its value) carries
        the index of the row it was raised at as ``exc.point``, where the
        exception takes attributes.
        """
        fun, args, name, plain = self.fun, self.args, self.name, _PLAIN_FLOATS
        values: list[Any] = []
        append = values.append
        try:
            if args:
                for x in X:
                    value = fun(x, *args)
                    append(value if type(value) in plain else scalar_value(value, name))
            else:  # the usual case, without the unpacking of an empty tuple at every call
                for x in X:
                    value = fun(x)
                    append(value if type(value) in plain else scalar_value(value, name))
        except Exception as exc:
            if not hasattr(exc, "point"):  # an attribute the exception has of its own stays
                with contextlib.suppress(AttributeError):  # some built-in exceptions take no attributes
                    setattr(exc, "point", len(values))  # noqa: B010
            raise
        return np.array(values, dtype=float)

    def checked(self, values: Sequence[Any]) -> np.ndarray:
        """``values`` (one answer of ``fun`` per point, computed elsewhere) as floats.

        The first bad one raises (TypeError, or OverflowError for an integer
        beyond a float's range), naming the objective and carrying the
        point's index as ``exc.point``.
        """
        name, plain = self.name, _PLAIN_FLOATS
        out = []
        for k, value in enumerate(values):
            if type(value) not in plain:
                try:
                    value = scalar_value(value, name)
                except (TypeError, OverflowError) as exc:
                    setattr(exc, "point", k)  # noqa: B010 (which point, for the caller's message)
                    raise
            out.append(value)
        return np.array(out, dtype=float)


def scalar_value(value: Any, name: str) -> float:
    """``value`` as one real number, or a TypeError (OverflowError past a float's range) naming ``name``."""
    if _is_real(value):
        try:
            return float(value)
        except OverflowError:
            raise OverflowError(
                f"fun ({name}) returned {_shown_int(value)}, which is beyond the range of a 64-bit float "
                f"(about 1.8e308); return a float (it may be inf) instead"
            ) from None
    arr = None if isinstance(value, str | bytes) else np.asarray(value)
    if arr is not None and arr.size == 1 and arr.dtype.kind in "fiub":
        return float(arr.reshape(()))
    raise TypeError(
        f"fun ({name}) must return a real number for a 1-D array; it returned "
        f"{value!r} (type {type(value).__name__})"
    )


def _shown_int(value: Any) -> str:
    """A huge integer as a message shows it: its magnitude, not thousands of digits."""
    try:
        digits = len(str(abs(int(value))))
    except (TypeError, ValueError):  # str() of an int over the interpreter's digit limit
        return f"an integer ({type(value).__name__}) too large to print"
    return f"an integer of {digits} digits ({type(value).__name__})"


class VectorObjective:
    """Call a vectorised function in its layout and check it returns ``(n,)`` real values.

    With a square block (as many points as dimensions) the shape of the answer
    cannot tell the two layouts apart, so the first square call is followed by
    a one-point call whose answer must have shape ``(1,)``: a function written
    for the other layout fails there instead of optimising something else.
    """

    def __init__(self, fun: Callable[..., Any], args: tuple = (), layout: str = "rows", name: str = "fun"):
        self.fun = fun
        self.args = args
        self.layout = layout
        self.name = name
        self.probed = False

    def __fingerprint__(self) -> tuple:
        """What identifies the objective for a checkpoint: the function, its arguments and layout."""
        return (self.fun, self.args, self.layout)

    def _describe(self) -> str:
        if self.layout == "columns":
            return "vectorized=True: scipy's layout, X of shape (d, S), one point per column"
        return "vectorized='rows': X of shape (n, d), one point per row"

    def _call(self, X: np.ndarray) -> np.ndarray:
        n = X.shape[0]
        shape = (X.shape[1], n) if self.layout == "columns" else X.shape
        value = self.fun(X.T if self.layout == "columns" else X, *self.args)
        out = real_values(value, f"fun ({self.name}, {self._describe()})")
        if out.shape != (n,):
            other = (
                "vectorized='rows'" if self.layout == "columns" else "vectorized=True (one point per column)"
            )
            raise ValueError(
                f"fun ({self.name}) must return shape ({n},) for an input of shape {shape} "
                f"({self._describe()}); it returned shape {out.shape}. A function written for the "
                f"other layout needs {other}"
            )
        return out

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """The values of the rows of ``X`` ``(n, d)``, shape ``(n,)``, checked."""
        out = self._call(X)
        if not self.probed and X.shape[0] == X.shape[1] > 1:
            self._call(X[:1])  # the layout check a square block cannot give (see the class docstring)
        self.probed = self.probed or X.shape[0] == X.shape[1]
        return out


def objective_name(fun: Any) -> str:
    """The name a function given to ``minimize`` goes by: its ``__name__``, else its type's.

    Examples
    --------
    >>> import functools
    >>> objective_name(sum), objective_name(functools.partial(sum))
    ('sum', 'partial')
    """
    return str(getattr(fun, "__name__", type(fun).__name__))


def as_problem(fun: Any, bounds: Any = None, *, vectorized: bool | str = False, args: tuple = ()) -> Problem:
    """Adapt what a user passes to ``minimize`` into a :class:`Problem`.

    ``fun`` may be a :class:`Problem` (its bounds are the default), a scalar
    function ``f(x, *args)`` of a 1-D array, with ``vectorized=True`` a
    function of a ``(d, S)`` array (scipy's layout: one point per column), or
    with ``vectorized="rows"`` a function of an ``(n, d)`` array (one point
    per row, as :meth:`Problem.evaluate`); either returns one value per point.
    """
    if vectorized is not False and (not isinstance(vectorized, bool | str) or vectorized not in LAYOUTS):
        raise ValueError(
            f"vectorized must be False (fun takes one point), True (scipy's layout: X of shape (d, S), "
            f"one point per column) or 'rows' (X of shape (n, d), one point per row); got {vectorized!r}"
        )
    if isinstance(fun, Problem):
        if bounds is None:
            return fun
        lower, upper = check_bounds(bounds)
        if lower.size != fun.dim:
            raise ValueError(f"bounds has {lower.size} dimensions but the problem {fun.name!r} has {fun.dim}")
        return dataclasses.replace(fun, bounds=(lower, upper))
    if not callable(fun):
        raise TypeError(f"fun must be callable or a Problem; got {type(fun).__name__}")
    if bounds is None:
        raise ValueError("bounds is required when fun is a function (it is optional only for a Problem)")
    name = objective_name(fun)
    adapter: Callable[..., np.ndarray] = (
        VectorObjective(fun, args, LAYOUTS[vectorized], name)
        if vectorized
        else ScalarObjective(fun, args, name)
    )
    return Problem(adapter, check_bounds(bounds), name=name)
