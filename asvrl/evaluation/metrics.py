"""The paper's six trial metrics, the first-approach truncation and the sim-to-real gap.

A batch of trials is a dict of tensors with a time axis, plus a ``valid`` mask for trials of
different lengths (see :func:`first_crossing`). Definitions (``shared/reference/evaluation.md``),
with d_1 the initial distance, d_N the distance at the end of the first approach:

======  ==============================================================================
NT      T / d_1 [s/m], T the time from the first sample to the crossing sample
NE      sum_t (|u_L| + |u_R|) / d_1 [1/m], commands summed at the control rate; ``NE_20Hz``
        is the same sum over the 20 Hz command stream of the authors (each 10 Hz command
        counted at both 20 Hz ticks) for comparison with the paper's table
ER      sum_{t>=2} |wrap(psi_t - psi_{t-1})| - |delta_1| [rad], delta_1 the initial bearing
FD      d_N [m]
PD      sum_{t>=2} |d_t - d_{t-1}| + d_N - d_1 [m] (zero for a monotone approach)
SR      1 if d_N <= success_radius else 0
======  ==============================================================================

A trial that never crosses is a failure (SR 0) with its metrics computed over the whole record;
it is never dropped.
"""

from __future__ import annotations

import math

import torch

__all__ = ["METRICS", "first_crossing", "episode_metrics", "sim_to_real_gap"]

METRICS = ("NT", "NE", "ER", "FD", "PD", "SR")


def first_crossing(positions: torch.Tensor, start: torch.Tensor, goal: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Index of the first sample at or beyond the line through the goal orthogonal to start-goal.

    Args:
        positions: ``[B, T, 2]`` trajectory. start, goal: ``[B, 2]``.

    Returns:
        ``(index [B], crossed [B])``: for trials that never cross, ``index = T - 1``.
    """
    axis = goal - start
    beyond = ((positions - goal.unsqueeze(1)) * axis.unsqueeze(1)).sum(-1) >= 0
    crossed = beyond.any(1)
    idx = torch.where(crossed, beyond.float().argmax(1), torch.full_like(crossed, positions.shape[1] - 1, dtype=torch.long))
    return idx, crossed


def _wrap(a: torch.Tensor) -> torch.Tensor:
    return torch.atan2(torch.sin(a), torch.cos(a))


def episode_metrics(
    trajectory: dict[str, torch.Tensor],
    success_radius: float = 0.15,
    distance_key: str = "distance",
) -> dict[str, torch.Tensor]:
    """The six metrics of each trial, truncated at the first crossing, ``{name: [B]}``.

    Args:
        trajectory: ``pose`` [B, T, 3] (true x, y, psi), ``goal`` [B, 2] (true goal),
            ``command`` [B, T, 2] (the commands summed for NE, one per control step),
            ``dt`` (control period, float); optional ``start`` [B, 2] (default the first
            position), ``initial_bearing`` [B] (default from the first pose), and
            ``measured_distance`` [B, T] for the measured-distance PD variant
            (``distance_key="measured_distance"``).
        success_radius: SR threshold [m] (the paper's table: 0.15; the authors' scripts 0.30).
        distance_key: ``"distance"`` (true distance, default) or ``"measured_distance"`` for PD.

    Returns:
        ``NT, NE, NE_20Hz, ER, FD, PD, SR`` and ``crossed``, ``steps`` (samples used), ``[B]`` each.
    """
    pose, goal, cmd, dt = trajectory["pose"], trajectory["goal"], trajectory["command"], float(trajectory["dt"])
    if pose.dim() != 3 or pose.shape[-1] != 3:
        raise ValueError(f"pose must be [B, T, 3], got {tuple(pose.shape)}")
    if cmd.shape[:2] != pose.shape[:2]:
        raise ValueError(f"command {tuple(cmd.shape)} and pose {tuple(pose.shape)} need the same [B, T]")
    B, T = pose.shape[:2]
    pos = pose[..., :2]
    start = trajectory.get("start", pos[:, 0])
    idx, crossed = first_crossing(pos, start, goal)
    t_idx = torch.arange(T, device=pose.device).unsqueeze(0)
    keep = t_idx <= idx.unsqueeze(1)  # samples 0 .. N
    dist = torch.linalg.norm(pos - goal.unsqueeze(1), dim=-1)
    d1 = dist[:, 0]
    dN = dist.gather(1, idx.unsqueeze(1)).squeeze(1)
    step_keep = keep[:, 1:]  # differences t = 2 .. N (1-based)
    nt = idx.to(pose.dtype) * dt / d1
    ne = (cmd.abs().sum(-1) * keep).sum(1) / d1
    if "initial_bearing" in trajectory:
        delta1 = trajectory["initial_bearing"]
    else:
        to_goal = goal - pos[:, 0]
        delta1 = _wrap(torch.atan2(to_goal[:, 1], to_goal[:, 0]) - pose[:, 0, 2])
    dpsi = _wrap(pose[:, 1:, 2] - pose[:, :-1, 2]).abs()
    er = (dpsi * step_keep).sum(1) - delta1.abs()
    d_pd = dist if distance_key == "distance" else trajectory[distance_key]
    dd = (d_pd[:, 1:] - d_pd[:, :-1]).abs()
    d_pd_n = d_pd.gather(1, idx.unsqueeze(1)).squeeze(1)
    pd = (dd * step_keep).sum(1) + d_pd_n - d_pd[:, 0]
    sr = ((dN <= success_radius) & crossed).to(pose.dtype)
    return {
        "NT": nt, "NE": ne, "NE_20Hz": 2.0 * ne, "ER": er, "FD": dN, "PD": pd, "SR": sr,
        "crossed": crossed, "steps": idx + 1,
    }  # fmt: skip


def sim_to_real_gap(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor], metrics=METRICS) -> dict[str, float]:
    """G = (1/n) sum_i |Psi_a^i - Psi_b^i| per metric, over matched trials (same order)."""
    out = {}
    for m in metrics:
        x, y = torch.as_tensor(a[m], dtype=torch.float64), torch.as_tensor(b[m], dtype=torch.float64)
        if x.shape != y.shape:
            raise ValueError(f"{m}: unmatched trials, shapes {tuple(x.shape)} vs {tuple(y.shape)}")
        out[m] = float((x - y).abs().mean()) if x.numel() else math.nan
    return out
