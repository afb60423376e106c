"""IslandOptimizer and minimize's run options: stopping rules, x0, map-like workers, ask/tell,
callbacks, progress, bad objective values and layouts."""

import concurrent.futures
import multiprocessing
import time

import multiprocess
import numpy as np
import pytest
from stacks import OneIslandAtATime

from island_aoa import METHODS, IslandOptimizer, IslandPool, get_benchmark, minimize

BOUNDS = [(-5.0, 5.0)] * 4


def sphere(x):
    return float(np.sum(x**2))


def shifted_sphere(x):
    return float(np.sum((x - 1.5) ** 2))


def sphere_rows(X):
    return (X**2).sum(axis=1)


def sphere_columns(X):
    return (X**2).sum(axis=0)


def same_result(a, b):
    np.testing.assert_array_equal(a.x, b.x)
    assert (a.fun, a.nfev, a.nit, a.status, a.success) == (b.fun, b.nfev, b.nit, b.status, b.success)
    np.testing.assert_array_equal(a.history, b.history)


# ---- stopping rules --------------------------------------------------------------


@pytest.mark.parametrize("method", sorted(METHODS))
@pytest.mark.parametrize("maxfev", [40, 79, 80, 1000, 1039])
def test_maxfev_is_never_exceeded_and_cuts_after_the_last_whole_iteration(method, maxfev):
    full = minimize(sphere_rows, BOUNDS, method=method, maxiter=40, vectorized="rows", seed=1)
    res = minimize(sphere_rows, BOUNDS, method=method, maxiter=40, maxfev=maxfev, vectorized="rows", seed=1)
    assert res.nfev <= maxfev and res.nfev == 40 * (res.nit + 1)
    assert res.nit == maxfev // 40 - 1
    assert (res.status, res.success) == (2, False) and "evaluations" in res.message
    # the rule only cuts the run: the same trajectory, shorter
    np.testing.assert_array_equal(res.history, full.history[: res.nit])


def test_maxfev_that_does_not_bind_leaves_maxiter_in_charge():
    res = minimize(sphere, BOUNDS, maxiter=10, maxfev=10**6, seed=0)
    assert (res.nit, res.status, res.success) == (10, 1, False)


def test_f_target_stops_at_the_first_iteration_that_reaches_it():
    full = minimize(sphere, BOUNDS, maxiter=60, seed=3)
    target = float(full.history[30])
    k = int(np.argmax(full.history <= target))  # first iteration (0-based) at or below the target
    res = minimize(sphere, BOUNDS, maxiter=60, seed=3, f_target=target)
    assert res.nit == k + 1 and res.fun <= target and res.fun == full.history[k]
    assert (res.status, res.success) == (4, True) and "f_target" in res.message
    np.testing.assert_array_equal(res.history, full.history[: k + 1])
    assert res.fun == sphere(res.x)


def population_converged(opt, tol, atol):
    f = np.sort(opt._backend.stack.fitness, axis=1).ravel()
    return np.std(f) <= atol + tol * abs(np.mean(f))


def test_tol_is_scipys_population_spread_over_every_island():
    tol, atol = 1e-2, 1e-12
    res = minimize(sphere, BOUNDS, maxiter=300, seed=4, tol=tol, atol=atol)
    assert (res.status, res.success) == (0, True) and res.nit < 300
    opt = IslandOptimizer(None, BOUNDS, maxiter=300, seed=4)
    converged_at = None
    while not opt.done:
        X = opt.ask()
        opt.tell(X, [sphere(x) for x in X])
        if opt.nit and population_converged(opt, tol, atol):
            converged_at = opt.nit
            break
    assert converged_at == res.nit


def test_maxtime_is_checked_after_every_iteration():
    def slow(X):
        time.sleep(0.01)
        return sphere_rows(X)

    start = time.monotonic()
    res = minimize(slow, BOUNDS, maxiter=10**6, maxtime=0.3, vectorized="rows", seed=0)
    elapsed = time.monotonic() - start
    # at most one iteration (4 islands of 0.01 s) after the limit, plus the initial population
    assert 0.3 <= elapsed < 0.3 + 0.2 + 0.5
    assert (res.status, res.success) == (3, False) and "maxtime" in res.message
    assert res.nit >= 1 and res.nfev == 40 * (res.nit + 1)


@pytest.mark.parametrize(
    "rule",
    [dict(maxfev=777), dict(f_target=1e-6), dict(tol=1e-3, atol=1e-10)],
    ids=["maxfev", "f_target", "tol"],
)
def test_stopping_rules_give_the_same_result_whatever_the_backend(rule):
    kw = dict(maxiter=200, migration_interval=3, migrants=2, seed=5, vectorized="rows", **rule)
    serial = minimize(sphere_rows, BOUNDS, **kw)
    assert serial.nit < 200
    same_result(serial, minimize(sphere_rows, BOUNDS, workers=OneIslandAtATime(), **kw))
    with IslandPool(2) as pool:
        same_result(serial, minimize(sphere_rows, BOUNDS, workers=pool, **kw))
    same_result(serial, minimize(sphere_rows, BOUNDS, workers=2, **kw))


def test_f_target_reached_by_the_initial_population_stops_at_once():
    res = minimize(sphere, BOUNDS, maxiter=50, seed=0, f_target=100.0)
    assert (res.nit, res.nfev, res.status) == (0, 40, 4) and res.history.shape == (0,)


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        (
            dict(maxiter=10**30),
            ValueError,
            r"maxiter must be an integer <= \d+ \(pop_size \* \(maxiter \+ 1\)",
        ),
        (dict(maxiter=2**62), ValueError, "maxiter"),
        (dict(maxfev=10**30), ValueError, "maxfev must be an integer <="),
        (dict(maxfev=39), ValueError, "maxfev must be at least pop_size=40"),
        (
            dict(maxfev=1.5),
            ValueError,
            "maxfev must be an integer >= 1 .*; got 1.5, which is not a whole number",
        ),
        (dict(maxfev="9"), TypeError, "maxfev must be an integer"),
        (dict(maxtime=0), ValueError, "maxtime must be a real number > 0; got 0"),
        (dict(maxtime="1"), TypeError, "maxtime must be a real number"),
        (dict(f_target=float("nan")), ValueError, "f_target"),
        (dict(tol=-1.0), ValueError, "tol must be a real number >= 0; got -1.0"),
        (dict(atol="x"), TypeError, "atol"),
        (
            dict(callback_every="epochs"),
            ValueError,
            "callback_every must be one of .epoch., .iteration.; got .epochs.",
        ),
        (dict(progress="yes"), TypeError, "progress"),
        (dict(vectorized="cols"), ValueError, "vectorized must be False"),
    ],
)
def test_bad_run_options_are_refused_before_anything_runs(kwargs, exc, match):
    calls = []

    def counted(x):
        calls.append(1)
        return sphere(x)

    with pytest.raises(exc, match=match):
        minimize(counted, BOUNDS, **{"maxiter": 2, **kwargs})
    assert calls == []


# ---- x0 and init ----------------------------------------------------------------


def test_x0_points_are_spread_across_the_islands():
    x0 = np.array([[0.1 * j, 0, 0, 0] for j in range(6)])
    opt = IslandOptimizer(None, BOUNDS, x0=x0, seed=0)  # 4 islands of 10
    first = opt.ask().reshape(4, 10, 4)
    for j in range(6):
        np.testing.assert_array_equal(first[j % 4, j // 4], x0[j])
    random = IslandOptimizer(None, BOUNDS, seed=0).ask().reshape(4, 10, 4)
    keep = np.ones((4, 10), dtype=bool)
    keep[np.arange(6) % 4, np.arange(6) // 4] = False
    np.testing.assert_array_equal(first[keep], random[keep])  # the other members keep their draw


def test_x0_single_point_is_evaluated_and_can_win():
    res = minimize(
        shifted_sphere, BOUNDS, x0=[1.5] * 4, maxiter=1, seed=0, callback=lambda intermediate_result: True
    )
    assert res.fun == 0.0 and np.array_equal(res.x, [1.5] * 4)
    same_result(
        res,
        minimize(
            shifted_sphere,
            BOUNDS,
            x0=[1.5] * 4,
            maxiter=1,
            seed=0,
            workers=2,
            callback=lambda intermediate_result: True,
        ),
    )


@pytest.mark.parametrize(
    ("x0", "match"),
    [
        ([1.0, 2.0], r"x0 must be a point of length 4"),
        ([[6.0, 0, 0, 0]], "x0 row 0 is not a finite point within the bounds"),
        (np.zeros((41, 4)), "x0 must be a point"),
        ([np.nan, 0, 0, 0], "x0 row 0"),
    ],
)
def test_x0_is_checked(x0, match):
    with pytest.raises(ValueError, match=match):
        minimize(sphere, BOUNDS, x0=x0)


def test_init_errors_name_init():
    with pytest.raises(ValueError, match="init must have shape"):
        minimize(sphere, BOUNDS, init=np.zeros((3, 4)))
    with pytest.raises(ValueError, match="init row 2"):
        minimize(sphere, BOUNDS, init=np.where(np.arange(40)[:, None] == 2, 9.0, 0.0) + np.zeros((40, 4)))


# ---- map-like workers -----------------------------------------------------------


@pytest.mark.parametrize("method", ["apaoa", "pso"])
def test_executor_map_equals_serial(method):
    kw = dict(method=method, maxiter=12, seed=6, maxfev=400)
    serial = minimize(shifted_sphere, BOUNDS, **kw)
    with concurrent.futures.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork")) as ex:
        same_result(serial, minimize(shifted_sphere, BOUNDS, workers=ex.map, **kw))


def test_multiprocess_pool_map_equals_serial_with_one_island_and_a_lambda():
    kw = dict(method="ga", maxiter=10, seed=2)  # one island, two processes
    f = lambda x: float(np.sum(np.abs(x - 0.3)))  # noqa: E731
    serial = minimize(f, BOUNDS, **kw)
    with multiprocess.Pool(2) as pool:
        same_result(serial, minimize(f, BOUNDS, workers=pool.map, **kw))


def test_map_workers_see_every_point_of_an_iteration_at_once():
    batches = []

    def recording_map(fun, points):
        points = list(points)
        batches.append(len(points))
        return map(fun, points)

    res = minimize(sphere, BOUNDS, maxiter=5, seed=0, workers=recording_map)
    assert batches == [40] * 6 and res.nfev == 240
    same_result(res, minimize(sphere, BOUNDS, maxiter=5, seed=0))


def test_map_workers_with_vectorised_and_noisy_problems():
    for problem in (get_benchmark("F10", dim=5), get_benchmark("F7", dim=5)):  # F7 is noisy
        serial = minimize(problem, maxiter=15, seed=1)
        same_result(serial, minimize(problem, maxiter=15, seed=1, workers=map))
    serial = minimize(sphere_columns, BOUNDS, maxiter=15, seed=1, vectorized=True)
    same_result(serial, minimize(sphere_columns, BOUNDS, maxiter=15, seed=1, vectorized=True, workers=map))


def test_map_workers_bad_value_names_the_island():
    def half_none(x):
        return None if x[0] > 0 else sphere(x)

    with pytest.raises(TypeError, match=r"returned None .*\(island \d, point \d+\)"):
        minimize(half_none, BOUNDS, maxiter=3, seed=0, workers=map)


# ---- ask / tell -----------------------------------------------------------------


@pytest.mark.parametrize("method", sorted(METHODS))
def test_ask_tell_loop_equals_minimize(method):
    kw = dict(method=method, maxiter=23, migration_interval=4, seed=9, maxfev=800)
    expected = minimize(sphere, BOUNDS, **kw)
    with IslandOptimizer(None, BOUNDS, **kw) as opt:
        while not opt.done:
            X = opt.ask()
            assert X.shape == (40, 4)
            opt.tell(X, [sphere(x) for x in X])
        same_result(expected, opt.result())


def test_ask_twice_returns_the_same_points_and_tell_checks_them():
    opt = IslandOptimizer(None, BOUNDS, seed=0, maxiter=3)
    X = opt.ask()
    np.testing.assert_array_equal(X, opt.ask())
    with pytest.raises(ValueError, match="the points that ask"):
        opt.tell(X[:-1], np.zeros(39))
    with pytest.raises(ValueError, match=r"one value per point: shape \(40,\)"):
        opt.tell(X, np.zeros(3))
    with pytest.raises(TypeError, match="real numbers"):
        opt.tell(X, [None] * 40)
    with pytest.raises(TypeError, match="complex"):
        opt.tell(X, np.zeros(40) * 1j)
    opt.tell(X, sphere_rows(X))
    with pytest.raises(RuntimeError, match="no objective"):
        opt.run()


def test_iterating_the_optimizer_and_stepping_mixed_with_ask_tell():
    expected = minimize(sphere, BOUNDS, maxiter=20, seed=1)
    with IslandOptimizer(sphere, BOUNDS, maxiter=20, seed=1) as opt:
        steps = [r.nit for r in opt]
        assert steps == [5, 10, 15, 20]
        same_result(expected, opt.result())
    with IslandOptimizer(sphere, BOUNDS, maxiter=20, seed=1) as opt:
        next(opt)
        X = opt.ask()  # the islands in this process take over
        opt.tell(X, [sphere(x) for x in X])
        same_result(expected, opt.run())


def test_ask_tell_needs_the_islands_here():
    with (
        IslandOptimizer(sphere, BOUNDS, workers=2, maxiter=2) as opt,
        pytest.raises(RuntimeError, match="in this process"),
    ):
        opt.ask()


# ---- callbacks and progress -------------------------------------------------------


def test_callback_every_iteration():
    seen = []
    res = minimize(
        sphere,
        BOUNDS,
        maxiter=12,
        seed=0,
        callback=lambda intermediate_result: seen.append(intermediate_result.nit),
        callback_every="iteration",
    )
    assert seen == list(range(1, 13))
    same_result(res, minimize(sphere, BOUNDS, maxiter=12, seed=0))


def test_a_callback_neither_form_fits_is_refused_before_the_run():
    calls = []

    def counted(x):
        calls.append(1)
        return sphere(x)

    def neither(result):
        return False

    with pytest.raises(TypeError, match=r"callback\(result\) cannot be called either way scipy calls"):
        minimize(counted, BOUNDS, callback=neither, maxiter=5)
    assert calls == []


def test_progress_bar_on_stderr(capsys):
    res = minimize(sphere, BOUNDS, maxiter=20, seed=0, progress=True)
    err = capsys.readouterr().err
    assert "20/20" in err and "best=" in err and "nfev=840" in err
    same_result(res, minimize(sphere, BOUNDS, maxiter=20, seed=0))


def test_progress_bar_is_closed_when_the_objective_fails(capsys):
    def fails_later(x):
        if time.monotonic() > deadline:
            raise KeyboardInterrupt
        return sphere(x)

    deadline = time.monotonic() + 0.2
    opt = IslandOptimizer(fails_later, BOUNDS, maxiter=10**6, progress=True)
    with pytest.raises(KeyboardInterrupt):
        opt.run()
    assert opt._bar is None
    assert "best=" in capsys.readouterr().err


# ---- bad objective values ----------------------------------------------------------


@pytest.mark.parametrize(
    ("value", "shown"),
    [(None, "None"), ("abc", "'abc'"), (1 + 2j, r"\(1\+2j\)"), (np.complex128(3), "complex128")],
)
def test_objective_returning_a_non_real_value_fails_at_the_first_evaluation(value, shown):
    calls = []

    def bad(x):
        calls.append(1)
        return value

    with pytest.raises(TypeError, match=rf"fun \(bad\) must return a real number .* {shown}") as info:
        minimize(bad, BOUNDS, maxiter=5)
    assert calls == [1] and info.value.island == 0
    assert "raised by the objective in island 0" in info.value.__notes__


@pytest.mark.parametrize(
    "bad",
    [lambda X: [None] * X.shape[1], lambda X: sphere_columns(X) * 1j, lambda X: np.array(["a"] * X.shape[1])],
)
def test_vectorised_objective_returning_non_real_values(bad):
    with pytest.raises(TypeError, match="must return real numbers"):
        minimize(bad, BOUNDS, maxiter=5, vectorized=True)


# ---- layouts ------------------------------------------------------------------------

D10 = [(-5.0, 5.0)] * 10  # d equals the default island size (40 / 4 islands)


def test_scipy_layout_with_d_equal_to_the_island_size():
    res = minimize(lambda X: ((X - 2.5) ** 2).sum(axis=0), D10, vectorized=True, maxiter=30, seed=0)
    assert res.fun == float(((res.x - 2.5) ** 2).sum())
    rows = minimize(lambda X: ((X - 2.5) ** 2).sum(axis=1), D10, vectorized="rows", maxiter=30, seed=0)
    scalar = minimize(lambda x: float(((x - 2.5) ** 2).sum()), D10, maxiter=30, seed=0)
    same_result(res, rows)
    same_result(res, scalar)


@pytest.mark.parametrize(
    ("fun", "vectorized", "match"),
    [
        (lambda X: ((X - 2.5) ** 2).sum(axis=1), True, r"shape \(10, 1\) .* needs vectorized='rows'"),
        (lambda X: ((X - 2.5) ** 2).sum(axis=0), "rows", r"shape \(1, 10\) .* needs vectorized=True"),
    ],
)
def test_a_function_of_the_other_layout_fails_even_with_square_blocks(fun, vectorized, match):
    with pytest.raises(ValueError, match=match):
        minimize(fun, D10, vectorized=vectorized, maxiter=30, seed=0)
    with pytest.raises(ValueError, match=match):
        minimize(fun, D10, vectorized=vectorized, maxiter=30, seed=0, workers=2)


def test_a_function_of_the_other_layout_fails_with_rectangular_blocks():
    with pytest.raises(ValueError, match=r"must return shape \(10,\) for an input of shape \(4, 10\)"):
        minimize(sphere_rows, BOUNDS, vectorized=True, maxiter=3)


def test_stopping_rules_on_a_dask_cluster_equal_the_in_process_run():
    distributed = pytest.importorskip("distributed")
    kw = dict(maxiter=200, migration_interval=3, seed=5, vectorized="rows")
    rules = [dict(f_target=1e-6), dict(tol=1e-3, atol=1e-10), dict(maxfev=777)]
    serial = [minimize(sphere_rows, BOUNDS, **kw, **rule) for rule in rules]
    with (
        distributed.LocalCluster(n_workers=2, processes=False, dashboard_address=None) as cluster,
        distributed.Client(cluster, set_as_default=False) as client,
    ):
        for rule, expected in zip(rules, serial, strict=True):
            same_result(expected, minimize(sphere_rows, BOUNDS, workers=client, **kw, **rule))


def test_a_run_interrupted_mid_step_refuses_to_continue():
    def fails_once(x):
        if x[0] > 4.5 and not failed:
            failed.append(1)
            raise ValueError("simulator crashed")
        return sphere(x)

    failed = []
    opt = IslandOptimizer(fails_once, BOUNDS, maxiter=100, seed=0)
    with pytest.raises(ValueError, match="simulator crashed"):
        opt.run()
    with pytest.raises(RuntimeError, match="interrupted in the middle of a step"):
        opt.run()
