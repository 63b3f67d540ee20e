"""OnboardController's safety rules and latency compensation, each on its own, with a fake clock."""

import time

import numpy as np
import pytest
import torch

from asvrl.deploy import load_bundle
from asvrl.deploy.runtime import Heartbeat, OnboardController
from asvrl.perception import CameraModel, Detection
from asvrl.perception.pipeline import PerceptionPipeline, PoseHistory


class Clock:
    def __init__(self, t=0.0):
        self.t = t

    def __call__(self):
        return self.t


@pytest.fixture(scope="module")
def bundle(heading_bundle_dir):
    return load_bundle(heading_bundle_dir)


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


def test_a_frozen_clock_gives_zero_thrust_once_the_poses_run_ahead_then_resumes(bundle):
    """The clock stops at 40 s while poses keep coming at 10 Hz: those more than the 1 s timeout
    ahead are refused, and the last accepted one (41.0 s) is never "ahead" by more than 1 s, so
    the runtime once drove on it for as long as the clock stayed frozen (the HIL frozen-clock fault
    measured 0.44 thrust where zero was expected). The refused poses now stop the thrusters."""
    clk = Clock(40.0)
    rt = runtime(bundle, clk)
    rt.on_pose(40.0, (0, 0, 0), (0.3, 0, 0))
    moving = []
    for k in range(1, 16):  # poses 40.1 ... 41.5 s, the clock frozen at 40 s
        rt.on_pose(40.0 + 0.1 * k, (0.03 * k, 0, 0), (0.3, 0, 0))
        moving.append(bool(np.abs(rt.tick()).sum() > 0))
    assert moving == [True] * 10 + [False] * 5  # 41.1 s is the first pose more than 1 s ahead
    assert rt.rejections[-1][1] == "pose 1.50 s ahead of the clock (frozen or skewed clock)"
    clk.t = 41.55  # the clock runs again: the next pose is accepted and the thrusters resume
    assert rt.on_pose(41.6, (0.5, 0, 0), (0.3, 0, 0)) and np.abs(rt.tick()).sum() > 0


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
    clk = Clock(0.0)  # staleness is judged on the injected clock; only the beat itself runs in real time
    sent = []
    hb = Heartbeat(lambda c, s: sent.append((c.copy(), s)), period=0.005, stale_s=0.1, clock=clk)
    hb.set((0.5, 2.0))
    hb.start()

    def wait_for(n):
        deadline = time.monotonic() + 10.0
        while len(sent) < n and time.monotonic() < deadline:
            time.sleep(0.005)

    wait_for(3)
    clk.t = 0.1001  # the loop stalled for longer than stale_s
    mid = len(sent)
    wait_for(mid + 3)
    hb.stop()
    assert np.allclose(sent[0][0], (0.5, 1.0))  # clamped
    assert np.all(sent[-1][0] == 0)  # no update for > stale_s: zero
    assert [s for _, s in sent] == list(range(1, len(sent) + 1))  # one sequence number per beat, none skipped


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


def test_heartbeat_default_stale_time_is_a_quarter_second_on_its_clock():
    clk = Clock(10.0)
    hb = Heartbeat(lambda c, s: None, clock=clk)  # defaults: period 25 ms, stale 0.25 s
    hb.set((0.5, -0.25))
    clk.t = 10.25
    np.testing.assert_array_equal(hb.current(), (0.5, -0.25))
    clk.t = 10.2501
    np.testing.assert_array_equal(hb.current(), (0.0, 0.0))


def test_heartbeat_zeroes_a_non_finite_command_and_survives_a_failing_send():
    clk = Clock(0.0)
    calls = []

    def send(c, s):
        calls.append(c.copy())
        if len(calls) == 1:
            raise OSError("network is unreachable")

    hb = Heartbeat(send, period=0.005, clock=clk)
    hb.set((float("nan"), float("inf")))
    np.testing.assert_array_equal(hb.current(), (0.0, 0.0))
    hb.start()
    deadline = time.monotonic() + 5.0
    while len(calls) < 3 and time.monotonic() < deadline:
        time.sleep(0.005)
    hb.stop()
    assert len(calls) >= 3 and hb.send_errors == 1


@pytest.mark.parametrize("kw", [{"period": 0.0}, {"period": float("nan")}, {"stale_s": -1.0}, {"stale_s": float("inf")}])
def test_heartbeat_refuses_non_positive_or_non_finite_times(kw):
    with pytest.raises(ValueError, match="must be positive and finite"):
        Heartbeat(lambda c, s: None, **kw)


class _Wild(torch.nn.Module):
    """A controller that asks for far more than the thrusters can give."""

    def forward(self, pose, velocity, goal, prev):
        return torch.tensor([[5.0, -3.0]], dtype=pose.dtype)


def test_the_runtime_clamps_commands_to_the_unit_interval_with_default_arguments(bundle):
    mods, manifest = bundle
    clk = Clock(0.0)
    rt = OnboardController(({**mods, "controller": torch.jit.script(_Wild())}, manifest), waypoints=[(10.0, 0.0)],
                           clock=clk)  # fmt: skip
    rt.on_pose(0.0, (0.0, 0.0, 0.0), (0.3, 0.0, 0.0))
    clk.t = 0.1
    np.testing.assert_array_equal(rt.tick(), (1.0, -1.0))


def test_one_pose_from_the_future_does_not_latch_zero_thrust(bundle):
    clk = Clock(0.0)
    rt = runtime(bundle, clk)
    assert rt.on_pose(0.0, (0, 0, 0), (0.3, 0, 0))
    assert not rt.on_pose(3600.0, (0, 0, 0), (0.3, 0, 0))  # before: accepted, then every good pose refused
    assert "ahead of the clock" in rt.rejections[-1][1] and rt.last_pose_stamp == 0.0
    for k in range(1, 101):  # 10 s of good poses at 10 Hz
        clk.t = 0.1 * k
        assert rt.on_pose(clk.t, (0.03 * k, 0, 0), (0.3, 0, 0))
        cmd = rt.tick()
    assert np.abs(cmd).sum() > 0


@pytest.mark.parametrize("kw", [{"pose_timeout": float("nan")}, {"pose_timeout": 0.0}, {"goal_timeout": -1.0},
                                {"history_s": float("inf")}, {"max_detections": 0}, {"laps": 0}])  # fmt: skip
def test_non_positive_or_non_finite_limits_are_refused(bundle, kw):
    # before: pose_timeout=nan switched the stale-pose rule off (a 600 s old pose gave [0.5, 0.5])
    with pytest.raises(ValueError, match="OnboardController: " + next(iter(kw))):
        runtime(bundle, Clock(0.0), **kw)


@pytest.mark.parametrize("content", ["", '{"k": 1', '{"k": -3, "lap": 0}', '{"k": 1}', '{"k": "1", "lap": 0}'])
def test_a_corrupt_state_file_is_set_aside_and_the_tour_starts_over(bundle, tmp_path, content):
    state = tmp_path / "state.json"
    state.write_text(content)
    rt = runtime(bundle, Clock(0.0), state_path=state)  # before: JSONDecodeError, or k = -3 used as an index
    assert int(rt._tour[0]) == 0 and not state.exists() and (tmp_path / "state.json.corrupt").read_text() == content
    assert "state file unusable" in rt.rejections[-1][1]


class _InfPolicy(torch.nn.Module):
    def forward(self, obs):
        return torch.full_like(obs[..., :2], float("inf"))


def test_a_non_finite_policy_output_is_zero_thrust_with_a_reason(bundle):
    # before: +inf was clamped to full thrust by the bundle's controller
    from asvrl.deploy.bundle import ControllerModule

    mods, manifest = bundle
    ctrl = torch.jit.script(ControllerModule(_InfPolicy()))
    clk = Clock(0.0)
    rt = OnboardController(({**mods, "controller": ctrl}, manifest), waypoints=[(10.0, 0.0)], clock=clk)
    rt.on_pose(0.0, (0.0, 0.0, 0.0), (0.3, 0.0, 0.0))
    clk.t = 0.1
    np.testing.assert_array_equal(rt.tick(), (0.0, 0.0))
    assert rt.rejections[-1][1] == "the policy gave a non-finite command"
    z = torch.zeros(1, 3)
    assert ctrl(z, z, torch.ones(1, 2), torch.zeros(1, 2)).tolist() == [[0.0, 0.0]]  # controller.pt alone: zero too


def test_a_policy_with_range_beams_takes_scans_and_stops_without_a_fresh_one(tmp_path):
    import math

    from asvrl.deploy import export_bundle
    from asvrl.deploy.export import DeployedPolicy
    from asvrl.geometry.scans import RangeScan
    from asvrl.spec.obstacles import RangeSensorSpec

    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(12, 2), torch.nn.Tanh())  # 8 capture inputs + 4 beams
    torch.jit.script(DeployedPolicy(net, obs_dim=12)).save(str(tmp_path / "policy.pt"))
    spec = RangeSensorSpec(num_beams=4, max_range=8.0)
    with pytest.raises(ValueError, match="give ranges=RangeSensorSpec"):
        export_bundle(tmp_path / "policy.pt", tmp_path / "nob")
    with pytest.raises(ValueError, match="does not read 8 \\+ 6 inputs"):
        export_bundle(tmp_path / "policy.pt", tmp_path / "bad", ranges=RangeSensorSpec(num_beams=6))
    mods, manifest = load_bundle(export_bundle(tmp_path / "policy.pt", tmp_path / "b", ranges=spec))
    assert manifest["ranges"]["num_beams"] == 4 and manifest["ranges"]["angles_rad"] == pytest.approx(
        [-math.pi, -math.pi / 2, 0.0, math.pi / 2])  # all round, from astern, counter-clockwise  # fmt: skip
    clk = Clock(0.0)
    rt = OnboardController((mods, manifest), waypoints=[(5.0, 0.0)], clock=clk)
    rt.on_pose(0.0, (0, 0, 0), (0.3, 0, 0))
    assert np.all(rt.tick() == 0) and rt.rejections[-1][1] == "no range scan yet"
    # a scan every 45 deg: an obstacle 2 m ahead, one too close to measure on the left, nothing elsewhere
    ang = np.radians(np.arange(-180, 180, 45))
    r = np.full(8, np.inf)
    r[4], r[6] = 2.0, -np.inf
    assert rt.on_scan(0.05, RangeScan(ang, r, 0.2, 20.0))
    clk.t = 0.1
    cmd = rt.tick()
    # the same policy by hand: the 8 capture inputs, then the beams / max range (back, right, front, left)
    obs = torch.tensor([[0, 0, 0.3, 0, 0, 1.0, 0.0, 5.0, 8.0 / 8, 8.0 / 8, 2.0 / 8, 0.0]])
    np.testing.assert_allclose(cmd, net(obs).clamp(-1, 1).detach().numpy()[0], atol=1e-5)
    assert rt.range_counts == {"nan": 0, "+inf": 6, "-inf": 1, "blind": 0}
    assert not rt.on_scan(0.05, RangeScan(ang, r, 0.2, 20.0)) and "not after the last one" in rt.rejections[-1][1]
    rt.on_pose(1.0, (0, 0, 0), (0.3, 0, 0))
    clk.t = 1.1  # a fresh pose, a scan 1.05 s old: no thrust, as for a stale pose
    assert np.all(rt.tick() == 0) and rt.rejections[-1][1] == "range scan 1.05 s old"
