"""Hardware in the loop: two real processes over loopback UDP, with faults injected."""

import math
import re

import numpy as np
import pytest
import torch

from asvrl.deploy import messages as msg
from asvrl.deploy.hil import HILFaults, max_thrust, run_hil
from asvrl.testing.controllers import HeadingController


def test_messages_round_trip_and_malformed_datagrams_are_named():
    k, s, t, (p, v, a) = msg.unpack(msg.pack_pose(7, 1.5, (1, 2, 3), (4, 5, 6), (7, 8)))
    assert (k, s, t) == (msg.POSE, 7, 1.5) and list(p) == [1, 2, 3] and list(v) == [4, 5, 6] and list(a) == [7, 8]
    k, _, t, px = msg.unpack(msg.pack_detections(1, 2.0, [[10.0, 20.0], [30.0, 40.0]]))
    assert k == msg.DETECTIONS and t == 2.0 and px.tolist() == [[10, 20], [30, 40]]
    assert msg.unpack(msg.pack_detections(1, 2.0, np.zeros((0, 2))))[3].shape == (0, 2)
    k, _, _, c = msg.unpack(msg.pack_command(3, 0.1, (0.5, -0.5)))
    assert k == msg.COMMAND and c.tolist() == [0.5, -0.5]
    assert msg.unpack(msg.pack_stop())[0] == msg.STOP
    with pytest.raises(ValueError, match="shorter than"):
        msg.unpack(b"\x01\x00")
    with pytest.raises(ValueError, match="POSE datagram must be"):
        msg.unpack(msg.pack_pose(1, 0.0, (0, 0, 0), (0, 0, 0), (0, 0))[:-8])
    with pytest.raises(ValueError, match="for 2 detections"):
        msg.unpack(msg.pack_detections(1, 0.0, [[1, 2], [3, 4]])[:-1])
    with pytest.raises(ValueError, match="unknown message type 9"):
        msg.unpack(b"\x09" + msg.pack_stop()[1:])


def _received(rx, verifier) -> list[tuple[int, float]]:
    out = []
    while True:
        try:
            data, addr = rx.recvfrom(4096)
        except BlockingIOError:
            return out
        kind, _, stamp, _ = verifier.open(data, addr)
        out.append((kind, stamp))


@pytest.mark.parametrize("faults", [HILFaults(detection_delay=0.5), HILFaults(detection_reorder=True)])
def test_late_or_reordered_detections_are_signed_when_sent_and_so_accepted(faults):
    """A detection the perception delivers late, or out of order, is a datagram sent late: the
    runtime's verifier accepts it after the poses sent meanwhile (it was once signed when queued,
    so every delayed detection was dropped as replayed), and the runtime sees its image time."""
    import socket
    from types import SimpleNamespace

    from asvrl.deploy.hil.twin_side import _TwinLink

    key = bytes(range(32))
    link = _TwinLink(faults, seed=0, speedup=1.0, key=key)
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.setblocking(False)
    link.peer = rx.getsockname()
    mm = {"t": 1.0, "pose": np.zeros(3), "velocity": np.zeros(3), "attitude": np.zeros(3)}
    try:
        link.queue_detections([SimpleNamespace(stamp=s, pixel=np.array([320.0, 240.0]), available=s + 0.2) for s in (0.8, 0.9)])
        for ts in (1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6):  # poses at 10 Hz, detections flushed when due
            link.send_pose(ts, {**mm, "t": ts}, 0.1)
            link.flush_detections(ts)
        got = _received(rx, verifier := msg.Verifier(key))
    finally:
        link.sock.close()
        rx.close()
    dets = [stamp for kind, stamp in got if kind == msg.DETECTIONS]
    assert verifier.dropped["replayed"] == 0 and len(got) == 9  # 7 poses, 2 detections
    assert dets == ([0.8, 0.9] if faults.detection_delay else [0.9, 0.8])
    first_det = [kind for kind, _ in got].index(msg.DETECTIONS)
    assert first_det == (6 if faults.detection_delay else 2)  # 0.5 s late: after the poses of 1.0-1.5 s


@pytest.mark.slow
def test_e2_small_over_udp_survives_nan_poses_a_pose_burst_and_a_killed_runtime(tmp_path, heading_bundle_dir):
    bundle = heading_bundle_dir
    faults = HILFaults(nan_poses=(10.0,), pose_burst=(20.0, 3.0), kill_at=35.0, restart_after=3.0)
    r = run_hil(bundle, tmp_path / "run", faults, speedup=5.0, mission="E2-small", laps=2)
    # the mission goes on through the faults (a bottle passed during the outage may be missed: the
    # restarted runtime resumes the tour but, like the paper's mu, has no memory of old detections)
    assert r.targets == 5 and r.captured >= 4
    assert r.out_of_range == 0 and r.commands > 500
    reasons = [why for _, why in r.rejections]
    assert any("non-finite pose" in w for w in reasons)
    assert any(re.fullmatch(r"pose \d+\.\d+ s old", w) for w in reasons)  # stale -> zero thrust
    # the boat stopped: zero commands once the pose is 1 s old, and the MCU's timeout with the runtime
    # dead (0.1 s), each followed by the MCU's slew to zero (1 /s from at most full thrust); the
    # windows start 0.3 mission-s (0.06 s of wall time at 5x) late: the kill and the burst are
    # scheduled on the wall clock, which this VM's thread wake-ups delay by up to ~0.05 s
    assert max_thrust(r, 22.5, 23.0) == 0.0
    assert max_thrust(r, 36.5, 38.0) == 0.0
    # and it went on after the restart: the new runtime process (interpreter, torch import, bundle load)
    # takes 2-5 s of wall time on this VM, 10-25 mission-s at 5x, and over 12 s (60 mission-s) once
    # on a loaded CI machine: so the window runs to the end of the mission
    assert max_thrust(r, 40.0, math.inf) > 0.1
    assert (tmp_path / "run" / "runtime_log_1.json").is_file()
    # measured against the bundle's timing contract, per runtime process: the stale poses of the
    # burst broke the declared 1 s pose age, and the run says so
    from asvrl.deploy.contract import timing_summary

    assert len(r.timing) == 2 and r.timing[0]["declared"]["control_period_s"] == 0.1
    t = timing_summary(r.timing)
    assert t["declared_max_pose_age_s"] == 1.0 and t["pose_age_max_s"] > 1.0 and t["violations_pose_age"] > 0
    assert 0.09 < t["tick_period_p99_s"] < 0.2


@pytest.mark.slow
def test_the_same_mission_in_process_and_over_hil_agrees_where_the_protocol_allows(tmp_path, heading_bundle_dir):
    """... and hostile traffic from a third socket changes nothing: 1000 random datagrams, 100 crafted
    STOPs and 100 spoofed COMMANDs to each side, every one dropped and counted."""
    import json

    from asvrl.envs.twin import as_controller
    from asvrl.integration import NearestEligibleArbiter, run_mission
    from asvrl.integration.experiments import e2_mission

    ctrl = torch.jit.script(HeadingController())
    inproc = run_mission(as_controller(ctrl), e2_mission("small"), NearestEligibleArbiter())
    hil = run_hil(heading_bundle_dir, tmp_path / "run", HILFaults(hostile=100), speedup=5.0, mission="E2-small",
                  time_limit_s=15.0)  # fmt: skip
    assert hil.hostile_sent == 1200
    assert sum(hil.dropped["twin"].values()) == 1200 and sum(hil.dropped["runtime"].values()) == 1200
    assert hil.dropped["runtime"]["wrong_peer"] == 1200  # the runtime knows its twin's address
    hil_times = np.asarray(json.loads((tmp_path / "run" / "twin_result.json").read_text())["capture_times"])
    # the first bottles (in process: two, at 7.5 s and 11.9 s) are caught over the link too, within a
    # period or two: there the command acts one period later and the detections cross it as pixels.
    # Later choices may differ (a small timing difference can change which bottle the arbiter picks
    # next), so the comparison stops at the second capture.
    first = np.argsort(inproc.capture_times)[:2]
    assert np.all(inproc.capture_times[first] < 15.0)
    np.testing.assert_allclose(hil_times[first], inproc.capture_times[first], atol=0.5)
    # the same path until then, up to the link's delay: each pose of the twin's log lies within 0.15 m
    # of an in-process pose from at most 1 s (10 periods) earlier. Sample against sample the gap grows
    # with how many periods the link's delay takes (speed x delay: 0.2 m idle, 0.31 m once on a loaded
    # CI machine), while the lag-tolerant gap stays near 0.05 m.
    t, x, y = (np.asarray(hil.log[k]) for k in ("t", "x", "y"))
    n = int(np.sum(t <= inproc.capture_times[first].max()))
    np.testing.assert_array_equal(t[:n], inproc.t[:n])
    hil_xy, ref_xy = np.stack([x[:n], y[:n]], axis=1), inproc.pose[:n, :2]
    gaps = [np.hypot(*(ref_xy[max(0, i - 10) : i + 1] - hil_xy[i]).T).min() for i in range(n)]
    assert max(gaps) < 0.15


@pytest.mark.slow
def test_e2_small_over_mavlink_with_the_fault_injection(tmp_path, heading_bundle_dir):
    """The twin as an ArduPilot Rover autopilot (signed MAVLink: ATTITUDE and LOCAL_POSITION_NED
    out, RC_CHANNELS_OVERRIDE in), NaN poses, a pose burst and a killed runtime: the mission still
    completes; the stale poses give zero thrust; with the runtime dead the autopilot holds the last
    override for its 0.5 s override timeout, then its failsafe zeroes the throttle (the MCU slews
    to zero at 1 /s). All the while an attacker sends full-astern overrides signed with another key
    under the companion's stream id and timestamps near 2^48 (pymavlink alone would then refuse every
    genuine override), 3-byte fragments, and the autopilot forwards a ground station's heartbeats
    and a second boat's telemetry: all dropped, counted, and the captures unchanged."""
    faults = HILFaults(nan_poses=(10.0,), pose_burst=(20.0, 3.0), kill_at=35.0, restart_after=3.0, hostile=20,
                       hostile_window=(1.0, 30.0))  # fmt: skip
    r = run_hil(heading_bundle_dir, tmp_path / "run", faults, speedup=5.0, mission="E2-small", laps=2, transport="mavlink")
    assert r.targets == 5 and r.captured >= 4 and r.out_of_range == 0 and r.commands > 500
    reasons = [why for _, why in r.rejections]
    assert any("non-finite pose" in w for w in reasons)
    assert any(re.fullmatch(r"pose \d+\.\d+ s old", w) for w in reasons)
    assert max_thrust(r, 22.5, 23.0) == 0.0
    assert max_thrust(r, 37.6, 38.0) == 0.0  # 0.5 s held + at most 1 s of slew + the wake-up margin
    assert max_thrust(r, 40.0, math.inf) > 0.1  # after the restart, however long it took (see the UDP test)
    import json

    twin = json.loads((tmp_path / "run" / "twin_result.json").read_text())
    assert twin["mavlink"]["failsafes"] >= 1 and r.hostile_mavlink_sent == 60
    assert twin["mavlink"]["dropped"]["bad_signature"] == 40 and twin["mavlink"]["dropped"]["malformed"] == 20
    assert not any(v for k, v in twin["mavlink"]["dropped"].items() if k not in ("bad_signature", "malformed"))
    mav = r.dropped["runtime_mavlink"]
    assert mav["wrong_peer"] == 60  # the attacker's socket is not the autopilot's address
    # forwarded each period of the 29 s window (fewer in the 3 s pose burst): the GCS heartbeat (unsigned),
    # the second boat's two messages (signed with the key, another system), one fragment
    assert mav["wrong_source"] >= 2 * 250 and mav["unsigned"] >= 250 and mav["malformed"] >= 250
    assert twin["mavlink"]["forwarded"] >= 4 * 250
    with pytest.raises(ValueError, match="transport must be"):
        run_hil(heading_bundle_dir, tmp_path / "x", transport="serial")
