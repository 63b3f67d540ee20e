"""What both stage runners take and return: any controller, one result type."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from asvrl.envs.twin.episode import as_controller
from asvrl.evaluation.goals import GoalSet

__all__ = ["StageResult", "as_batch_controller", "as_single_controller"]


@dataclass
class StageResult:
    """The trials of one (stage, condition) run: one per goal, in the goal set's order.

    Attributes:
        stage: 1 or 2. condition: the condition's name. goals: the goal set.
        trials: one trajectory dict per goal (``pose`` [1, T, 3], ``goal`` [1, 2], ``command``,
            ``applied_command``, ``perceived_goal``, ``measured_distance``, ``dt``, ...), each
            truncated at its own first crossing and holding its own ``metrics``.
        metrics: every metric of :func:`~asvrl.evaluation.episode_metrics` over the goals, ``[G]``.
    """

    stage: int
    condition: str
    goals: GoalSet
    trials: list[dict[str, Any]]
    metrics: dict[str, torch.Tensor] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.metrics and self.trials:
            keys = self.trials[0]["metrics"].keys()
            self.metrics = {k: torch.cat([t["metrics"][k].reshape(-1) for t in self.trials]) for k in keys}

    def __len__(self) -> int:
        return len(self.trials)


def _is_torch(controller) -> bool:
    return isinstance(controller, (torch.nn.Module, torch.jit.ScriptModule))


def as_batch_controller(controller: Callable) -> Callable[[torch.Tensor], torch.Tensor]:
    """``obs [B, 8] -> command [B, 2]`` (torch) from a torch module (TorchScript too, called as
    is) or a callable on one NumPy observation ``[8] -> [2]`` (called row by row)."""
    if _is_torch(controller):
        return controller

    def batched(obs: torch.Tensor) -> torch.Tensor:
        rows = [np.asarray(controller(o), dtype=np.float32).reshape(2) for o in obs.detach().cpu().numpy()]
        return torch.from_numpy(np.stack(rows)).to(obs.device)

    return batched


#: ``obs [8] -> command [2]`` (NumPy) from a torch module or a NumPy callable: the twin's one adapter
as_single_controller = as_controller
