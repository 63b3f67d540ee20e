"""The tour planner against brute force and hand-computed costs; the tour arbiter's behaviour."""

import itertools
import math

import numpy as np
import pytest

from asvrl.integration import TourArbiter
from asvrl.integration.tour import (
    TourCosts,
    _insertion,
    _insertion_deltas,
    _relocation_deltas,
    _two_opt_deltas,
    held_karp,
    improve_tour,  # fmt: skip
    plan_tour,
)
from tests.integration.test_tracking import seen


def test_costs_of_a_path_by_hand():
    # boat at the origin heading +x; points (2, 0) then (2, 2); end at (0, 2)
    cs = TourCosts((0.0, 0.0), 0.0, [(2.0, 0.0), (2.0, 2.0)], end=(0.0, 2.0), turn_radius=1.5)
    # legs 2 + 2 + 2; turns: 0 at the start, 90 deg at (2, 0), 90 deg at (2, 2)
    assert cs.cost([0, 1]) == pytest.approx(6.0 + 1.5 * math.pi)
    # the other order: legs sqrt(8) + 2 + sqrt(8); turns 45 deg at the start, 135 deg at (2, 2) (from
    # heading 45 to -90 deg) and 135 deg at (2, 0) (from -90 to 135 deg)
    assert cs.cost([1, 0]) == pytest.approx(2 * math.sqrt(8) + 2 + 1.5 * (math.pi / 4 + 2 * 3 * math.pi / 4))
    # open path: no leg to an end and no turn towards it
    op = TourCosts((0.0, 0.0), 0.0, [(2.0, 0.0), (2.0, 2.0)], turn_radius=1.5)
    assert op.cost([0, 1]) == pytest.approx(4.0 + 1.5 * math.pi / 2)


@pytest.mark.parametrize("turn_radius", [0.0, 1.5, 4.0])
def test_held_karp_is_optimal_against_brute_force(turn_radius):
    rng = np.random.default_rng(int(turn_radius * 10))
    for trial in range(25):
        n = int(rng.integers(1, 7))
        end = (rng.uniform(0, 20), 5.0) if trial % 2 else None
        cs = TourCosts((0.0, 0.0), rng.uniform(-3, 3), rng.uniform(0, 20, (n, 2)), end, turn_radius)
        order, cost = held_karp(cs)
        best = min(cs.cost(p) for p in itertools.permutations(range(n)))
        assert cost == pytest.approx(best, abs=1e-9) and cs.cost(order) == pytest.approx(cost, abs=1e-9)
        assert sorted(order.tolist()) == list(range(n))


def test_two_opt_deltas_equal_the_change_of_the_full_cost():
    rng = np.random.default_rng(5)
    cs = TourCosts((0.0, 0.0), 0.4, rng.uniform(0, 20, (9, 2)), (20.0, 10.0), 1.5)
    p = cs.path(rng.permutation(9))
    i, j = np.triu_indices(9, 1)
    d = _two_opt_deltas(cs, p, i + 2, j + 2)
    for a, b, delta in zip(i + 2, j + 2, d):
        q = p.copy()
        q[a : b + 1] = q[a : b + 1][::-1]
        assert cs.path_cost(q) - cs.path_cost(p) == pytest.approx(delta, abs=1e-9)


@pytest.mark.parametrize("end", [None, (20.0, 10.0)])
def test_insertion_deltas_equal_the_change_of_the_full_cost(end):
    """Cheapest insertion (what plans above 8 targets): each candidate's delta, the turn at the
    inserted point included, is the change of the whole path's cost."""
    rng = np.random.default_rng(7)
    cs = TourCosts((0.0, 0.0), 0.9, rng.uniform(0, 20, (14, 2)), end, 1.5)
    p = cs.path(rng.permutation(14)[:9])
    todo = [i for i in range(14) if i not in set(p)]
    d, es = _insertion_deltas(cs, p, todo)
    for a, e in enumerate(es):
        for b, x in enumerate(todo):
            q = np.insert(p, e + 1, x)
            assert cs.path_cost(q) - cs.path_cost(p) == pytest.approx(d[a, b], abs=1e-9)
    full = _insertion(cs, p, todo)  # each step takes the cheapest: no single insertion left beats the one taken
    assert sorted(full[2:-2].tolist()) == list(range(14))


def test_relocation_deltas_equal_the_change_of_the_full_cost():
    rng = np.random.default_rng(6)
    cs = TourCosts((0.0, 0.0), -0.3, rng.uniform(0, 20, (10, 2)), None, 1.5)
    p = cs.path(rng.permutation(10))
    d, ks, es = _relocation_deltas(cs, p)
    checked = 0
    for a, k in enumerate(ks):
        for b, e in enumerate(es):
            if np.isfinite(d[a, b]):
                q = np.insert(np.delete(p, k), e + 1 if e < k else e, p[k])
                assert cs.path_cost(q) - cs.path_cost(p) == pytest.approx(d[a, b], abs=1e-9)
                checked += 1
    assert checked > 50


def test_the_heuristic_is_near_optimal_deterministic_and_improves_on_insertion():
    rng = np.random.default_rng(7)
    gaps = []
    for _ in range(20):
        cs = TourCosts((0.0, 0.0), 0.0, rng.uniform(0, 25, (8, 2)), (25.0, 12.0), 1.5)
        _, exact = held_karp(cs)
        order, cost = plan_tour(cs, exact_max=0)
        assert sorted(order.tolist()) == list(range(8)) and cost >= exact - 1e-9
        assert plan_tour(cs, exact_max=0)[0].tolist() == order.tolist()  # no time budget: the same every time
        gaps.append(cost / exact - 1)
    assert np.mean(gaps) < 0.03 and max(gaps) < 0.12
    cs = TourCosts((0.0, 0.0), 0.0, rng.uniform(0, 30, (30, 2)), (30.0, 15.0), 1.5)
    start = cs.path(np.arange(30))
    assert cs.path_cost(improve_tour(cs, start)) < 0.6 * cs.path_cost(start)


def test_the_tour_arbiter_collects_along_a_row_instead_of_the_nearest_first():
    # targets at x = 3 (slightly left), 6, 9 on the lane, and one at (2, -1.2) just right of the bow:
    # the greedy cost-to-go takes (2, -1.2) ... both orders are checked against the planner's optimum
    arb = TourArbiter(cover_range=None)
    arb.reset([(20.0, 0.0)], area=(0.0, -5.0, 30.0, 5.0))
    pose = (0.0, 0.0, 0.0)
    pts = [(3.0, 0.4), (6.0, 0.0), (9.0, -0.3), (4.5, -1.0)]
    for t in (0.0, 0.5):
        g = arb.update(t, pose, [seen(p, pose, t, target=i) for i, p in enumerate(pts)])
    assert g.source == "track"
    cs = TourCosts(pose[:2], 0.0, [p for p in pts], (20.0, 0.0), arb.turn_radius)
    best, _ = held_karp(cs)
    ids = {tr.id: tr.target for tr in arb.tracker.tracks}
    assert [ids[i] for i in arb.plan] == best.tolist()
    assert g.target == best[0] and len(arb.plan_times) >= 1


def test_the_tour_arbiter_keeps_its_first_target_on_a_near_tie():
    arb = TourArbiter(cover_range=None, switch_margin=1.0, replan_period=0.0)
    arb.reset([(20.0, 0.0)], area=(0.0, -5.0, 30.0, 5.0))
    pose = (0.0, 0.0, 0.0)
    two = [(5.0, 0.6), (5.0, -0.6)]  # mirror images: the same cost either way
    for t in (0.0, 0.5):
        g = arb.update(t, pose, [seen(p, pose, t, target=i) for i, p in enumerate(two)])
    first = g.target
    for k in range(2, 10):  # tiny sideways moves make the other one a little cheaper: no switch
        side = 0.05 if first == 1 else -0.05
        p = (0.1 * k, side * k / 9, 0.0)
        g = arb.update(0.5 * k, p, [seen(q, p, 0.5 * k, target=i) for i, q in enumerate(two)])
        assert g.target == first


def test_bad_tour_arbiter_parameters_raise():
    with pytest.raises(ValueError, match="switch_margin"):
        TourArbiter(switch_margin=-1.0)
    with pytest.raises(ValueError, match="exact_max"):
        TourArbiter(exact_max=20)
    with pytest.raises(ValueError, match="replan_period"):
        TourArbiter(replan_period=math.nan)


def test_the_dense_cluster_scenario():
    from asvrl.integration.experiments import cluster_mission, experiment_missions

    sizes = set()
    for seed in range(8):
        m = cluster_mission(seed)
        x0, y0, x1, y1 = m.area
        assert (x0, y0, x1, y1) == (0.0, 0.0, 30.0, 15.0) and m.weather is None and m.stop_when_all_captured
        k = len(m.targets) // 8
        sizes.add(k)
        assert len(m.targets) == 8 * k and 3 <= k <= 5
        assert (m.targets >= [0.5, 0.5]).all() and (m.targets <= [29.5, 14.5]).all()
        groups = m.targets.reshape(k, 8, 2)  # each cluster is tight: its bottles within ~3 sigma of their mean
        assert (np.hypot(*(groups - groups.mean(1, keepdims=True)).transpose(2, 0, 1)) < 3.5).all()
    assert sizes == {3, 4, 5}
    assert [mm.name for mm in experiment_missions("cluster", seed=2)] == ["cluster"]
    np.testing.assert_array_equal(cluster_mission(2).targets, cluster_mission(2).targets)
