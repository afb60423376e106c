"""scipy.optimize.differential_evolution's conventions, one test per behaviour its documentation states.

Each test names the scipy behaviour it follows (scipy 1.17's documentation of
``differential_evolution`` and ``OptimizeResult``), or the deliberate
difference, which docs/algorithm.md gives with its reason.
"""

import numpy as np
import pytest
from scipy.optimize import OptimizeResult, rosen

from island_aoa import get_benchmark, minimize

BOUNDS = [(-5.0, 5.0)] * 3
EPS = float(np.finfo(float).eps)


def sphere(x):
    return float(np.dot(x, x))


def same(a, b):
    assert (a.fun, a.nfev, a.nit, a.status) == (b.fun, b.nfev, b.nit, b.status)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    np.testing.assert_array_equal(a.population, b.population)


# 1. "success: Whether or not the optimizer exited successfully"; a callback stop is not a success.


def test_reaching_maxiter_with_tol_zero_is_not_convergence():
    res = minimize(sphere, BOUNDS, tol=0, maxiter=30, seed=0)
    assert res.nit == 30 and res.status == 1 and not res.success
    assert res.message == "Maximum number of iterations has been reached."


def test_the_spread_test_before_the_schedule_ends_is_convergence():
    res = minimize(sphere, BOUNDS, tol=0.5, maxiter=500, seed=0)
    assert res.nit < 500 and res.status == 0 and res.success


@pytest.mark.parametrize("how", ["return True", "raise StopIteration", "return [10]"])
def test_a_callback_stop_is_not_a_success_and_says_so(how):
    def callback(intermediate_result):
        if how == "raise StopIteration":
            raise StopIteration
        return True if how == "return True" else [10]

    res = minimize(sphere, BOUNDS, maxiter=50, seed=0, callback=callback)
    assert res.status == 5 and not res.success
    assert res.message == "callback function requested stop early"  # scipy's words
    assert minimize(sphere, BOUNDS, maxiter=10, seed=0, callback=lambda intermediate_result: []).status == 1


# 2. "a callback with a parameter named intermediate_result gets the OptimizeResult; otherwise
#    callback(x, convergence: float=val)".


def test_a_callback_named_intermediate_result_gets_the_result_positional_or_keyword_only():
    seen = []

    def positional(intermediate_result):
        seen.append(intermediate_result)

    def keyword_only(*, intermediate_result):
        seen.append(intermediate_result)

    for callback in (positional, keyword_only):
        minimize(sphere, BOUNDS, maxiter=10, seed=0, callback=callback)
    assert len(seen) == 4 and all(isinstance(r, OptimizeResult) for r in seen)
    assert all(r.message == "in progress" and r.success is True for r in seen)


@pytest.mark.parametrize("style", ["default", "positional"])
def test_the_old_form_gets_the_best_point_and_scipys_convergence_value(style):
    seen = []
    if style == "default":

        def callback(xk, convergence=0.0):
            seen.append((xk, convergence))
    else:

        def callback(xk, convergence):
            seen.append((xk, convergence))

    results = []
    minimize(sphere, BOUNDS, maxiter=10, seed=0, tol=0.02, callback=callback)
    minimize(
        sphere,
        BOUNDS,
        maxiter=10,
        seed=0,
        tol=0.02,
        callback=lambda intermediate_result: results.append(intermediate_result),
    )
    for (xk, convergence), r in zip(seen, results, strict=True):
        assert isinstance(xk, np.ndarray) and xk.shape == (3,) and np.array_equal(xk, r.x)
        f = r.population_energies
        assert convergence == pytest.approx(0.02 / (np.std(f) / (abs(np.mean(f)) + EPS) + EPS))


def test_a_callback_that_fits_neither_form_is_refused_before_any_evaluation():
    calls = []

    def counted(x):
        calls.append(1)
        return sphere(x)

    with pytest.raises(TypeError, match="either way scipy calls a callback"):
        minimize(counted, BOUNDS, callback=lambda result: None)
    assert calls == []


# 3. "workers: int ... the population is subdivided into workers sections and evaluated in
#    parallel": any count, whatever the islands, with the same bits.


@pytest.mark.slow
@pytest.mark.parametrize("method", ["apaoa", "pso", "ga", "aco"])
def test_any_integer_worker_count_gives_the_bits_of_one_process(method):
    base = minimize(sphere, BOUNDS, method=method, maxiter=12, seed=4)
    for workers in (2, 3, 5, -1):
        same(minimize(sphere, BOUNDS, method=method, maxiter=12, seed=4, workers=workers), base)
    problem = get_benchmark("F9", dim=3)  # rowwise: its blocks are split into row chunks
    same(
        minimize(problem, method=method, maxiter=12, seed=4, workers=5),
        minimize(problem, method=method, maxiter=12, seed=4),
    )


@pytest.mark.slow
def test_an_error_in_an_evaluation_process_names_its_island():
    def fails(x):
        if x[0] > 4.5:
            raise ArithmeticError("boom")
        return sphere(x)

    with pytest.raises(ArithmeticError, match="boom") as here:
        minimize(fails, BOUNDS, method="apaoa", maxiter=50, seed=1)
    with pytest.raises(ArithmeticError, match="boom") as there:
        minimize(fails, BOUNDS, method="apaoa", maxiter=50, seed=1, workers=6)
    assert there.value.island == here.value.island


# 4. "equal bounds: lb == ub holds that parameter fixed" (scipy's test_equal_bounds).


@pytest.mark.parametrize("method", ["apaoa", "aoa", "pso", "ga", "aco"])
def test_equal_bounds_hold_a_coordinate_and_the_others_are_searched(method):
    seen = []
    bounds = [(-5.0, 5.0), (2.0, 2.0), (-5.0, 5.0)]
    res = minimize(
        lambda x: float((x[0] - 1) ** 2 + (x[2] + 1) ** 2 + x[1]),
        bounds,
        method=method,
        maxiter=60,
        seed=0,
        callback=lambda intermediate_result: seen.append(intermediate_result),
    )
    assert res.x.shape == (3,) and res.x[1] == 2.0 and (res.population[:, 1] == 2.0).all()
    assert all(r.x[1] == 2.0 and r.population.shape[1] == 3 for r in seen)
    assert res.fun < 2.5  # the free coordinates moved towards (1, -1)
    fixed = minimize(lambda x: float(x.sum()), [(2.0, 2.0), (3.0, 3.0)], maxiter=5, seed=0)
    np.testing.assert_array_equal(fixed.x, [2.0, 3.0])


def test_bounds_whose_width_overflows_are_refused():
    with pytest.raises(ValueError, match=r"dimension 1 spans .* beyond a 64-bit float"):
        minimize(sphere, [(-1.0, 1.0), (-1e308, 1e308)])
    with pytest.raises(ValueError, match=r"lower=3.0 > upper=2.0"):
        minimize(sphere, [(3.0, 2.0)])


# 5. "population, population_energies" on the result and on every intermediate result.


def test_the_population_and_its_energies_are_on_every_result():
    seen = []
    res = minimize(
        sphere,
        BOUNDS,
        maxiter=20,
        seed=0,
        callback=lambda intermediate_result: seen.append(intermediate_result),
    )
    for r in [*seen, res]:
        assert r.population.shape == (40, 3) and r.population_energies.shape == (40,)
        np.testing.assert_array_equal(r.population_energies, [sphere(x) for x in r.population])
        assert r.fun == r.population_energies.min() and r.fun == sphere(r.x)
        # island order, each island's best first
        for island in r.population_energies.reshape(4, 10):
            assert island[0] == island.min()


# 6. seeds, budgets and maxiter=0 as scipy takes them.


def test_a_randomstate_seed_gives_a_reproducible_run():
    a = minimize(sphere, BOUNDS, maxiter=10, seed=np.random.RandomState(5))
    b = minimize(sphere, BOUNDS, maxiter=10, seed=np.random.RandomState(5))
    c = minimize(sphere, BOUNDS, maxiter=10, seed=np.random.RandomState(6))
    same(a, b)
    assert not np.array_equal(a.x, c.x)


def test_integral_float_budgets_are_taken():
    same(
        minimize(sphere, BOUNDS, maxiter=10.0, maxfev=1e3, seed=0),
        minimize(sphere, BOUNDS, maxiter=10, maxfev=1000, seed=0),
    )
    with pytest.raises(ValueError, match="not a whole number"):
        minimize(sphere, BOUNDS, maxiter=10.5)


def test_maxiter_zero_evaluates_the_initial_population_and_stops():
    res = minimize(sphere, BOUNDS, maxiter=0, seed=0)
    assert res.nit == 0 and res.nfev == 40 and res.history.shape == (0,)
    assert res.status == 1 and not res.success and res.fun == sphere(res.x)


# 7. "polish: if True, scipy.optimize.minimize with L-BFGS-B polishes the best member at the end".


def test_polish_refines_the_best_point_and_counts_its_evaluations():
    plain = minimize(rosen, [(-5, 5)] * 2, tol=0.01, seed=3)
    polished = minimize(rosen, [(-5, 5)] * 2, tol=0.01, seed=3, polish=True)
    assert polished.fun < 1e-8 < plain.fun and polished.fun == rosen(polished.x)
    assert polished.nfev > plain.nfev and "Polished with L-BFGS-B" in polished.message
    assert polished.nit == plain.nit and polished.status == plain.status
    budget = minimize(rosen, [(-5, 5)] * 2, seed=3, maxfev=450, polish=True)
    assert budget.nfev <= 450


def test_polish_is_off_by_default():
    res = minimize(rosen, [(-5, 5)] * 2, maxiter=20, seed=0)
    assert "Polished" not in res.message


# 8. deliberate differences (docs/algorithm.md says why).


def test_init_rows_outside_the_bounds_are_refused_not_clipped():
    init = np.zeros((40, 3))
    init[3, 1] = 6.0
    with pytest.raises(ValueError, match="init row 3 is not a finite point within the bounds"):
        minimize(sphere, BOUNDS, init=init)


def test_maxfev_is_never_exceeded_and_nfev_counts_points_when_vectorised():
    res = minimize(lambda X: (X**2).sum(axis=0), BOUNDS, vectorized=True, maxfev=333, seed=0)
    assert res.nfev <= 333 and res.nfev == 40 * (res.nit + 1)


def test_the_polish_study_quick_writes_its_page(tmp_path):
    from reproduction.polish_study import main

    assert main(["--quick", "--out", str(tmp_path)]) == 0
    page = (tmp_path / "polish.md").read_text()
    assert page.count("| apaoa |") == 4 and page.count("| pso |") == 4 and (tmp_path / "polish.json").exists()


def test_the_committed_polish_page_is_the_rendering_of_its_data():
    import json
    from pathlib import Path

    from reproduction.polish_study import render

    docs = Path(__file__).resolve().parent.parent / "docs"
    study = json.loads((docs / "polish.json").read_text())
    assert (docs / "polish.md").read_text() == render(study, "python -m reproduction.polish_study")
