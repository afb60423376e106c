"""The AOA / APAOA equations against hand-computed values."""

import numpy as np
import pytest

from island_aoa.aoa import EPSILON, AOAParams, adaptive_alpha, aoa_candidates, moa, mop, step_scale


def test_moa_eq1():
    assert moa(250, 500) == pytest.approx(0.2 + 250 * 0.8 / 500)
    assert moa(250, 500) == pytest.approx(0.6)
    assert moa(500, 500) == pytest.approx(1.0)
    assert moa(1, 100, 0.2, 0.9) == pytest.approx(0.207)


def test_mop_eq2():
    assert mop(250, 500, 5.0) == pytest.approx(1 - 0.5**0.2)
    assert mop(250, 500, 5.0) == pytest.approx(0.12944943670387588)
    assert mop(100, 400, 1.0) == pytest.approx(0.75)
    assert mop(500, 500, 5.0) == 0.0
    # one alpha per individual gives one MOP per individual
    np.testing.assert_allclose(mop(1, 4, np.array([1.0, 0.5])), [0.75, 1 - 0.25**2])


def test_mop_with_tiny_alpha_is_one_before_the_end():
    # alpha = epsilon (alpha' = alpha_max): (t/T)^(1/eps) underflows to 0 without warnings
    with np.errstate(divide="raise", over="raise", invalid="raise"):
        assert mop(499, 500, EPSILON) == 1.0
        assert mop(500, 500, EPSILON) == 0.0


def test_adaptive_alpha_eqs5_6_hand_computed():
    # f_min = 1, f_avg = 5, f_max = 13
    f = np.array([1.0, 2.0, 3.0, 6.0, 13.0])
    a_prime = np.array(
        [
            0.1,  # f = f_min: ratio 0
            0.1 + 0.9 * (1 / 4),  # (2 - 1) / (5 - 1)
            0.1 + 0.9 * (2 / 4),  # (3 - 1) / (5 - 1)
            0.1 + 0.9 * (7 / 8),  # (13 - 6) / (13 - 5)
            0.1,  # f = f_max: ratio 0
        ]
    )
    np.testing.assert_allclose(adaptive_alpha(f), 1 - a_prime + EPSILON, rtol=0, atol=1e-15)


def test_adaptive_alpha_average_individual_gets_alpha_max():
    f = np.array([1.0, 2.0, 3.0])  # f_avg = 2
    np.testing.assert_allclose(adaptive_alpha(f, 0.1, 1.0), [0.9 + EPSILON, EPSILON, 0.9 + EPSILON])


def test_adaptive_alpha_is_per_island_over_the_last_axis():
    f = np.array([[1.0, 2.0, 3.0], [10.0, 10.0, 40.0]])
    out = adaptive_alpha(f)
    np.testing.assert_array_equal(out[0], adaptive_alpha(f[0]))
    np.testing.assert_array_equal(out[1], adaptive_alpha(f[1]))


def test_adaptive_alpha_all_equal():
    # f_avg == f_min == f_max: every ratio is 0, alpha' = alpha_min
    out = adaptive_alpha(np.full(6, 3.5), 0.1, 1.0)
    np.testing.assert_array_equal(out, np.full(6, 1 - 0.1 + EPSILON))


def test_adaptive_alpha_mean_rounding_to_the_minimum():
    # the mean of [1, 1, 1 + ulp] rounds to 1: f_avg == f_min although f_max > f_avg
    f = np.array([1.0, 1.0, np.nextafter(1.0, 2.0)])
    out = adaptive_alpha(f)
    assert np.all(np.isfinite(out))
    assert np.all((out >= EPSILON) & (out <= 0.9 + EPSILON))


def test_adaptive_alpha_mean_equal_to_max():
    # two at the max, f_max - f_avg small but positive, and the rounding case f_max == f_avg
    f = np.array([np.nextafter(5.0, 0.0), 5.0, 5.0])
    out = adaptive_alpha(f)
    assert np.all(np.isfinite(out))
    assert np.all((out >= EPSILON) & (out <= 0.9 + EPSILON))


def test_adaptive_alpha_non_finite_fitness():
    f = np.array([1.0, 2.0, 3.0, np.nan, np.inf, -np.inf])
    out = adaptive_alpha(f)
    # statistics over [1, 2, 3]: the average individual gets alpha_max
    np.testing.assert_allclose(out[:3], [0.9 + EPSILON, EPSILON, 0.9 + EPSILON])
    np.testing.assert_array_equal(out[3:], 0.9 + EPSILON)
    with np.errstate(divide="raise", over="raise", invalid="raise"):
        np.testing.assert_array_equal(adaptive_alpha(np.full(4, np.nan)), 0.9 + EPSILON)


def test_aoa_candidates_four_operators_hand_computed():
    lower, upper = np.array([-10.0, -10.0]), np.array([90.0, 90.0])
    scale = 100 * 0.499 - 10  # 39.9
    best = np.array([[1.0, 2.0]])
    m = 0.5
    # individual 0: explore in both dims (r1 > MOA = 0.5): divide in dim 0, multiply in dim 1
    # individual 1: exploit in both: subtract in dim 0 (clipped to -10), add in dim 1
    r1 = np.array([[0.9, 0.9], [0.1, 0.1]])
    r2 = np.array([[0.2, 0.7], [0.0, 0.0]])
    r3 = np.array([[0.0, 0.0], [0.3, 0.8]])
    out = aoa_candidates(best, m, 0.5, r1, r2, r3, lower, upper, mu=0.499)
    expected = np.array(
        [
            [1.0 / (m + EPSILON) * scale, 2.0 * m * scale],
            [max(1.0 - m * scale, -10.0), 2.0 + m * scale],
        ]
    )
    np.testing.assert_allclose(out, expected, rtol=1e-14)
    assert out[1, 0] == -10.0  # clipped to the lower bound


def test_aoa_candidates_clip_to_upper_and_per_individual_mop():
    lower, upper = np.zeros(1), np.full(1, 10.0)
    best = np.array([[5.0]])
    mops = np.array([[1.0], [0.1]])
    # divide: 5 / (MOP + eps) * 4.99 -> 24.95 (clipped to 10) and 249.5 (clipped)
    out = aoa_candidates(
        best, mops, 0.2, np.full((2, 1), 0.9), np.zeros((2, 1)), np.zeros((2, 1)), lower, upper
    )
    np.testing.assert_array_equal(out, [[10.0], [10.0]])
    # add: 5 + MOP * 4.99
    out = aoa_candidates(best, mops, 0.2, np.zeros((2, 1)), np.zeros((2, 1)), np.ones((2, 1)), lower, upper)
    np.testing.assert_allclose(out, [[9.99], [5.499]])


def test_exploration_probability_falls_as_moa_rises():
    rng = np.random.default_rng(0)
    r1 = rng.random((200, 50))
    for t, expected in [(1, 0.8), (250, 0.4), (500, 0.0)]:
        share = np.mean(r1 > moa(t, 500))
        assert share == pytest.approx(expected, abs=0.02)


def test_params_validation():
    with pytest.raises(ValueError, match="alpha"):
        AOAParams(alpha=0)
    with pytest.raises(ValueError, match="moa_min"):
        AOAParams(moa_min=0.8, moa_max=0.5)
    with pytest.raises(ValueError, match="alpha_min"):
        AOAParams(alpha_min=2.0)


def test_one_operator_draw_gives_what_two_equal_draws_give():
    # aoa_candidates compares r2 once when r3 is the same array: bit for bit the general path
    rng = np.random.default_rng(4)
    r1, r = rng.random((3, 5, 7)), rng.random((3, 5, 7))
    best = rng.uniform(-3, 3, (3, 1, 7))
    lower, upper = np.full(7, -3.0), np.full(7, 3.0)
    for m in (0.3, rng.random((3, 5, 1))):
        shared = aoa_candidates(best, m, 0.5, r1, r, r, lower, upper)
        separate = aoa_candidates(best, m, 0.5, r1, r, r.copy(), lower, upper)
        assert np.array_equal(shared.view(np.int64), separate.view(np.int64))


def test_adaptive_alpha_finite_path_equals_the_masked_path_bit_for_bit():
    # an overflowing but finite island takes the masked path; on finite data both agree exactly
    rng = np.random.default_rng(5)
    f = rng.lognormal(0, 3, (4, 10))
    fast = adaptive_alpha(f)
    masked = adaptive_alpha(np.concatenate([f, np.full((4, 1), np.nan)], axis=1))[:, :-1]
    assert np.array_equal(fast, masked)
    huge = np.array([[1.7e308, 1.7e308, 1.0]])  # the sum overflows to inf
    with np.errstate(over="ignore"):
        out = adaptive_alpha(huge)
    assert out.shape == (1, 3)


def test_adaptive_alpha_warns_about_nothing_with_infinities():
    f = np.array([[1.0, np.inf, -np.inf, 2.0], [np.inf, np.inf, 3.0, 3.0]])
    with np.errstate(all="raise"):
        out = adaptive_alpha(f)
    assert np.all((out >= EPSILON) & (out <= 0.9 + EPSILON))


def test_step_scale_is_kept_only_for_fixed_bounds():
    lower, upper = np.array([-10.0, 0.5]), np.array([10.0, 4.0])
    expected = (upper - lower) * 0.499 + lower
    np.testing.assert_array_equal(step_scale(lower, upper, 0.499), expected)
    lower[0] = -20.0  # writable bounds are never cached
    np.testing.assert_array_equal(step_scale(lower, upper, 0.499), (upper - lower) * 0.499 + lower)
    lower.setflags(write=False)
    upper.setflags(write=False)
    first = step_scale(lower, upper, 0.499)
    assert step_scale(lower, upper, 0.499) is first and not first.flags.writeable
    np.testing.assert_array_equal(first, (upper - lower) * 0.499 + lower)
    assert step_scale(lower, upper, 0.3) is not first  # another mu, another scale
    view = lower[:]  # read-only but not the owner of its data: computed afresh
    assert step_scale(view, upper, 0.499) is not first
