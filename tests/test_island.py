"""Islands: stacked == one at a time, greedy replacement, migrants, budgets."""

import numpy as np
import pytest
from stacks import NOISY, SPHERE, assert_same_stack, make, split_stack, stack_islands

from island_aoa import AOA, METHODS, AOAParams, Problem
from island_aoa.island import Immigrants, advance_stack, apply_immigrants, island_reports

STRATEGIES = {"aoa": AOA(AOAParams()), "apaoa": AOA(AOAParams(adaptive_alpha=True))}


@pytest.mark.parametrize("problem", [SPHERE, NOISY], ids=["sphere", "noisy"])
@pytest.mark.parametrize("name", sorted(METHODS))
def test_stacked_islands_equal_islands_advanced_one_by_one(problem, name):
    strategy = METHODS[name].strategy
    stacked = make(problem, strategy)
    alone = split_stack(make(problem, strategy))
    immigrants = {2: [Immigrants(np.zeros((1, 6)), np.zeros(1))]}
    for epoch in range(3):
        reports = advance_stack(stacked, problem, strategy, 20, immigrants if epoch == 1 else None)
        single = [
            advance_stack(s, problem, strategy, 20, immigrants if epoch == 1 else None)[0] for s in alone
        ]
        for r, q in zip(reports, single, strict=True):
            np.testing.assert_array_equal(r.history, q.history)
            np.testing.assert_array_equal(r.best_x, q.best_x)
            assert r.nfev == q.nfev
    assert_same_stack(stacked, stack_islands(alone))


def test_split_then_stack_round_trip():
    stack = make(SPHERE, STRATEGIES["apaoa"])
    assert_same_stack(stack, stack_islands(split_stack(stack)))


def test_greedy_replacement_is_strict():
    strategy = STRATEGIES["aoa"]
    stack = make(SPHERE, strategy, islands=1, size=4)
    before = stack.population.copy()
    candidates = before + 1.0
    fitness = stack.fitness.copy()
    fitness[0, 0] -= 1.0  # strictly better: replaced
    # equal fitness (all others): kept
    strategy.tell(stack, candidates, fitness)
    np.testing.assert_array_equal(stack.population[0, 0], candidates[0, 0])
    np.testing.assert_array_equal(stack.population[0, 1:], before[0, 1:])


def test_best_so_far_history_is_monotone_and_counts_evaluations():
    stack = make(SPHERE, STRATEGIES["apaoa"], islands=2, size=5, maxiter=30)
    assert list(stack.nfev) == [5, 5]
    reports = advance_stack(stack, SPHERE, STRATEGIES["apaoa"], 30)
    for r in reports:
        assert r.history.shape == (30,)
        assert np.all(np.diff(r.history) <= 0)
        assert r.nfev == 5 * 31
        assert r.best_f[0] == r.history[-1]


def test_migrants_replace_the_worst_in_order():
    strategy = STRATEGIES["aoa"]
    stack = make(SPHERE, strategy, islands=2, size=5)
    worst_two = np.argsort(stack.fitness[1])[-2:]
    keep = np.argsort(stack.fitness[1])[:3]
    kept = stack.population[1, keep].copy()
    local = Immigrants(np.full((1, 6), 0.5), np.array([1.5]))
    glob = Immigrants(np.zeros((1, 6)), np.array([0.0]))
    apply_immigrants(stack, strategy, {1: [local, glob]})
    # the local migrant replaced the worst; the global best then replaced the next worst
    assert set(np.flatnonzero(stack.fitness[1] == 1.5)) | set(np.flatnonzero(stack.fitness[1] == 0.0)) == set(
        worst_two
    )
    np.testing.assert_array_equal(stack.population[1, keep], kept)
    assert stack.best_ever_f[1] == 0.0
    np.testing.assert_array_equal(stack.best_ever_x[1], np.zeros(6))


def test_nan_ranks_worst_and_never_becomes_best():
    def half_nan(X):
        f = (X**2).sum(axis=1)
        f[X[:, 0] > 0] = np.nan
        return f

    problem = Problem(half_nan, bounds=(np.full(3, -1.0), np.full(3, 1.0)))
    stack = make(problem, STRATEGIES["apaoa"], islands=2, size=8, maxiter=20)
    advance_stack(stack, problem, STRATEGIES["apaoa"], 20)
    assert not np.isnan(stack.fitness).any()
    assert np.all(np.isfinite(stack.best_ever_f))
    assert np.all(stack.best_ever_x[:, 0] <= 0)


@pytest.mark.parametrize("name", sorted(METHODS))
def test_ask_returns_a_fresh_array_and_reports_share_nothing_with_the_stack(name):
    # an objective may keep the points it was given; the stack is updated in place
    strategy = METHODS[name].strategy
    stack = make(SPHERE, strategy, islands=2, size=6)
    first = strategy.ask(stack, 1)
    kept = first.copy()
    reports = advance_stack(stack, SPHERE, strategy, 5, report_size=2)
    np.testing.assert_array_equal(first, kept)
    snapshot = [(r.best_x.copy(), r.best_f.copy(), r.history.copy()) for r in reports]
    advance_stack(stack, SPHERE, strategy, 5)
    stack.population[:] = 0.0
    for r, (x, f, h) in zip(reports, snapshot, strict=True):
        np.testing.assert_array_equal(r.best_x, x)
        np.testing.assert_array_equal(r.best_f, f)
        np.testing.assert_array_equal(r.history, h)


def test_best_ever_is_the_best_so_far_and_a_report_the_current_best():
    strategy = STRATEGIES["apaoa"]
    stack = make(SPHERE, strategy, islands=2, size=5)
    reports = advance_stack(stack, SPHERE, strategy, 10, report_size=3)
    for i, r in enumerate(reports):
        assert stack.best_ever_f[i] == r.history[-1] == r.best_f[0]
        np.testing.assert_array_equal(stack.best_ever_x[i], r.best_x[0])
        assert np.all(np.diff(r.best_f) >= 0) and r.best_x.shape == (3, 6)
    # a migrant worse than the whole island replaces its worst: the best ever is unchanged
    before = stack.best_ever_f.copy()
    apply_immigrants(stack, strategy, {0: [Immigrants(np.full((1, 6), 4.0), np.array([96.0]))]})
    np.testing.assert_array_equal(stack.best_ever_f, before)
    assert island_reports(stack, np.empty((2, 0)), 1)[0].best_f[0] == before[0]
