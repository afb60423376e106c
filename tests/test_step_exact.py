"""The faster step gives the same bits: rowwise evaluation, adaptive alpha, the candidates."""

from __future__ import annotations

import numpy as np
import pytest

import island_aoa
from island_aoa.aoa import EPSILON, _ratio_general, adaptive_alpha, aoa_candidates, mop, step_scale
from island_aoa.benchmarks import BENCHMARK_INFO, BENCHMARKS, get_benchmark, random_shift
from island_aoa.island import ObjectiveError, evaluate_islands, init_stack
from island_aoa.methods import METHODS
from island_aoa.problem import Problem, as_problem


def bits(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).view(np.int64)


def assert_same_bits(a, b) -> None:
    assert np.shape(a) == np.shape(b)
    np.testing.assert_array_equal(bits(a), bits(b))


# ---------------------------------------------------------------------------
# rowwise problems
# ---------------------------------------------------------------------------


def _problems():
    for name, info in BENCHMARK_INFO.items():
        for dim in (2, 5, 30) if info.scalable and info.min_dim <= 2 else (info.default_dim,):
            yield name, get_benchmark(name, dim)
    yield "F10 shifted", get_benchmark("F10", 7, shift=random_shift("F10", 7, np.random.default_rng(3)))


@pytest.mark.parametrize(
    ("name", "problem"), list(_problems()), ids=lambda v: v if isinstance(v, str) else ""
)
def test_builtin_values_do_not_depend_on_the_other_rows(name, problem):
    assert problem.rowwise is (not problem.noisy)
    if not problem.rowwise:
        return
    X = np.random.default_rng(len(name)).uniform(problem.lower, problem.upper, (40, problem.dim))
    whole = problem.evaluate(X)
    assert_same_bits(np.concatenate([problem.evaluate(X[i : i + 10]) for i in range(0, 40, 10)]), whole)
    assert_same_bits(np.concatenate([problem.evaluate(X[i : i + 1]) for i in range(40)]), whole)
    assert_same_bits(problem.evaluate(np.concatenate([X, X, X]))[40:80], whole)


def test_only_noise_free_problems_are_rowwise():
    assert not BENCHMARKS["F7"].rowwise and BENCHMARKS["F7"].noisy
    assert all(p.rowwise for name, p in BENCHMARKS.items() if name != "F7")
    with pytest.raises(ValueError, match="rowwise=True needs a noise-free objective"):
        Problem(lambda X, rng: X[:, 0], ([0.0], [1.0]), noisy=True, rowwise=True)
    with pytest.raises(TypeError, match="rowwise must be True or False; got 1"):
        Problem(lambda X: X[:, 0], ([0.0], [1.0]), rowwise=1)  # type: ignore[arg-type]
    assert not as_problem(lambda x: float(x[0]), [(0, 1)]).rowwise  # a user's function is not assumed to be
    assert as_problem(BENCHMARKS["F1"], [(-1, 1)] * 30).rowwise  # new bounds keep the flag


class Counting:
    """A sphere that counts its calls and fails for points whose first coordinate is above ``fail_above``."""

    def __init__(self, fail_above: float = np.inf):
        self.calls = 0
        self.fail_above = fail_above

    def __call__(self, X: np.ndarray) -> np.ndarray:
        self.calls += 1
        if np.any(X[:, 0] > self.fail_above):
            raise ArithmeticError("the first coordinate is too large")
        return np.add.reduce(X**2, axis=1)


def _stack(problem: Problem, islands: int = 4):
    seeds = np.random.SeedSequence(5).spawn(islands)
    return init_stack(problem, METHODS["apaoa"].strategy, range(islands), seeds, 10, 100)


def test_a_rowwise_problem_is_evaluated_in_one_call_with_the_same_values():
    fast, slow = Counting(), Counting()
    bounds = ([-1.0] * 6, [1.0] * 6)
    rowwise, plain = Problem(fast, bounds, rowwise=True), Problem(slow, bounds)
    a, b = _stack(rowwise), _stack(plain)
    assert (fast.calls, slow.calls) == (1, 4)  # the initial population
    assert_same_bits(a.fitness, b.fitness)
    X = np.random.default_rng(0).uniform(-1, 1, (4, 10, 6))
    X[2, 3, 0] = np.nan  # NaN is stored as +inf either way
    fa, fb = evaluate_islands(rowwise, X, a), evaluate_islands(plain, X, b)
    assert (fast.calls, slow.calls) == (2, 8)
    assert_same_bits(fa, fb)
    assert fa[2, 3] == np.inf and a.nfev.tolist() == b.nfev.tolist() == [20] * 4


def test_an_error_of_a_rowwise_problem_still_names_its_island():
    problem = Problem(Counting(fail_above=0.9), ([-1.0] * 3, [1.0] * 3), rowwise=True)
    stack = _stack(Problem(Counting(), problem.bounds, rowwise=True))
    X = np.zeros((4, 10, 3))
    X[2, 7, 0] = 0.95
    with pytest.raises(ArithmeticError, match="too large") as info:
        evaluate_islands(problem, X, stack)
    assert info.value.island == 2  # type: ignore[attr-defined]
    assert problem.function.calls == 1 + 3  # the joint call, then islands 0, 1 and 2


def test_a_wrong_shape_from_the_joint_call_is_reported_per_island():
    def first_ten(X):
        return np.add.reduce(X**2, axis=1)[:10]  # right for one island of 10, wrong for several

    problem = Problem(first_ten, ([-1.0] * 2, [1.0] * 2), rowwise=True)
    stack = _stack(Problem(Counting(), problem.bounds, rowwise=True))
    X = np.random.default_rng(1).uniform(-1, 1, (4, 10, 2))
    assert_same_bits(evaluate_islands(problem, X, stack), np.add.reduce(X**2, axis=2))

    def one_short(X):
        return np.add.reduce(X**2, axis=1)[:-1]

    with pytest.raises(ObjectiveError, match=r"shape \(9,\) for 10 points") as info:
        evaluate_islands(Problem(one_short, problem.bounds, rowwise=True), X, stack)
    assert info.value.island == 0  # type: ignore[attr-defined]


@pytest.mark.parametrize("method", ["apaoa", "aoa", "pso"])
def test_minimize_gives_the_same_bits_with_and_without_rowwise(method):
    f1 = BENCHMARKS["F1"]
    plain = Problem(f1.function, f1.bounds, name=f1.name)
    a = island_aoa.minimize(f1, method=method, maxiter=60, seed=4)
    b = island_aoa.minimize(plain, method=method, maxiter=60, seed=4)
    assert_same_bits(a.x, b.x)
    assert_same_bits(a.history, b.history)
    assert a.nfev == b.nfev


# ---------------------------------------------------------------------------
# adaptive alpha and the candidates against their plain formulas
# ---------------------------------------------------------------------------


def _fitness_cases():
    rng = np.random.default_rng(0)
    for k in range(400):
        shape = (int(rng.integers(1, 5)), int(rng.integers(1, 12)))
        kind = k % 6
        if kind == 0:
            yield rng.normal(size=shape)
        elif kind == 1:
            yield rng.integers(0, 3, size=shape).astype(float)  # ties
        elif kind == 2:
            yield np.full(shape, rng.normal())  # every value equal: f_avg may round either side of them
        elif kind == 3:
            yield rng.normal(size=shape) * 1e-310  # subnormal values
        elif kind == 4:
            yield np.exp(rng.normal(size=shape) * 30)
        else:
            yield rng.choice([0.0, -0.0, 1.0, 5e-324, 3.0], size=shape)


def test_adaptive_alpha_equals_the_guarded_formula_bit_for_bit():
    for f in _fitness_cases():
        for lo, hi in ((0.1, 1.0), (0.3, 0.3), (0.0, 1.0)):
            expected = np.subtract(1.0 - lo + EPSILON, _ratio_general(f) * (hi - lo))
            assert_same_bits(adaptive_alpha(f, lo, hi), expected)


def _where_candidates(best, mop_value, moa_value, r1, r2, r3, lower, upper, mu):
    """Eqs. 3-4 written with np.where, the definition the faster code must match."""
    scale = (upper - lower) * mu + lower
    step = mop_value * scale
    explore = best * np.where(r2 < 0.5, scale / (mop_value + EPSILON), step)
    exploit = best + np.where(r3 < 0.5, -step, step)
    return np.clip(np.where(r1 > moa_value, explore, exploit), lower, upper)


def test_candidates_equal_the_np_where_formula_bit_for_bit():
    rng = np.random.default_rng(1)
    for k in range(300):
        islands, n, d = (int(v) for v in rng.integers(1, 6, size=3))
        lower = rng.uniform(-10, 0, d)
        upper = lower + rng.uniform(0.1, 20, d)
        if k % 2:
            lower.setflags(write=False)
            upper.setflags(write=False)
        best = rng.uniform(lower, upper, (islands, 1, d))
        best[..., 0] = -0.0 if k % 3 == 0 else best[..., 0]
        t = int(rng.integers(1, 501))
        alpha = rng.uniform(0.1, 1.0, (islands, n, 1)) if k % 4 else 5.0
        mop_value = mop(t, 500, alpha)
        moa_value = float(rng.choice([0.2, 0.5, 1.0]))
        r1, r2 = rng.random((islands, n, d)), rng.random((islands, n, d))
        r1[rng.random(r1.shape) < 0.1] = moa_value  # ties with MOA and with 0.5 decide as np.where does
        r2[rng.random(r2.shape) < 0.1] = 0.5
        r3 = r2 if k % 5 else rng.random((islands, n, d))
        for mu in (0.499, 0.0):
            got = aoa_candidates(best, mop_value, moa_value, r1, r2, r3, lower, upper, mu)
            assert_same_bits(got, _where_candidates(best, mop_value, moa_value, r1, r2, r3, lower, upper, mu))
        one = aoa_candidates(best[0], mop_value if np.ndim(mop_value) == 0 else mop_value[0], moa_value,
                             r1[0], r2[0], r3[0], lower, upper)  # fmt: skip
        assert_same_bits(one, aoa_candidates(best, mop_value, moa_value, r1, r2, r3, lower, upper)[0])
    assert step_scale(lower, upper, 0.5).shape == (d,)


# ---------------------------------------------------------------------------
# the uniform numbers of an epoch drawn in one call per island
# ---------------------------------------------------------------------------


def _state(stack):
    return (
        stack.population.tobytes(),
        stack.fitness.tobytes(),
        stack.best_ever_x.tobytes(),
        stack.best_ever_f.tobytes(),
        stack.nfev.tolist(),
        stack.iteration,
        [r.bit_generator.state for r in stack.rngs],
    )


@pytest.mark.parametrize("method", ["apaoa", "aoa"])
@pytest.mark.parametrize("name", ["F1", "F7"])  # F7 is noisy: its islands draw per iteration
def test_an_epoch_drawn_at_once_equals_one_iteration_at_a_time(method, name, monkeypatch):
    from island_aoa import island

    problem, strategy = get_benchmark(name, 6), METHODS[method].strategy
    spec = METHODS[method]
    seeds = np.random.SeedSequence(9).spawn(spec.islands)
    epoch = init_stack(problem, strategy, range(spec.islands), seeds, 40 // spec.islands, 60)
    single = init_stack(problem, strategy, range(spec.islands), seeds, 40 // spec.islands, 60)
    # apaoa: all 7 iterations in one call per island; aoa (one island of 40): chunks of 3, 3 and 1
    monkeypatch.setattr(island, "PREFETCH_NUMBERS", 3 * 2 * 40 * 6)
    reports = island.advance_stack(epoch, problem, strategy, 7)
    for _ in range(7):
        island.advance_stack(single, problem, strategy, 1)
    assert _state(epoch) == _state(single)  # the generators end where one call per iteration leaves them
    assert [r.history.size for r in reports] == [7] * spec.islands
    assert strategy.uniforms(epoch) == (2, 40 // spec.islands, 6)


def test_a_subclass_that_draws_otherwise_is_asked():
    from island_aoa.island import advance_stack
    from island_aoa.strategies import AOA

    class Counted(AOA):
        asked = 0

        def ask(self, stack, t):
            Counted.asked += 1
            return super().ask(stack, t)

    strategy = Counted(METHODS["apaoa"].strategy.params)
    assert strategy.uniforms(_stack(BENCHMARKS["F1"])) is None
    stack = init_stack(BENCHMARKS["F1"], strategy, range(2), np.random.SeedSequence(2).spawn(2), 10, 20)
    advance_stack(stack, BENCHMARKS["F1"], strategy, 5)
    assert Counted.asked == 5
