"""A real-coded genetic algorithm on the ask -> evaluate -> tell interface.

Holland, "Adaptation in Natural and Artificial Systems" (1975) for the
scheme; the real-coded operators are:

* binary tournament selection: Goldberg & Deb, "A comparative analysis of
  selection schemes used in genetic algorithms", FOGA 1 (1991) 69-93;
* blend crossover BLX-alpha (alpha = 0.5): Eshelman & Schaffer, "Real-coded
  genetic algorithms and interval-schemata", FOGA 2 (1993) 187-202;
* Gaussian mutation of each gene with probability pm (normally distributed
  perturbations: Baeck & Schwefel, "An overview of evolutionary algorithms
  for parameter optimization", Evolutionary Computation 1 (1993) 1-23); its
  standard deviation is 0.1 of the range at the first iteration and shrinks
  linearly over the run, the idea of the non-uniform mutation of Michalewicz,
  "Genetic Algorithms + Data Structures = Evolution Programs", Springer 1992;
* (mu + lambda) truncation: the n best of parents and children survive, so
  the best is never lost (elitism) and ``population`` is always the current
  population.

The crossover and mutation probabilities are the APAOA paper's Table 7
(pc = 0.8, pm = 0.2).  Each iteration makes and evaluates exactly n
children.  The choices are explained in ``docs/baselines.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..island import IslandStack, Strategy
from .survival import keep_best

__all__ = ["GA", "blx_crossover", "gaussian_mutation", "mutation_scale", "tournament"]


def tournament(fitness: np.ndarray, contestants: np.ndarray) -> np.ndarray:
    """Winners of tournaments among injected ``contestants``.

    Parameters
    ----------
    fitness : ndarray, shape (..., n)
    contestants : ndarray of int, shape (..., m, size)
        Row indices into the last axis of ``fitness``, one tournament a row.

    Returns
    -------
    ndarray of int, shape (..., m)
        In each tournament the contestant with the lowest fitness; on a tie
        the one listed first.

    Examples
    --------
    >>> import numpy as np
    >>> tournament(np.array([3.0, 1.0, 2.0]), np.array([[0, 1], [2, 0], [2, 2]]))
    array([1, 2, 2])
    """
    flat = contestants.reshape(*contestants.shape[:-2], -1)
    f = np.take_along_axis(fitness, flat, axis=-1).reshape(contestants.shape)
    best = np.argmin(f, axis=-1)[..., None]  # argmin takes the first of equal values
    return np.take_along_axis(contestants, best, axis=-1)[..., 0]


def blx_crossover(p1: np.ndarray, p2: np.ndarray, u: np.ndarray, alpha: float = 0.5) -> np.ndarray:
    """A BLX-alpha child of parents ``p1``, ``p2`` from injected uniform ``u``.

    Each gene is drawn uniformly from the parents' interval widened by
    ``alpha`` times its length on both sides:
    ``c = lo - alpha I + u (1 + 2 alpha) I`` with ``lo = min(p1, p2)``,
    ``I = |p1 - p2|``.  The child is not clipped here.

    Examples
    --------
    >>> import numpy as np
    >>> blx_crossover(np.array([0.0, 4.0]), np.array([2.0, 2.0]), np.array([0.0, 0.5]))
    array([-1.,  3.])
    """
    lo = np.minimum(p1, p2)
    span = np.abs(p1 - p2)
    return lo - alpha * span + u * (1.0 + 2.0 * alpha) * span


def mutation_scale(t: int, maxiter: int, initial: float) -> float:
    """The mutation standard deviation, as a fraction of the range, at iteration ``t``.

    It falls linearly from ``initial`` at ``t = 1`` to ``initial / maxiter``
    at ``t = maxiter``: ``initial * (1 - (t - 1) / maxiter)``.
    """
    return initial * (1.0 - (t - 1) / maxiter)


def gaussian_mutation(
    x: np.ndarray,
    u: np.ndarray,
    z: np.ndarray,
    pm: float,
    sigma: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray:
    """Gaussian mutation of each gene with probability ``pm``, from injected draws.

    A gene whose uniform ``u`` is below ``pm`` gets ``sigma * z`` added
    (``z`` standard normal); the result is clipped to the bounds.

    Examples
    --------
    >>> import numpy as np
    >>> gaussian_mutation(np.array([0.0, 0.0, 0.9]), u=np.array([0.1, 0.5, 0.1]),
    ...                   z=np.array([1.0, 1.0, 1.0]), pm=0.2, sigma=np.array([0.5, 0.5, 0.5]),
    ...                   lower=-np.ones(3), upper=np.ones(3))
    array([0.5, 0. , 1. ])
    """
    out = np.where(u < pm, x + sigma * z, x)
    return np.minimum(np.maximum(out, lower), upper)


@dataclass(frozen=True)
class GA(Strategy):
    """Real-coded GA: tournament, BLX-alpha, Gaussian mutation, (mu + lambda).

    Parameters
    ----------
    pc : float
        Probability that a pair of parents is crossed (otherwise the children
        are copies of the parents).
    pm : float
        Probability that a gene is mutated.
    blx_alpha : float
        The widening of BLX-alpha crossover.
    mutation_sigma : float
        Standard deviation of the Gaussian mutation at the first iteration, as
        a fraction of each dimension's range; it shrinks linearly over the run
        (:func:`mutation_scale`).
    tournament_size : int
        Contestants per tournament.

    Examples
    --------
    >>> import island_aoa
    >>> res = island_aoa.minimize(lambda X: (X ** 2).sum(axis=1), [(-5, 5)] * 5, method=GA(),
    ...                           maxiter=200, vectorized="rows", seed=0)
    >>> res.nfev, res.fun < 1e-4
    (8040, True)
    """

    pc: float = 0.8
    pm: float = 0.2
    blx_alpha: float = 0.5
    mutation_sigma: float = 0.1
    tournament_size: int = 2

    def __post_init__(self) -> None:
        if not 0 <= self.pc <= 1:
            raise ValueError(f"pc must be in [0, 1]; got {self.pc!r}")
        if not 0 <= self.pm <= 1:
            raise ValueError(f"pm must be in [0, 1]; got {self.pm!r}")
        if not self.blx_alpha >= 0:
            raise ValueError(f"blx_alpha must be >= 0; got {self.blx_alpha!r}")
        if not self.mutation_sigma >= 0:
            raise ValueError(f"mutation_sigma must be >= 0; got {self.mutation_sigma!r}")
        if (
            isinstance(self.tournament_size, bool)
            or not isinstance(self.tournament_size, int)
            or self.tournament_size < 1
        ):
            raise ValueError(f"tournament_size must be an integer >= 1; got {self.tournament_size!r}")

    def ask(self, stack: IslandStack, t: int) -> np.ndarray:
        """Candidates ``(I, n, d)`` for iteration ``t``, each island drawing from its own generator."""
        islands = len(stack.rngs)
        n, d = stack.population.shape[1:]
        pairs = (n + 1) // 2  # with n odd the last pair's second child is dropped
        contestants = np.empty((islands, 2 * pairs, self.tournament_size), dtype=np.int64)
        cross = np.empty((islands, pairs))
        u = np.empty((islands, 2, pairs, d))
        mutate = np.empty((islands, n, d))
        z = np.empty((islands, n, d))
        for i, rng in enumerate(stack.rngs):
            contestants[i] = rng.integers(0, n, size=contestants.shape[1:])
            rng.random(out=cross[i])
            rng.random(out=u[i])
            rng.random(out=mutate[i])
            rng.standard_normal(out=z[i])
        parents = np.take_along_axis(
            stack.population, tournament(stack.fitness, contestants)[..., None], axis=1
        )
        p1, p2 = parents[:, :pairs], parents[:, pairs:]
        crossed = (cross < self.pc)[..., None]
        c1 = np.where(crossed, blx_crossover(p1, p2, u[:, 0], self.blx_alpha), p1)
        c2 = np.where(crossed, blx_crossover(p1, p2, u[:, 1], self.blx_alpha), p2)
        children = np.concatenate([c1, c2], axis=1)[:, :n]
        children = np.minimum(np.maximum(children, stack.lower), stack.upper)  # BLX may leave the box
        sigma = mutation_scale(t, stack.maxiter, self.mutation_sigma) * (stack.upper - stack.lower)
        return gaussian_mutation(children, mutate, z, self.pm, sigma, stack.lower, stack.upper)

    def tell(self, stack: IslandStack, candidates: np.ndarray, fitness: np.ndarray) -> None:
        """(mu + lambda): the n best of parents and children, parents first on ties."""
        stack.population, stack.fitness = keep_best(stack.population, stack.fitness, candidates, fitness)
