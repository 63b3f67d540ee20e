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

from typing import Optional

import numpy as np
import torch
from torch import nn

from asvrl.envs.dynamics import steady_command
from asvrl.geometry.tensor import wrap_angle
from asvrl.spec import VesselParams

__all__ = ["LOSCaptureController", "LOSAvoidController"]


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

    def forward(self, obs: torch.Tensor, speed_scale: Optional[torch.Tensor] = None) -> torch.Tensor:  # noqa: UP045 (TorchScript)
        """``speed_scale`` [...] in [0, 1] multiplies the speed reference (0: brake to a stop)."""
        u, v, r, d = obs[..., 2], obs[..., 3], obs[..., 4], obs[..., 7]
        beta = torch.atan2(obs[..., 6], obs[..., 5])
        s = (u / 0.2).clamp(0.0, 1.0)
        chi = beta - s * torch.atan2(v, u.clamp_min(1e-3))
        chi = wrap_angle(chi)
        turn = (self.k_chi * chi - self.k_r * r).clamp(-self.turn_max, self.turn_max)
        u_ref = (self.u_min + (self.u_max - self.u_min) * (d / self.d_slow).clamp(0.0, 1.0)) * torch.cos(chi).clamp_min(0.0)
        if speed_scale is not None:
            u_ref = u_ref * speed_scale
        fwd = self.feed_forward(u_ref) + self.k_u * (u_ref - u)
        return torch.stack((fwd - turn, fwd + turn), -1).clamp(-1.0, 1.0)


class LOSAvoidController(nn.Module):
    """obs [..., 8 + B] -> command [..., 2]: :class:`LOSCaptureController` with an obstacle filter
    on the same range beams the learned policy reads (the observation of a condition with
    ``ranges``: the beams as ``range / max_range`` after the 8 capture inputs).

    The filter is a gap selection in the manner of the vector field histogram (Borenstein & Koren,
    1991), on the beams themselves:

    * a beam direction is *free* when no beam's return lies in the corridor the hull would sweep
      along it: within the half beam plus ``margin`` to either side, from the stern (-0.7 m, so a
      turn does not swing the hull into what is beside it) to ``min(look, d + 0.5)`` ahead (so an
      obstacle beyond the goal does not block it);
    * the LOS course chi is kept when its own direction is free; else the free direction nearest
      to it is steered to (the course error measured to that beam; between two nearly as near, the
      side the boat already turns to, so it does not dither); with none free the boat turns on the
      spot toward the longest beam;
    * the speed reference is scaled by the clearance ahead, clamp((r_front - stop) / look, 0, 1),
      with ``r_front`` the shortest beam within +-45 deg of the bow (through the LOS law's speed
      loop, so the boat brakes to a stop rather than coasting into what is ahead).

    Args:
        angles: the beams' body angles [rad] (``RangeBeams.angles``), ``max_range``: their cap [m].
        look: look-ahead distance [m]. margin: lateral margin beyond the half beam [m]. stop:
            frontal range at which forward speed goes to zero [m]. The rest: :class:`LOSCaptureController`.
    """

    def __init__(self, angles, max_range: float, look: float = 4.0, margin: float = 0.35, stop: float = 0.6,
                 **los):  # fmt: skip
        super().__init__()
        a = torch.as_tensor(angles, dtype=torch.float32).reshape(-1)
        if a.numel() < 3 or not bool(torch.isfinite(a).all()):
            raise ValueError("LOSAvoidController needs >= 3 finite beam angles")
        for name, v in (("max_range", max_range), ("look", look), ("margin", margin), ("stop", stop)):
            if not (np.isfinite(v) and v >= 0) or (name in ("max_range", "look") and v <= 0):
                raise ValueError(f"{name} must be finite and {'> 0' if name in ('max_range', 'look') else '>= 0'}, got {v}")
        self.los = LOSCaptureController(**los)
        self.max_range, self.look, self.stop = float(max_range), float(look), float(stop)
        self.register_buffer("angles", a)
        self.width = 0.49 + float(margin)  # the hull's half beam (0.98 m / 2) plus the margin
        diff = wrap_angle(a[None, :] - a[:, None])  # [direction i, beam j]
        self.register_buffer("cos_d", torch.cos(diff))
        self.register_buffer("sin_d", torch.sin(diff))
        self.register_buffer("front", (wrap_angle(a).abs() <= np.pi / 4))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        base, ranges = obs[..., :8], obs[..., 8:] * self.max_range
        d = base[..., 7]
        need = torch.minimum(torch.full_like(d, self.look), d + 0.5)[..., None, None]  # [..., 1, 1]
        r = ranges.unsqueeze(-2)  # [..., 1, B]: every beam's return, seen along each direction i
        along, lateral = r * self.cos_d, r * self.sin_d  # [..., B, B]
        hits = (along > -0.7) & (along < need) & (lateral.abs() < self.width) & (r < self.max_range)
        free = ~hits.any(-1)
        beta = torch.atan2(base[..., 6], base[..., 5])
        u, v = base[..., 2], base[..., 3]
        s = (u / 0.2).clamp(0.0, 1.0)
        chi = wrap_angle(beta - s * torch.atan2(v, u.clamp_min(1e-3)))
        gap = wrap_angle(self.angles - chi.unsqueeze(-1)).abs()
        goal_beam = gap.argmin(-1, keepdim=True)
        goal_free = free.gather(-1, goal_beam).squeeze(-1)
        # the free direction nearest the course; of two on either side, the one the boat already turns toward
        side = torch.sign(wrap_angle(self.angles - chi.unsqueeze(-1))) * base[..., 4].unsqueeze(-1)
        cost = torch.where(free, gap - 0.5 * side.clamp(-0.3, 0.3), torch.full_like(gap, 1e3))
        best = cost.argmin(-1, keepdim=True)
        any_free = free.any(-1)
        longest = ranges.argmax(-1, keepdim=True)
        target = torch.where(any_free.unsqueeze(-1), best, longest)
        aim = torch.where(goal_free, chi, self.angles[target.squeeze(-1)])
        front = torch.where(self.front, ranges, torch.full_like(ranges, self.max_range)).amin(-1)
        scale = ((front - self.stop) / self.look).clamp(0.0, 1.0)
        scale = torch.where(goal_free & (d < front), torch.ones_like(scale), scale)  # the goal before the obstacle: go
        scale = torch.where(any_free | goal_free, scale, torch.zeros_like(scale))
        # the LOS law on the chosen course (the observation's bearing replaced by the aim, the sway
        # already in chi), its speed reference scaled by the clearance ahead: it brakes, not coasts
        steer = base.clone()
        steer[..., 5], steer[..., 6], steer[..., 3] = torch.cos(aim), torch.sin(aim), torch.zeros_like(v)
        return self.los(steer, scale)
