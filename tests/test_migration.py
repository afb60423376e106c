"""The local (every T) and global (every 2T) exchanges."""

import numpy as np
import pytest

from island_aoa.coordinator import epoch_lengths
from island_aoa.island import IslandReport
from island_aoa.migration import MigrationPolicy


def reports(best_values, k=1, d=3):
    out = []
    for i, b in enumerate(best_values):
        f = b + np.arange(k, dtype=float)
        out.append(
            IslandReport(island=i, best_x=np.full((k, d), float(i)), best_f=f, history=np.empty(0), nfev=0)
        )
    return out


def test_nothing_between_exchanges():
    policy = MigrationPolicy(interval=10)
    rng = np.random.default_rng(0)
    assert policy.plan(15, reports([3.0, 1.0, 2.0, 4.0]), rng) == {}
    assert policy.plan(10, reports([3.0]), rng) == {}  # one island: nothing to exchange


def test_local_exchange_every_T_moves_k_best_between_two_distinct_islands():
    policy = MigrationPolicy(interval=10, migrants=2)
    rng = np.random.default_rng(1)
    seen = set()
    for _ in range(50):
        plan = policy.plan(10, reports([3.0, 1.0, 2.0, 4.0], k=2), rng)
        assert len(plan) == 1
        ((target, moves),) = plan.items()
        assert len(moves) == 1
        source = int(moves[0].x[0, 0])  # best_x rows carry their island id
        assert source != target
        assert moves[0].f.shape == (2,)
        seen.add((source, target))
    assert len(seen) > 6  # drawn at random, not a fixed ring


def test_at_2T_local_then_global_best_to_every_other_island():
    policy = MigrationPolicy(interval=5)
    rng = np.random.default_rng(2)
    best_values = [3.0, 1.0, 2.0, 4.0]  # island 1 holds the global best
    for _ in range(20):
        plan = policy.plan(10, reports(best_values), rng)
        assert 1 not in plan or len(plan[1]) == 1  # the home island only ever gets the local migrant
        for island in (0, 2, 3):
            moves = plan[island]
            assert moves[-1].f[0] == 1.0 and moves[-1].x[0, 0] == 1.0  # global best applied last
            assert len(moves) in (1, 2)
        total_local = sum(len(m) for m in plan.values()) - 3
        assert total_local == 1


def test_plan_is_deterministic_in_the_coordinator_stream():
    policy = MigrationPolicy(interval=4)
    a = [policy.plan(t, reports([3.0, 1.0, 2.0]), np.random.default_rng(7)) for t in (4, 8)]
    b = [policy.plan(t, reports([3.0, 1.0, 2.0]), np.random.default_rng(7)) for t in (4, 8)]
    for pa, pb in zip(a, b, strict=True):
        assert pa.keys() == pb.keys()


@pytest.mark.parametrize("maxiter, interval, expected", [(10, 5, [5, 5]), (12, 5, [5, 5, 2]), (3, 5, [3])])
def test_epoch_lengths(maxiter, interval, expected):
    assert epoch_lengths(maxiter, interval) == expected


def test_the_three_parts_compose_and_a_custom_replacement_travels_with_the_immigrants():
    from island_aoa.island import apply_immigrants
    from island_aoa.migration import (
        BestSelection,
        Immigrants,
        PaperTopology,
        ReplacementPolicy,
        Route,
        WorstReplacement,
    )
    from island_aoa.strategies import AOA

    class FirstRows(ReplacementPolicy):
        def rows(self, fitness, count):
            return np.arange(count)

    default = MigrationPolicy(interval=5)
    assert (default.topology, default.selection, default.replacement) == (
        PaperTopology(),
        BestSelection(),
        WorstReplacement(),
    )
    policy = MigrationPolicy(interval=5, migrants=2, replacement=FirstRows())
    plan = policy.plan(5, reports([3.0, 1.0], k=2), np.random.default_rng(0))
    ((target, (batch,)),) = plan.items()
    assert isinstance(batch, Immigrants) and isinstance(batch.replacement, FirstRows) and len(batch.f) == 2

    class Stack:  # the members apply_immigrants touches
        ids = (target,)
        population = np.full((1, 4, 3), 9.0)
        fitness = np.full((1, 4), 9.0)
        best_ever_f = np.full(1, 9.0)
        best_ever_x = np.full((1, 3), 9.0)

    stack = Stack()
    apply_immigrants(stack, AOA(), plan)
    assert stack.fitness[0].tolist() == [*batch.f.tolist(), 9.0, 9.0]  # the first rows, not the worst
    # a topology is who sends to whom: the paper's routes at a global exchange
    routes = PaperTopology().routes(10, 5, 2, reports([3.0, 1.0, 2.0]), np.random.default_rng(1))
    assert routes[0].size == 2 and routes[1:] == [Route(1, 0, 1), Route(1, 2, 1)]


def test_the_pair_is_numpys_choice_without_replacement_to_the_bit():
    from island_aoa.migration import distinct_pair

    for n in range(2, 61):
        a, b = np.random.default_rng(n), np.random.default_rng(n)
        for _ in range(30):
            assert distinct_pair(a, n) == tuple(b.choice(n, size=2, replace=False).tolist())
        assert a.random() == b.random()  # both generators left in the same state
