"""The public minimize(): results, budgets, reproducibility, callbacks, errors."""

import numpy as np
import pytest
from scipy.optimize import Bounds, OptimizeResult
from stacks import OneIslandAtATime

import island_aoa
from island_aoa import METHODS, Problem, minimize

BOUNDS = [(-5.0, 5.0)] * 4


def sphere(x):
    return float(np.sum(x**2))


def sphere_rows(X):
    return (X**2).sum(axis=1)


def same_result(a, b):
    np.testing.assert_array_equal(a.x, b.x)
    assert a.fun == b.fun and a.nfev == b.nfev and a.nit == b.nit
    np.testing.assert_array_equal(a.history, b.history)


def test_result_fields_and_convergence():
    res = minimize(sphere, BOUNDS, maxiter=100, seed=0)
    assert isinstance(res, OptimizeResult)
    assert res.x.shape == (4,) and res.fun == sphere(res.x)
    assert res.nit == 100 and res.history.shape == (100,)
    assert not res.success and res.status == 1 and "iterations" in res.message
    assert np.all(np.diff(res.history) <= 0) and res.history[-1] == res.fun
    assert res.fun < 1e-3


@pytest.mark.parametrize("method", sorted(METHODS))
def test_every_method_spends_pop_size_times_maxiter_plus_one_evaluations(method):
    calls = []

    def counted(X):
        calls.append(len(X))
        return sphere_rows(X)

    res = minimize(counted, BOUNDS, method=method, pop_size=40, maxiter=37, vectorized="rows", seed=1)
    assert res.nfev == sum(calls) == 40 * 38


def test_apaoa_and_aoa_spend_equal_budgets():
    a = minimize(sphere_rows, BOUNDS, method="apaoa", maxiter=50, vectorized="rows", seed=2)
    b = minimize(sphere_rows, BOUNDS, method="aoa", maxiter=50, vectorized="rows", seed=2)
    assert a.nfev == b.nfev == 40 * 51


def test_scalar_and_vectorized_and_problem_forms_agree():
    a = minimize(sphere, BOUNDS, maxiter=30, seed=5)
    b = minimize(sphere_rows, BOUNDS, maxiter=30, seed=5, vectorized="rows")
    c = minimize(Problem(sphere_rows, (np.full(4, -5.0), np.full(4, 5.0))), maxiter=30, seed=5)
    d = minimize(sphere, Bounds(-5 * np.ones(4), 5 * np.ones(4)), maxiter=30, seed=5)
    for other in (b, c, d):
        same_result(a, other)


def test_args_are_passed():
    def shifted(x, c):
        return float(np.sum((x - c) ** 2))

    a = minimize(shifted, BOUNDS, args=(1.0,), maxiter=20, seed=0)
    b = minimize(lambda x: shifted(x, 1.0), BOUNDS, maxiter=20, seed=0)
    same_result(a, b)
    assert a.fun == shifted(a.x, 1.0)


@pytest.mark.parametrize("method", sorted(METHODS))
def test_same_seed_identical_different_seed_different(method):
    a = minimize(sphere_rows, BOUNDS, method=method, maxiter=40, vectorized="rows", seed=11)
    b = minimize(sphere_rows, BOUNDS, method=method, maxiter=40, vectorized="rows", seed=11)
    c = minimize(sphere_rows, BOUNDS, method=method, maxiter=40, vectorized="rows", seed=12)
    same_result(a, b)
    assert not np.array_equal(a.x, c.x)
    assert not np.array_equal(a.history, c.history)


def test_seed_forms():
    a = minimize(sphere_rows, BOUNDS, maxiter=10, vectorized="rows", seed=np.random.SeedSequence(4))
    b = minimize(sphere_rows, BOUNDS, maxiter=10, vectorized="rows", seed=4)
    same_result(a, b)
    c = minimize(sphere_rows, BOUNDS, maxiter=10, vectorized="rows", seed=np.random.default_rng(4))
    d = minimize(sphere_rows, BOUNDS, maxiter=10, vectorized="rows", seed=np.random.default_rng(4))
    same_result(c, d)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("interval", [3, 10])
def test_stacked_backend_equals_one_island_per_stack(seed, interval):
    kw = dict(maxiter=45, migration_interval=interval, migrants=2, seed=seed, vectorized="rows")
    same_result(
        minimize(sphere_rows, BOUNDS, **kw), minimize(sphere_rows, BOUNDS, workers=OneIslandAtATime(), **kw)
    )


def test_migration_changes_the_run():
    kw = dict(maxiter=60, seed=3, vectorized="rows")
    a = minimize(sphere_rows, BOUNDS, migration_interval=5, **kw)
    b = minimize(sphere_rows, BOUNDS, migration_interval=1000, **kw)  # no exchange at all
    assert not np.array_equal(a.history, b.history)


def test_callback_every_epoch_and_early_stop():
    seen = []

    def callback(intermediate_result):
        seen.append((intermediate_result.nit, intermediate_result.fun, intermediate_result.nfev))
        return intermediate_result.nit >= 20

    res = minimize(
        sphere_rows, BOUNDS, maxiter=100, migration_interval=10, callback=callback, vectorized="rows", seed=0
    )
    assert [s[0] for s in seen] == [10, 20]
    assert res.nit == 20 and res.history.shape == (20,) and res.nfev == 40 * 21
    assert not res.success and res.status == 5 and res.message == "callback function requested stop early"
    assert seen[-1][1] == res.fun


def test_callback_stop_iteration():
    def callback(intermediate_result):
        raise StopIteration

    res = minimize(
        sphere_rows, BOUNDS, maxiter=100, migration_interval=10, callback=callback, vectorized="rows", seed=0
    )
    assert res.nit == 10 and not res.success and res.status == 5


def test_nan_and_inf_do_not_poison_the_run():
    def partly_bad(x):
        if x[0] > 2:
            return np.nan
        if x[1] > 2:
            return np.inf
        return sphere(x)

    res = minimize(partly_bad, BOUNDS, maxiter=50, seed=0)
    assert np.isfinite(res.fun) and res.status == 1
    assert res.x[0] <= 2 and res.x[1] <= 2
    assert np.all(np.isfinite(res.history))


def test_all_nan_objective_fails_cleanly():
    res = minimize(lambda x: np.nan, BOUNDS, maxiter=5, seed=0)
    assert not res.success and res.status == 6 and res.fun == np.inf and "finite" in res.message


def test_exception_in_objective_reaches_caller_with_island():
    class Boom(Exception):
        pass

    def bad(x):
        if x[0] > 4.0:
            raise Boom("too far")
        return sphere(x)

    with pytest.raises(Boom, match="too far") as info:
        minimize(bad, BOUNDS, maxiter=200, seed=0)
    assert info.value.island in range(4)


# ---- bad input ------------------------------------------------------------------


@pytest.mark.parametrize(
    "bounds, match",
    [
        ([(-1, 1, 2)] * 3, r"shape \(d, 2\)"),
        ([], r"shape \(d, 2\)"),
        ([(1.0, -1.0), (0, 1)], r"lower bound must be <= its upper bound \(equal holds .*\); dimension 0"),
        ([(0.0, 1.0), (3.0, 2.0)], "dimension 1"),
        ([(0.0, np.inf)], "finite"),
        ([(np.nan, 1.0)], "finite"),
        ("abc", "bounds"),
    ],
)
def test_bad_bounds(bounds, match):
    with pytest.raises(ValueError, match=match):
        minimize(sphere, bounds, maxiter=2)


def test_missing_bounds_for_a_function():
    with pytest.raises(ValueError, match="bounds is required"):
        minimize(sphere, maxiter=2)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        (dict(pop_size=6), ValueError, "pop_size must be a multiple of islands with at least 2"),
        (dict(pop_size=42), ValueError, r"pop_size=42 for islands=4 \(try pop_size=40 or 44\)"),
        (dict(pop_size=1, islands=1), ValueError, "pop_size must be an integer >= 2"),
        (dict(maxiter=-1), ValueError, "maxiter must be an integer >= 0"),
        (dict(maxiter=-3), ValueError, "maxiter"),
        (dict(maxiter=2.5), ValueError, "maxiter must be an integer >= 0 .*not a whole number"),
        (dict(maxiter="2"), TypeError, "maxiter must be an integer"),
        (dict(migration_interval=0), ValueError, "migration_interval must be an integer >= 1"),
        (dict(migrants=10), ValueError, r"migrants must be smaller than the island size \(10"),
        (dict(migrants=0), ValueError, "migrants must be an integer >= 1"),
        (dict(islands=0), ValueError, "islands must be an integer >= 1"),
        (dict(islands=True), TypeError, "islands"),
        (
            dict(method="pso2"),
            ValueError,
            "unknown method 'pso2'; known methods: " + ", ".join(sorted(METHODS)),
        ),
        (dict(seed=-1), ValueError, "seed"),
        (dict(seed="x"), TypeError, "seed"),
        (dict(callback=3), TypeError, "callback must be callable"),
        (dict(workers=1.5), TypeError, "workers"),
    ],
)
def test_bad_arguments(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        minimize(sphere, BOUNDS, **{"maxiter": 2, **kwargs})


def test_objective_returning_wrong_shape_or_non_number():
    with pytest.raises(ValueError, match=r"must return shape \(10,\) for an input of shape \(10, 4\)"):
        minimize(lambda X: X.sum(axis=1, keepdims=True), BOUNDS, vectorized="rows", maxiter=2)
    with pytest.raises(TypeError, match=r"fun \(<lambda>\) must return a real number"):
        minimize(lambda x: "abc", BOUNDS, maxiter=2)
    with pytest.raises(TypeError, match="must return a real number"):
        minimize(lambda x: x, BOUNDS, maxiter=2)
    with pytest.raises(TypeError, match="fun must be callable"):
        minimize(42, BOUNDS, maxiter=2)


def test_public_api():
    for name in ("minimize", "Problem", "METHODS", "AOA", "AOAParams"):
        assert hasattr(island_aoa, name)


def test_init_is_the_initial_population_island_by_island():
    rng = np.random.default_rng(3)
    init = rng.uniform(-5, 5, size=(40, 4))
    init[17] = [0.25, -0.5, 0.0, 1.0]  # island 1 (rows 10..19) starts with the best point
    res = minimize(sphere, BOUNDS, init=init, maxiter=1, seed=0, migration_interval=1)
    assert res.fun <= sphere(init[17]) and res.nfev == 80
    for backend in (1, OneIslandAtATime()):
        same_result(
            res, minimize(sphere, BOUNDS, init=init, maxiter=1, seed=0, migration_interval=1, workers=backend)
        )
    # the given members are evaluated: at iteration 0 the best is the best of init
    first = minimize(sphere, BOUNDS, init=init, maxiter=1, seed=0, callback=lambda intermediate_result: True)
    assert first.history[0] <= sphere(init[17])


@pytest.mark.parametrize(
    ("init", "match"),
    [
        (np.zeros((39, 4)), "shape"),
        (np.full((40, 4), 6.0), "row 0 .* within the bounds"),
        (np.where(np.eye(40, 4, k=-5) > 0, np.nan, 0.0), "row 5"),
    ],
)
def test_init_is_checked_before_the_run(init, match):
    with pytest.raises(ValueError, match=match):
        minimize(sphere, BOUNDS, init=init, seed=0)
