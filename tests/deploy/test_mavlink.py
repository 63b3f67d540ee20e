"""The MAVLink transport: ArduPilot's skid-steer mix by hand, NED against this library's frames in
four quadrants, and both ends over real UDP sockets, signed and not."""

import math
import time

import numpy as np
import pytest

from asvrl.deploy.mavlink import IGNORE, AutopilotSide, MavlinkLink, RoverRC, skid_mix, skid_unmix
from asvrl.geometry.frames import ned_to_world, world_to_ned


def test_the_skid_steer_mix_and_its_inverse_by_hand():
    assert skid_mix(0.5, 0.25) == (0.75, 0.25)  # steering right: the left side faster
    assert skid_mix(0.8, 0.6) == pytest.approx((1.0, 0.2 / 1.4))  # 1.4 and 0.2, both scaled by 1 / 1.4
    assert skid_unmix(0.75, 0.25) == (0.5, 0.25)
    assert skid_unmix(-1.0, 1.0) == (0.0, -1.0)  # spinning left in place: full left steering
    rng = np.random.default_rng(0)
    for left, right in rng.uniform(-1, 1, (200, 2)):
        assert skid_mix(*skid_unmix(left, right)) == pytest.approx((left, right), abs=1e-12)
    with pytest.raises(ValueError, match=r"in \[-1, 1\]"):
        skid_unmix(1.2, 0.0)


def test_rc_override_channels_by_hand():
    rc = RoverRC()
    ch = rc.channels(0.75, 0.25)  # throttle 0.5 -> 1700 us on channel 3; steering 0.25 -> 1600 on channel 1
    assert ch == [1600, IGNORE, 1700, IGNORE, IGNORE, IGNORE, IGNORE, IGNORE]
    assert rc.command(ch) == pytest.approx((0.75, 0.25))
    assert rc.command([IGNORE] * 8) is None
    with pytest.raises(ValueError, match="two different channels"):
        RoverRC(steering_channel=3, throttle_channel=3)


@pytest.mark.parametrize("psi_deg,heading", [(45.0, "north-east"), (135.0, "north-west"), (-135.0, "south-west"),
                                             (-45.0, "south-east")])  # fmt: skip
def test_ned_frames_in_all_four_quadrants_by_hand(psi_deg, heading):
    psi = math.radians(psi_deg)
    # a boat at world (3, -2) (3 m east, 2 m south) going 1 m/s forward and 0.2 m/s to its left, turning left
    north, east, yaw, vn, ve, r_frd = world_to_ned(3.0, -2.0, psi, 1.0, 0.2, 0.3)
    assert (float(north), float(east)) == (-2.0, 3.0)
    assert math.degrees(float(yaw)) == pytest.approx({"north-east": 45.0, "north-west": -45.0, "south-west": -135.0,
                                                      "south-east": 135.0}[heading])  # fmt: skip
    # the velocity in the world: forward along psi plus left along psi + 90 deg
    assert (float(ve), float(vn)) == pytest.approx((math.cos(psi) - 0.2 * math.sin(psi), math.sin(psi) + 0.2 * math.cos(psi)))
    assert float(r_frd) == -0.3  # turning left is a negative yaw rate about down
    x, y, p, u, v, r = map(float, ned_to_world(north, east, yaw, vn, ve, r_frd))
    assert (x, y, u, v, r) == pytest.approx((3.0, -2.0, 1.0, 0.2, 0.3))
    assert math.remainder(p - psi, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


class _Runtime:
    def __init__(self):
        self.poses = []

    def on_pose(self, stamp, pose, velocity, attitude):
        self.poses.append((stamp, pose, velocity, attitude))
        return True


def _exchange(link, ap, rt, t, pose, vel, att, heartbeat=True):
    ap.send_state(t, pose, vel, att, heartbeat=heartbeat)
    for _ in range(200):
        time.sleep(0.001)
        if link.poll(rt):
            return


@pytest.mark.parametrize("signed", [False, True])
def test_both_ends_over_udp(signed):
    key = bytes(range(32)) if signed else None
    ap = AutopilotSide(key=key, override_timeout=0.5)
    link = MavlinkLink(("127.0.0.1", ap.port), key=key)
    rt = _Runtime()
    try:
        link.send_command((0.75, 0.25))  # the companion speaks first (heartbeat, override)
        time.sleep(0.01)
        assert ap.receive(10.0) == pytest.approx((0.75, 0.25))
        for k, psi in enumerate((0.3, 2.0, -2.5, -0.7)):
            _exchange(link, ap, rt, 10.0 + 0.1 * k, (1.5, -4.0, psi), (0.6, -0.1, 0.2), (0.02, -0.03))
            stamp, pose, vel, att = rt.poses[-1]
            assert stamp == pytest.approx(10.0 + 0.1 * k, abs=1e-3)  # boot time, whole milliseconds
            np.testing.assert_allclose(pose[:2], (1.5, -4.0), atol=1e-5)  # float32 on the wire
            assert math.remainder(pose[2] - psi, 2 * math.pi) == pytest.approx(0.0, abs=1e-6)
            np.testing.assert_allclose(vel, (0.6, -0.1, 0.2), atol=1e-5)
            np.testing.assert_allclose(att, (0.02, -0.03), atol=1e-6)
        assert link.vehicle_type == 11 and link.not_a_boat == 0  # MAV_TYPE_SURFACE_BOAT
        # the failsafe: overrides stop, the throttle goes to zero after the timeout
        assert ap.receive(10.3) == pytest.approx((0.75, 0.25))
        assert (ap.receive(10.6) == 0).all() and ap.failsafes == 1
        assert link.dropped == {"bad_signature": 0, "malformed": 0}
    finally:
        link.close()
        ap.close()


def test_a_wrong_key_or_an_unsigned_sender_is_dropped_never_acted_on():
    ap = AutopilotSide(key=bytes(32))  # another key than the companion's
    link = MavlinkLink(("127.0.0.1", ap.port), key=bytes(range(32)))
    rt = _Runtime()
    try:
        link.send_command((0.5, 0.5))
        time.sleep(0.01)
        assert ap.receive(1.0) is None and ap.codec.dropped["bad_signature"] >= 1
        ap.codec.peer = link.sock.getsockname()
        _exchange(link, ap, rt, 1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0))
        assert rt.poses == [] and link.dropped["bad_signature"] >= 1
        plain = AutopilotSide(key=None)
        plain.codec.peer = link.sock.getsockname()
        link.codec.peer = ("127.0.0.1", plain.port)
        _exchange(link, plain, rt, 1.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0))
        assert rt.poses == []  # unsigned: refused when a key is configured
        plain.close()
    finally:
        link.close()
        ap.close()
    with pytest.raises(ValueError, match="32 bytes"):
        MavlinkLink(("127.0.0.1", 9), key=b"short")
