"""Particle swarm optimisation (PSO) on the ask -> evaluate -> tell interface.

Kennedy & Eberhart, "Particle swarm optimization", Proc. ICNN'95, IEEE (1995)
1942-1948; the inertia weight is from Shi & Eberhart, "A modified particle
swarm optimizer", Proc. IEEE ICEC (1998) 69-73.  The defaults follow the
APAOA paper's Table 7 (c1 = c2 = 1.5, w = 1) and, for what Table 7 leaves
open, Yarpiz's "Path Planning using PSO in MATLAB" (YPAP115), whose settings
match Table 7 exactly: inertia damping w_damp = 0.98 per iteration, velocity
clamp 0.1 of the range, velocity mirrored where a particle leaves the box.

``population``/``fitness`` hold each particle's personal best; the current
positions and velocities live in ``stack.extra`` (``"position"``,
``"velocity"``).  The choices are explained in ``docs/baselines.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..island import IslandStack, Strategy
from ..migration import Immigrants

__all__ = ["PSO", "inertia_weight", "pso_update"]


def inertia_weight(t: int, w: float, w_damp: float) -> float:
    """Inertia weight at iteration ``t`` (1-based): ``w * w_damp ** (t - 1)``."""
    return w * w_damp ** (t - 1)


def pso_update(
    x: np.ndarray,
    v: np.ndarray,
    pbest: np.ndarray,
    gbest: np.ndarray,
    r1: np.ndarray,
    r2: np.ndarray,
    w: float,
    c1: float,
    c2: float,
    vmax: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """One PSO move with injected uniform draws ``r1``, ``r2``.

    Parameters
    ----------
    x, v, pbest : ndarray, shape (..., n, d)
        Positions, velocities and personal bests.
    gbest : ndarray, shape (..., 1, d)
        The swarm's (island's) best position, broadcast over its particles.
    r1, r2 : ndarray, shape (..., n, d)
        Uniform [0, 1) numbers, one per (particle, dimension).
    w, c1, c2 : float
        Inertia weight, cognitive and social coefficients.
    vmax : ndarray, shape (d,)
        Velocity clamp: each component is kept in ``[-vmax, vmax]``.
    lower, upper : ndarray, shape (d,)
        The bounds.

    Returns
    -------
    x_new, v_new : ndarray, shape (..., n, d)
        ``v' = clip(w v + c1 r1 (pbest - x) + c2 r2 (gbest - x), -vmax, vmax)``,
        ``x' = x + v'``; where ``x'`` leaves the box, that component of the
        velocity is reversed and ``x'`` is clipped to the bound.

    Examples
    --------
    >>> import numpy as np
    >>> x, v = np.array([[0.0, 0.9]]), np.array([[0.1, 0.2]])
    >>> xn, vn = pso_update(x, v, pbest=np.array([[1.0, 1.0]]), gbest=np.array([[2.0, 1.0]]),
    ...                     r1=np.full((1, 2), 0.5), r2=np.full((1, 2), 0.5), w=1.0, c1=1.0, c2=1.0,
    ...                     vmax=np.array([1.0, 1.0]), lower=np.array([-1.0, -1.0]), upper=np.array([1.0, 1.0]))
    >>> xn, vn
    (array([[1., 1.]]), array([[ 1. , -0.3]]))
    """
    v_new = w * v + c1 * r1 * (pbest - x) + c2 * r2 * (gbest - x)
    v_new = np.minimum(np.maximum(v_new, -vmax), vmax)
    x_new = x + v_new
    outside = (x_new < lower) | (x_new > upper)
    v_new = np.where(outside, -v_new, v_new)  # velocity mirroring
    x_new = np.minimum(np.maximum(x_new, lower), upper)
    return x_new, v_new


@dataclass(frozen=True)
class PSO(Strategy):
    """Global-best PSO with a damped inertia weight.

    Parameters
    ----------
    c1, c2 : float
        Cognitive (personal-best) and social (island-best) coefficients.
    w : float
        Initial inertia weight.
    w_damp : float
        The inertia weight is multiplied by ``w_damp`` after every iteration.
    velocity_fraction : float
        The velocity clamp as a fraction of each dimension's range.

    Examples
    --------
    >>> import island_aoa
    >>> res = island_aoa.minimize(lambda X: (X ** 2).sum(axis=1), [(-5, 5)] * 5, method=PSO(w_damp=0.99),
    ...                           maxiter=200, vectorized="rows", seed=0)
    >>> res.nfev, res.fun < 1e-8
    (8040, True)
    """

    c1: float = 1.5
    c2: float = 1.5
    w: float = 1.0
    w_damp: float = 0.98
    velocity_fraction: float = 0.1

    def __post_init__(self) -> None:
        if not (self.c1 >= 0 and self.c2 >= 0):
            raise ValueError(f"c1 and c2 must be >= 0; got c1={self.c1!r}, c2={self.c2!r}")
        if not self.w >= 0:
            raise ValueError(f"w must be >= 0; got {self.w!r}")
        if not 0 < self.w_damp <= 1:
            raise ValueError(f"w_damp must be in (0, 1]; got {self.w_damp!r}")
        if not self.velocity_fraction > 0:
            raise ValueError(f"velocity_fraction must be > 0; got {self.velocity_fraction!r}")

    def initialize(self, stack: IslandStack) -> None:
        """Personal bests start as the initial population, velocities at zero."""
        # The initial population is both the particles and their personal bests;
        # particles start at rest, as in the Yarpiz code.
        stack.extra["position"] = stack.population.copy()
        stack.extra["velocity"] = np.zeros_like(stack.population)

    def state_shapes(self, islands: int, n: int, d: int) -> dict[str, tuple[int, ...]]:
        """The particles' positions and velocities, ``(islands, n, d)`` each."""
        return {"position": (islands, n, d), "velocity": (islands, n, d)}

    def ask(self, stack: IslandStack, t: int) -> np.ndarray:
        """Candidates ``(I, n, d)`` for iteration ``t``: the particles moved by their new velocities."""
        n, d = stack.population.shape[1:]
        r = np.empty((len(stack.rngs), 2, n, d))
        for i, rng in enumerate(stack.rngs):
            rng.random(out=r[i])
        x, v = pso_update(
            stack.extra["position"],
            stack.extra["velocity"],
            stack.population,
            stack.best_ever_x[:, None, :],
            r[:, 0],
            r[:, 1],
            inertia_weight(t, self.w, self.w_damp),
            self.c1,
            self.c2,
            self.velocity_fraction * (stack.upper - stack.lower),
            stack.lower,
            stack.upper,
        )
        # The move is the swarm's state whatever the evaluation says; the
        # inherited greedy tell then updates the personal bests (strictly
        # better only).
        stack.extra["position"] = x
        stack.extra["velocity"] = v
        return x

    def replace(
        self, stack: IslandStack, island: int, rows: np.ndarray | slice, migrants: Immigrants
    ) -> None:
        """A migrant becomes a particle at rest whose personal best is where it stands."""
        super().replace(stack, island, rows, migrants)
        stack.extra["position"][island, rows] = migrants.x
        stack.extra["velocity"][island, rows] = 0.0
