"""Goal sets of the evaluation protocol."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from asvrl.spec.task import PAPER_GOAL_BEARINGS_DEG, PAPER_GOAL_RANGES

__all__ = ["GoalSet", "paper_goals", "goal_set"]


@dataclass(frozen=True)
class GoalSet:
    """Goals relative to the boat's start pose.

    Attributes:
        ranges: distance of each goal [m], ``[G]``.
        bearings_deg: bearing of each goal from the start heading [deg] (left positive), ``[G]``.
    """

    ranges: tuple[float, ...]
    bearings_deg: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.ranges) != len(self.bearings_deg) or not self.ranges:
            raise ValueError("ranges and bearings_deg must be non-empty and of equal length")
        if min(self.ranges) <= 0:
            raise ValueError("goal ranges must be positive")

    def __len__(self) -> int:
        return len(self.ranges)

    def positions(self, start_pose: torch.Tensor | None = None) -> torch.Tensor:
        """World positions ``[G, 2]`` for a start pose (x, y, psi) (default: the origin, psi = 0)."""
        r = torch.tensor(self.ranges, dtype=torch.float32)
        b = torch.tensor([math.radians(x) for x in self.bearings_deg], dtype=torch.float32)
        x0, y0, psi = (0.0, 0.0, 0.0) if start_pose is None else [float(v) for v in start_pose]
        return torch.stack((x0 + r * torch.cos(psi + b), y0 + r * torch.sin(psi + b)), -1)


def goal_set(ranges, bearings_deg) -> GoalSet:
    """The full grid ``ranges x bearings_deg`` (range-major)."""
    rr = [float(r) for r in ranges for _ in bearings_deg]
    bb = [float(b) for _ in ranges for b in bearings_deg]
    return GoalSet(tuple(rr), tuple(bb))


def paper_goals() -> GoalSet:
    """The paper's 15 goals: {3, 6, 9} m x {-30, -15, 0, 15, 30} deg."""
    return goal_set(PAPER_GOAL_RANGES, PAPER_GOAL_BEARINGS_DEG)
