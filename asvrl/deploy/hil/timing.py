"""The faults a HIL run injects, and the mission clock both processes share."""

from __future__ import annotations

import time
from dataclasses import dataclass

__all__ = ["HILFaults", "mission_clock", "sleep_until"]


@dataclass
class HILFaults:
    """Faults to inject (mission-clock seconds).

    Attributes:
        pose_drop: probability of dropping each POSE message.
        pose_burst: (start, duration): every POSE in that window is dropped.
        detection_delay: extra perception latency [s]: every DETECTIONS message is sent (and
            signed) that much later, with its image time unchanged.
        detection_reorder: send DETECTIONS messages in swapped pairs (the newer image first).
        nan_poses: times at which a POSE with NaN position is sent instead of the real one.
        frozen_clock: (start, duration): the runtime's clock stops for that long.
        kill_at, restart_after: kill the runtime process at ``kill_at`` and start a new one
            ``restart_after`` seconds later.
        hostile, hostile_window: from a third socket, send ``10 * hostile`` random datagrams,
            ``hostile`` crafted STOPs and ``hostile`` spoofed COMMANDs (unsigned, signed with
            another key, or a genuine-looking full-thrust command) to each side, spread over the
            window; every one must be dropped and counted (:attr:`HILResult.dropped`).
    """

    pose_drop: float = 0.0
    pose_burst: tuple[float, float] | None = None
    detection_delay: float = 0.0
    detection_reorder: bool = False
    nan_poses: tuple[float, ...] = ()
    frozen_clock: tuple[float, float] | None = None
    kill_at: float | None = None
    restart_after: float = 3.0
    hostile: int = 0
    hostile_window: tuple[float, float] = (1.0, 11.0)


def mission_clock(t0: float, speedup: float):
    return lambda: (time.monotonic() - t0) * speedup


def sleep_until(t0: float, speedup: float, t_sim: float) -> None:
    dt = t0 + t_sim / speedup - time.monotonic()
    if dt > 0:
        time.sleep(dt)
