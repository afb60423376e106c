"""Islands: their state, and the ask -> evaluate -> tell loop that advances them.

An :class:`IslandStack` holds any number of islands of equal size as stacked
``(islands, n, d)`` arrays, so that one numpy call advances them all.  Each
island still draws every random number from its own generator and is
evaluated on its own ``(n, d)`` block, and nothing in an update mixes islands,
so an island gives bit-identical results whether it is advanced alone or in a
stack with others: that is what lets one process host all islands, or one
island per process, with the same results.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .aoa import AOAParams, adaptive_alpha, aoa_candidates, moa, mop
from .problem import Problem

__all__ = [
    "AOA",
    "IslandReport",
    "IslandStack",
    "Migrants",
    "ObjectiveError",
    "Strategy",
    "advance_stack",
    "init_stack",
    "split_stack",
    "stack_islands",
]


@dataclass(frozen=True)
class Migrants:
    """Individuals sent to an island; they replace its ``len(f)`` worst members."""

    x: np.ndarray  # (k, d)
    f: np.ndarray  # (k,)


@dataclass(frozen=True)
class IslandReport:
    """What the coordinator learns of one island after an epoch.

    Only what migration and the result need: the island's ``k`` best members
    (best first), the best-so-far value after each iteration of the epoch and
    the island's evaluation count.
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
    """

    ids: tuple[int, ...]
    population: np.ndarray  # (I, n, d)
    fitness: np.ndarray  # (I, n); NaN is stored as +inf
    best_x: np.ndarray  # (I, d)
    best_f: np.ndarray  # (I,)
    nfev: np.ndarray  # (I,) int
    rngs: list[np.random.Generator]
    iteration: int
    maxiter: int
    lower: np.ndarray  # (d,)
    upper: np.ndarray  # (d,)
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def size(self) -> int:
        return self.population.shape[1]


class ObjectiveError(RuntimeError):
    """Raised when an objective returns something that is not one number per point."""


class Strategy:
    """An optimiser step on the ask -> evaluate -> tell interface.

    Subclasses are frozen dataclasses of their static parameters; all changing
    state lives in the :class:`IslandStack`.  ``ask`` draws its random numbers
    from ``stack.rngs[i]`` for island ``i`` only.
    """

    def initialize(self, stack: IslandStack) -> None:
        """Set up ``stack.extra`` after the initial population is evaluated."""

    def ask(self, stack: IslandStack, t: int) -> np.ndarray:
        """Candidates ``(I, n_candidates, d)`` for iteration ``t`` (1-based)."""
        raise NotImplementedError

    def tell(self, stack: IslandStack, candidates: np.ndarray, fitness: np.ndarray) -> None:
        """Greedy replacement: a candidate replaces its parent only when strictly better."""
        better = fitness < stack.fitness
        stack.population = np.where(better[..., None], candidates, stack.population)
        stack.fitness = np.where(better, fitness, stack.fitness)

    def replace(self, stack: IslandStack, island: int, rows: np.ndarray, migrants: Migrants) -> None:
        """Put ``migrants`` in place of members ``rows`` of island index ``island``."""
        stack.population[island, rows] = migrants.x
        stack.fitness[island, rows] = migrants.f


@dataclass(frozen=True)
class AOA(Strategy):
    """AOA (fixed alpha) or, with ``params.adaptive_alpha``, the APAOA step."""

    params: AOAParams = AOAParams()

    def ask(self, stack: IslandStack, t: int) -> np.ndarray:
        p = self.params
        lower, upper = stack.lower, stack.upper
        n, d = stack.population.shape[1:]
        # r1 picks the phase; one more number picks the operator within it (r2
        # when exploring, r3 when exploiting: never both for one coordinate).
        r = np.empty((len(stack.rngs), 2, n, d))
        for i, rng in enumerate(stack.rngs):
            rng.random(out=r[i])
        r = r.transpose(1, 0, 2, 3)
        if p.adaptive_alpha:
            alpha = adaptive_alpha(stack.fitness, p.alpha_min, p.alpha_max, p.epsilon)[..., None]
        else:
            alpha = p.alpha
        return aoa_candidates(
            stack.best_x[:, None, :],
            mop(t, stack.maxiter, alpha),
            moa(t, stack.maxiter, p.moa_min, p.moa_max),
            r[0],
            r[1],
            r[1],
            lower,
            upper,
            p.mu,
            p.epsilon,
        )


def evaluate_islands(problem: Problem, X: np.ndarray, stack: IslandStack) -> np.ndarray:
    """Evaluate each island's block ``X[i]`` on its own, with its own generator.

    Returns fitness ``(I, m)`` with NaN mapped to +inf (NaN ranks worst and
    never becomes the best).  An exception from the objective propagates
    unchanged in type, with the island id attached as ``exc.island`` (and as
    a note where Python supports notes).
    """
    out = np.empty(X.shape[:2])
    for i, island in enumerate(stack.ids):
        try:
            f = problem.evaluate(X[i], rng=stack.rngs[i])
            f = np.asarray(f, dtype=float)
            if f.shape != (X.shape[1],):
                raise ObjectiveError(
                    f"the objective returned shape {f.shape} for {X.shape[1]} points; "
                    f"expected ({X.shape[1]},)"
                )
        except Exception as exc:
            if getattr(exc, "island", None) is None:
                try:
                    exc.island = island
                except AttributeError:  # some built-in exceptions take no attributes
                    pass
                if hasattr(exc, "add_note"):
                    exc.add_note(f"raised by the objective in island {island}")
            raise
        out[i] = f
    stack.nfev += X.shape[1]
    return np.where(np.isnan(out), np.inf, out)


def init_stack(
    problem: Problem,
    strategy: Strategy,
    ids: Sequence[int],
    seeds: Sequence[np.random.SeedSequence],
    island_size: int,
    maxiter: int,
    initial: np.ndarray | None = None,
) -> IslandStack:
    """Draw and evaluate each island's initial population from its own stream.

    ``initial`` (``(I, island_size, d)``, optional) replaces the drawn members
    of its finite rows; its NaN rows keep their draw.  The draw happens either
    way, so an island's stream is the same with or without ``initial``.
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
        fitness=np.empty(population.shape[:2]),
        best_x=np.empty((len(rngs), problem.dim)),
        best_f=np.full(len(rngs), np.inf),
        nfev=np.zeros(len(rngs), dtype=np.int64),
        rngs=rngs,
        iteration=0,
        maxiter=maxiter,
        lower=lower,
        upper=upper,
    )
    stack.fitness = evaluate_islands(problem, population, stack)
    rows = np.argmin(stack.fitness, axis=1)
    stack.best_x = population[np.arange(len(rngs)), rows]
    stack.best_f = stack.fitness[np.arange(len(rngs)), rows]
    strategy.initialize(stack)
    return stack


def _update_best(stack: IslandStack) -> None:
    rows = np.argmin(stack.fitness, axis=1)
    islands = np.arange(len(stack.ids))
    f = stack.fitness[islands, rows]
    better = f < stack.best_f
    stack.best_f = np.where(better, f, stack.best_f)
    stack.best_x = np.where(better[:, None], stack.population[islands, rows], stack.best_x)


def apply_migrants(stack: IslandStack, strategy: Strategy, immigrants: dict[int, Sequence[Migrants]]) -> None:
    """Apply each island's incoming migrations in order, each replacing the current worst."""
    for i, island in enumerate(stack.ids):
        for m in immigrants.get(island, ()):
            worst = np.argsort(stack.fitness[i], kind="stable")[::-1][: len(m.f)]
            strategy.replace(stack, i, worst, m)
    _update_best(stack)


def advance_stack(
    stack: IslandStack,
    problem: Problem,
    strategy: Strategy,
    iterations: int,
    immigrants: dict[int, Sequence[Migrants]] | None = None,
    migrants: int = 1,
) -> list[IslandReport]:
    """Take in ``immigrants``, then run ``iterations`` of ask -> evaluate -> tell.

    Returns one :class:`IslandReport` per island, with its ``migrants`` best.
    """
    if immigrants:
        apply_migrants(stack, strategy, immigrants)
    history = np.empty((len(stack.ids), iterations))
    for k in range(iterations):
        t = stack.iteration + 1
        candidates = strategy.ask(stack, t)
        fitness = evaluate_islands(problem, candidates, stack)
        strategy.tell(stack, candidates, fitness)
        stack.iteration = t
        _update_best(stack)
        history[:, k] = stack.best_f
    return island_reports(stack, history, migrants)


def island_reports(stack: IslandStack, history: np.ndarray, migrants: int) -> list[IslandReport]:
    order = np.argsort(stack.fitness, axis=1, kind="stable")[:, :migrants]
    reports = []
    for i, island in enumerate(stack.ids):
        rows = order[i]
        reports.append(
            IslandReport(
                island=island,
                best_x=stack.population[i, rows].copy(),
                best_f=stack.fitness[i, rows].copy(),
                history=history[i].copy(),
                nfev=int(stack.nfev[i]),
            )
        )
    return reports


def split_stack(stack: IslandStack) -> list[IslandStack]:
    """One single-island stack per island (copies)."""
    return [
        IslandStack(
            ids=(island,),
            population=stack.population[i : i + 1].copy(),
            fitness=stack.fitness[i : i + 1].copy(),
            best_x=stack.best_x[i : i + 1].copy(),
            best_f=stack.best_f[i : i + 1].copy(),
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
        best_x=np.concatenate([s.best_x for s in stacks]),
        best_f=np.concatenate([s.best_f for s in stacks]),
        nfev=np.concatenate([s.nfev for s in stacks]),
        rngs=[r for s in stacks for r in s.rngs],
        iteration=first.iteration,
        maxiter=first.maxiter,
        lower=first.lower,
        upper=first.upper,
        extra={k: np.concatenate([s.extra[k] for s in stacks]) for k in first.extra},
    )
