"""Field streams onto the identification log's uniform grid (shared by the bag and DataFlash readers)."""

from __future__ import annotations

import math

import numpy as np

from asvrl.sysid.logs import ManoeuvreLog

__all__ = ["to_manoeuvre_log"]


def to_manoeuvre_log(name: str, odo: np.ndarray, cmd: np.ndarray, period: float | None = None) -> ManoeuvreLog:
    """``odo`` [n, 7] = (t, x, y, psi, u, v, r) in this library's frames and ``cmd`` [m, 3] =
    (t, left, right) -> a :class:`ManoeuvreLog` at the control ``period`` (default: the median
    command interval): the odometry interpolated at each grid time (the heading unwrapped), the
    command the last one sent at or before it. The grid runs from the first time both streams
    have a value to the last odometry sample. ``name`` names the source in errors."""
    for what, a in (("odometry", odo), ("command", cmd)):
        if len(a) < 2:
            raise ValueError(f"{name}: {len(a)} {what} message(s); a log needs at least 2 of each")
        bad = ~np.isfinite(a).all(1)
        if bad.any():
            raise ValueError(f"{name}: {int(bad.sum())} {what} message(s) hold a non-finite value")
    odo, cmd = odo[np.argsort(odo[:, 0], kind="stable")], cmd[np.argsort(cmd[:, 0], kind="stable")]
    dt = float(np.median(np.diff(cmd[:, 0]))) if period is None else float(period)
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"{name}: the control period must be positive, got {dt}")
    t0, t1 = max(odo[0, 0], cmd[0, 0]), odo[-1, 0]
    if t1 < t0:
        raise ValueError(f"{name}: the odometry ends before the first command")
    n = int(math.floor((t1 - t0) / dt + 1e-3)) + 1  # stamps jitter by nanoseconds
    t = t0 + dt * np.arange(n)
    yaw = np.unwrap(odo[:, 3])
    cols = [np.interp(t, odo[:, 0], c) for c in (odo[:, 1], odo[:, 2], yaw, odo[:, 4], odo[:, 5], odo[:, 6])]
    held = np.searchsorted(cmd[:, 0], t + 1e-9, side="right") - 1  # the last command sent at or before t
    return ManoeuvreLog(t=t - t0, command=cmd[held, 1:], pose=np.column_stack(cols[:3]), velocity=np.column_stack(cols[3:]))
