"""The capture geometry: the net opening between the Kingfisher's hulls."""

from __future__ import annotations

import numpy as np

from asvrl.geometry import world_to_body
from asvrl.spec.vessel import NET_OPENING  # the boat's geometry lives with its other parameters

__all__ = ["NET_OPENING", "in_net"]


def in_net(pose, targets) -> np.ndarray:
    """Which world targets ``[n, 2]`` lie in the net opening of a boat at ``pose`` (x, y, psi)."""
    tg = np.asarray(targets, dtype=float).reshape(-1, 2)
    bx, by = world_to_body(tg[:, 0] - pose[0], tg[:, 1] - pose[1], float(pose[2]))
    bx, by = np.asarray(bx), np.asarray(by)
    return (bx >= NET_OPENING["x_min"]) & (bx <= NET_OPENING["x_max"]) & (np.abs(by) <= NET_OPENING["half_width"])
