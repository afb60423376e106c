"""A minimisation problem: box bounds plus a vectorised ``evaluate(X) -> f``.

Every optimiser in the package talks to a :class:`Problem`; a plain scalar
function of a 1-D array is adapted once, at the edge, by :func:`as_problem`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["Problem", "as_problem", "check_bounds", "check_lower_upper"]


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
    """Validate a ``(lower, upper)`` pair of 1-D arrays and return read-only copies."""
    lower = np.array(lower, dtype=float, ndmin=1)
    upper = np.array(upper, dtype=float, ndmin=1)
    if lower.shape != upper.shape or lower.ndim != 1 or lower.size == 0:
        raise ValueError(
            f"{name}: lower and upper must be 1-D arrays of the same, non-zero length; "
            f"got shapes {lower.shape} and {upper.shape}"
        )
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        raise ValueError(f"{name} must be finite; got lower={lower}, upper={upper}")
    bad = np.flatnonzero(lower >= upper)
    if bad.size:
        j = int(bad[0])
        raise ValueError(
            f"{name}: every lower bound must be < its upper bound; dimension {j} has "
            f"lower={float(lower[j])!r} >= upper={float(upper[j])!r}"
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
    _default_rng: np.random.Generator = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "bounds", check_lower_upper(*self.bounds))
        if self.x_min is not None:
            x_min = np.asarray(self.x_min, dtype=float)
            x_min.setflags(write=False)
            object.__setattr__(self, "x_min", x_min)
        object.__setattr__(self, "_default_rng", np.random.default_rng(self.default_seed))

    @property
    def dim(self) -> int:
        return int(self.bounds[0].size)

    @property
    def lower(self) -> np.ndarray:
        return self.bounds[0]

    @property
    def upper(self) -> np.ndarray:
        return self.bounds[1]

    def evaluate(self, X: np.ndarray, rng: np.random.Generator | None = None) -> np.ndarray:
        """Objective values of the rows of ``X`` (shape ``(n, d)``), shape ``(n,)``.

        ``rng`` feeds a noisy objective; it is ignored otherwise.  Without it a
        noisy problem draws from its own generator, never the global one.
        """
        X = np.asarray(X, dtype=float)
        if self.noisy:
            return self.function(X, self._default_rng if rng is None else rng)
        return self.function(X)


class _ScalarAdapter:
    """Evaluate a scalar function of a 1-D array row by row (picklable)."""

    def __init__(self, fun: Callable[..., Any], args: tuple = ()):
        self.fun = fun
        self.args = args

    def __call__(self, X: np.ndarray) -> np.ndarray:
        out = np.empty(X.shape[0])
        for i, x in enumerate(X):
            value = self.fun(x, *self.args)
            try:
                out[i] = value
            except (TypeError, ValueError) as exc:
                raise TypeError(
                    f"fun must return a real number for a 1-D array; it returned "
                    f"{value!r} (type {type(value).__name__})"
                ) from exc
        return out


class _VectorAdapter:
    """Call a vectorised function on ``(n, d)`` and check it returns ``(n,)``."""

    def __init__(self, fun: Callable[..., Any], args: tuple = ()):
        self.fun = fun
        self.args = args

    def __call__(self, X: np.ndarray) -> np.ndarray:
        value = self.fun(X, *self.args)
        try:
            out = np.asarray(value, dtype=float)
        except (TypeError, ValueError) as exc:
            raise TypeError(
                f"fun (vectorized=True) must return an array of real numbers; it "
                f"returned {type(value).__name__}"
            ) from exc
        if out.shape != (X.shape[0],):
            raise ValueError(
                f"fun (vectorized=True) must return shape ({X.shape[0]},) for an input "
                f"of shape {X.shape} (one value per row); it returned shape {out.shape}"
            )
        return out


def as_problem(fun: Any, bounds: Any = None, *, vectorized: bool = False, args: tuple = ()) -> Problem:
    """Adapt what a user passes to ``minimize`` into a :class:`Problem`.

    ``fun`` may be a :class:`Problem` (its bounds are the default), a scalar
    function ``f(x, *args)`` of a 1-D array, or with ``vectorized=True`` a
    function of an ``(n, d)`` array (one point per row) returning ``(n,)``.
    """
    if isinstance(fun, Problem):
        if bounds is None:
            return fun
        lower, upper = check_bounds(bounds)
        if lower.size != fun.dim:
            raise ValueError(f"bounds has {lower.size} dimensions but the problem {fun.name!r} has {fun.dim}")
        return Problem(
            fun.function,
            (lower, upper),
            name=fun.name,
            f_min=fun.f_min,
            x_min=fun.x_min,
            noisy=fun.noisy,
            default_seed=fun.default_seed,
        )
    if not callable(fun):
        raise TypeError(f"fun must be callable or a Problem; got {type(fun).__name__}")
    if bounds is None:
        raise ValueError("bounds is required when fun is a function (it is optional only for a Problem)")
    adapter = _VectorAdapter(fun, args) if vectorized else _ScalarAdapter(fun, args)
    name = getattr(fun, "__name__", "fun")
    return Problem(adapter, check_bounds(bounds), name=name)
