"""OnboardController's safety rules and latency compensation, each on its own, with a fake clock."""

import time

import numpy as np
import pytest
import torch

from asvrl.deploy import export_bundle, load_bundle
from asvrl.deploy.runtime import Heartbeat, OnboardController
from asvrl.perception import CameraModel, Detection
from asvrl.perception.pipeline import PerceptionPipeline, PoseHistory
from asvrl.testing.controllers import HeadingController


class Clock:
    def __init__(self, t=0.0):
        self.t = t

    def __call__(self):
        return self.t


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    d = export_bundle(torch.jit.script(HeadingController()), tmp_path_factory.mktemp("b") / "bundle")
    return load_bundle(d)


def runtime(bundle, clock, **kw):
    return OnboardController(bundle, waypoints=[(10.0, 0.0), (10.0, 10.0)], clock=clock, **kw)


def test_stale_or_future_pose_gives_zero_thrust(bundle):
    clk = Clock(0.0)
    rt = runtime(bundle, clk)
    assert np.all(rt.tick() == 0) and rt.rejections[-1][1] == "no pose yet"
    rt.on_pose(0.0, (0, 0, 0), (0.3, 0, 0))
    clk.t = 0.5
    assert np.abs(rt.tick()).sum() > 0
    clk.t = 1.01
    assert np.all(rt.tick() == 0) and rt.rejections[-1][1] == "pose 1.01 s old"
    rt.on_pose(1.0, (0.3, 0, 0), (0.3, 0, 0))
    assert np.abs(rt.tick()).sum() > 0
    clk.t = -0.5  # the clock is behind the poses by more than the timeout: frozen or skewed
    assert np.all(rt.tick() == 0) and "ahead of the clock" in rt.rejections[-1][1]


def test_bad_input_is_rejected_with_a_reason_and_commands_stay_in_range(bundle):
    clk = Clock(0.0)
    rt = runtime(bundle, clk)
    assert rt.on_pose(0.0, (0, 0, 0), (0, 0, 0))
    assert not rt.on_pose(0.1, (np.nan, 0, 0), (0, 0, 0)) and "non-finite pose" in rt.rejections[-1][1]
    assert not rt.on_pose(0.1, (0, 0), (0, 0, 0)) and "malformed pose" in rt.rejections[-1][1]
    assert not rt.on_pose(0.0, (0, 0, 0), (0, 0, 0)) and "not after the last" in rt.rejections[-1][1]
    assert not rt.on_detections(0.0, [[np.inf, 3.0]]) and "non-finite detections" in rt.rejections[-1][1]
    assert not rt.on_detections(0.0, [[1.0, 2.0, 3.0]]) and "malformed detections" in rt.rejections[-1][1]
    assert not rt.on_detections(7.0, [[600.0, 500.0]]) and "no pose at the image time" in rt.rejections[-1][1]
    assert not rt.on_detections(-1.0, [[600.0, 500.0]]) and "no pose at the image time" in rt.rejections[-1][1]
    rng = np.random.default_rng(0)
    for k in range(1, 200):
        clk.t = 0.1 * k
        rt.on_pose(clk.t, rng.normal(0, 50, 3), rng.normal(0, 5, 3), rng.normal(0, 0.3, 2))
        if k % 5 == 0:
            rt.on_detections(clk.t, rng.uniform(-100, 1400, (3, 2)))
        cmd = rt.tick()
        assert cmd.shape == (2,) and np.all(np.isfinite(cmd)) and np.all(np.abs(cmd) <= 1.0)


def test_detections_are_placed_with_the_pose_at_their_image_time(bundle):
    clk = Clock(0.0)
    rt = OnboardController(bundle, waypoints=[(3.0, 0.0)], clock=clk)
    poses = PoseHistory()
    for k in range(11):  # the boat turns and moves while the image is processed
        t = 0.05 * k
        pose, att = (0.4 * t, 0.1 * t, 0.3 * t), (0.01 * k, -0.005 * k)
        rt.on_pose(t, pose, (0.4, 0, 0.3), att)
        poses.add(t, pose, att)
    px = [[700.0, 600.0]]
    rt.on_detections(0.13, px)  # between two samples: interpolated
    clk.t = 0.5
    rt.tick()
    lib = PerceptionPipeline(detector=None, camera=CameraModel(), pitch_compensation=True)
    want = lib.project([Detection(pixel=tuple(px[0]), stamp=0.13)], 0.13, poses)[0].world
    assert rt.source == 1
    np.testing.assert_allclose(rt.goal, want, atol=1e-6)


def test_a_goal_not_reached_in_time_is_dropped(bundle):
    clk = Clock(0.0)
    rt = runtime(bundle, clk, goal_timeout=5.0)
    rt.on_pose(0.0, (8.0, 0.0, 0.0), (0, 0, 0))
    rt.on_detections(0.0, [[614.0, 300.0]])  # a point ~2.3 m ahead, within r_d of (10, 0)
    for k in range(1, 70):
        clk.t = 0.1 * k
        rt.on_pose(clk.t, (8.0, 0.0, 0.0), (0, 0, 0))  # the boat does not get there (stuck)
        if k < 20:
            rt.on_detections(clk.t, [[614.0, 300.0]])
        rt.tick()
        if k == 45:
            assert rt.source == 1  # still pursued after 4.5 s
    assert rt.source == 0 and rt._banned  # dropped after 5 s, the spot ignored
    # the same spot seen again is ignored while banned
    rt.on_detections(clk.t, [[614.0, 300.0]])
    rt.tick()
    assert rt.source == 0
    # a waypoint not reached in time is skipped
    for k in range(70, 140):
        clk.t = 0.1 * k
        rt.on_pose(clk.t, (8.0, 0.0, 0.0), (0, 0, 0))
        rt.tick()
    assert int(rt._tour[0]) == 1


def test_the_tour_position_survives_a_restart(bundle, tmp_path):
    clk = Clock(0.0)
    state = tmp_path / "state.json"
    rt = runtime(bundle, clk, state_path=state)
    rt.on_pose(0.0, (9.5, 0.0, 0.0), (0, 0, 0))
    rt.tick()  # within r_w of (10, 0): advances
    assert int(rt._tour[0]) == 1 and state.is_file()
    again = runtime(bundle, clk, state_path=state)
    again.on_pose(0.1, (9.5, 0.0, 0.0), (0, 0, 0))
    clk.t = 0.1
    again.tick()
    assert int(again._tour[0]) == 1 and np.allclose(again.goal, (10.0, 10.0))


def test_heartbeat_keeps_the_stream_alive_and_zeroes_a_stale_command():
    sent = []
    hb = Heartbeat(lambda c, s: sent.append((time.monotonic(), c.copy(), s)), period=0.02, stale_s=0.1).start()
    hb.set((0.5, 2.0))
    time.sleep(0.06)
    mid = len(sent)
    time.sleep(0.15)
    hb.stop()
    gaps = np.diff([t for t, _, _ in sent])
    # every period sends once (this VM's thread wake-ups occasionally run 0.1 s late, so the
    # bound is on the 90th percentile and the count, not the single worst gap)
    assert len(sent) >= 8 and np.quantile(gaps, 0.9) < 0.05
    assert np.allclose(sent[mid - 1][1], (0.5, 1.0))  # clamped
    assert np.all(sent[-1][1] == 0)  # no update for > stale_s: zero
    assert [s for _, _, s in sent] == list(range(1, len(sent) + 1))


def test_a_detection_newer_than_the_last_pose_waits_for_the_next_one(bundle):
    clk = Clock(0.0)
    rt = OnboardController(bundle, waypoints=[(3.0, 0.0)], clock=clk)
    rt.on_pose(0.0, (0.0, 0.0, 0.0), (0.4, 0, 0))
    assert rt.on_detections(0.05, [[614.0, 300.0]]) and rt._waiting  # its pose (0.05) is not in yet
    rt.on_pose(0.1, (0.04, 0.0, 0.0), (0.4, 0, 0))
    assert not rt._waiting and len(rt._pending) == 1
    # placed with the pose interpolated at 0.05 s: x = 0.02
    lone = OnboardController(bundle, waypoints=[(3.0, 0.0)], clock=clk)
    lone.on_pose(0.05, (0.02, 0.0, 0.0), (0.4, 0, 0))
    lone.on_detections(0.05, [[614.0, 300.0]])
    np.testing.assert_allclose(rt._pending[0][1], lone._pending[0][1], atol=1e-12)
    rt.on_detections(0.5, [[614.0, 300.0]])  # waits; no pose follows within the 1 s timeout
    clk.t = 1.6
    rt.tick()
    assert any("no pose after the image time 0.500" in w for _, w in rt.rejections) and not rt._waiting
