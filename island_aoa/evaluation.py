"""The evaluation contract: how the islands' points get their objective values.

Every backend and the ask/tell interface obtain values through one function,
:func:`evaluate`, from one of three *sources*:

- :class:`LocalValues`: the problem called in this process (one call per
  island, or one for every island when the problem is rowwise);
- :class:`MapValues`: a map-like ``workers`` callable, ``workers(f, items)``;
- :class:`GivenValues`: values a caller computed itself (``tell``).

A source returns an ``(I, m)`` float array of real values for the points
``X`` of shape ``(I, m, d)``, every answer it received counted and checked
first (a number per point, a block of the right shape per island, nothing
more, nothing less); an exception it raises carries the island it concerns
as ``exc.island``.  :func:`evaluate` then counts ``m`` evaluations per island
and stores NaN as +inf (NaN ranks worst and never becomes the best), so those
two rules are written once.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, Protocol

import numpy as np

from .problem import Problem, ScalarObjective, real_values

__all__ = [
    "EvaluatedIslands",
    "GivenValues",
    "LocalValues",
    "MapValues",
    "ObjectiveError",
    "ValueSource",
    "evaluate",
    "evaluate_islands",
    "island_values",
    "tag_island",
]


class ObjectiveError(RuntimeError):
    """Raised when an objective returns something that is not one number per point."""


class EvaluatedIslands(Protocol):
    """What evaluation needs of the islands: their ids, generators and evaluation counters."""

    ids: tuple[int, ...]
    rngs: list[np.random.Generator]
    nfev: np.ndarray


class ValueSource(Protocol):
    """Where values come from: ``source(X, islands)`` gives the ``(I, m)`` real values of ``X``."""

    def __call__(self, X: np.ndarray, islands: EvaluatedIslands) -> np.ndarray:
        """The values of ``X`` ``(I, m, d)``, ``(I, m)``; an exception names its island."""
        ...


def evaluate(islands: EvaluatedIslands, X: np.ndarray, source: ValueSource) -> np.ndarray:
    """The values ``(I, m)`` of the points ``X`` ``(I, m, d)`` from ``source``: counted, NaN as +inf.

    Each island's counter grows by ``m`` once ``source`` has answered for
    every point (an exception leaves the counters as they were).

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from island_aoa import get_benchmark
    >>> one = SimpleNamespace(ids=(0,), rngs=[np.random.default_rng(0)], nfev=np.zeros(1, dtype=np.int64))
    >>> evaluate(one, np.array([[[1.0, 2.0], [0.0, 0.0], [3.0, 0.0]]]), LocalValues(get_benchmark("F1", dim=2)))
    array([[5., 0., 9.]])
    >>> evaluate(one, np.zeros((1, 2, 2)), GivenValues([float("nan"), 1.0])), one.nfev
    (array([[inf,  1.]]), array([5]))
    """
    f = source(X, islands)
    islands.nfev += X.shape[1]
    # fmin returns the other operand where one is NaN: NaN becomes +inf, anything else stays (-0.0 too).
    return np.fmin(f, np.inf, out=f)


def evaluate_islands(problem: Problem, X: np.ndarray, islands: EvaluatedIslands) -> np.ndarray:
    """:func:`evaluate` with the problem called in this process (:class:`LocalValues`)."""
    return evaluate(islands, X, LocalValues(problem))


def tag_island(exc: BaseException, island: int) -> None:
    """Attach ``island`` to ``exc`` (``exc.island`` and a note) unless it names one already."""
    if getattr(exc, "island", None) is not None:
        return
    try:
        setattr(exc, "island", island)  # noqa: B010 (any exception type)
    except AttributeError:  # some built-in exceptions take no attributes
        pass
    if hasattr(exc, "add_note"):
        exc.add_note(f"raised by the objective in island {island}")


def island_values(
    problem: Problem, X: np.ndarray, island: int, rng: np.random.Generator | None = None
) -> np.ndarray:
    """The values of one island's points ``X`` ``(m, d)``, one call, checked to be one per point.

    An exception from the objective (or from the check) carries ``island``
    (:func:`tag_island`).
    """
    try:
        f = np.asarray(problem.evaluate(X, rng=rng), dtype=float)
        if f.shape != (X.shape[0],):
            raise ObjectiveError(
                f"the objective returned shape {f.shape} for {X.shape[0]} points; expected ({X.shape[0]},)"
            )
    except Exception as exc:
        tag_island(exc, island)
        raise
    return f


class LocalValues:
    """The problem called here: once per island (a noisy one with the island's generator).

    A scalar objective (:class:`~island_aoa.problem.ScalarObjective`) is
    called point by point over every island's points in one pass, in island
    order, which is the order of the per-island calls; an exception names the
    island of the point that raised it.

    A :attr:`~island_aoa.problem.Problem.rowwise` problem is called once on
    every island's points (its values do not depend on which rows share a
    call, so they are those of one call per island).  If that call raises or
    returns the wrong shape, the islands are evaluated again one by one, so
    that the error names its island as it would without ``rowwise``.
    """

    def __init__(self, problem: Problem) -> None:
        self.problem = problem

    def __call__(self, X: np.ndarray, islands: EvaluatedIslands) -> np.ndarray:
        """The ``(I, m)`` values of ``X``; an exception tagged with the island that raised it."""
        problem = self.problem
        count, m = X.shape[:2]
        if count > 1 and not problem.noisy and isinstance(problem.function, ScalarObjective):
            # a scalar objective is called point by point in island order either way: one pass over
            # every island's points makes the same calls, and a failing point names its island
            try:
                return problem.function(X.reshape(count * m, X.shape[2])).reshape(count, m)
            except Exception as exc:
                point = getattr(exc, "point", None)
                if isinstance(point, int) and 0 <= point < count * m:
                    tag_island(exc, islands.ids[point // m])
                raise
        if problem.rowwise and count > 1:
            try:
                f = np.array(problem.evaluate(X.reshape(count * m, X.shape[2])), dtype=float)
            except Exception:
                f = None  # evaluated again island by island below, to name the island that fails
            if f is not None and f.shape == (count * m,):
                return f.reshape(count, m)
        out = np.empty((count, m))
        for i, island in enumerate(islands.ids):
            out[i] = island_values(problem, X[i], island, islands.rngs[i])
        return out


class GivenValues:
    """Values computed by the caller (``tell``): one real number per point, in the order asked."""

    def __init__(self, values: Any, what: str = "tell(X, y): the objective") -> None:
        self.values = values
        self.what = what

    def __call__(self, X: np.ndarray, islands: EvaluatedIslands) -> np.ndarray:
        """``values`` checked to hold one real number per point of ``X``, as ``(I, m)``."""
        count, m = X.shape[:2]
        try:
            f = real_values(self.values, self.what)
        except TypeError as exc:
            raise TypeError(f"{exc} (y must hold one real number per point)") from None
        if f.shape != (count * m,):
            raise ValueError(f"tell() needs one value per point: shape ({count * m},); got shape {f.shape}")
        return np.array(f, dtype=float).reshape(count, m)


class _RawPoint:
    """A scalar objective at one point, its value returned unchecked (checked by :class:`MapValues`)."""

    def __init__(self, objective: ScalarObjective) -> None:
        self.fun, self.args = objective.fun, objective.args

    def __call__(self, x: np.ndarray) -> Any:
        return self.fun(x, *self.args)


def _describe_answer(value: Any) -> str:
    text = repr(value)
    return f"{text[:60] + '...' if len(text) > 60 else text} ({type(value).__name__})"


def _answers(workers: Callable[..., Any], fun: Callable[..., Any], items: Sequence[Any], what: str) -> list:
    """``workers(fun, items)``, read as exactly ``len(items)`` answers, or an error saying what came back."""
    n = len(items)
    returned = workers(fun, items)
    expected = f"expected {n} {what}, one per item, in order, as map(fun, items) gives them"
    if isinstance(returned, str | bytes | Mapping) or not isinstance(returned, Iterable):
        raise TypeError(f"workers(fun, items) returned {_describe_answer(returned)}; {expected}")
    # one more than asked for, at most: an endless iterator is not consumed forever
    answers = list(itertools.islice(iter(returned), n + 1))
    if len(answers) != n:
        got = f"more than {n}" if len(answers) > n else str(len(answers))
        raise ValueError(f"workers(fun, items) returned {got} {what} for {n} items; {expected}")
    return answers


class MapValues:
    """Values through a map-like callable, ``workers(fun, items)``, its answers counted and checked.

    A scalar objective is mapped point by point over every island's points at
    once (island-major), so the parallelism is not bounded by the island
    count; a vectorised objective or a :class:`~island_aoa.Problem` is mapped
    island block by island block, each block evaluated exactly as in this
    process.  A noisy problem draws its noise from each island's generator,
    which lives here: it is evaluated in this process, not through
    ``workers``.  ``workers`` must return an iterable (not a mapping) of
    exactly one answer per item; anything else is an error naming
    ``workers``, what came back and what was expected.
    """

    def __init__(self, workers: Callable[..., Any], problem: Problem) -> None:
        self.workers = workers
        self.problem = problem

    def __call__(self, X: np.ndarray, islands: EvaluatedIslands) -> np.ndarray:
        """The ``(I, m)`` values of ``X``, every answer of ``workers`` checked before it is used."""
        problem = self.problem
        if problem.noisy:
            return LocalValues(problem)(X, islands)
        count, m, d = X.shape
        if isinstance(problem.function, ScalarObjective):
            return self._points(problem.function, X.reshape(count * m, d), islands, m)
        blocks = _answers(self.workers, problem.function, list(X), "blocks of values")
        rows = []
        for i, block in enumerate(blocks):
            island = islands.ids[i]
            try:
                f = real_values(block, f"the objective {problem.name!r}")
                if f.shape != (m,):
                    raise ValueError(
                        f"the objective {problem.name!r} returned shape {f.shape} for {m} points "
                        f"(island {island}, through workers); expected ({m},)"
                    )
            except (TypeError, ValueError, OverflowError) as exc:
                tag_island(exc, island)
                raise
            rows.append(f)
        return np.array(rows, dtype=float)

    def _points(
        self, objective: ScalarObjective, points: np.ndarray, islands: EvaluatedIslands, m: int
    ) -> np.ndarray:
        values = _answers(self.workers, _RawPoint(objective), list(points), "values")
        try:
            return objective.checked(values).reshape(-1, m)
        except (TypeError, OverflowError) as exc:
            island, row = divmod(getattr(exc, "point", 0), m)
            named = type(exc)(f"{exc} (island {islands.ids[island]}, point {row})")
            tag_island(named, islands.ids[island])
            raise named from None
