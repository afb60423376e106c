"""Small problems and island stacks shared by the island and strategy tests."""

import numpy as np

from island_aoa import Problem
from island_aoa.backends import Backend
from island_aoa.island import (  # noqa: F401 (re-exported for the tests)
    IslandStack,
    advance_stack,
    init_stack,
    island_reports,
    split_stack,
    stack_islands,
)


def sphere(X):
    return (X**2).sum(axis=1)


def noisy_sphere(X, rng):
    return (X**2).sum(axis=1) + rng.random(X.shape[0])


SPHERE = Problem(sphere, bounds=(np.full(6, -5.0), np.full(6, 5.0)))
NOISY = Problem(noisy_sphere, bounds=(np.full(6, -5.0), np.full(6, 5.0)), noisy=True)


def make(problem, strategy, islands=4, size=10, maxiter=60, seed=3):
    """A stack of ``islands`` islands of ``size``, seeded from ``seed``."""
    seeds = np.random.SeedSequence(seed).spawn(islands)
    return init_stack(problem, strategy, range(islands), seeds, size, maxiter)


def assert_same_stack(a, b):
    """Every array and the island ids and extra state of two stacks are equal."""
    for name in ("population", "fitness", "best_ever_x", "best_ever_f", "nfev"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.ids == b.ids and a.extra.keys() == b.extra.keys()
    for k in a.extra:
        np.testing.assert_array_equal(a.extra[k], b.extra[k])


class OneIslandAtATime(Backend):
    """A test backend: each island in its own stack, as one process per island would hold it."""

    def start(self, spec):
        self.args = spec.problem, spec.strategy, spec.report_size
        self.stacks = [
            init_stack(
                spec.problem, spec.strategy, [i], [s], spec.island_size, spec.maxiter, spec.initial_of([i])
            )
            for i, s in enumerate(spec.seeds)
        ]
        return [island_reports(s, np.empty((1, 0)), spec.report_size)[0] for s in self.stacks]

    def advance(self, iterations, immigrants):
        problem, strategy, migrants = self.args
        return [advance_stack(s, problem, strategy, iterations, immigrants, migrants)[0] for s in self.stacks]
