"""What both stage runners take and return: any controller, one result type."""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch

from asvrl.envs.twin.episode import as_controller
from asvrl.evaluation.goals import GoalSet

__all__ = ["StageResult", "as_batch_controller", "as_single_controller", "reset_trial"]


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


def reset_trial(controller, trial: int) -> None:
    """The controller protocol's per-trial hook: a controller with a ``reset(trial)`` method (a
    stateful one: its own observation history, previous action or filter) is reset before each
    trial of :func:`run_stage1`, :func:`run_stage2` and :func:`asvrl.integration.run_mission`."""
    reset = getattr(controller, "reset", None)
    if callable(reset):
        reset(int(trial))


def as_batch_controller(controller: Callable) -> Callable[[torch.Tensor], torch.Tensor]:
    """``obs [B, 8] -> command [B, 2]`` (torch) from a torch module (TorchScript too, called as
    is) or a callable on one NumPy observation ``[8] -> [2]`` (called row by row). A NumPy
    controller with ``reset(trial)`` gets one copy per row (each row is a trial of its own),
    each copy reset with its row's index, so its state never mixes trials."""
    if _is_torch(controller):
        return controller
    copies: list = []

    def batched(obs: torch.Tensor) -> torch.Tensor:
        rows = obs.detach().cpu().numpy()
        if callable(getattr(controller, "reset", None)) and len(copies) != len(rows):
            copies[:] = [copy.deepcopy(controller) for _ in rows]
            for i, c in enumerate(copies):
                c.reset(i)
        calls = copies or [controller] * len(rows)
        out = [np.asarray(c(o), dtype=np.float32).reshape(2) for c, o in zip(calls, rows)]
        return torch.from_numpy(np.stack(out)).to(obs.device)

    return batched


#: ``obs [8] -> command [2]`` (NumPy) from a torch module or a NumPy callable: the twin's one adapter
as_single_controller = as_controller
