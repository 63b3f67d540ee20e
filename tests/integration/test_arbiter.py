"""The paper's goal selection mu, one rule at a time, on hand-built detection sequences."""

import numpy as np
import pytest

from asvrl.integration import NearestEligibleArbiter
from asvrl.perception import Detection

WPS = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)]


def det(x, y, t, target=-1):
    return Detection(pixel=(600.0, 500.0), stamp=t, world=(x, y), target=target)


def arbiter(**kw):
    a = NearestEligibleArbiter(**{"tau_max": 5.0, "r_z": 0.3, "r_w": 1.5, "r_d": 5.0, **kw})
    a.reset(WPS)
    return a


def test_the_paper_defaults():
    a = NearestEligibleArbiter()
    assert a.params() == {"tau_max": 5.0, "r_z": 0.3, "r_w": 1.5, "r_d": 5.0, "loop": False}


def test_no_detection_gives_the_current_waypoint_and_it_advances_within_r_w():
    a = arbiter()
    g = a.update(0.0, (-5.0, 0.0, 0.0))
    assert g.source == "waypoint" and g.waypoint_index == 0 and tuple(g.goal) == (0.0, 0.0)
    g = a.update(0.1, (-1.49, 0.0, 0.0))  # within r_w = 1.5 of w_0
    assert g.waypoint_index == 1 and tuple(g.goal) == (10.0, 0.0)
    g = a.update(0.2, (8.4, 0.0, 0.0))  # 1.6 m from w_1: not yet
    assert g.waypoint_index == 1


def test_nearest_eligible_detection_wins():
    a = arbiter()
    a.update(0.0, (-1.0, 0.0, 0.0))  # w_0 visited, k = 1 (w_1 = (10, 0))
    # eligible: within r_d = 5 of w_1; the nearest to the boat is chosen, not the nearest to w_1
    g = a.update(0.5, (2.0, 0.0, 0.0), [det(9.0, 0.0, 0.5, 1), det(6.0, 1.0, 0.5, 2), det(2.0, 1.0, 0.5, 3)])
    assert g.source == "detection" and g.target == 2 and tuple(g.goal) == (6.0, 1.0)
    # (2, 1) is 8.06 m from w_1: not eligible although it is the closest to the boat


def test_detection_outside_r_d_is_not_eligible_until_its_waypoint_is_current():
    a = arbiter()
    a.update(0.0, (-1.0, 0.0, 0.0))  # k = 1
    g = a.update(0.1, (5.0, 0.0, 0.0), [det(10.0, 6.0, 0.1, 7)])  # 6 m from w_1 = (10, 0)
    assert g.source == "waypoint" and g.waypoint_index == 1
    g = a.update(0.2, (9.0, 0.0, 0.0))  # w_1 reached: w_2 = (10, 10) is 4 m from the detection
    assert g.waypoint_index == 2 and g.source == "detection" and g.target == 7


def test_detections_expire_after_tau_max():
    a = arbiter()
    a.update(0.0, (-1.0, 0.0, 0.0))
    assert a.update(1.0, (0.0, 0.0, 0.0), [det(8.0, 0.0, 1.0)]).source == "detection"
    assert a.update(6.0, (0.0, 0.0, 0.0)).source == "detection"  # exactly tau_max old: still active
    g = a.update(6.01, (0.0, 0.0, 0.0))
    assert g.source == "waypoint" and len(a.active) == 0


def test_collection_removes_a_young_detection_within_r_z():
    a = arbiter()
    a.update(0.0, (-1.0, 0.0, 0.0))
    a.update(1.0, (0.0, 0.0, 0.0), [det(5.0, 0.0, 1.0), det(5.0, 0.5, 1.0)])
    g = a.update(1.1, (5.0, 0.29, 0.0))  # within 0.3 of both
    assert g.source == "waypoint" and a.collected == 2 and len(a.active) == 0


def test_end_of_tour_loop_and_laps():
    a = arbiter()
    for p in WPS:
        g = a.update(0.0, (*p, 0.0))
    assert g.source == "done" and g.goal is None and a.tour_done
    b = arbiter(loop=True)
    for p in WPS:
        g = b.update(0.0, (*p, 0.0))
    assert g.source == "waypoint" and g.waypoint_index == 0 and b.lap == 1
    c = arbiter()
    c.reset(WPS, laps=2)
    for p in WPS + WPS:
        g = c.update(0.0, (*p, 0.0))
    assert g.source == "done" and c.lap == 1


def test_after_the_tour_detections_near_the_last_waypoint_are_still_pursued():
    a = arbiter()
    for p in WPS[:2]:
        a.update(0.0, (*p, 0.0))
    g = a.update(0.5, (10.0, 9.0, 0.0), [det(12.0, 12.0, 0.5, 4)])  # w_2 visited; detection 2.8 m from it
    assert a.tour_done and g.source == "detection" and g.target == 4
    assert a.update(0.6, (12.0, 12.0, 0.0)).source == "done"  # collected: nothing left


@pytest.mark.parametrize("kw", [{"tau_max": 0.0}, {"r_z": -1.0}, {"r_w": float("nan")}, {"r_d": float("inf")}])
def test_bad_parameters_raise(kw):
    with pytest.raises(ValueError, match="NearestEligibleArbiter"):
        NearestEligibleArbiter(**kw)


def test_bad_inputs_raise():
    a = arbiter()
    with pytest.raises(ValueError, match="finite"):
        a.update(0.0, (np.nan, 0.0, 0.0))
    with pytest.raises(ValueError, match="world position"):
        a.update(0.0, (0.0, 0.0, 0.0), [Detection(pixel=(1.0, 1.0), stamp=0.0)])
    with pytest.raises(ValueError, match="world position"):
        a.update(0.0, (0.0, 0.0, 0.0), [det(np.inf, 0.0, 0.0)])
    with pytest.raises(ValueError, match="laps"):
        a.reset(WPS, laps=0)


def test_exactly_r_w_from_the_waypoint_advances_the_tour():
    # the paper's rule: w_k is visited when ||p - w_k|| <= r_w (r_w = 1.5 m, the authors' field code)
    arb = NearestEligibleArbiter()
    arb.reset([(1.5, 0.0), (5.0, 0.0)])
    c = arb.update(0.0, (0.0, 0.0, 0.0))
    assert c.waypoint_index == 1 and c.source == "waypoint" and np.allclose(c.goal, (5.0, 0.0))
    arb.reset([(1.5 + 1e-9, 0.0), (5.0, 0.0)])
    assert arb.update(0.0, (0.0, 0.0, 0.0)).waypoint_index == 0
