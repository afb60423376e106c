"""Ant colony optimisation for continuous domains (ACO_R) on the ask -> evaluate -> tell interface.

Socha & Dorigo, "Ant colony optimization for continuous domains", European
Journal of Operational Research 185 (2008) 1155-1173.

The pheromone is a solution archive of k solutions ranked by fitness (here
the island's ``population``, k = n).  An ant picks archive solution ``s_l``
with probability ``p_l = w_l / sum_r w_r``, where the Gaussian-kernel weight
of rank ``l`` (1 = best) is

    w_l = exp(-(l - 1)^2 / (2 q^2 k^2)) / (q k sqrt(2 pi)),

and samples each coordinate from a normal distribution with mean ``s_l^i``
and standard deviation

    sigma_l^i = xi * sum_e |s_e^i - s_l^i| / (k - 1).

n ants are sampled per iteration; the archive keeps the n best of archive and
ants.  Samples are clipped to the bounds.

The APAOA paper's Table 7 gives the *discrete* ACO's parameters (alpha = 1,
beta = 7, rho = 0.2, Q = 1).  Where they apply in ACO_R:

* alpha = 1 (pheromone exponent): holds as is; an archive solution is chosen
  with probability proportional to its weight, i.e. to the first power.
* beta = 7 (heuristic exponent): does not apply; ACO_R uses no heuristic
  information.
* rho = 0.2 (evaporation): no direct counterpart; its role, the speed of
  convergence, is played by xi (Socha & Dorigo draw this analogy), which has
  no formula in terms of rho; xi = 0.85 is kept from Socha & Dorigo.
* Q = 1 (deposit): does not apply; the archive update replaces deposit and
  evaporation, and the weights are normalised, so a deposit constant cancels.

q, the locality of the search, has no Table 7 counterpart.  Socha & Dorigo's
q = 1e-4 was tuned for 2 ants per iteration; with n ants per iteration it
sends every ant to the best solution.  The default q = 0.1 gives q k = 4 ranks
at k = 40, about the locality of the Yarpiz code's q = 0.5 with an archive of
10; see ``docs/baselines.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..island import IslandStack, Strategy
from .survival import keep_best

__all__ = ["ACOR", "acor_sample", "acor_select", "acor_sigma", "acor_weights"]


def acor_weights(k: int, q: float) -> np.ndarray:
    """Gaussian-kernel weights ``w_l`` of ranks ``l = 1..k`` (1 = best), shape (k,).

    Examples
    --------
    >>> w = acor_weights(3, 1.0)
    >>> np.allclose(w * 3 * np.sqrt(2 * np.pi), np.exp(-np.array([0, 1, 4]) / 18))
    True
    """
    rank = np.arange(k, dtype=float)  # l - 1
    qk = q * k
    return np.exp(-(rank**2) / (2.0 * qk**2)) / (qk * np.sqrt(2.0 * np.pi))


def acor_sigma(archive: np.ndarray, xi: float) -> np.ndarray:
    """Standard deviations ``sigma_l^i = xi * sum_e |s_e^i - s_l^i| / (k - 1)``.

    ``archive`` is ``(..., k, d)``; the result has the same shape.

    Examples
    --------
    >>> acor_sigma(np.array([[0.0], [1.0], [3.0]]), xi=1.0)
    array([[2. ],
           [1.5],
           [2.5]])
    """
    k = archive.shape[-2]
    distance = np.abs(archive[..., None, :, :] - archive[..., :, None, :]).sum(axis=-2)
    return xi * distance / (k - 1)


def acor_select(probabilities: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Roulette-wheel choice of archive ranks (0-based) from injected uniform ``u``.

    Rank ``l`` is chosen when ``u`` falls in ``[P_{l-1}, P_l)`` of the
    cumulative probabilities ``P``.

    Examples
    --------
    >>> acor_select(np.array([0.5, 0.3, 0.2]), np.array([0.0, 0.49, 0.5, 0.85, 0.999]))
    array([0, 0, 1, 2, 2])
    """
    cumulative = np.cumsum(probabilities)
    return np.minimum(np.searchsorted(cumulative, u, side="right"), probabilities.size - 1)


def acor_sample(
    archive: np.ndarray,
    sigma: np.ndarray,
    chosen: np.ndarray,
    z: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray:
    """New ants ``s_l + sigma_l z``, clipped to the bounds.

    Parameters
    ----------
    archive, sigma : ndarray, shape (..., k, d)
        The archive (sorted best first) and its standard deviations.
    chosen : ndarray of int, shape (..., m) or (..., m, d)
        The archive rank each ant samples around: one per ant, or one per
        (ant, coordinate).
    z : ndarray, shape (..., m, d)
        Standard normal numbers.
    lower, upper : ndarray, shape (d,)

    Examples
    --------
    >>> archive = np.array([[0.0, 0.0], [1.0, 3.0]])
    >>> acor_sample(archive, acor_sigma(archive, 1.0), np.array([1]), np.array([[1.0, -1.0]]),
    ...             lower=np.array([-5.0, -5.0]), upper=np.array([5.0, 5.0]))
    array([[2., 0.]])
    """
    if chosen.ndim == z.ndim - 1:
        chosen = np.broadcast_to(chosen[..., None], z.shape)
    mean = np.take_along_axis(archive, chosen, axis=-2)
    std = np.take_along_axis(sigma, chosen, axis=-2)
    out = mean + std * z
    return np.minimum(np.maximum(out, lower), upper)


@dataclass(frozen=True)
class ACOR(Strategy):
    """ACO_R with an archive of the island's size and as many ants per iteration.

    Parameters
    ----------
    q : float
        Locality of the search: the width, as a fraction of the archive, of
        the rank weights; small values favour the best-ranked solutions.
    xi : float
        Speed of convergence: the deviation's factor, "similar to the
        pheromone evaporation rate" (the higher, the slower the convergence).
    per_dimension : bool
        Choose the archive solution anew for every coordinate, as the Yarpiz
        ACO_R code does, instead of once per ant as Socha & Dorigo.

    Examples
    --------
    >>> import island_aoa
    >>> res = island_aoa.minimize(lambda X: (X ** 2).sum(axis=1), [(-5, 5)] * 5, method=ACOR(),
    ...                           maxiter=200, vectorized="rows", seed=0)
    >>> res.nfev, res.fun < 1e-8
    (8040, True)
    """

    q: float = 0.1
    xi: float = 0.85
    per_dimension: bool = False

    def __post_init__(self) -> None:
        if not self.q > 0:
            raise ValueError(f"q must be > 0; got {self.q!r}")
        if not self.xi > 0:
            raise ValueError(f"xi must be > 0; got {self.xi!r}")

    def ask(self, stack: IslandStack, t: int) -> np.ndarray:
        """Candidates ``(I, n, d)`` for iteration ``t``, each island drawing from its own generator."""
        islands = len(stack.rngs)
        k, d = stack.population.shape[1:]
        u = np.empty((islands, k, d) if self.per_dimension else (islands, k))
        z = np.empty((islands, k, d))
        for i, rng in enumerate(stack.rngs):
            rng.random(out=u[i])
            rng.standard_normal(out=z[i])
        # Migration puts members anywhere in the archive, so rank it afresh.
        order = np.argsort(stack.fitness, axis=1, kind="stable")
        archive = np.take_along_axis(stack.population, order[..., None], axis=1)
        weights = acor_weights(k, self.q)
        chosen = acor_select(weights / weights.sum(), u)
        return acor_sample(archive, acor_sigma(archive, self.xi), chosen, z, stack.lower, stack.upper)

    def tell(self, stack: IslandStack, candidates: np.ndarray, fitness: np.ndarray) -> None:
        """The archive keeps the n best of archive and ants, archive members first on ties."""
        stack.population, stack.fitness = keep_best(stack.population, stack.fitness, candidates, fitness)
