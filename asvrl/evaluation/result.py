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

__all__ = ["StageResult", "as_batch_controller", "as_single_controller", "batched", "reset_trial"]

#: what :meth:`StageResult.summary` averages, in the paper's order, both variants of NE and PD by name,
#: then (runs with obstacles only) the collision rate and the mean of the trials' minimum clearance
SUMMARY_METRICS = ("NT", "NE", "NE_20Hz", "ER", "FD", "PD", "PD_path", "SR", "captured", "collision", "min_clearance")


@dataclass
class StageResult:
    """The trials of one (stage, condition) run: one per goal, in the goal set's order.

    Attributes:
        stage: 1 or 2. condition: the condition's name. goals: the goal set.
        trials: one trajectory dict per goal (``pose`` [1, T, 3], ``goal`` [1, 2], ``command``,
            ``applied_command``, ``perceived_goal``, ``measured_distance``, ``dt``, ...), each
            truncated at its own first crossing and holding its own ``metrics``.
        metrics: every metric of :func:`~asvrl.evaluation.episode_metrics` over the goals, ``[G]``
            (float64 in both stages; ``crossed`` bool, ``steps`` int64).

    ``numpy()`` gives the metrics as NumPy arrays, ``summary()`` their means as floats (ER over the
    trials that crossed, as the paper averages it), ``table()`` one line per goal as plain text.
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
        # one dtype in both stages (stage 1 computes in float32, the twin in float64)
        self.metrics = {k: v.double() if v.is_floating_point() else v for k, v in self.metrics.items()}

    def __len__(self) -> int:
        return len(self.trials)

    def numpy(self) -> dict[str, np.ndarray]:
        """The metrics as NumPy arrays ``[G]`` (float64; ``crossed`` bool, ``steps`` int64)."""
        return {k: v.detach().cpu().numpy() for k, v in self.metrics.items()}

    def summary(self) -> dict[str, float]:
        """The means over the goals as plain floats (NaN entries, e.g. ER of a trial that never
        crossed, left out), keyed as :data:`SUMMARY_METRICS`."""
        m = self.numpy()
        return {k: float(np.nanmean(m[k])) if np.isfinite(m[k]).any() else float("nan") for k in SUMMARY_METRICS if k in m}

    def table(self) -> str:
        """One line per goal (range, bearing and every metric of :data:`SUMMARY_METRICS`), plain text."""
        m = self.numpy()
        keys = [k for k in SUMMARY_METRICS if k in m]
        rows = [f"{'range_m':>8s} {'bearing_deg':>11s} " + " ".join(f"{k:>8s}" for k in keys)]
        for i in range(len(self.goals)):
            rows.append(f"{float(self.goals.ranges[i]):8.2f} {float(self.goals.bearings_deg[i]):11.1f} "
                        + " ".join(f"{float(m[k][i]):8.3f}" for k in keys))  # fmt: skip
        return "\n".join(rows)


def _is_torch(controller) -> bool:
    return isinstance(controller, (torch.nn.Module, torch.jit.ScriptModule))


def reset_trial(controller, trial: int) -> None:
    """The controller protocol's per-trial hook: a controller with a ``reset(trial)`` method (a
    stateful one: its own observation history, previous action or filter) is reset before each
    trial of :func:`run_stage1`, :func:`run_stage2` and :func:`asvrl.integration.run_mission`."""
    reset = getattr(controller, "reset", None)
    if callable(reset):
        reset(int(trial))


def batched(fn: Callable) -> Callable:
    """Marks a plain function over the whole batch, ``obs [B, 8] (torch) -> command [B, 2]``
    (a tensor or anything NumPy takes), as a controller of :func:`run_stage1` / :func:`run_stage2`
    (without it, a plain callable is taken to act on one NumPy observation ``[8] -> [2]``)::

        run_stage1(batched(lambda obs: torch.stack([0.5 + 0.3 * obs[:, 6], 0.5 - 0.3 * obs[:, 6]], -1)), "01-Ideal")
    """
    if not callable(fn):
        raise TypeError(f"batched: expected a function obs [B, 8] -> command [B, 2], got {type(fn).__name__}")
    fn.batched = True
    return fn


_HINT = ("a plain callable is called on one NumPy observation [8] and must return 2 commands; a function "
         "over the whole batch (torch [B, 8] -> [B, 2]) is marked with asvrl.evaluation.batched(fn)")


def as_batch_controller(controller: Callable) -> Callable[[torch.Tensor], torch.Tensor]:
    """``obs [B, 8] -> command [B, 2]`` (torch) from a torch module (TorchScript too, called as
    is), a function marked :func:`batched` (called on the batch) or a callable on one NumPy
    observation ``[8] -> [2]`` (called row by row). A NumPy controller with ``reset(trial)`` gets
    one copy per row (each row is a trial of its own), each copy reset with its row's index, so
    its state never mixes trials. A controller that fails or answers in the wrong shape is a
    ``TypeError`` saying which kind it was taken for."""
    if _is_torch(controller):
        return controller
    if getattr(controller, "batched", False):

        def whole(obs: torch.Tensor) -> torch.Tensor:
            out = controller(obs)
            out = out if torch.is_tensor(out) else torch.as_tensor(np.asarray(out, dtype=np.float32))
            if tuple(out.shape) != (obs.shape[0], 2):
                raise TypeError(f"a batched controller must return commands [{obs.shape[0]}, 2], got {tuple(out.shape)}")
            return out.float().to(obs.device)

        return whole
    copies: list = []

    def per_row(obs: torch.Tensor) -> torch.Tensor:
        rows = obs.detach().cpu().numpy()
        if callable(getattr(controller, "reset", None)) and len(copies) != len(rows):
            copies[:] = [copy.deepcopy(controller) for _ in rows]
            for i, c in enumerate(copies):
                c.reset(i)
        calls = copies or [controller] * len(rows)
        try:
            out = [np.asarray(c(o), dtype=np.float32).reshape(2) for c, o in zip(calls, rows)]
        except (IndexError, ValueError, TypeError, AttributeError) as e:
            raise TypeError(f"the controller failed on one observation ({type(e).__name__}: {e}): {_HINT}") from e
        return torch.from_numpy(np.stack(out)).to(obs.device)

    return per_row


def as_single_controller(controller: Callable) -> Callable[[np.ndarray], np.ndarray]:
    """``obs [8] (or [8 + beams]) -> command [2]`` (NumPy) from a torch module, a :func:`batched` function (called
    on a batch of one) or a NumPy callable: the twin's one adapter."""
    if getattr(controller, "batched", False) and not _is_torch(controller):
        whole = as_batch_controller(controller)

        def one(obs: np.ndarray) -> np.ndarray:
            with torch.no_grad():
                return whole(torch.as_tensor(np.asarray(obs, dtype=np.float32)).view(1, -1)).view(2).numpy()

        return one
    return as_controller(controller)
