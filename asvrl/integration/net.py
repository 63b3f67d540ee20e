"""The capture geometry: the net opening between the Kingfisher's hulls."""

from __future__ import annotations

import numpy as np

from asvrl.geometry import world_to_body

__all__ = ["NET_OPENING", "in_net"]

#: The net opening between the Kingfisher's hulls, body frame (x forward, y left) [m]: the hulls
#: are 0.98 m apart outside (the twin's hydrostatic box: 1.0 m) with pontoons 0.127 m wide (its
#: waterplane area 0.33 m^2 over 2 x 1.3 m), leaving a 0.75 m gap; less a bottle's diameter
#: (~0.07 m) and a margin for the pontoon's rounding, a bottle whose centre is within 0.30 m of the
#: centre line is inside. Along x the opening runs from the bows (x = +0.65 m, half the 1.3 m
#: pontoon) back to the net's closed end, taken at x = -0.10 m just behind the boat's centre.
NET_OPENING = {"x_min": -0.10, "x_max": 0.65, "half_width": 0.30}


def in_net(pose, targets) -> np.ndarray:
    """Which world targets ``[n, 2]`` lie in the net opening of a boat at ``pose`` (x, y, psi)."""
    tg = np.asarray(targets, dtype=float).reshape(-1, 2)
    bx, by = world_to_body(tg[:, 0] - pose[0], tg[:, 1] - pose[1], float(pose[2]))
    bx, by = np.asarray(bx), np.asarray(by)
    return (bx >= NET_OPENING["x_min"]) & (bx <= NET_OPENING["x_max"]) & (np.abs(by) <= NET_OPENING["half_width"])
