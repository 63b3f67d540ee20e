"""NED / FRD (ArduPilot, MAVLink) against this library's frames (a world with z up, yaw
counter-clockwise from world x; a body with x forward, y left, z up).

World: x = east, y = north, psi = pi/2 - yaw (yaw clockwise from north). Body: forward is the same,
left = -right, so v = -v_frd; a yaw rate about down is minus one about up, r = -r_frd; roll about
the forward axis keeps its sign (right side down is positive in both), pitch flips (nose up is
positive in FRD, nose down about the left axis here)."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ned_to_world", "world_to_ned", "frd_attitude_to_flu"]


def ned_to_world(north, east, yaw_rad, v_north, v_east, yaw_rate_frd):
    """NED position / velocity, heading [rad, clockwise from north] and FRD yaw rate -> this
    library's (x, y, psi) and body (u, v, r)."""
    north, east, vn, ve = (np.asarray(a, dtype=float) for a in (north, east, v_north, v_east))
    psi = math.pi / 2 - np.asarray(yaw_rad, dtype=float)
    c, s = np.cos(psi), np.sin(psi)
    u, v = c * ve + s * vn, -s * ve + c * vn  # world (east, north) velocity into the body (forward, left)
    return east, north, psi, u, v, -np.asarray(yaw_rate_frd, dtype=float)


def world_to_ned(x, y, psi, u, v, r):
    """The inverse of :func:`ned_to_world`: (north, east, yaw [rad, in (-pi, pi]], v_north,
    v_east, yaw rate FRD)."""
    x, y, psi, u, v = (np.asarray(a, dtype=float) for a in (x, y, psi, u, v))
    c, s = np.cos(psi), np.sin(psi)
    ve, vn = c * u - s * v, s * u + c * v
    yaw = np.arctan2(np.sin(math.pi / 2 - psi), np.cos(math.pi / 2 - psi))
    return y, x, yaw, vn, ve, -np.asarray(r, dtype=float)


def frd_attitude_to_flu(roll, pitch):
    """(roll, pitch) of an FRD body -> this library's (roll, pitch)."""
    return float(roll), -float(pitch)
