"""A map-like ``workers``' answers are counted and typed before any value is used."""

import itertools

import numpy as np
import pytest

from island_aoa import get_benchmark, minimize

BOUNDS = [(-5, 5)] * 3


def sphere(x):
    return float(np.dot(x, x))


def sphere_rows(X):
    return (X**2).sum(axis=1)


def short_by_one(fun, items):
    return list(map(fun, items))[:-1]


def long_by_one(fun, items):
    answers = list(map(fun, items))
    return answers + answers[:1]


def as_dict(fun, items):
    return {i: fun(x) for i, x in enumerate(items)}


def endless(fun, items):
    answers = list(map(fun, items))
    return itertools.cycle(answers)


OBJECTIVES = {
    "scalar": dict(fun=sphere, bounds=BOUNDS),
    "rows": dict(fun=sphere_rows, bounds=BOUNDS, vectorized="rows"),
    "problem": dict(fun=get_benchmark("F1", dim=3)),
}


@pytest.mark.parametrize("objective", sorted(OBJECTIVES))
@pytest.mark.parametrize(
    ("workers", "error", "match"),
    [
        (
            short_by_one,
            ValueError,
            r"workers\(fun, items\) returned (39|3) (values|blocks of values) for (40|4) items",
        ),
        (long_by_one, ValueError, r"returned more than (40|4) (values|blocks of values) for (40|4) items"),
        (endless, ValueError, r"returned more than (40|4)"),
        (as_dict, TypeError, r"workers\(fun, items\) returned \{.*\(dict\); expected (40|4)"),
        (lambda fun, items: None, TypeError, r"returned None \(NoneType\); expected"),
        (lambda fun, items: 7, TypeError, r"returned 7 \(int\); expected"),
        (lambda fun, items: "abc", TypeError, r"returned 'abc' \(str\); expected"),
    ],
    ids=["short", "long", "endless", "dict", "None", "int", "str"],
)
def test_a_wrong_number_or_kind_of_answers_is_an_error_naming_workers(objective, workers, error, match):
    kw = OBJECTIVES[objective]
    with pytest.raises(error, match=match):
        minimize(**kw, maxiter=3, seed=0, workers=workers)


def test_an_iterator_of_exactly_the_right_answers_is_taken():
    lazy = lambda fun, items: (fun(x) for x in items)  # noqa: E731
    a = minimize(sphere, BOUNDS, maxiter=5, seed=1, workers=lazy)
    b = minimize(sphere, BOUNDS, maxiter=5, seed=1)
    assert (a.fun, a.nfev) == (b.fun, b.nfev) and np.array_equal(a.x, b.x)


def test_a_block_of_the_wrong_shape_names_its_island():
    def bad_block(fun, items):
        blocks = list(map(fun, items))
        blocks[2] = blocks[2][:-1]
        return blocks

    with pytest.raises(ValueError, match=r"returned shape \(9,\) for 10 points \(island 2") as info:
        minimize(sphere_rows, BOUNDS, vectorized="rows", maxiter=3, seed=0, workers=bad_block)
    assert info.value.island == 2


def test_a_bad_value_through_a_map_names_its_island_as_workers_1_does():
    def bad(x):
        return None if x[0] > 0 else float(np.dot(x, x))

    with pytest.raises(TypeError, match=r"must return a real number") as here:
        minimize(bad, BOUNDS, maxiter=3, seed=0)
    with pytest.raises(TypeError, match=r"must return a real number .*\(island \d+, point \d+\)") as mapped:
        minimize(bad, BOUNDS, maxiter=3, seed=0, workers=map)
    assert here.value.island == 0 and mapped.value.island == 0


def test_an_integer_beyond_a_float_is_an_overflow_error_naming_the_objective():
    def huge(x):
        return 10**400

    for workers in (1, map):
        with pytest.raises(OverflowError, match=r"fun \(huge\) returned an integer of 401 digits") as info:
            minimize(huge, BOUNDS, maxiter=3, seed=0, workers=workers)
        assert info.value.island == 0
    with pytest.raises(OverflowError, match=r"returned an integer of 401 digits"):
        minimize(lambda X: [10**400] * X.shape[0], BOUNDS, vectorized="rows", maxiter=3, seed=0)


def test_a_scalar_objective_is_called_once_per_point_in_island_order_and_an_error_names_its_island():
    seen = []

    def logged(x):
        seen.append(x.copy())
        return float(np.dot(x, x))

    minimize(logged, BOUNDS, maxiter=2, seed=3)
    again = minimize(get_benchmark("F1", dim=3), maxiter=2, seed=3)
    assert len(seen) == again.nfev == 120  # once per point, none twice

    def fails_in_island_2(x):
        fails_in_island_2.calls += 1
        if fails_in_island_2.calls == 25:  # the 25th point: island 2's fifth (islands of 10)
            raise ArithmeticError("boom")
        return float(np.dot(x, x))

    fails_in_island_2.calls = 0
    with pytest.raises(ArithmeticError) as info:
        minimize(fails_in_island_2, BOUNDS, maxiter=2, seed=3)
    assert info.value.island == 2 and fails_in_island_2.calls == 25  # nothing evaluated again
