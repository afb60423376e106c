"""Tests of the F1–F23 benchmark suite: values, minima, noise, shifts, pickling."""

import math
import pickle

import numpy as np
import pytest
from scipy.optimize import minimize

from island_aoa.benchmarks import (
    BENCHMARK_INFO,
    BENCHMARKS,
    get_benchmark,
    quartic,
    random_shift,
)
from island_aoa.problem import Problem

NAMES = list(BENCHMARKS)
FIXED = [name for name in NAMES if not BENCHMARK_INFO[name].scalable]


class ZeroNoise:
    """A stand-in generator whose uniform draws are all 0: F7 without noise."""

    def random(self, size=None):
        return np.zeros(size)


def evaluate(problem, X, rng=None):
    """Evaluate with a seeded generator for the noisy problem, so tests are repeatable."""
    if problem.noisy and rng is None:
        rng = np.random.default_rng(1)
    return problem.evaluate(X, rng)


def uniform_points(problem, n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(problem.lower, problem.upper, size=(n, problem.dim))


def close_to_minimum(value, f_min):
    # 1e-12 relative, or absolute where f_min = 0; values may undershoot by rounding.
    return abs(value - f_min) <= 1e-12 * max(1.0, abs(f_min))


# ---------------------------------------------------------------------------
# Plain-loop references written from the standard definitions (Yao et al. 1999)
# ---------------------------------------------------------------------------


def _u(x, a, k, m):
    return k * (x - a) ** m if x > a else (k * (-x - a) ** m if x < -a else 0.0)


FOXHOLES = [(a1, a2) for a2 in (-32, -16, 0, 16, 32) for a1 in (-32, -16, 0, 16, 32)]
KOWALIK_A = [0.1957, 0.1947, 0.1735, 0.16, 0.0844, 0.0627, 0.0456, 0.0342, 0.0323, 0.0235, 0.0246]
KOWALIK_B = [1 / v for v in (0.25, 0.5, 1, 2, 4, 6, 8, 10, 12, 14, 16)]
HARTMANN_C = [1.0, 1.2, 3.0, 3.2]
HARTMANN_3 = (
    [[3, 10, 30], [0.1, 10, 35], [3, 10, 30], [0.1, 10, 35]],
    [[0.3689, 0.117, 0.2673], [0.4699, 0.4387, 0.747], [0.1091, 0.8732, 0.5547], [0.03815, 0.5743, 0.8828]],
)
HARTMANN_6 = (
    [
        [10, 3, 17, 3.5, 1.7, 8],
        [0.05, 10, 17, 0.1, 8, 14],
        [3, 3.5, 1.7, 10, 17, 8],
        [17, 8, 0.05, 10, 0.1, 14],
    ],
    [
        [0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886],
        [0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991],
        [0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650],
        [0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381],
    ],
)
SHEKEL_A = [
    [4] * 4,
    [1] * 4,
    [8] * 4,
    [6] * 4,
    [3, 7, 3, 7],
    [2, 9, 2, 9],
    [5, 5, 3, 3],
    [8, 1, 8, 1],
    [6, 2, 6, 2],
    [7, 3.6, 7, 3.6],
]
SHEKEL_C = [0.1, 0.2, 0.2, 0.4, 0.4, 0.6, 0.3, 0.7, 0.5, 0.5]


def _hartmann(x, a, p):
    return -sum(
        c * math.exp(-sum(a[i][j] * (x[j] - p[i][j]) ** 2 for j in range(len(x))))
        for i, c in enumerate(HARTMANN_C)
    )


def _shekel(x, m):
    return -sum(1 / (sum((x[j] - SHEKEL_A[i][j]) ** 2 for j in range(4)) + SHEKEL_C[i]) for i in range(m))


def _penalized_1(x):
    n = len(x)
    y = [1 + (v + 1) / 4 for v in x]
    core = 10 * math.sin(math.pi * y[0]) ** 2 + (y[-1] - 1) ** 2
    core += sum((y[i] - 1) ** 2 * (1 + 10 * math.sin(math.pi * y[i + 1]) ** 2) for i in range(n - 1))
    return math.pi / n * core + sum(_u(v, 10, 100, 4) for v in x)


def _penalized_2(x):
    n = len(x)
    core = math.sin(3 * math.pi * x[0]) ** 2 + (x[-1] - 1) ** 2 * (1 + math.sin(2 * math.pi * x[-1]) ** 2)
    core += sum((x[i] - 1) ** 2 * (1 + math.sin(3 * math.pi * x[i + 1]) ** 2) for i in range(n - 1))
    return 0.1 * core + sum(_u(v, 5, 100, 4) for v in x)


def _goldstein_price(x):
    x1, x2 = x
    return (1 + (x1 + x2 + 1) ** 2 * (19 - 14 * x1 + 3 * x1**2 - 14 * x2 + 6 * x1 * x2 + 3 * x2**2)) * (
        30 + (2 * x1 - 3 * x2) ** 2 * (18 - 32 * x1 + 12 * x1**2 + 48 * x2 - 36 * x1 * x2 + 27 * x2**2)
    )


REFERENCE = {
    "F1": lambda x: sum(v * v for v in x),
    "F2": lambda x: sum(abs(v) for v in x) + math.prod(abs(v) for v in x),
    "F3": lambda x: sum(sum(x[: i + 1]) ** 2 for i in range(len(x))),
    "F4": lambda x: max(abs(v) for v in x),
    "F5": lambda x: sum(100 * (x[i + 1] - x[i] ** 2) ** 2 + (x[i] - 1) ** 2 for i in range(len(x) - 1)),
    "F6": lambda x: sum(math.floor(v + 0.5) ** 2 for v in x),
    "F7": lambda x: sum((i + 1) * v**4 for i, v in enumerate(x)),  # noise-free part
    "F8": lambda x: sum(-v * math.sin(math.sqrt(abs(v))) for v in x),
    "F9": lambda x: sum(v * v - 10 * math.cos(2 * math.pi * v) + 10 for v in x),
    "F10": lambda x: (
        -20 * math.exp(-0.2 * math.sqrt(sum(v * v for v in x) / len(x)))
        - math.exp(sum(math.cos(2 * math.pi * v) for v in x) / len(x))
        + 20
        + math.e
    ),
    "F11": lambda x: (
        sum(v * v for v in x) / 4000 - math.prod(math.cos(v / math.sqrt(i + 1)) for i, v in enumerate(x)) + 1
    ),
    "F12": _penalized_1,
    "F13": _penalized_2,
    "F14": lambda x: (
        1
        / (
            1 / 500
            + sum(1 / (j + 1 + (x[0] - a1) ** 6 + (x[1] - a2) ** 6) for j, (a1, a2) in enumerate(FOXHOLES))
        )
    ),
    "F15": lambda x: sum(
        (a - x[0] * (b * b + b * x[1]) / (b * b + b * x[2] + x[3])) ** 2
        for a, b in zip(KOWALIK_A, KOWALIK_B, strict=True)
    ),
    "F16": lambda x: (
        4 * x[0] ** 2 - 2.1 * x[0] ** 4 + x[0] ** 6 / 3 + x[0] * x[1] - 4 * x[1] ** 2 + 4 * x[1] ** 4
    ),
    "F17": lambda x: (
        (x[1] - 5.1 / (4 * math.pi**2) * x[0] ** 2 + 5 / math.pi * x[0] - 6) ** 2
        + 10 * (1 - 1 / (8 * math.pi)) * math.cos(x[0])
        + 10
    ),
    "F18": _goldstein_price,
    "F19": lambda x: _hartmann(x, *HARTMANN_3),
    "F20": lambda x: _hartmann(x, *HARTMANN_6),
    "F21": lambda x: _shekel(x, 5),
    "F22": lambda x: _shekel(x, 7),
    "F23": lambda x: _shekel(x, 10),
}


def test_registry_holds_f1_to_f23_at_the_papers_dimensions():
    assert NAMES == [f"F{i}" for i in range(1, 24)]
    assert list(BENCHMARK_INFO) == NAMES
    expected = {
        **{f"F{i}": 30 for i in range(1, 14)},
        "F14": 2,
        "F15": 4,
        "F16": 2,
        "F17": 2,
        "F18": 2,
        "F19": 3,
        "F20": 6,
        "F21": 4,
        "F22": 4,
        "F23": 4,
    }
    assert {name: p.dim for name, p in BENCHMARKS.items()} == expected
    assert all(isinstance(p, Problem) and p.name == name for name, p in BENCHMARKS.items())
    kinds = {name: info.kind for name, info in BENCHMARK_INFO.items()}
    assert {kinds[f"F{i}"] for i in range(1, 8)} == {"unimodal"}
    assert {kinds[f"F{i}"] for i in range(8, 14)} == {"multimodal"}
    assert {kinds[f"F{i}"] for i in range(14, 24)} == {"fixed-dimension multimodal"}
    assert [name for name, p in BENCHMARKS.items() if p.noisy] == ["F7"]


def test_standard_boxes():
    # The standard ranges, not the paper's typeset F7 [-128, 128], F14 [-65, 65], F17 [-5, 5].
    assert BENCHMARKS["F7"].upper[0] == 1.28
    assert BENCHMARKS["F14"].upper[0] == 65.536
    np.testing.assert_array_equal(BENCHMARKS["F17"].lower, [-5.0, 0.0])
    np.testing.assert_array_equal(BENCHMARKS["F17"].upper, [10.0, 15.0])


@pytest.mark.parametrize("name", NAMES)
def test_matches_a_plain_loop_reference(name):
    problem = get_benchmark(name, dim=None if name in FIXED else 5)
    X = uniform_points(problem, 4, seed=3)
    X[0] = problem.x_min
    values = problem.evaluate(X, ZeroNoise())
    expected = [REFERENCE[name](list(x)) for x in X]
    np.testing.assert_allclose(values, expected, rtol=1e-12, atol=1e-12)


def test_hand_computed_values():
    assert get_benchmark("F2", 2).evaluate(np.array([[1.0, -2.0]]))[0] == 5.0
    assert get_benchmark("F3", 3).evaluate(np.array([[1.0, 2.0, 3.0]]))[0] == 46.0
    assert get_benchmark("F4", 3).evaluate(np.array([[1.0, -7.0, 3.0]]))[0] == 7.0
    # floor(0.4 + .5) = 0, floor(0.6 + .5) = 1, floor(-1.6 + .5) = -2
    assert get_benchmark("F6", 3).evaluate(np.array([[0.4, 0.6, -1.6]]))[0] == 5.0
    # one coordinate at 2 (y = 1.75) and one at -1 (y = 1); no penalty inside [-10, 10]
    expected = np.pi / 2 * (10 * np.sin(1.75 * np.pi) ** 2 + 0.75**2 * (1 + 10 * np.sin(np.pi) ** 2))
    assert get_benchmark("F12", 2).evaluate(np.array([[2.0, -1.0]]))[0] == pytest.approx(expected, rel=1e-14)
    # the penalty u(x, 10, 100, 4) at x = 12 is 100 * 2^4 = 1600
    assert get_benchmark("F12", 1).evaluate(np.array([[12.0]]))[0] == pytest.approx(
        np.pi * (10 * np.sin(np.pi * 4.25) ** 2 + 3.25**2) + 1600, rel=1e-14
    )
    assert get_benchmark("F18").evaluate(np.array([[0.0, 0.0]]))[0] == 600.0


@pytest.mark.parametrize("name", NAMES)
def test_value_at_the_known_minimiser(name):
    problem = BENCHMARKS[name]
    assert np.all(problem.lower <= problem.x_min) and np.all(problem.x_min <= problem.upper)
    value = problem.evaluate(problem.x_min[None, :], ZeroNoise())[0]
    assert close_to_minimum(value, problem.f_min), (value, problem.f_min)


@pytest.mark.parametrize("name", FIXED)
def test_every_listed_minimiser_attains_f_min(name):
    problem = BENCHMARKS[name]
    minimisers = np.array(BENCHMARK_INFO[name].minimisers)
    np.testing.assert_array_equal(minimisers[0], problem.x_min)
    for value in problem.evaluate(minimisers):
        assert close_to_minimum(value, problem.f_min)


@pytest.mark.parametrize("name", FIXED + ["F8"])
def test_polishing_from_the_minimiser_finds_nothing_lower(name):
    # The stored minimisers are numerical; a local search started there must not improve them.
    problem = get_benchmark(name, dim=3 if name == "F8" else None)
    x_min = problem.x_min
    simplex = x_min + np.vstack([np.zeros(problem.dim), 1e-5 * np.eye(problem.dim)])
    result = minimize(
        lambda x: problem.evaluate(x[None, :])[0],
        x_min,
        method="Nelder-Mead",
        options={"initial_simplex": simplex, "xatol": 1e-12, "fatol": 1e-15},
    )
    assert result.fun >= problem.f_min - 1e-12 * max(1.0, abs(problem.f_min))
    np.testing.assert_allclose(result.x, x_min, atol=1e-6)


def test_f7_at_its_minimiser_is_noise_only():
    problem = BENCHMARKS["F7"]
    values = problem.evaluate(np.tile(problem.x_min, (1000, 1)), np.random.default_rng(5))
    assert np.all(values >= problem.f_min) and np.all(values < problem.f_min + 1.0)
    assert values.std() > 0.2  # the noise is really uniform on [0, 1), not constant
    np.testing.assert_array_equal(quartic(problem.x_min[None, :]), [0.0])


def test_f8_minimum_scales_with_dimension():
    for dim in (1, 2, 10, 30):
        problem = get_benchmark("F8", dim)
        assert problem.f_min == pytest.approx(-418.9828872724337 * dim, rel=1e-15)
        np.testing.assert_array_equal(problem.x_min, np.full(dim, 420.96874635998205))
        assert close_to_minimum(problem.evaluate(problem.x_min[None, :])[0], problem.f_min)


@pytest.mark.parametrize("name", NAMES)
def test_shape_and_row_independence(name):
    problem = BENCHMARKS[name]
    X = uniform_points(problem, 9, seed=11)
    stacked = evaluate(problem, X, np.random.default_rng(2))
    assert stacked.shape == (9,) and stacked.dtype == np.float64
    rng = np.random.default_rng(2)  # the noisy problem draws one value per row, in order
    one_by_one = np.concatenate([evaluate(problem, X[i : i + 1], rng) for i in range(len(X))])
    np.testing.assert_array_equal(stacked, one_by_one)
    fortran_ordered = evaluate(problem, np.asfortranarray(X), np.random.default_rng(2))
    np.testing.assert_array_equal(stacked, fortran_ordered)


@pytest.mark.parametrize("name", NAMES)
def test_never_below_f_min_on_random_points(name):
    problem = BENCHMARKS[name]
    X = uniform_points(problem, 2000, seed=int(name[1:]))
    values = evaluate(problem, X)
    assert np.all(values >= problem.f_min - 1e-12 * max(1.0, abs(problem.f_min)))


def test_objectives_reject_other_shapes():
    with pytest.raises(ValueError, match=r"six_hump_camel \(F16\) is defined for 2 variables"):
        BENCHMARKS["F16"].evaluate(np.zeros((3, 4)))
    with pytest.raises(ValueError, match=r"one point per row; got shape \(30,\)"):
        BENCHMARKS["F1"].evaluate(np.zeros(30))


# ---------------------------------------------------------------------------
# F7's noise comes from the generator it is given
# ---------------------------------------------------------------------------


def test_f7_noise_comes_from_the_passed_generator_only():
    problem = BENCHMARKS["F7"]
    X = uniform_points(problem, 50, seed=0)
    state = np.random.get_state()  # noqa: NPY002 (the global state must stay untouched)
    first = problem.evaluate(X, np.random.default_rng(42))
    again = problem.evaluate(X, np.random.default_rng(42))
    other = problem.evaluate(X, np.random.default_rng(43))
    without = problem.evaluate(X)  # the problem's own default generator
    after = np.random.get_state()  # noqa: NPY002
    np.testing.assert_array_equal(first, again)
    assert not np.any(first == other)
    assert np.all(np.isfinite(without))
    assert state[0] == after[0] and state[2:] == after[2:]
    np.testing.assert_array_equal(state[1], after[1])
    np.testing.assert_allclose(first - quartic(X), np.random.default_rng(42).random(50), rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------
# Argument checking
# ---------------------------------------------------------------------------


def test_names_are_case_insensitive():
    assert get_benchmark("f9").name == "F9"


@pytest.mark.parametrize("name", ["F0", "F24", "sphere", "", 9, None])
def test_unknown_name_lists_the_known_ones(name):
    with pytest.raises(ValueError, match=r"name: unknown benchmark .*F1, F2, .*F23"):
        get_benchmark(name)


@pytest.mark.parametrize("dim", [0, -3, 2.5, 30.0, "30", True])
def test_bad_dim(dim):
    with pytest.raises(ValueError, match=r"dim must be None or an integer >= 1"):
        get_benchmark("F1", dim)


def test_fixed_dimension_function_accepts_only_its_own_dimension():
    assert get_benchmark("F20", 6).dim == 6
    assert get_benchmark("F20", np.int64(6)).dim == 6
    with pytest.raises(ValueError, match=r"dim: F16 .* fixed dimension 2; dim must be None or 2, got 30"):
        get_benchmark("F16", 30)


def test_rosenbrock_needs_two_dimensions():
    assert get_benchmark("F5", 2).dim == 2
    with pytest.raises(ValueError, match=r"F5 .* needs dim >= 2"):
        get_benchmark("F5", 1)


def test_scalable_dimension():
    problem = get_benchmark("F10", np.int32(7))
    assert problem.dim == 7 and problem.x_min.shape == (7,)
    assert problem.evaluate(uniform_points(problem, 3, seed=1)).shape == (3,)


# ---------------------------------------------------------------------------
# Shifts
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_shift_moves_the_minimiser(name):
    base = BENCHMARKS[name]
    shift = random_shift(name, None, np.random.default_rng(8))
    shifted = get_benchmark(name, shift=shift)
    np.testing.assert_array_equal(shifted.x_min, base.x_min + shift)
    np.testing.assert_array_equal(shifted.lower, base.lower)
    np.testing.assert_array_equal(shifted.upper, base.upper)
    assert shifted.f_min == base.f_min and shifted.noisy == base.noisy
    assert close_to_minimum(shifted.evaluate(shifted.x_min[None, :], ZeroNoise())[0], shifted.f_min)
    X = uniform_points(base, 5, seed=4)
    np.testing.assert_array_equal(shifted.evaluate(X, ZeroNoise()), base.evaluate(X - shift, ZeroNoise()))
    values = evaluate(shifted, uniform_points(base, 500, seed=6))
    assert np.all(values >= shifted.f_min - 1e-12 * max(1.0, abs(shifted.f_min)))


def test_random_shift_keeps_the_optimum_in_the_inner_box():
    rng = np.random.default_rng(3)
    for fraction in (0.1, 0.8, 1.0):
        shifts = np.array([random_shift("F17", None, rng, fraction) for _ in range(200)])
        problem = BENCHMARKS["F17"]
        centre, half_width = (problem.lower + problem.upper) / 2, (problem.upper - problem.lower) / 2
        assert np.all(np.abs(problem.x_min + shifts - centre) <= fraction * half_width)
    np.testing.assert_array_equal(random_shift("F3", 4, 17), random_shift("F3", 4, np.random.default_rng(17)))
    assert not np.array_equal(random_shift("F3", 4, 17), random_shift("F3", 4, 18))


def test_f8_shift_is_limited_to_where_f_min_is_a_lower_bound():
    # Beyond x = -525.0963 the term -x sin(sqrt|x|) falls below -418.98..., so a
    # shift of +30 would let points near the lower bound score below f_min.
    assert BENCHMARKS["F8"].evaluate(np.array([[-530.0]]) * np.ones((1, 30)))[0] < BENCHMARKS["F8"].f_min
    with pytest.raises(
        ValueError, match=r"shift\[0\] = 30 is too large for F8 .* must lie in \[-166.2994, 25.0962\]"
    ):
        get_benchmark("F8", 2, shift=[30.0, 0.0])
    shifted = get_benchmark("F8", 2, shift=[25.0, -166.0])
    assert shifted.f_min == pytest.approx(2 * -418.9828872724337, rel=1e-15)
    shifts = np.array([random_shift("F8", 2, seed) for seed in range(50)])
    assert np.all((-166.2994 <= shifts) & (shifts <= 25.0962))
    with pytest.raises(ValueError, match="fraction"):
        random_shift("F8", 2, 0, fraction=0.5)


def test_bad_shifts():
    with pytest.raises(ValueError, match=r"shift must have shape \(3,\)"):
        get_benchmark("F1", 3, shift=[1.0, 2.0])
    with pytest.raises(ValueError, match="shift must be finite"):
        get_benchmark("F1", 2, shift=[np.nan, 0.0])
    with pytest.raises(ValueError, match=r"out of its box: coordinate 1 .* shift\[1\] must lie in"):
        get_benchmark("F1", 2, shift=[0.0, 150.0])
    for fraction in (0.0, 1.5, -0.2, "half"):
        with pytest.raises(ValueError, match="fraction must be a number in"):
            random_shift("F1", 2, 0, fraction)


# ---------------------------------------------------------------------------
# Pickling
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", NAMES)
def test_pickle_round_trip(name):
    X = uniform_points(BENCHMARKS[name], 6, seed=9)
    shift = random_shift(name, None, 5)
    for problem in (BENCHMARKS[name], get_benchmark(name, shift=shift)):
        copy = pickle.loads(pickle.dumps(problem))
        assert (copy.name, copy.dim, copy.f_min, copy.noisy) == (
            problem.name,
            problem.dim,
            problem.f_min,
            problem.noisy,
        )
        np.testing.assert_array_equal(copy.x_min, problem.x_min)
        np.testing.assert_array_equal(evaluate(copy, X), evaluate(problem, X))
