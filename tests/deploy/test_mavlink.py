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
        assert not any(link.dropped.values()) and not any(ap.codec.dropped.values())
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


# --- the edges: forged signatures, fragments, other systems, clock glitches -----------------------

KEY = bytes(range(32))


def _encoder(key=KEY, system=1, component=191, link_id=2, timestamp=None):
    """pymavlink's own encoder (an independent signer): frames as a companion, a GCS or a second vehicle sends them."""
    from asvrl.deploy.mavlink import mavlink_module

    m = mavlink_module()
    enc = m.MAVLink(None, srcSystem=system, srcComponent=component)
    if key is not None:
        enc.signing.secret_key, enc.signing.link_id, enc.signing.sign_outgoing = key, link_id, True
        enc.signing.timestamp = timestamp if timestamp is not None else int((time.time() - 1420070400) * 1e5)
    return m, enc


def _override(enc, m, left=0.5, right=0.5, target=(1, 1)):
    return bytes(m.MAVLink_rc_channels_override_message(*target, *RoverRC().channels(left, right)).pack(enc))


def test_the_signature_tag_by_hand_against_pymavlinks_signer():
    """MAVLink 2 signing: tag = SHA-256(key + frame up to and including the timestamp)[:6]; link
    id and 48-bit little-endian timestamp before it. pymavlink's frames pass, one flipped bit fails."""
    import hashlib

    from asvrl.deploy.mavlink import SigningState, split_frames

    m, enc = _encoder(timestamp=123456789)
    frame = _override(enc, m)
    assert frame[0] == 0xFD and frame[2] & 1 and frame[-13] == 2
    assert int.from_bytes(frame[-12:-6], "little") == 123456789
    assert hashlib.sha256(KEY + frame[:-6]).digest()[:6] == frame[-6:]
    assert split_frames(frame) == ([frame], 0)
    state = SigningState(KEY)
    assert state.check(frame, now=123456789) is None
    assert state.check(frame, now=123456789) == "replayed"  # the same timestamp again
    bad = bytearray(_override(enc, m))
    bad[12] ^= 1
    assert state.check(bytes(bad), now=123456789) == "bad_signature"
    assert SigningState(KEY).check(_override(_encoder(key=None)[1], m), now=0) == "unsigned"
    # a new stream more than a minute behind our clock is a replay of an old session
    assert SigningState(KEY).check(frame, now=123456789 + 60 * 100_000 + 1) == "replayed"


def test_a_forged_frame_stamped_near_2_48_locks_nobody_out():
    """A frame signed with a wrong key but with the companion's stream id (link 2, system 1,
    component 191) and a timestamp near 2^48 moves no state: the genuine overrides after it count
    (pymavlink's own check_signature records the stream timestamp first and rejects them all)."""
    ap = AutopilotSide(key=KEY)
    link = MavlinkLink(("127.0.0.1", ap.port), key=KEY)
    raw = __import__("socket").socket(__import__("socket").AF_INET, __import__("socket").SOCK_DGRAM)
    raw.bind(link.sock.getsockname()[:1] + (0,))
    try:
        m, forger = _encoder(key=bytes(32), timestamp=2**48 - 10)
        raw.sendto(_override(forger, m, 1.0, -1.0), ("127.0.0.1", ap.port))
        time.sleep(0.01)
        assert ap.receive(0.0) is None and ap.codec.dropped["bad_signature"] == 1
        for _ in range(20):
            link.send_command((0.5, 0.25))
        time.sleep(0.02)
        assert ap.receive(0.1) == pytest.approx((0.5, 0.25)) and ap.overrides == 20
        # and pymavlink's parser, given the same datagrams, would have refused the genuine ones
        m2 = __import__("asvrl.deploy.mavlink", fromlist=["x"]).mavlink_module()
        naive = m2.MAVLink(None)
        naive.signing.secret_key, naive.signing.allow_unsigned_callback = KEY, (lambda mav, i: False)
        _, forger2 = _encoder(key=bytes(32), timestamp=2**48 - 10)
        with pytest.raises(m2.MAVError):
            naive.decode(bytearray(_override(forger2, m2)))
        _, genuine = _encoder()
        with pytest.raises(m2.MAVError, match="signature"):
            naive.decode(bytearray(_override(genuine, m2)))
    finally:
        raw.close()
        link.close()
        ap.close()


def test_a_three_byte_fragment_before_each_override_swallows_nothing():
    ap = AutopilotSide(key=KEY)
    link = MavlinkLink(("127.0.0.1", ap.port), key=KEY)
    try:
        for _ in range(20):
            link.sock.sendto(b"\xfd\xff\x01", ("127.0.0.1", ap.port))  # the start of a 255-byte frame, cut
            link.send_command((0.25, 0.5))
        time.sleep(0.02)
        assert ap.receive(0.0) == pytest.approx((0.25, 0.5))
        assert ap.overrides == 20 and ap.codec.dropped["malformed"] == 20
    finally:
        link.close()
        ap.close()


def _send(sock, port, frames):
    for f in frames:
        sock.sendto(f, ("127.0.0.1", port))
    time.sleep(0.02)


def test_only_our_autopilot_is_listened_to():
    """A second vehicle's LOCAL_POSITION_NED never reaches the runtime as ours, and a ground
    station's heartbeat (system 255, MAV_TYPE_GCS) changes neither the vehicle type nor the poses."""
    link = MavlinkLink(("127.0.0.1", 9), key=KEY)
    ap_sock = __import__("socket").socket(__import__("socket").AF_INET, __import__("socket").SOCK_DGRAM)
    ap_sock.bind(("127.0.0.1", 0))
    link.codec.peer = ap_sock.getsockname()
    rt = _Runtime()
    m, ours = _encoder(system=1, component=1, link_id=1)
    _, other = _encoder(system=2, component=1, link_id=1)
    _, gcs = _encoder(system=255, component=190, link_id=3)
    hb = lambda enc, kind: bytes(m.MAVLink_heartbeat_message(kind, m.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 4, 3).pack(enc))  # noqa: E731
    att = lambda enc, ms: bytes(m.MAVLink_attitude_message(ms, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0).pack(enc))  # noqa: E731
    pos = lambda enc, ms, n, e: bytes(m.MAVLink_local_position_ned_message(ms, n, e, 0.0, 0.0, 0.0, 0.0).pack(enc))  # noqa: E731
    try:
        _send(ap_sock, link.sock.getsockname()[1], [hb(ours, m.MAV_TYPE_SURFACE_BOAT), att(ours, 1000), pos(ours, 1000, 1.0, 2.0)])
        link.poll(rt)
        assert len(rt.poses) == 1 and rt.poses[0][1][:2] == pytest.approx((2.0, 1.0))  # world x = east
        _send(ap_sock, link.sock.getsockname()[1], [att(other, 1100), pos(other, 1100, 500.0, -300.0),
                                                    hb(gcs, m.MAV_TYPE_GCS), att(ours, 1100), pos(ours, 1100, 1.1, 2.0)])  # fmt: skip
        link.poll(rt)
        assert len(rt.poses) == 2 and rt.poses[1][1][:2] == pytest.approx((2.0, 1.1), abs=1e-6)
        assert link.vehicle_type == m.MAV_TYPE_SURFACE_BOAT and link.dropped["wrong_source"] == 3
    finally:
        ap_sock.close()
        link.close()


def test_poses_only_from_a_vehicle_that_said_it_is_a_surface_boat():
    link = MavlinkLink(("127.0.0.1", 9), key=None)
    ap_sock = __import__("socket").socket(__import__("socket").AF_INET, __import__("socket").SOCK_DGRAM)
    ap_sock.bind(("127.0.0.1", 0))
    link.codec.peer = ap_sock.getsockname()
    rt = _Runtime()
    m, ours = _encoder(key=None, system=1, component=1)
    port = link.sock.getsockname()[1]
    try:
        _send(ap_sock, port, [bytes(m.MAVLink_attitude_message(1000, 0, 0, 0, 0, 0, 0).pack(ours)),
                              bytes(m.MAVLink_local_position_ned_message(1000, 1, 2, 0, 0, 0, 0).pack(ours))])  # fmt: skip
        link.poll(rt)
        assert rt.poses == []  # no heartbeat yet
        _send(ap_sock, port, [bytes(m.MAVLink_heartbeat_message(m.MAV_TYPE_QUADROTOR, 3, 0, 0, 4, 3).pack(ours)),
                              bytes(m.MAVLink_local_position_ned_message(1100, 1, 2, 0, 0, 0, 0).pack(ours))])  # fmt: skip
        link.poll(rt)
        assert rt.poses == [] and link.not_a_boat == 1
        _send(ap_sock, port, [bytes(m.MAVLink_heartbeat_message(m.MAV_TYPE_SURFACE_BOAT, 3, 0, 0, 4, 3).pack(ours)),
                              bytes(m.MAVLink_local_position_ned_message(1200, 1, 2, 0, 0, 0, 0).pack(ours))])  # fmt: skip
        link.poll(rt)
        assert len(rt.poses) == 1
    finally:
        ap_sock.close()
        link.close()


def test_one_large_boot_time_does_not_latch_the_clock_a_reboot_reanchors_it(monkeypatch):
    link = MavlinkLink(("127.0.0.1", 9), key=None, clock_jump_s=2.0, clock_confirm=5)
    try:
        t0 = time.monotonic()
        assert link._stamp(100_000) == 100.0
        assert link.clock() == pytest.approx(100.0 + time.monotonic() - t0, abs=0.01)
        assert link._stamp(4_000_000_000) is None  # a glitch, another system: ignored, counted
        assert link.clock() == pytest.approx(100.0 + time.monotonic() - t0, abs=0.01) and link.clock_jumps == 1
        assert link._stamp(100_010) == pytest.approx(100.01)
        assert link._stamp(99_000) == pytest.approx(99.0)  # a late message: kept (the runtime judges its age) ...
        assert link.clock() == pytest.approx(100.0 + time.monotonic() - t0, abs=0.01)  # ... and the clock unmoved
        # a forward jump the autopilot holds to: re-anchored after clock_confirm agreeing stamps
        for k in range(4):
            assert link._stamp(500_000 + k) is None
        assert link._stamp(500_010) == pytest.approx(500.01) and link.clock_reanchors == 1
        assert link.clock() == pytest.approx(500.01, abs=0.01)
        # the autopilot rebooted: its boot time restarts near zero; the clock follows once the window passed
        monkeypatch.setattr(MavlinkLink, "CLOCK_WINDOW_S", 0.05)
        time.sleep(0.06)
        assert link._stamp(50) == pytest.approx(0.05)
        assert link.clock() == pytest.approx(0.05, abs=0.01)
    finally:
        link.close()


def test_obstacle_distance_from_the_rangefinder_reaches_the_runtime_as_a_scan():
    """ArduPilot's proximity message, encoded by pymavlink: from the named rangefinder component only,
    stamped with its boot time, a malformed one counted and dropped."""
    import math

    class ScanRuntime(_Runtime):
        ranges_spec = {"num_beams": 4}

        def __init__(self):
            super().__init__()
            self.scans = []

        def on_scan(self, stamp, scan):
            self.scans.append((stamp, scan))
            return True

    link = MavlinkLink(("127.0.0.1", 9), key=None, rangefinder=(1, 173))
    ap_sock = __import__("socket").socket(__import__("socket").AF_INET, __import__("socket").SOCK_DGRAM)
    ap_sock.bind(("127.0.0.1", 0))
    link.codec.peer = ap_sock.getsockname()
    rt = ScanRuntime()
    m, lidar = _encoder(key=None, system=1, component=173)
    _, autopilot = _encoder(key=None, system=1, component=1)
    d = [65535] * 72
    d[0], d[1] = 250, 901  # 2.5 m at the bow; max_distance + 1: nothing at 5 deg to the right
    od = lambda enc, us, dist, frame=12: bytes(m.MAVLink_obstacle_distance_message(  # noqa: E731
        us, 0, dist, 5, 20, 900, 0.0, 0.0, frame).pack(enc))  # fmt: skip
    try:
        _send(ap_sock, link.sock.getsockname()[1], [od(lidar, 2_000_000, d), od(autopilot, 2_100_000, d),
                                                    od(lidar, 2_200_000, d, frame=0)])  # fmt: skip
        link.poll(rt)
        assert len(rt.scans) == 1 and rt.scans[0][0] == pytest.approx(2.0)
        scan = rt.scans[0][1]
        assert scan.ranges.tolist() == [2.5, math.inf] and np.degrees(scan.angles).tolist() == pytest.approx([0.0, -5.0])
        assert link.scans_refused == 1 and link.dropped["wrong_source"] == 1  # the north-aligned one; the autopilot's
    finally:
        ap_sock.close()
        link.close()
