"""Range sensors: MAVLink ``OBSTACLE_DISTANCE`` and ROS ``sensor_msgs/LaserScan`` as one
scan, and the scan as the policy's beams.

A :class:`RangeScan` holds body-frame angles (this library's: x forward, y left, counter-clockwise
positive, REP 103) and ranges [m] with ROS REP 117's meanings: ``+inf`` nothing within range,
``-inf`` something too close to measure, ``NaN`` an invalid reading. Both sources are hostile input
and are checked before use (lengths, types, finiteness, ranges); nothing is silently clipped.

* :func:`from_obstacle_distance` reads ArduPilot's proximity message (distances in cm, clockwise
  angles, ``UINT16_MAX`` unknown, ``max_distance + 1`` no obstacle; body frame ``MAV_FRAME_BODY_FRD``);
* :func:`from_laserscan` reads a LaserScan's fields (angle_min, angle_increment, range_min,
  range_max, ranges; readings outside [range_min, range_max] are the older drivers' way of saying
  +inf or -inf, and are read so);
* :func:`beams_from_scan` gives the policy's beams (``RangeBeams.angles``, capped at its
  ``max_range``), conservatively: each beam the shortest reading within half a beam spacing of it;
  ``+inf`` reads ``max_range``, ``-inf`` reads 0 (touching), and a beam with only invalid readings
  reads the sensor's minimum range (something may be as close as the sensor can see). Each kind of
  non-finite reading is counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["RangeScan", "from_obstacle_distance", "from_laserscan", "beams_from_scan", "MAV_FRAME_BODY_FRD"]

#: MAVLink's body frame (front, right, down): angles measured from the bow, clockwise
MAV_FRAME_BODY_FRD = 12
_UINT16_MAX = 65535


@dataclass(frozen=True)
class RangeScan:
    """One scan: ``angles`` [rad] (body, counter-clockwise, ``[n]``), ``ranges`` [m] (REP 117),
    ``min_range`` / ``max_range`` of the sensor [m], ``stamp`` [s] (its own clock)."""

    angles: np.ndarray
    ranges: np.ndarray
    min_range: float
    max_range: float
    stamp: float = 0.0
    counts: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        a = np.asarray(self.angles, dtype=np.float64).reshape(-1)
        r = np.asarray(self.ranges, dtype=np.float64).reshape(-1)
        if a.shape != r.shape or not len(a):
            raise ValueError(f"RangeScan: {len(a)} angles and {len(r)} ranges (need as many, >= 1)")
        if not np.isfinite(a).all():
            raise ValueError("RangeScan: non-finite angles")
        if not (math.isfinite(self.min_range) and math.isfinite(self.max_range) and 0 <= self.min_range < self.max_range):
            raise ValueError(f"RangeScan: need 0 <= min_range < max_range, finite (got {self.min_range}, {self.max_range})")
        finite = r[np.isfinite(r)]
        if (finite < 0).any():
            raise ValueError(f"RangeScan: negative ranges {finite[finite < 0][:4].tolist()} (REP 117: -inf for too close)")
        object.__setattr__(self, "angles", a)
        object.__setattr__(self, "ranges", r)
        object.__setattr__(self, "counts", {"nan": int(np.isnan(r).sum()), "+inf": int(np.isposinf(r).sum()),
                                            "-inf": int(np.isneginf(r).sum())})  # fmt: skip


def _number(name: str, v, integer: bool = False) -> float:
    ok = isinstance(v, (int, np.integer)) if integer else isinstance(v, (int, float, np.integer, np.floating))
    if isinstance(v, bool) or not ok or not math.isfinite(float(v)):
        raise ValueError(f"OBSTACLE_DISTANCE: {name} must be a finite {'integer' if integer else 'number'}, got {v!r}")
    return float(v)


def from_obstacle_distance(msg) -> RangeScan:
    """A :class:`RangeScan` of a MAVLink ``OBSTACLE_DISTANCE`` (a pymavlink message or anything with
    its fields). Only the body frame is read (``frame`` 12, ``MAV_FRAME_BODY_FRD``): a north-aligned
    scan needs the heading it was taken at, which the message does not carry, and is refused.
    Elements marked ``UINT16_MAX`` (unknown or not used) are left out; the rest: ``max_distance + 1``
    (no obstacle) +inf, below ``min_distance`` -inf, else the distance."""
    get = (lambda k: msg[k]) if isinstance(msg, dict) else (lambda k: getattr(msg, k))  # noqa: E731
    try:
        dist, inc_i, inc_f, offset = get("distances"), get("increment"), get("increment_f"), get("angle_offset")
        lo, hi, frame, stamp = get("min_distance"), get("max_distance"), get("frame"), get("time_usec")
    except (KeyError, AttributeError) as e:
        raise ValueError(f"OBSTACLE_DISTANCE: missing field {e}") from None
    if isinstance(dist, (str, bytes)) or len(dist) != 72:
        raise ValueError(f"OBSTACLE_DISTANCE: distances must be 72 values, got {len(dist) if hasattr(dist, '__len__') else dist!r}")
    d = np.array([_number(f"distances[{i}]", v, integer=True) for i, v in enumerate(dist)])
    if (d < 0).any() or (d > _UINT16_MAX).any():
        raise ValueError("OBSTACLE_DISTANCE: distances must be uint16")
    lo, hi = _number("min_distance", lo, True), _number("max_distance", hi, True)
    if not 0 <= lo < hi < _UINT16_MAX:
        raise ValueError(f"OBSTACLE_DISTANCE: need 0 <= min_distance < max_distance (cm), got {lo:g}, {hi:g}")
    if _number("frame", frame, True) != MAV_FRAME_BODY_FRD:
        raise ValueError(f"OBSTACLE_DISTANCE: frame {frame} is not MAV_FRAME_BODY_FRD (12); a north-aligned scan "
                         "needs the heading it was taken at")  # fmt: skip
    inc = _number("increment_f", inc_f) or _number("increment", inc_i, True)
    if not 0 < abs(inc) <= 360 / 2:
        raise ValueError(f"OBSTACLE_DISTANCE: the angular increment must be non-zero and at most 180 deg, got {inc}")
    offset = _number("angle_offset", offset)
    used = d != _UINT16_MAX
    if not used.any():
        raise ValueError("OBSTACLE_DISTANCE: every element is UINT16_MAX (unknown or not used)")
    idx = np.flatnonzero(used)
    cw_deg = offset + idx * inc  # clockwise from the bow
    metres = d[used] / 100.0
    r = np.where(d[used] > hi, np.inf, np.where(d[used] < lo, -np.inf, metres))
    return RangeScan(np.radians(-cw_deg), r, lo / 100.0, hi / 100.0, _number("time_usec", stamp, True) * 1e-6)


def from_laserscan(angle_min: float, angle_increment: float, ranges, range_min: float, range_max: float,
                   stamp: float = 0.0) -> RangeScan:  # fmt: skip
    """A :class:`RangeScan` of a ``sensor_msgs/LaserScan``'s fields (REP 103 angles: already this
    library's). A finite reading above ``range_max`` is +inf, below ``range_min`` -inf (the older
    drivers' out-of-range values); NaN and infinities are kept as REP 117 reads them."""
    for name, v in (("angle_min", angle_min), ("angle_increment", angle_increment), ("range_min", range_min),
                    ("range_max", range_max), ("stamp", stamp)):  # fmt: skip
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
            raise ValueError(f"LaserScan: {name} must be a finite number, got {v!r}")
    r = np.asarray(ranges, dtype=np.float64).reshape(-1)
    if not len(r) or angle_increment == 0 or abs(angle_increment) * (len(r) - 1) > 2 * math.pi + 1e-6:
        raise ValueError(f"LaserScan: {len(r)} ranges at {angle_increment} rad apart do not make a scan of at most a turn")
    with np.errstate(invalid="ignore"):
        r = np.where(np.isfinite(r) & (r > range_max), np.inf, np.where(np.isfinite(r) & (r < range_min), -np.inf, r))
    return RangeScan(angle_min + angle_increment * np.arange(len(r)), r, float(range_min), float(range_max), float(stamp))


def beams_from_scan(scan: RangeScan, angles, max_range: float) -> tuple[np.ndarray, dict]:
    """The policy's beams ``[B]`` [m] at body ``angles`` from a scan, and what was non-finite
    (``{"nan", "+inf", "-inf"}`` readings of the scan, ``"blind"`` beams with no valid reading).
    See the module docstring for the conservative rules."""
    a = np.asarray(angles, dtype=np.float64).reshape(-1)
    if len(a) < 1 or not (math.isfinite(max_range) and max_range > 0):
        raise ValueError("beams_from_scan: need >= 1 beam angle and a finite max_range > 0")
    half = np.pi / len(a) if len(a) > 1 else np.pi  # half the spacing of evenly spread beams (all round)
    if len(a) > 1:
        half = max(half, float(np.min(np.abs(np.diff(np.sort(a))))) / 2)
    diff = np.abs((scan.angles[None, :] - a[:, None] + np.pi) % (2 * np.pi) - np.pi)  # [B, n]
    near = diff <= half + 1e-9
    r = np.where(np.isposinf(scan.ranges), max_range, np.where(np.isneginf(scan.ranges), 0.0, scan.ranges))
    valid = near & ~np.isnan(r)[None, :]
    best = np.where(valid, r[None, :], np.inf).min(1)
    blind = ~valid.any(1)
    best = np.where(blind, scan.min_range, np.minimum(best, max_range))
    return best, {**scan.counts, "blind": int(blind.sum())}
