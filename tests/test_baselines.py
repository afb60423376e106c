"""The baselines (PSO, GA, ACO_R): equations by hand, stacked == alone, budgets, seeds, convergence."""

import copy

import numpy as np
import pytest
import stacks
from stacks import NOISY, SPHERE, assert_same_stack, sphere, split_stack, stack_islands

from island_aoa import METHODS, Problem, minimize
from island_aoa.island import Immigrants, advance_stack, apply_immigrants
from island_aoa.strategies import ACOR, GA, PSO
from island_aoa.strategies.aco import acor_sample, acor_select, acor_sigma, acor_weights
from island_aoa.strategies.ga import blx_crossover, gaussian_mutation, mutation_scale, tournament
from island_aoa.strategies.pso import inertia_weight, pso_update
from island_aoa.strategies.survival import keep_best

BASELINES = {"pso": PSO(), "ga": GA(), "aco": ACOR()}
BOUNDS5 = [(-5.0, 5.0)] * 5


def make(problem, strategy, islands=3, **kwargs):
    return stacks.make(problem, strategy, islands, **kwargs)


# ---- PSO ----------------------------------------------------------------------------


def test_pso_update_by_hand():
    lower, upper, vmax = np.full(3, -1.0), np.full(3, 1.0), np.full(3, 0.5)
    x = np.array([[0.0, 0.8, -0.9]])
    v = np.array([[0.1, 0.4, -0.3]])
    pbest = np.array([[0.2, 1.0, -1.0]])
    gbest = np.array([[0.4, 1.0, -1.0]])
    r1 = np.array([[0.5, 0.5, 0.5]])
    r2 = np.array([[0.25, 0.5, 0.5]])
    xn, vn = pso_update(x, v, pbest, gbest, r1, r2, 0.9, 1.5, 1.5, vmax, lower, upper)
    # dim 0: 0.9*0.1 + 1.5*0.5*0.2 + 1.5*0.25*0.4 = 0.39, inside the box
    # dim 1: 0.36 + 0.15 + 0.15 = 0.66 -> clamped to 0.5; 0.8 + 0.5 = 1.3 > 1: mirrored, clipped
    # dim 2: -0.27 - 0.075 - 0.075 = -0.42; -0.9 - 0.42 = -1.32 < -1: mirrored, clipped
    np.testing.assert_allclose(vn, [[0.39, -0.5, 0.42]], rtol=1e-12)
    np.testing.assert_allclose(xn, [[0.39, 1.0, -1.0]], rtol=1e-12)


def test_pso_update_broadcasts_over_a_stack_and_is_pure():
    rng = np.random.default_rng(0)
    x, v, pb = (rng.uniform(-1, 1, (2, 4, 3)) for _ in range(3))
    gb = rng.uniform(-1, 1, (2, 1, 3))
    r1, r2 = rng.random((2, 4, 3)), rng.random((2, 4, 3))
    args = (0.7, 1.5, 1.5, np.full(3, 0.2), np.full(3, -1.0), np.full(3, 1.0))
    before = x.copy()
    xs, vs = pso_update(x, v, pb, gb, r1, r2, *args)
    np.testing.assert_array_equal(x, before)
    for i in range(2):
        xi, vi = pso_update(x[i], v[i], pb[i], gb[i], r1[i], r2[i], *args)
        np.testing.assert_array_equal(xs[i], xi)
        np.testing.assert_array_equal(vs[i], vi)


def test_inertia_weight_damping():
    assert inertia_weight(1, 1.0, 0.98) == 1.0
    assert inertia_weight(3, 1.0, 0.98) == pytest.approx(0.98**2)


def test_pso_ask_uses_the_island_best_and_its_own_draws():
    strategy = PSO()
    stack = make(SPHERE, strategy, islands=2, size=6)
    advance_stack(stack, SPHERE, strategy, 5)
    rngs = copy.deepcopy(stack.rngs)
    x0, v0, pbest = stack.extra["position"].copy(), stack.extra["velocity"].copy(), stack.population.copy()
    out = strategy.ask(stack, 6)
    for i, rng in enumerate(rngs):
        r = rng.random((2, 6, 6))
        xi, vi = pso_update(
            x0[i],
            v0[i],
            pbest[i],
            stack.best_ever_x[i][None],
            r[0],
            r[1],
            0.98**5,
            1.5,
            1.5,
            0.1 * (SPHERE.upper - SPHERE.lower),
            SPHERE.lower,
            SPHERE.upper,
        )
        np.testing.assert_array_equal(out[i], xi)
        np.testing.assert_array_equal(stack.extra["velocity"][i], vi)


def test_pso_population_holds_personal_bests():
    strategy = PSO()
    stack = make(SPHERE, strategy, islands=2, size=8)
    for _ in range(4):
        before = stack.fitness.copy()
        advance_stack(stack, SPHERE, strategy, 5)
        assert np.all(stack.fitness <= before)
        np.testing.assert_array_equal(stack.fitness, sphere(stack.population.reshape(-1, 6)).reshape(2, 8))
        assert np.all(stack.fitness <= sphere(stack.extra["position"].reshape(-1, 6)).reshape(2, 8))


def test_pso_migrant_becomes_a_particle_at_rest():
    strategy = PSO()
    stack = make(SPHERE, strategy, islands=2, size=5)
    advance_stack(stack, SPHERE, strategy, 3)
    worst = int(np.argmax(stack.fitness[1]))
    apply_immigrants(stack, strategy, {1: [Immigrants(np.full((1, 6), 0.25), np.array([0.375]))]})
    np.testing.assert_array_equal(stack.population[1, worst], np.full(6, 0.25))
    np.testing.assert_array_equal(stack.extra["position"][1, worst], np.full(6, 0.25))
    np.testing.assert_array_equal(stack.extra["velocity"][1, worst], np.zeros(6))
    assert stack.fitness[1, worst] == 0.375
    assert np.any(stack.extra["velocity"][0] != 0)  # the other island is untouched


# ---- GA -----------------------------------------------------------------------------


def test_tournament_by_hand():
    fitness = np.array([[3.0, 1.0, np.inf, 1.0]])
    contestants = np.array([[[0, 1], [2, 0], [3, 1], [2, 2]]])
    # the lower fitness wins; +inf (NaN) always loses; on a tie the first listed wins
    np.testing.assert_array_equal(tournament(fitness, contestants), [[1, 0, 3, 2]])


def test_blx_crossover_by_hand():
    p1 = np.array([0.0, 4.0, 1.0])
    p2 = np.array([2.0, 2.0, 1.0])
    u = np.array([0.0, 0.5, 0.7])
    # interval [min - 0.5 I, max + 0.5 I]: [-1, 3] and [1, 5]; equal parents give the parent
    np.testing.assert_array_equal(blx_crossover(p1, p2, u, 0.5), [-1.0, 3.0, 1.0])
    np.testing.assert_array_equal(blx_crossover(p1, p2, np.ones(3), 0.5), [3.0, 5.0, 1.0])
    np.testing.assert_allclose(blx_crossover(p1, p2, np.full(3, 0.25), 0.0), [0.5, 2.5, 1.0])


def test_gaussian_mutation_by_hand():
    x = np.array([[0.0, 0.0, 0.9, -0.9]])
    u = np.array([[0.1, 0.5, 0.1, 0.19]])
    z = np.array([[1.0, 1.0, 1.0, -2.0]])
    out = gaussian_mutation(x, u, z, 0.2, np.full(4, 0.5), np.full(4, -1.0), np.full(4, 1.0))
    # genes 0, 2, 3 mutate (u < 0.2); 0.9 + 0.5 and -0.9 - 1.0 are clipped
    np.testing.assert_array_equal(out, [[0.5, 0.0, 1.0, -1.0]])


def test_mutation_scale_shrinks_linearly():
    assert mutation_scale(1, 100, 0.1) == 0.1
    assert mutation_scale(51, 100, 0.1) == pytest.approx(0.05)
    assert mutation_scale(100, 100, 0.1) == pytest.approx(0.001)


def test_keep_best_is_elitist_and_prefers_parents_on_ties():
    pop = np.array([[[0.0], [1.0], [2.0]]])
    f = np.array([[0.0, 1.0, 2.0]])
    kids = np.array([[[10.0], [11.0], [12.0]]])
    kf = np.array([[1.0, np.inf, -1.0]])
    x, fx = keep_best(pop, f, kids, kf)
    np.testing.assert_array_equal(fx, [[-1.0, 0.0, 1.0]])
    np.testing.assert_array_equal(x[0, :, 0], [12.0, 0.0, 1.0])  # the parent wins the tie at 1.0


def test_ga_ask_assembles_the_operators_from_its_own_draws():
    strategy = GA()
    stack = make(SPHERE, strategy, islands=2, size=5, maxiter=10)
    rngs = copy.deepcopy(stack.rngs)
    out = strategy.ask(stack, 4)
    lower, upper = SPHERE.lower, SPHERE.upper
    for i, rng in enumerate(rngs):
        contestants = rng.integers(0, 5, size=(6, 2))
        cross, u = rng.random(3), rng.random((2, 3, 6))
        mutate, z = rng.random((5, 6)), rng.standard_normal((5, 6))
        parents = stack.population[i, tournament(stack.fitness[i], contestants)]
        p1, p2 = parents[:3], parents[3:]
        crossed = (cross < 0.8)[:, None]
        c1 = np.where(crossed, blx_crossover(p1, p2, u[0]), p1)
        c2 = np.where(crossed, blx_crossover(p1, p2, u[1]), p2)
        children = np.clip(np.concatenate([c1, c2])[:5], lower, upper)  # n = 5: one child dropped
        sigma = mutation_scale(4, 10, 0.1) * (upper - lower)
        np.testing.assert_array_equal(
            out[i], gaussian_mutation(children, mutate, z, 0.2, sigma, lower, upper)
        )


def test_ga_asks_exactly_n_children_for_odd_islands_and_never_loses_its_best():
    strategy = GA()
    stack = make(SPHERE, strategy, islands=2, size=7, maxiter=30)
    assert strategy.ask(stack, 1).shape == (2, 7, 6)
    best = stack.fitness.min(axis=1)
    for _ in range(6):
        advance_stack(stack, SPHERE, strategy, 5)
        assert np.all(stack.fitness.min(axis=1) <= best)
        best = stack.fitness.min(axis=1)
    assert list(stack.nfev) == [7 * 31, 7 * 31]


# ---- ACO_R --------------------------------------------------------------------------


def test_acor_weights_formula():
    k, q = 4, 0.5  # q k = 2
    expected = np.exp(-np.array([0.0, 1.0, 4.0, 9.0]) / 8.0) / (2.0 * np.sqrt(2.0 * np.pi))
    np.testing.assert_allclose(acor_weights(k, q), expected, rtol=1e-15)
    w = acor_weights(40, 1e-4)
    assert w[0] > 0 and w[1] == 0.0  # a tiny q puts all the weight on the best


def test_acor_sigma_and_sampling_by_hand():
    archive = np.array([[0.0, 0.0], [1.0, 2.0], [4.0, -1.0]])  # sorted best first
    sigma = acor_sigma(archive, xi=0.5)
    # rank 0: xi * (|0-1| + |0-4|) / 2 = 1.25 and xi * (2 + 1) / 2 = 0.75
    np.testing.assert_allclose(sigma, [[1.25, 0.75], [1.0, 1.25], [1.75, 1.0]])
    z = np.array([[1.0, -1.0], [2.0, 0.0]])
    lower, upper = np.full(2, -10.0), np.full(2, 10.0)
    out = acor_sample(archive, sigma, np.array([1, 2]), z, lower, upper)
    np.testing.assert_allclose(out, [[2.0, 0.75], [7.5, -1.0]])
    # one kernel per coordinate
    out = acor_sample(archive, sigma, np.array([[0, 2], [2, 0]]), z, lower, upper)
    np.testing.assert_allclose(out, [[1.25, -2.0], [7.5, 0.0]])


def test_acor_sampling_mean_and_std():
    archive = np.array([[0.0, 0.0], [1.0, 2.0], [4.0, -1.0]])
    sigma = acor_sigma(archive, xi=0.85)
    z = np.random.default_rng(0).standard_normal((200_000, 2))
    out = acor_sample(archive, sigma, np.full(200_000, 1), z, np.full(2, -1e3), np.full(2, 1e3))
    np.testing.assert_allclose(out.mean(axis=0), archive[1], atol=0.01)
    np.testing.assert_allclose(out.std(axis=0), sigma[1], rtol=0.01)


def test_acor_select_roulette():
    p = np.array([0.5, 0.3, 0.2])
    np.testing.assert_array_equal(
        acor_select(p, np.array([0.0, 0.4999, 0.5, 0.7999, 0.8, 0.99999])), [0, 0, 1, 1, 2, 2]
    )
    counts = np.bincount(
        acor_select(
            acor_weights(5, 0.3) / acor_weights(5, 0.3).sum(), np.random.default_rng(1).random(100_000)
        ),
        minlength=5,
    )
    w = acor_weights(5, 0.3)
    np.testing.assert_allclose(counts / 1e5, w / w.sum(), atol=0.01)


def test_acor_ask_ranks_the_archive_and_uses_its_own_draws():
    strategy = ACOR(q=0.3)
    stack = make(SPHERE, strategy, islands=2, size=8)
    order = np.argsort(stack.fitness, axis=1, kind="stable")
    assert not np.all(order == np.arange(8))  # the initial archive is unsorted
    rngs = copy.deepcopy(stack.rngs)
    out = strategy.ask(stack, 1)
    w = acor_weights(8, 0.3)
    for i, rng in enumerate(rngs):
        u, z = rng.random(8), rng.standard_normal((8, 6))
        archive = stack.population[i, order[i]]
        expected = acor_sample(
            archive, acor_sigma(archive, 0.85), acor_select(w / w.sum(), u), z, SPHERE.lower, SPHERE.upper
        )
        np.testing.assert_array_equal(out[i], expected)


def test_acor_archive_keeps_the_n_best():
    strategy = ACOR()
    stack = make(SPHERE, strategy, islands=1, size=6)
    archive, f = stack.population.copy(), stack.fitness.copy()
    ants = strategy.ask(stack, 1)
    fa = sphere(ants[0])[None]
    strategy.tell(stack, ants, fa)
    allf = np.concatenate([f, fa], axis=1)
    np.testing.assert_array_equal(stack.fitness, np.sort(allf, axis=1)[:, :6])
    every = np.concatenate([archive, ants], axis=1)[0]
    np.testing.assert_array_equal(stack.population[0], every[np.argsort(allf[0], kind="stable")[:6]])


# ---- all three through the shared machinery -----------------------------------------


@pytest.mark.parametrize("problem", [SPHERE, NOISY], ids=["sphere", "noisy"])
@pytest.mark.parametrize("name", sorted(BASELINES))
def test_stacked_islands_equal_islands_advanced_one_by_one(problem, name):
    strategy = BASELINES[name]
    stacked = make(problem, strategy)
    alone = split_stack(make(problem, strategy))
    immigrants = {
        2: [Immigrants(np.zeros((1, 6)), np.zeros(1))],
        0: [Immigrants(np.ones((2, 6)), np.full(2, 6.0))],
    }
    for epoch in range(3):
        reports = advance_stack(
            stacked, problem, strategy, 15, immigrants if epoch == 1 else None, report_size=2
        )
        single = [
            advance_stack(s, problem, strategy, 15, immigrants if epoch == 1 else None, report_size=2)[0]
            for s in alone
        ]
        for r, q in zip(reports, single, strict=True):
            np.testing.assert_array_equal(r.history, q.history)
            np.testing.assert_array_equal(r.best_x, q.best_x)
            assert r.nfev == q.nfev
    assert_same_stack(stacked, stack_islands(alone))


@pytest.mark.parametrize("name", sorted(BASELINES))
@pytest.mark.parametrize("islands, pop_size", [(1, 40), (2, 42)], ids=["one", "two-odd"])
def test_equal_budgets(name, islands, pop_size):
    calls = []

    def counted(X):
        calls.append(len(X))
        return sphere(X)

    res = minimize(
        counted,
        BOUNDS5,
        method=name,
        islands=islands,
        pop_size=pop_size,
        maxiter=23,
        migration_interval=5,
        vectorized="rows",
        seed=0,
    )
    assert res.nfev == sum(calls) == pop_size * 24
    assert set(calls) == {pop_size // islands}


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_registered_with_one_island_by_default(name):
    assert METHODS[name].islands == 1
    assert METHODS[name].strategy == BASELINES[name]


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_same_seed_identical_different_seed_different_with_migration(name):
    kw = dict(method=name, islands=2, maxiter=40, migration_interval=5, migrants=2, vectorized="rows")
    a, b = minimize(sphere, BOUNDS5, seed=7, **kw), minimize(sphere, BOUNDS5, seed=7, **kw)
    c = minimize(sphere, BOUNDS5, seed=8, **kw)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.history, b.history)
    assert a.fun == b.fun and a.nfev == b.nfev
    assert not np.array_equal(a.x, c.x)


@pytest.mark.parametrize("name", sorted(BASELINES))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_converges_on_the_5d_sphere(name, seed):
    # Worst of 30 seeds measured at pop 40 x 200 iterations: PSO 6e-17, GA 1e-6, ACO_R 4e-43.
    res = minimize(sphere, BOUNDS5, method=name, pop_size=40, maxiter=200, vectorized="rows", seed=seed)
    assert res.status == 1 and res.fun < 1e-4
    assert np.all(np.diff(res.history) <= 0)


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_works_with_two_islands_and_migration(name):
    kw = dict(method=name, islands=2, pop_size=40, maxiter=100, vectorized="rows", seed=4)
    a = minimize(sphere, BOUNDS5, migration_interval=5, **kw)
    b = minimize(sphere, BOUNDS5, migration_interval=1000, **kw)  # no exchange at all
    assert a.status == 1 and a.fun < 1e-2
    assert not np.array_equal(a.history, b.history)


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_nan_never_becomes_the_best(name):
    def half_nan(X):
        f = (X**2).sum(axis=1)
        f[X[:, 0] > 0] = np.nan
        return f

    problem = Problem(half_nan, bounds=(np.full(3, -1.0), np.full(3, 1.0)))
    strategy = BASELINES[name]
    stack = make(problem, strategy, islands=2, size=8, maxiter=20)
    advance_stack(stack, problem, strategy, 20)
    assert not np.isnan(stack.fitness).any()
    assert np.all(np.isfinite(stack.best_ever_f)) and np.all(stack.best_ever_x[:, 0] <= 0)
    res = minimize(half_nan, [(-1.0, 1.0)] * 3, method=name, maxiter=30, vectorized="rows", seed=0)
    assert res.status == 1 and np.isfinite(res.fun) and res.x[0] <= 0


@pytest.mark.parametrize(
    "make_bad, match",
    [
        (lambda: PSO(w_damp=0.0), "w_damp"),
        (lambda: PSO(c1=-1.0), "c1"),
        (lambda: PSO(velocity_fraction=0.0), "velocity_fraction"),
        (lambda: GA(pc=1.5), "pc"),
        (lambda: GA(pm=-0.1), "pm"),
        (lambda: GA(tournament_size=0), "tournament_size"),
        (lambda: ACOR(q=0.0), "q"),
        (lambda: ACOR(xi=-1.0), "xi"),
    ],
)
def test_bad_parameters(make_bad, match):
    with pytest.raises(ValueError, match=match):
        make_bad()
