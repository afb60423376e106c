"""AOA and APAOA as a :class:`~island_aoa.island.Strategy`.

The equations of :mod:`island_aoa.aoa` applied to every island of a stack at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..aoa import AOAParams, adaptive_alpha, aoa_candidates, moa, mop
from ..island import IslandStack, Strategy

__all__ = ["AOA"]


@dataclass(frozen=True)
class AOA(Strategy):
    """AOA (fixed alpha) or, with ``params.adaptive_alpha``, the APAOA step.

    Examples
    --------
    >>> import island_aoa
    >>> res = island_aoa.minimize(island_aoa.get_benchmark("F1", dim=5), method=AOA(AOAParams(alpha=3.0)),
    ...                           maxiter=100, seed=0)
    >>> res.nfev
    4040
    """

    params: AOAParams = AOAParams()

    def ask(self, stack: IslandStack, t: int) -> np.ndarray:
        """Candidates ``(I, n, d)`` for iteration ``t``, each island drawing from its own generator."""
        islands, n, d = stack.population.shape
        # Per island, r1 (the phase) then one number that picks the operator
        # within the phase (r2 when exploring, r3 when exploiting: never both
        # for one coordinate), each island from its own generator.
        r = np.empty((islands, 2, n, d))
        for i, rng in enumerate(stack.rngs):
            rng.random(out=r[i])
        return self.ask_with(stack, t, r)

    def uniforms(self, stack: IslandStack) -> tuple[int, ...] | None:
        """``(2, n, d)``: r1, then the operator number, for every coordinate of every member.

        None for a subclass that overrides :meth:`ask` (its ask may draw otherwise).
        """
        return (2, *stack.population.shape[1:]) if type(self).ask is AOA.ask else None

    def ask_with(self, stack: IslandStack, t: int, uniforms: np.ndarray) -> np.ndarray:
        """The candidates of :meth:`ask` from the islands' numbers ``uniforms`` ``(I, 2, n, d)``."""
        return self.candidates(stack, t, uniforms, self.mop_values(stack, t))

    def mop_values(self, stack: IslandStack, t: int) -> float | np.ndarray:
        """MOP (eq. 2) at iteration ``t``: one number, or ``(I, n, 1)`` from the adaptive alpha (eqs. 5-6)."""
        p = self.params
        if p.adaptive_alpha:
            alpha = adaptive_alpha(stack.fitness, p.alpha_min, p.alpha_max, p.epsilon)[..., None]
            return mop(t, stack.maxiter, alpha)
        return mop(t, stack.maxiter, p.alpha)

    def candidates(
        self, stack: IslandStack, t: int, uniforms: np.ndarray, mop_value: float | np.ndarray
    ) -> np.ndarray:
        """The candidates (eqs. 3-4) at iteration ``t`` from ``uniforms`` ``(I, 2, n, d)`` and ``mop_value``."""
        p = self.params
        r1, r_op = uniforms[:, 0], uniforms[:, 1]
        return aoa_candidates(
            stack.best_ever_x[:, None, :],
            mop_value,
            moa(t, stack.maxiter, p.moa_min, p.moa_max),
            r1,
            r_op,
            r_op,
            stack.lower,
            stack.upper,
            p.mu,
            p.epsilon,
        )
