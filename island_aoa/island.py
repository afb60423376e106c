"""Islands: their state, and the ask -> evaluate -> tell loop that advances them.

An :class:`IslandStack` holds any number of islands of equal size as stacked
``(islands, n, d)`` arrays, so that one numpy call advances them all.  Each
island still draws every random number from its own generator and gets the
values of its own ``(n, d)`` block (a rowwise problem evaluates all blocks in
one call, with the same values), and nothing in an update mixes islands, so an
island gives bit-identical results whether it is advanced alone or in a stack
with others: that is what lets one process host all islands, or one island per
process, with the same results.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .evaluation import LocalValues, ObjectiveError, ValueSource, evaluate, evaluate_islands
from .migration import Immigrants
from .problem import Problem

__all__ = [
    "Immigrants",
    "IslandReport",
    "IslandStack",
    "ObjectiveError",
    "Strategy",
    "advance_stack",
    "apply_immigrants",
    "evaluate_islands",
    "init_stack",
    "island_reports",
    "split_stack",
    "stack_islands",
    "start_stack",
    "tell_stack",
]


#: the most uniform numbers per island that advance_stack draws ahead in one call
PREFETCH_NUMBERS = 1 << 15


class IslandReport(NamedTuple):
    """What the coordinator learns of one island after an epoch.

    Only what migration and the result need: the island's ``k`` best members
    (best first), the best-so-far value after each iteration of the epoch and
    the island's evaluation count.  An immutable record (a named tuple: made
    every epoch for every island, it costs a third of a frozen dataclass).
    """

    island: int
    best_x: np.ndarray  # (k, d), best first
    best_f: np.ndarray  # (k,)
    history: np.ndarray  # (iterations,)
    nfev: int


@dataclass
class IslandStack:
    """State of a stack of equally sized islands (small, picklable).

    ``population``/``fitness`` are the members that migration exchanges and
    the best is taken from; a strategy keeps anything else it needs (PSO
    velocities, say) in ``extra`` as arrays with the island axis first.
    ``best_ever_x``/``best_ever_f`` are each island's best member found since
    the start; an :class:`IslandReport`'s ``best_x``/``best_f`` are the
    island's *current* best members.  ``iteration`` counts the iterations
    done and ``maxiter`` is the run's budget, which the strategies' schedules
    (MOA, MOP, the GA's mutation) read: a worker builds its stack from the
    run's settings, and ``Strategy.ask(stack, t)`` sees nothing else.

    The arrays are updated in place: a stack is owned by whoever advances it.
    """

    ids: tuple[int, ...]
    population: np.ndarray  # (I, n, d)
    fitness: np.ndarray  # (I, n); NaN is stored as +inf
    best_ever_x: np.ndarray  # (I, d): each island's best member ever found
    best_ever_f: np.ndarray  # (I,)
    nfev: np.ndarray  # (I,) int
    rngs: list[np.random.Generator]
    iteration: int
    maxiter: int
    lower: np.ndarray  # (d,)
    upper: np.ndarray  # (d,)
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def size(self) -> int:
        """Members per island."""
        return self.population.shape[1]


class Strategy:
    """An optimiser step on the ask -> evaluate -> tell interface.

    Subclasses are frozen dataclasses of their static parameters; all changing
    state lives in the :class:`IslandStack`.  ``ask`` draws its random numbers
    from ``stack.rngs[i]`` for island ``i`` only.
    """

    def initialize(self, stack: IslandStack) -> None:
        """Set up ``stack.extra`` after the initial population is evaluated."""

    def state_shapes(self, islands: int, n: int, d: int) -> dict[str, tuple[int, ...]]:
        """The shape of each array this strategy keeps in ``stack.extra`` (all a checkpoint may hold of it)."""
        return {}

    def ask(self, stack: IslandStack, t: int) -> np.ndarray:
        """Candidates ``(I, n_candidates, d)`` for iteration ``t`` (1-based)."""
        raise NotImplementedError

    def uniforms(self, stack: IslandStack) -> tuple[int, ...] | None:
        """The shape of the uniform numbers an island draws per :meth:`ask`, or None.

        A strategy whose ``ask`` draws nothing from ``stack.rngs[i]`` but one
        ``rng.random(shape)`` per island gives that shape and implements
        :meth:`ask_with`; :func:`advance_stack` may then draw the numbers of
        several iterations in one call per island (the same numbers, since a
        generator gives the same doubles in one call as in consecutive ones).
        """
        return None

    def ask_with(self, stack: IslandStack, t: int, uniforms: np.ndarray) -> np.ndarray:
        """:meth:`ask` with each island's numbers given, ``uniforms[i]`` of shape :meth:`uniforms`."""
        raise NotImplementedError

    def tell(self, stack: IslandStack, candidates: np.ndarray, fitness: np.ndarray) -> None:
        """Greedy replacement: a candidate replaces its parent only when strictly better."""
        better = fitness < stack.fitness
        np.copyto(stack.population, candidates, where=better[..., None])
        np.copyto(stack.fitness, fitness, where=better)

    def replace(
        self, stack: IslandStack, island: int, rows: np.ndarray | slice, incoming: Immigrants
    ) -> None:
        """Put the ``incoming`` individuals in place of members ``rows`` (an index array or a slice) of island index ``island``."""
        stack.population[island, rows] = incoming.x
        stack.fitness[island, rows] = incoming.f


def init_stack(
    problem: Problem,
    strategy: Strategy,
    ids: Sequence[int],
    seeds: Sequence[np.random.SeedSequence],
    island_size: int,
    maxiter: int,
    initial: np.ndarray | None = None,
    *,
    evaluated: bool = True,
) -> IslandStack:
    """Draw and evaluate each island's initial population from its own stream.

    Parameters
    ----------
    problem : Problem
        What is minimised; it gives the bounds and the dimension.
    strategy : Strategy
        Its :meth:`Strategy.initialize` sets up ``stack.extra`` last.
    ids : sequence of int
        The islands' ids, in stack order.
    seeds : sequence of SeedSequence
        One per island: island ``ids[i]`` draws everything from ``seeds[i]``.
    island_size : int
        Members per island.
    maxiter : int
        The run's iteration budget (the schedules of MOA, MOP and the GA's
        mutation need it).
    initial : ndarray, shape (I, island_size, d), optional
        Replaces the drawn members of its finite rows; its NaN rows keep their
        draw.  The draw happens either way, so an island's stream is the same
        with or without ``initial``.
    evaluated : bool
        False: the population is drawn but not evaluated (``fitness`` is NaN
        until :func:`start_stack` gives it the values, as ask/tell does).

    Examples
    --------
    >>> import numpy as np
    >>> from island_aoa import METHODS, get_benchmark
    >>> seeds = np.random.SeedSequence(0).spawn(2)
    >>> stack = init_stack(get_benchmark("F1", dim=3), METHODS["apaoa"].strategy, [0, 1], seeds, 5, 100)
    >>> stack.population.shape, stack.nfev.tolist()
    ((2, 5, 3), [5, 5])
    """
    lower, upper = problem.bounds
    rngs = [np.random.default_rng(s) for s in seeds]
    population = np.stack([lower + rng.random((island_size, problem.dim)) * (upper - lower) for rng in rngs])
    if initial is not None:
        given = ~np.isnan(initial).any(axis=-1)
        population[given] = initial[given]
    stack = IslandStack(
        ids=tuple(int(i) for i in ids),
        population=population,
        fitness=np.full(population.shape[:2], np.nan),
        best_ever_x=np.empty((len(rngs), problem.dim)),
        best_ever_f=np.full(len(rngs), np.inf),
        nfev=np.zeros(len(rngs), dtype=np.int64),
        rngs=rngs,
        iteration=0,
        maxiter=maxiter,
        lower=lower,
        upper=upper,
    )
    if evaluated:
        start_stack(stack, strategy, evaluate(stack, stack.population, LocalValues(problem)))
    return stack


def start_stack(stack: IslandStack, strategy: Strategy, fitness: np.ndarray) -> None:
    """Give a drawn stack its initial population's values ``(I, n)``, its bests and the strategy's state."""
    islands = np.arange(len(stack.ids))
    stack.fitness = fitness
    rows = fitness.argmin(axis=1)
    stack.best_ever_x = stack.population[islands, rows]
    stack.best_ever_f = fitness[islands, rows]
    strategy.initialize(stack)


def tell_stack(stack: IslandStack, strategy: Strategy, candidates: np.ndarray, fitness: np.ndarray) -> None:
    """Complete iteration ``stack.iteration + 1``: the strategy's replacement, then the best-ever update."""
    strategy.tell(stack, candidates, fitness)
    stack.iteration += 1
    _update_best(stack)


def _update_best(stack: IslandStack) -> None:
    """Keep each island's best ever member (strictly better only, so the first found stays)."""
    fitness = stack.fitness
    # the islands' current bests; most iterations improve none, and then nothing else is needed
    better = np.minimum.reduce(fitness, axis=1) < stack.best_ever_f
    if np.logical_or.reduce(better):
        rows = fitness.argmin(axis=1)  # the first of equal bests (its value, -0.0 or +0.0, is kept)
        islands = np.arange(fitness.shape[0])
        np.copyto(stack.best_ever_f, fitness[islands, rows], where=better)
        np.copyto(stack.best_ever_x, stack.population[islands, rows], where=better[:, None])


def apply_immigrants(
    stack: IslandStack, strategy: Strategy, immigrants: dict[int, Sequence[Immigrants]]
) -> None:
    """Apply each island's incoming individuals in order, in the rows their replacement policy picks.

    Examples
    --------
    >>> import numpy as np
    >>> from island_aoa import METHODS, get_benchmark
    >>> strategy = METHODS["aoa"].strategy
    >>> stack = init_stack(get_benchmark("F1", dim=2), strategy, [7], [np.random.SeedSequence(1)], 4, 10)
    >>> apply_immigrants(stack, strategy, {7: [Immigrants(np.zeros((1, 2)), np.zeros(1))]})
    >>> float(stack.best_ever_f[0]), stack.best_ever_x[0].tolist()
    (0.0, [0.0, 0.0])
    """
    if not immigrants:
        return
    fitness, replace = stack.fitness, strategy.replace
    for i, island in enumerate(stack.ids):
        for batch in immigrants.get(island, ()):
            replace(stack, i, batch.replacement.rows(fitness[i], len(batch.f)), batch)
    _update_best(stack)


def advance_stack(
    stack: IslandStack,
    problem: Problem,
    strategy: Strategy,
    iterations: int,
    immigrants: dict[int, Sequence[Immigrants]] | None = None,
    report_size: int = 1,
    source: ValueSource | None = None,
) -> list[IslandReport]:
    """Take in ``immigrants``, then run ``iterations`` of ask -> evaluate -> tell.

    Returns one :class:`IslandReport` per island, with its ``report_size``
    best members.  The candidates' values come from ``source`` (by default
    the problem called here, :class:`~island_aoa.evaluation.LocalValues`),
    through :func:`~island_aoa.evaluation.evaluate`.

    Examples
    --------
    >>> import numpy as np
    >>> from island_aoa import METHODS, get_benchmark
    >>> problem, strategy = get_benchmark("F1", dim=3), METHODS["apaoa"].strategy
    >>> stack = init_stack(problem, strategy, [0, 1], np.random.SeedSequence(0).spawn(2), 5, 20)
    >>> reports = advance_stack(stack, problem, strategy, 20)
    >>> [r.nfev for r in reports], reports[0].history.shape
    ([105, 105], (20,))
    """
    if immigrants:
        apply_immigrants(stack, strategy, immigrants)
    values = LocalValues(problem) if source is None else source
    history = np.empty((len(stack.ids), iterations))
    # A noise-free problem leaves the islands' generators to the strategy: its
    # uniform numbers for up to PREFETCH_NUMBERS per island are drawn in one
    # call per island (the same numbers as one call per iteration, and the
    # generators end the call where they would have).
    shape = None if problem.noisy or iterations < 2 else strategy.uniforms(stack)
    chunk = 1 if shape is None else max(1, min(iterations, PREFETCH_NUMBERS // max(1, math.prod(shape))))
    for start in range(0, iterations, chunk):
        if shape is not None and chunk > 1:
            drawn = np.empty((len(stack.ids), min(chunk, iterations - start), *shape))
            for i, rng in enumerate(stack.rngs):
                rng.random(out=drawn[i])
        for k in range(start, min(start + chunk, iterations)):
            t = stack.iteration + 1
            candidates = (
                strategy.ask(stack, t) if chunk == 1 else strategy.ask_with(stack, t, drawn[:, k - start])
            )
            tell_stack(stack, strategy, candidates, evaluate(stack, candidates, values))
            history[:, k] = stack.best_ever_f
    return island_reports(stack, history, report_size)


def split_stack(stack: IslandStack) -> list[IslandStack]:
    """One single-island stack per island (copies)."""
    return [
        IslandStack(
            ids=(island,),
            population=stack.population[i : i + 1].copy(),
            fitness=stack.fitness[i : i + 1].copy(),
            best_ever_x=stack.best_ever_x[i : i + 1].copy(),
            best_ever_f=stack.best_ever_f[i : i + 1].copy(),
            nfev=stack.nfev[i : i + 1].copy(),
            rngs=[stack.rngs[i]],
            iteration=stack.iteration,
            maxiter=stack.maxiter,
            lower=stack.lower,
            upper=stack.upper,
            extra={k: v[i : i + 1].copy() for k, v in stack.extra.items()},
        )
        for i, island in enumerate(stack.ids)
    ]


def stack_islands(stacks: Sequence[IslandStack]) -> IslandStack:
    """Join stacks (at the same iteration) into one, in the order given."""
    first = stacks[0]
    return IslandStack(
        ids=tuple(i for s in stacks for i in s.ids),
        population=np.concatenate([s.population for s in stacks]),
        fitness=np.concatenate([s.fitness for s in stacks]),
        best_ever_x=np.concatenate([s.best_ever_x for s in stacks]),
        best_ever_f=np.concatenate([s.best_ever_f for s in stacks]),
        nfev=np.concatenate([s.nfev for s in stacks]),
        rngs=[r for s in stacks for r in s.rngs],
        iteration=first.iteration,
        maxiter=first.maxiter,
        lower=first.lower,
        upper=first.upper,
        extra={k: np.concatenate([s.extra[k] for s in stacks]) for k in first.extra},
    )


def island_reports(stack: IslandStack, history: np.ndarray, report_size: int) -> list[IslandReport]:
    """One :class:`IslandReport` per island: its ``report_size`` best members (copies) and ``history[i]``."""
    if report_size == 1:  # the first of equal bests, as the stable sort puts first
        order = stack.fitness.argmin(axis=1)[:, None]
    else:
        order = np.argsort(stack.fitness, axis=1, kind="stable")[:, :report_size]
    islands = np.arange(len(stack.ids))[:, None]
    # Fancy indexing copies: the reports share nothing with the stack.
    best_x = stack.population[islands, order]
    best_f = stack.fitness[islands, order]
    history = np.array(history, dtype=float)
    return [
        IslandReport(island, best_x[i], best_f[i], history[i], nfev)
        for i, (island, nfev) in enumerate(zip(stack.ids, stack.nfev.tolist(), strict=True))
    ]


#: names this module had until "migrants" kept one meaning (a count), and what they are now
_MOVED = {"Migrants": "Immigrants", "apply_migrants": "apply_immigrants"}


def __getattr__(name: str) -> object:
    if name in _MOVED:
        import warnings

        warnings.warn(
            f"island_aoa.island.{name} is island_aoa.island.{_MOVED[name]} now",
            DeprecationWarning,
            stacklevel=2,
        )
        return globals()[_MOVED[name]]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
