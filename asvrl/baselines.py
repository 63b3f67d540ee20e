"""A classical capture controller beside the learned one: line-of-sight steering, scheduled speed.

:class:`LOSCaptureController` reads the policy's own 8-D observation ``(a_L, a_R, u, v, r, cos beta,
sin beta, d)`` and writes the same two thruster commands in [-1, 1], so every runner, condition,
transform stack and the deployment bundle take it exactly where they take ``policy.pt``; the
actuation limits (the MCU's slew, loss of effectiveness, saturation) act on it downstream as on
the policy.

The control law (Fossen 2021, ch. 12: line-of-sight guidance; for a point goal the LOS vector is
the goal itself):

* course error chi = beta - s atan2(v, u): the goal's bearing from the velocity over ground, the
  crab angle phased in with surge (s = clamp(u / 0.2, 0, 1)), so sway from a turn does not make
  the boat miss sideways;
* turn = clamp(k_chi chi - k_r r, +-turn_max): a PD law on the course error (r damps it);
* speed reference u_ref = (u_min + (u_max - u_min) clamp(d / d_slow, 0, 1)) clamp(cos chi, 0, 1):
  cruise far away, slow down over the last ``d_slow`` metres and while the goal is off the bow;
* forward command = feed-forward steady_command(u_ref) (the thrust table inverted on the nominal
  surge damping) + k_u (u_ref - u);
* left = forward - turn, right = forward + turn, saturated to [-1, 1].

It is plain torch and scriptable (``torch.jit.script``), batched over any leading shape.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from asvrl.envs.dynamics import steady_command
from asvrl.geometry.tensor import wrap_angle
from asvrl.spec import VesselParams

__all__ = ["LOSCaptureController"]


class LOSCaptureController(nn.Module):
    """obs [..., 8] -> command [..., 2]: LOS steering with speed scheduling on distance.

    Args:
        u_max, u_min: cruise and approach surge speeds [m/s] (inside the paper's 0 .. 0.6 window).
        d_slow: distance over which the speed falls from ``u_max`` to ``u_min`` [m].
        k_chi: turn command per radian of course error. k_r: turn command per rad/s of yaw rate.
        turn_max: largest differential half-command. k_u: command per m/s of surge error.
        vessel: the boat whose nominal damping and thrust table give the feed-forward.
    """

    def __init__(self, u_max: float = 0.5, u_min: float = 0.2, d_slow: float = 1.5, k_chi: float = 1.2,
                 k_r: float = 0.6, turn_max: float = 0.6, k_u: float = 0.8, vessel: VesselParams | None = None):  # fmt: skip
        super().__init__()
        for name, v in (("u_max", u_max), ("u_min", u_min), ("d_slow", d_slow), ("turn_max", turn_max)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be positive and finite, got {v}")
        for name, v in (("k_chi", k_chi), ("k_r", k_r), ("k_u", k_u)):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        if u_min > u_max:
            raise ValueError(f"u_min {u_min} > u_max {u_max}")
        self.u_max, self.u_min, self.d_slow = float(u_max), float(u_min), float(d_slow)
        self.k_chi, self.k_r, self.turn_max, self.k_u = float(k_chi), float(k_r), float(turn_max), float(k_u)
        speeds = np.linspace(0.0, u_max, 26)
        ff = [0.0] + [steady_command(float(s), vessel) for s in speeds[1:]]
        self.register_buffer("ff_speed", torch.tensor(speeds, dtype=torch.float32))
        self.register_buffer("ff_command", torch.tensor(ff, dtype=torch.float32))

    def feed_forward(self, u_ref: torch.Tensor) -> torch.Tensor:
        """The equal command holding surge ``u_ref`` (linear interpolation of the table, 0 at rest)."""
        s, c = self.ff_speed, self.ff_command
        x = u_ref.clamp(0.0, self.u_max)
        i = torch.searchsorted(s, x.contiguous()).clamp(1, s.shape[0] - 1)
        s0, s1, c0, c1 = s[i - 1], s[i], c[i - 1], c[i]
        return c0 + (c1 - c0) * (x - s0) / (s1 - s0)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        u, v, r, d = obs[..., 2], obs[..., 3], obs[..., 4], obs[..., 7]
        beta = torch.atan2(obs[..., 6], obs[..., 5])
        s = (u / 0.2).clamp(0.0, 1.0)
        chi = beta - s * torch.atan2(v, u.clamp_min(1e-3))
        chi = wrap_angle(chi)
        turn = (self.k_chi * chi - self.k_r * r).clamp(-self.turn_max, self.turn_max)
        u_ref = (self.u_min + (self.u_max - self.u_min) * (d / self.d_slow).clamp(0.0, 1.0)) * torch.cos(chi).clamp_min(0.0)
        fwd = self.feed_forward(u_ref) + self.k_u * (u_ref - u)
        return torch.stack((fwd - turn, fwd + turn), -1).clamp(-1.0, 1.0)
