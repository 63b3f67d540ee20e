"""World <-> body and attitude rotations: the one place both stages and perception take them from.

Frames (Fossen's, z up on the water plane): world x/y on the water, yaw psi counter-clockwise;
body x forward, y left. Every planar function works on Python floats, NumPy arrays and torch
tensors alike (elementwise, any batch shape), so stage 1 (torch, batched), the twin (floats) and
perception (NumPy and torch) share one definition. The 3x3 matrices are NumPy (single boat).

The stage-1 integrator's fused inner loop (:func:`asvrl.envs.dynamics.integrate`) writes the same
kinematics out with ``addcmul`` for speed; a test checks it against :func:`body_to_world`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "world_to_body",
    "body_to_world",
    "wrap_angle",
    "goal_in_body",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_zyx",
    "attitude_rotation",
    "level_to_hull",
]


def _ops(x: Any):
    """The module whose cos/sin/atan2/hypot apply to ``x`` (torch, NumPy or math)."""
    if type(x).__module__.startswith("torch"):
        import torch

        return torch
    if isinstance(x, np.ndarray) or isinstance(x, np.generic):
        return np
    return math


def world_to_body(dx, dy, psi):
    """A world-frame vector (dx, dy) in the body frame of heading ``psi``: R(psi)^T (dx, dy)."""
    m = _ops(psi)
    c, s = m.cos(psi), m.sin(psi)
    return c * dx + s * dy, -s * dx + c * dy


def body_to_world(xb, yb, psi):
    """A body-frame vector (xb, yb) in the world frame: R(psi) (xb, yb) (Fossen eq. 2.60)."""
    m = _ops(psi)
    c, s = m.cos(psi), m.sin(psi)
    return c * xb - s * yb, s * xb + c * yb


def _atan2(m, y, x):
    return np.arctan2(y, x) if m is np else m.atan2(y, x)


def wrap_angle(a):
    """``a`` wrapped to (-pi, pi]."""
    m = _ops(a)
    return _atan2(m, m.sin(a), m.cos(a))


def goal_in_body(pose, goal):
    """Distance d [m] and bearing beta [rad] (atan2 of the body-frame goal) of a world goal.

    Args:
        pose: ``[..., 3]`` world (x, y, psi), a tensor or an array.
        goal: ``[..., 2]`` world (x, y).
    """
    xb, yb = world_to_body(goal[..., 0] - pose[..., 0], goal[..., 1] - pose[..., 1], pose[..., 2])
    m = _ops(xb)
    return m.hypot(xb, yb), _atan2(m, yb, xb)


def rot_x(angle: float) -> np.ndarray:
    """Rotation about x (roll): positive tips +y toward +z."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation about y (pitch): positive tips +x toward -z (bow down)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation about z (yaw), counter-clockwise."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_zyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """R_b^n = Rz(psi) Ry(theta) Rx(phi), body -> world (Fossen eq. 2.18), written out."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, ct * sf, ct * cf],
        ]
    )


def attitude_rotation(roll: float, pitch: float) -> np.ndarray:
    """Ry(pitch) Rx(roll): hull axes -> the yaw-aligned level frame."""
    return rot_y(pitch) @ rot_x(roll)


def level_to_hull(x, y, z, roll, pitch):
    """A point of the yaw-aligned level frame in hull axes, (Ry(pitch) Rx(roll))^T (x, y, z),
    elementwise (torch, NumPy or floats)."""
    m = _ops(roll)
    cf, sf, ct, st = m.cos(roll), m.sin(roll), m.cos(pitch), m.sin(pitch)
    x1, z1 = ct * x - st * z, st * x + ct * z
    return x1, cf * y + sf * z1, -sf * y + cf * z1
