"""Survivor selection shared by the strategies that keep the best of parents and children (GA, ACO_R)."""

from __future__ import annotations

import numpy as np

__all__ = ["keep_best"]


def keep_best(
    population: np.ndarray, fitness: np.ndarray, candidates: np.ndarray, candidate_fitness: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The ``n`` best of ``population`` and ``candidates`` per island; on a tie the older first.

    ``population`` is ``(..., n, d)`` and ``candidates`` ``(..., m, d)``; the
    result is ``(..., n, d)`` sorted best first, with its fitness.
    """
    n = population.shape[-2]
    x = np.concatenate([population, candidates], axis=-2)
    f = np.concatenate([fitness, candidate_fitness], axis=-1)
    order = np.argsort(f, axis=-1, kind="stable")[..., :n]
    return np.take_along_axis(x, order[..., None], axis=-2), np.take_along_axis(f, order, axis=-1)
