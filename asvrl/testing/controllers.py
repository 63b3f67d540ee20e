"""A hand-written point-goal controller on the policy's 8-D observation (tests, examples).

``HeadingController`` steers the bearing to the goal to zero with a proportional-derivative
turn command and drives forward with a thrust that falls off as the goal moves off the bow. It
is plain torch and scriptable, so it stands in for a trained ``policy.pt`` wherever a test needs
a controller and cannot train one.
"""

from __future__ import annotations

import torch
from torch import nn

__all__ = ["HeadingController"]


class HeadingController(nn.Module):
    """obs [..., 8] = (a_L, a_R, u, v, r, cos beta, sin beta, d) -> command [..., 2] in [-1, 1]."""

    def __init__(self, forward: float = 0.5, k_bearing: float = 1.0, k_rate: float = 0.4):
        super().__init__()
        self.fwd, self.kb, self.kr = float(forward), float(k_bearing), float(k_rate)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        beta = torch.atan2(obs[..., 6], obs[..., 5])
        turn = torch.clamp(self.kb * beta - self.kr * obs[..., 4], -1.0, 1.0)
        fwd = self.fwd * torch.clamp(obs[..., 5], 0.0, 1.0)
        return torch.stack((fwd - turn, fwd + turn), -1).clamp(-1.0, 1.0)
