"""Range scans from MAVLink OBSTACLE_DISTANCE (pymavlink's own encoder) and LaserScan fields, and the
conservative resampling to the policy's beams."""

import math

import numpy as np
import pytest

from asvrl.geometry.scans import RangeScan, beams_from_scan, from_laserscan, from_obstacle_distance


def _obstacle_distance(distances, increment=5, offset=-90.0, lo=20, hi=1200, frame=12, increment_f=0.0):
    """Encoded and decoded by pymavlink (MAVLink 2, ardupilotmega dialect), as it arrives from ArduPilot."""
    from pymavlink.dialects.v20 import ardupilotmega as m

    mav = m.MAVLink(None, srcSystem=1, srcComponent=1)
    msg = m.MAVLink_obstacle_distance_message(123_000_000, 0, list(distances), increment, lo, hi, increment_f, offset, frame)
    buf = msg.pack(mav)
    out = m.MAVLink(None).parse_char(buf)
    assert out.get_type() == "OBSTACLE_DISTANCE"
    return out


def test_obstacle_distance_angles_units_and_markers():
    d = [65535] * 72  # UINT16_MAX: unknown / not used
    d[0] = 150  # the first element: 90 deg to the left (offset -90, clockwise positive)
    d[18] = 300  # 18 x 5 deg = straight ahead
    d[36] = 1201  # max_distance + 1: no obstacle, to the right
    d[27] = 10  # below min_distance: too close
    scan = from_obstacle_distance(_obstacle_distance(d))
    got = dict(zip(np.round(np.degrees(scan.angles)).astype(int).tolist(), scan.ranges.tolist()))
    # hand-computed: cw angle = -90 + 5 i; ours (counter-clockwise) is its negative
    assert got == {90: 1.5, 0: 3.0, -45: -math.inf, -90: math.inf}
    assert (scan.min_range, scan.max_range, scan.stamp) == (0.2, 12.0, 123.0)
    assert scan.counts == {"nan": 0, "+inf": 1, "-inf": 1}
    with pytest.raises(ValueError, match="not MAV_FRAME_BODY_FRD"):
        from_obstacle_distance(_obstacle_distance(d, frame=0))
    with pytest.raises(ValueError, match="every element is UINT16_MAX"):
        from_obstacle_distance(_obstacle_distance([65535] * 72))
    with pytest.raises(ValueError, match="min_distance < max_distance"):
        from_obstacle_distance(_obstacle_distance(d, lo=500, hi=100))
    with pytest.raises(ValueError, match="distances must be 72 values"):
        from_obstacle_distance({"distances": [1, 2], "increment": 5, "increment_f": 0.0, "angle_offset": 0.0,
                                "min_distance": 1, "max_distance": 9, "frame": 12, "time_usec": 0})  # fmt: skip
    fine = from_obstacle_distance(_obstacle_distance(d, increment=0, increment_f=2.5, offset=0.0))
    assert np.degrees(fine.angles).round(3).tolist()[:2] == [0.0, -45.0]  # element 18 at 2.5 deg per element


def test_laserscan_fields_and_rep117():
    r = [1.0, float("nan"), 40.0, 0.01, float("inf"), 2.0]
    scan = from_laserscan(-math.pi / 2, math.pi / 5, r, 0.1, 30.0, stamp=5.0)
    assert scan.angles.tolist() == pytest.approx([-math.pi / 2 + i * math.pi / 5 for i in range(6)])
    assert scan.ranges[0] == 1.0 and math.isnan(scan.ranges[1]) and scan.ranges[2] == math.inf
    assert scan.ranges[3] == -math.inf and scan.ranges[4] == math.inf
    with pytest.raises(ValueError, match="angle_increment must be a finite number"):
        from_laserscan(0.0, float("nan"), r, 0.1, 30.0)
    with pytest.raises(ValueError, match="negative ranges"):
        RangeScan(np.zeros(2), np.array([1.0, -2.0]), 0.1, 10.0)
    with pytest.raises(ValueError, match="do not make a scan of at most a turn"):
        from_laserscan(0.0, 1.0, [1.0] * 10, 0.1, 30.0)


def test_beams_are_the_nearest_reading_and_conservative_for_the_rest():
    # a scan every 10 deg all round; 4 policy beams (front, left, back, right)
    ang = np.radians(np.arange(-180, 180, 10))
    r = np.full(36, np.inf)
    r[18] = 4.0  # front (0 deg)
    r[19] = 3.0  # 10 deg left: within half the 90 deg spacing of the front beam
    r[27] = -np.inf  # 90 deg left: too close
    r[0:3] = np.nan  # behind: -180 .. -160 invalid
    r[35] = np.nan  # 170 deg: behind too
    r[9] = 20.0  # right (-90): beyond the policy's cap
    scan = RangeScan(ang, r, 0.3, 25.0)
    beams, counts = beams_from_scan(scan, np.radians([0.0, 90.0, 180.0, -90.0]), 10.0)
    # behind: every reading within +-45 deg of 180 is NaN or +inf; +inf counts as a valid "nothing": 10 m
    assert beams.tolist() == [3.0, 0.0, 10.0, 10.0]
    assert counts == {"nan": 4, "+inf": 28, "-inf": 1, "blind": 0}
    only_nan = RangeScan(ang, np.full(36, np.nan), 0.3, 25.0)
    beams, counts = beams_from_scan(only_nan, np.radians([0.0, 180.0]), 10.0)
    assert beams.tolist() == [0.3, 0.3] and counts["blind"] == 2  # as close as the sensor can see
