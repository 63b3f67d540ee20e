"""Capture geometry, target drift and recovery, and short missions end to end on the twin."""

import math

import numpy as np
import pytest
import torch

from asvrl.envs.twin import torchscript_controller
from asvrl.integration import (
    NET_OPENING,
    Mission,
    NearestEligibleArbiter,
    TourArbiter,
    TrackingArbiter,
    in_net,
    run_mission,
    small_area,
)
from asvrl.testing.controllers import HeadingController

CTRL = torchscript_controller(torch.jit.script(HeadingController()))


def test_net_opening_is_between_the_hulls():
    # Kingfisher: 0.98-1.0 m beam, 0.127 m pontoons -> a 0.75 m gap; bows at +0.65 m
    assert NET_OPENING == {"x_min": -0.10, "x_max": 0.65, "half_width": 0.30}
    pts = [(0.3, 0.0), (0.64, 0.29), (0.7, 0.0), (0.3, 0.31), (-0.11, 0.0), (-0.09, -0.29)]
    np.testing.assert_array_equal(in_net((0.0, 0.0, 0.0), pts), [True, True, False, False, False, True])
    # the same body-frame points for a boat at (2, 3) heading 90 deg: body (x, y) -> world (2 - y, 3 + x)
    world = [(2 - y, 3 + x) for x, y in pts]
    np.testing.assert_array_equal(in_net((2.0, 3.0, math.pi / 2), world), in_net((0.0, 0.0, 0.0), pts))


class Still:
    """A controller that never thrusts."""

    def __call__(self, obs):
        return np.zeros(2)


def test_targets_drift_with_the_leeway_in_calm_water():
    area, wps = small_area()
    m = Mission("drift-test", area, [(50.0, 50.0)], [(3.0, 2.0), (6.0, 3.0)], leeway=(0.02, -0.01),
                time_limit_s=20.0)  # fmt: skip
    r = run_mission(Still(), m, NearestEligibleArbiter())
    assert r.end == "time_limit"
    for i, p0 in enumerate([(3.0, 2.0), (6.0, 3.0)]):
        path = r.target_paths[i]
        # the position is recorded at every step before drifting: after n steps it moved n * dt * leeway
        n = len(path) - 1
        np.testing.assert_allclose(path[-1], np.array(p0) + n * 0.1 * np.array([0.02, -0.01]), atol=1e-12)
    assert r.distance_m == pytest.approx(0.0, abs=1e-9)


def test_targets_leaving_the_area_are_recovered_by_hand_and_the_next_is_deployed():
    area, wps = small_area()
    m = Mission("recovery", area, wps, [(5.0, 14.0), (2.0, 0.0)], max_active=1, time_limit_s=60.0,
                stop_when_all_captured=True)  # fmt: skip
    r = run_mission(CTRL, m, NearestEligibleArbiter())
    kinds = [(e["kind"], e.get("target")) for e in r.events if e["kind"] in ("deploy", "recovered", "capture")]
    assert kinds[:3] == [("deploy", 0), ("recovered", 0), ("deploy", 1)]
    assert r.failures["left_area"] == 1 and r.captured == 1 and r.never_captured == 1
    assert r.end == "no_targets_left"


@pytest.mark.parametrize("arbiter", [NearestEligibleArbiter(), TrackingArbiter(), TourArbiter()],
                         ids=["paper", "tracking", "tour"])  # fmt: skip
def test_a_short_mission_captures_targets_on_the_lane(arbiter):
    area, _ = small_area()
    wps = [(0.0, 0.0), (12.0, 0.0)]
    m = Mission("lane", area, wps, [(4.0, 0.2), (6.5, -0.2)], start_pose=(-2.0, 0.0, 0.0), time_limit_s=120.0)
    r = run_mission(CTRL, m, arbiter, seed=3)
    assert r.end == "tour_done" and r.captured == 2, r.events
    caps = [e for e in r.events if e["kind"] == "capture"]
    assert [e["target"] for e in caps] == [0, 1]
    # each capture happened with the target inside the net opening of the true pose then
    for e in caps:
        i = np.searchsorted(r.t, e["t"])
        assert in_net(r.pose[i], r.target_paths[e["target"]][-1:])[0]
    # the boat went at least from its start to the last target
    assert r.distance_m >= 8.4 and r.time_s > 0
    row = r.row()
    assert row["captured_autonomous"] == 2 and row["arbiter"] == arbiter.name and row["bottles"] == 2
    assert len(r.detections) and np.nanmax(r.detections[:, 3]) < 1.0  # SP noise-free: errors from the hull's pitch


def test_mission_validation():
    area, wps = small_area()
    for kw, msg in (({"waypoints": np.zeros((0, 2))}, "at least one waypoint"),
                    ({"targets": [(np.nan, 0.0)]}, "finite"), ({"max_active": 0}, "max_active"),
                    ({"area": (0, 0, -1, 5)}, "area"), ({"laps": 0}, "laps"), ({"capture_radius": 0.0}, "capture_radius")):  # fmt: skip
        args = {"name": "x", "area": area, "waypoints": wps, "targets": [(1.0, 1.0)], **kw}
        with pytest.raises(ValueError, match=msg):
            Mission(**args)


def test_targets_drift_with_the_twins_surface_current():
    from asvrl.envs.twin import WeatherConfig

    area, _ = small_area()
    calm_wind = WeatherConfig(current_mean=(0.05, -0.03), current_std=0.0, wind_force_std=0.0, wind_moment_std=0.0)
    m = Mission("current", area, [(50.0, 50.0)], [(3.0, 2.0)], leeway=(0.01, 0.0), windage=0.5, weather=calm_wind,
                time_limit_s=10.0)  # fmt: skip
    r = run_mission(Still(), m, NearestEligibleArbiter())
    n = len(r.target_paths[0]) - 1
    np.testing.assert_allclose(r.target_paths[0][-1], np.array([3.0, 2.0]) + n * 0.1 * np.array([0.06, -0.03]),
                               atol=1e-12)  # fmt: skip
    with pytest.raises(ValueError, match="windage"):
        Mission("x", area, [(0.0, 0.0)], [(1.0, 1.0)], windage=-1.0)


def test_a_bottle_half_a_metre_ahead_is_inside_the_net_and_captured_in_a_mission():
    # body (0.5, 0): between the hulls, behind the bows at +0.65 m; outside a 0.30 m disc at the centre
    m = Mission("net", (-5.0, -5.0, 5.0, 5.0), [(4.0, 4.0)], [(0.5, 0.0), (0.0, 0.5)], time_limit_s=1.0)
    r = run_mission(Still(), m, NearestEligibleArbiter())
    assert r.capture_times[0] == 0.0 and np.isnan(r.capture_times[1]) and r.captured == 1


@pytest.mark.parametrize("leeway", [(float("nan"), 0.0), (0.0, float("inf"))])
def test_a_non_finite_leeway_is_refused(leeway):
    # before: accepted, and every bottle then counted as recovered by hand
    area, wps = small_area()
    with pytest.raises(ValueError, match="leeway must be two finite numbers"):
        Mission("bad", area, wps, [(3.0, 2.0)], leeway=leeway)


def test_a_near_miss_is_a_pursuit_that_came_within_a_metre_and_ended_without_a_capture():
    import asvrl.integration.mission as mission_mod
    from asvrl.integration.arbiter import GoalChoice
    from asvrl.integration.mission import NEAR_MISS_M, PURSUIT_GRACE_S, Targets, _Pursuits

    assert NEAR_MISS_M == 1.0 and PURSUIT_GRACE_S == 3.0
    area, _ = small_area()
    m = Mission("nm", area, [(9.0, 0.0)], [(3.0, 0.0), (6.0, 0.0), (8.0, 0.0)])
    tg = Targets(m)
    tg.deploy(0.0, [])

    class Blind:  # a camera that sees nothing: every abandoned pursuit is "lost at the FOV edge"
        camera, max_range = None, 0.0

    def step(t, target, xy, source="track"):
        goal = GoalChoice(np.array([9.0, 0.0]), source, 0, max(target, 0), target)
        book.update(t, goal, tg, Blind, np.array([*xy, 0.0]), events)

    book, events = _Pursuits(), []
    in_view = mission_mod._in_view
    mission_mod._in_view = lambda cam, pose, xy, rng: np.zeros(len(xy), bool)
    try:
        step(0.0, 0, (0.0, 0.0))
        step(1.0, 0, (2.05, 0.0))  # 0.95 m from target 0
        step(2.0, 1, (3.0, 1.5))  # ... then off to target 1: judged 3 s later
        assert book.fails["near_misses"] == 0 and book.pending
        step(4.9, 1, (4.0, 1.1))
        assert book.fails["near_misses"] == 0
        step(5.0, 1, (4.0, 1.1))
        assert book.fails["near_misses"] == 1 and book.fails["lost_at_fov_edge"] == 1
        step(6.0, -1, (4.0, 1.1), "waypoint")  # target 1: 2.3 m at the closest, not near
        tg.captured[2], tg.capture_t[2] = False, np.nan
        step(7.0, 2, (7.5, 0.0))
        step(8.0, -1, (7.9, 0.0), "waypoint")  # target 2 left for the tour a moment before its capture ...
        tg.captured[2], tg.capture_t[2] = True, 8.5
        book.judge(math.inf, tg, events)
    finally:
        mission_mod._in_view = in_view
    # ... is no failure; target 1 (abandoned, never captured) is one, but not a near miss
    assert [(e["target"], e["near_miss"]) for e in events if e["kind"] == "switch"] == [(0, True), (1, False)]
    assert book.fails["near_misses"] == 1 and book.fails["lost_at_fov_edge"] == 2
