"""Field streams onto the identification log's uniform grid (shared by the bag and DataFlash readers)."""

from __future__ import annotations

import math

import numpy as np

from asvrl.sysid.logs import ManoeuvreLog

__all__ = ["to_manoeuvre_log", "check_stamps"]

#: the longest hole between two stamps of one stream that is not a gap: this many median intervals, at least 1 s
GAP_INTERVALS, GAP_MIN_S = 10.0, 1.0


def check_stamps(name: str, stream: str, t: np.ndarray) -> None:
    """Refuses a stream whose time cannot be trusted, naming the file, the stream and the index:
    a stamp not after the one before it (out of order, duplicated, a clock reset), or a hole longer
    than ``GAP_INTERVALS`` median intervals (at least ``GAP_MIN_S``: a dropped stretch, a far stamp).
    Nothing is sorted, and nothing is interpolated across a hole."""
    t = np.asarray(t, dtype=float)
    if len(t) < 2:
        return
    d = np.diff(t)
    back = np.flatnonzero(d <= 0)
    if back.size:
        i = int(back[0]) + 1
        what = "the same as" if d[i - 1] == 0 else "before"
        raise ValueError(f"{name}: {stream} stamp {i} ({t[i]:.6f} s) is {what} stamp {i - 1} ({t[i - 1]:.6f} s); "
                         f"{back.size} such step(s): a log's time must increase (cut it into pieces at the resets)")  # fmt: skip
    limit = max(GAP_INTERVALS * float(np.median(d)), GAP_MIN_S)
    gaps = np.flatnonzero(d > limit)
    if gaps.size:
        i = int(gaps[0]) + 1
        raise ValueError(f"{name}: {stream} stamps {i - 1} and {i} are {d[i - 1]:.3f} s apart (more than {limit:.3f} s); "
                         f"{gaps.size} such hole(s): nothing is interpolated across a hole (cut the log there)")  # fmt: skip


def to_manoeuvre_log(name: str, odo: np.ndarray, cmd: np.ndarray, period: float | None = None,
                     streams: tuple[str, str] = ("odometry", "command")) -> ManoeuvreLog:  # fmt: skip
    """``odo`` [n, 7] = (t, x, y, psi, u, v, r) in this library's frames and ``cmd`` [m, 3] =
    (t, left, right) -> a :class:`ManoeuvreLog` at the control ``period`` (default: the median
    command interval): the odometry interpolated at each grid time (the heading unwrapped), the
    command the last one sent at or before it. The grid runs from the first time both streams
    have a value to the last odometry sample. ``name`` and ``streams`` (the topics or message
    types) name the source in errors; each stream's stamps are checked first (:func:`check_stamps`)."""
    for what, a in ((streams[0], odo), (streams[1], cmd)):
        if len(a) < 2:
            raise ValueError(f"{name}: {len(a)} {what} message(s); a log needs at least 2 of each")
        bad = ~np.isfinite(a).all(1)
        if bad.any():
            raise ValueError(f"{name}: {int(bad.sum())} {what} message(s) hold a non-finite value")
        check_stamps(name, what, a[:, 0])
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
