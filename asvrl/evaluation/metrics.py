"""The paper's six trial metrics, the first-approach truncation and the sim-to-real gap.

A batch of trials is a dict of tensors with a time axis (see :func:`episode_metrics`). The first
approach ends at the **interpolated crossing** of the line through the goal orthogonal to the
start-goal segment (``shared/reference/evaluation.md``): with j the first sample at or beyond the
line and s_t the signed distance of sample t past it, the crossing lies a fraction
lambda = s_{j-1} / (s_{j-1} - s_j) of the way from sample j-1 to sample j, at p* = p_{j-1} +
lambda (p_j - p_{j-1}), heading psi* = psi_{j-1} + lambda wrap(psi_j - psi_{j-1}), time
T = (j - 1 + lambda) dt. With d_1 the initial distance and d_N = |p* - goal|:

========  ============================================================================
NT        T / d_1 [s/m]
NE        sum over the commands sent at samples 0 .. j-1 (before the line) of
          (|u_L| + |u_R|), / d_1 [1/m]; ``NE_20Hz`` is the same sum over the authors' 20 Hz
          command stream (each command held for dt counted at dt / 0.05 s ticks: 2 x NE at the
          policy's 10 Hz, NE itself at 20 Hz), for the paper's table
ER        sum |wrap(psi_t - psi_{t-1})| up to the crossing (its last step by lambda) - |delta_1|
          [rad], delta_1 the initial bearing
FD        d_N [m]
PD        sum |d_t - d_{t-1}| + d_N - d_1 up to the crossing [m] (the paper's formula: zero for
          any monotone approach)
PD_path   the excess path length sum |p_t - p_{t-1}| - (d_1 - d_N) up to the crossing [m]: what
          the tables set beside the paper's PD (non-zero where its formula gives zero)
SR        1 if the trial crosses and d_N <= success_radius, else 0
========  ============================================================================

A trial that never crosses is a failure (SR 0) with its metrics computed over the whole record
(every command summed, d_N the last sample's distance); it is never dropped. Its ER is NaN: with
no approach there is no rotation of an approach to measure (the record's heading change minus
|delta_1| went negative for a boat that barely turned), so summaries average ER over the trials
that crossed (``crossed`` counts them) instead of mixing the two.
"""

from __future__ import annotations

import math

import torch

from asvrl.geometry.tensor import wrap_angle
from asvrl.spec.task import PAPER_COLUMNS  # the one mapping from the paper's columns to ours

__all__ = ["METRICS", "PAPER_COLUMNS", "first_crossing", "crossing", "episode_metrics", "sim_to_real_gap"]

#: the authors' command stream runs at 20 Hz (their MCU bridge), the period NE_20Hz counts in [s]
AUTHORS_COMMAND_PERIOD_S = 0.05

METRICS = ("NT", "NE", "ER", "FD", "PD", "SR")



def _signed(positions: torch.Tensor, start: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """s_t = (p_t - goal) . (goal - start): >= 0 at or beyond the line, ``[B, T]``."""
    return ((positions - goal.unsqueeze(1)) * (goal - start).unsqueeze(1)).sum(-1)


def first_crossing(positions: torch.Tensor, start: torch.Tensor, goal: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Index of the first sample at or beyond the line through the goal orthogonal to start-goal.

    Args:
        positions: ``[B, T, 2]`` trajectory. start, goal: ``[B, 2]``.

    Returns:
        ``(index [B], crossed [B])``: for trials that never cross, ``index = T - 1``.
    """
    beyond = _signed(positions, start, goal) >= 0
    crossed = beyond.any(1)
    idx = torch.where(crossed, beyond.float().argmax(1), torch.full_like(crossed, positions.shape[1] - 1, dtype=torch.long))
    return idx, crossed


def crossing(positions: torch.Tensor, start: torch.Tensor, goal: torch.Tensor):
    """The interpolated crossing: ``(j [B], lam [B], point [B, 2], crossed [B])``.

    ``j`` is :func:`first_crossing`'s sample, ``lam`` in [0, 1] the fraction of the way from
    sample ``j - 1`` to ``j`` at which the line is crossed, ``point`` the crossing position. A
    trial that never crosses, or is beyond the line at its first sample, has ``lam = 1`` (the
    crossing is sample ``j`` itself).
    """
    j, crossed = first_crossing(positions, start, goal)
    s = _signed(positions, start, goal)
    prev = (j - 1).clamp_min(0)
    s0 = s.gather(1, prev.unsqueeze(1)).squeeze(1)
    s1 = s.gather(1, j.unsqueeze(1)).squeeze(1)
    interp = crossed & (j > 0)
    lam = torch.where(interp, s0 / torch.where(interp, s0 - s1, torch.ones_like(s0)), torch.ones_like(s0))
    p0 = positions.gather(1, prev.view(-1, 1, 1).expand(-1, 1, 2)).squeeze(1)
    p1 = positions.gather(1, j.view(-1, 1, 1).expand(-1, 1, 2)).squeeze(1)
    return j, lam, p0 + lam.unsqueeze(1) * (p1 - p0), crossed


def _wrap(a: torch.Tensor) -> torch.Tensor:
    return wrap_angle(a)


def _up_to_crossing(x: torch.Tensor, j: torch.Tensor, lam: torch.Tensor) -> torch.Tensor:
    """sum_{t=1}^{j-1} x_t + lam x_j of per-step increments ``x`` [B, T-1] (x_t between samples t-1, t)."""
    t = torch.arange(1, x.shape[1] + 1, device=x.device).unsqueeze(0)
    w = (t < j.unsqueeze(1)).to(x.dtype) + (t == j.unsqueeze(1)).to(x.dtype) * lam.unsqueeze(1)
    return (x * w).sum(1)


def episode_metrics(
    trajectory: dict[str, torch.Tensor],
    success_radius: float = 0.15,
    distance_key: str = "distance",
) -> dict[str, torch.Tensor]:
    """The six metrics of each trial, truncated at the interpolated first crossing, ``{name: [B]}``.

    Args:
        trajectory: ``pose`` [B, T, 3] (true x, y, psi), ``goal`` [B, 2] (true goal),
            ``command`` [B, T, 2] (``command[t]`` the command sent after sample t, one per
            control step), ``dt`` (control period, float); optional ``start`` [B, 2] (default the
            first position), ``initial_bearing`` [B] (default from the first pose), and
            ``measured_distance`` [B, T] for the measured-distance PD variant
            (``distance_key="measured_distance"``).
        success_radius: SR threshold [m] (the paper's table: 0.15; the authors' scripts 0.30).
        distance_key: ``"distance"`` (true distance, default) or ``"measured_distance"`` for PD.

    Returns:
        ``NT, NE, NE_20Hz, ER, FD, PD, PD_path, SR`` and ``crossed``, ``steps`` (samples up to and
        including the first one at or beyond the line), ``[B]`` each. With a ``clearance`` [B, T]
        entry (the hull's distance to the nearest obstacle, obstacles only) also ``captured`` (1
        when the bottle entered the net opening before the crossing without a collision: the
        missions' capture, what a bottle beside a quay is judged by; the trial ends at the capture),
        ``collision`` (1 when the clearance reached 0 before the capture or the crossing; SR is then
        0) and ``min_clearance`` [m] over that window.
    """
    pose, goal, cmd, dt = trajectory["pose"], trajectory["goal"], trajectory["command"], float(trajectory["dt"])
    if pose.dim() != 3 or pose.shape[-1] != 3:
        raise ValueError(f"pose must be [B, T, 3], got {tuple(pose.shape)}")
    if cmd.shape[:2] != pose.shape[:2]:
        raise ValueError(f"command {tuple(cmd.shape)} and pose {tuple(pose.shape)} need the same [B, T]")
    B, T = pose.shape[:2]
    pos = pose[..., :2]
    start = trajectory.get("start", pos[:, 0])
    j, lam, p_star, crossed = crossing(pos, start, goal)
    lam = lam.to(pose.dtype)
    d1 = torch.linalg.norm(pos[:, 0] - goal, dim=-1)
    dN = torch.linalg.norm(p_star - goal, dim=-1)
    t_idx = torch.arange(T, device=pose.device).unsqueeze(0)
    # commands before the line: samples 0 .. j-1 of a crossing trial, every sample otherwise
    n_cmd = torch.where(crossed, j, torch.full_like(j, T))
    ne = (cmd.abs().sum(-1) * (t_idx < n_cmd.unsqueeze(1))).sum(1) / d1
    nt = ((j - 1).clamp_min(0).to(pose.dtype) + torch.where(j > 0, lam, torch.zeros_like(lam))) * dt / d1
    if "initial_bearing" in trajectory:
        delta1 = trajectory["initial_bearing"]
    else:
        to_goal = goal - pos[:, 0]
        delta1 = _wrap(torch.atan2(to_goal[:, 1], to_goal[:, 0]) - pose[:, 0, 2])
    er = _up_to_crossing(_wrap(pose[:, 1:, 2] - pose[:, :-1, 2]).abs(), j, lam) - delta1.abs()
    er = torch.where(crossed, er, torch.full_like(er, math.nan))  # no approach, no approach rotation
    if distance_key == "distance":
        d_pd = torch.linalg.norm(pos - goal.unsqueeze(1), dim=-1)
        d_pd_star = dN
    else:
        d_pd = trajectory[distance_key]
        prev = (j - 1).clamp_min(0).unsqueeze(1)
        a, b = d_pd.gather(1, prev).squeeze(1), d_pd.gather(1, j.unsqueeze(1)).squeeze(1)
        d_pd_star = a + lam * (b - a)
    # the last (partial) step's |d| change is taken to the crossing's distance, not scaled by lam
    dd = (d_pd[:, 1:] - d_pd[:, :-1]).abs()
    full = _up_to_crossing(dd, j, torch.zeros_like(lam))
    prev_d = d_pd.gather(1, (j - 1).clamp_min(0).unsqueeze(1)).squeeze(1)
    pd = full + torch.where(j > 0, (d_pd_star - prev_d).abs(), torch.zeros_like(prev_d)) + d_pd_star - d_pd[:, 0]
    step_len = torch.linalg.norm(pos[:, 1:] - pos[:, :-1], dim=-1)
    path = _up_to_crossing(step_len, j, lam)  # the last step is straight: lam of its length
    pd_path = path - (d1 - dN)
    sr = ((dN <= success_radius) & crossed).to(pose.dtype)
    out = {
        "NT": nt, "NE": ne, "NE_20Hz": ne * (dt / AUTHORS_COMMAND_PERIOD_S), "ER": er, "FD": dN, "PD": pd, "PD_path": pd_path, "SR": sr,
        "crossed": crossed, "steps": j + 1,
    }  # fmt: skip
    if "clearance" in trajectory:  # obstacles: the hull's clearance [B, T]; a collision fails the trial
        out.update(_obstacle_metrics(trajectory["clearance"].to(pose.dtype), pose, goal, j, crossed, sr))
    return out


def _obstacle_metrics(clear, pose, goal, j, crossed, sr) -> dict:
    """``captured``, ``collision``, ``min_clearance`` and the SR a collision zeroes (see
    :func:`episode_metrics`)."""
    from asvrl.spec.vessel import NET_OPENING

    T = pose.shape[1]
    pos = pose[..., :2]
    t_idx = torch.arange(T, device=pose.device).unsqueeze(0)
    # the mission's capture: the bottle inside the net opening; the trial ends there (the boat
    # goes on to its next target) or at the first crossing, whichever comes first
    rel = goal.unsqueeze(1) - pos
    c, s_ = torch.cos(pose[..., 2]), torch.sin(pose[..., 2])
    xb, yb = c * rel[..., 0] + s_ * rel[..., 1], -s_ * rel[..., 0] + c * rel[..., 1]
    in_net = (xb >= NET_OPENING["x_min"]) & (xb <= NET_OPENING["x_max"]) & (yb.abs() <= NET_OPENING["half_width"])
    last = torch.where(crossed, j, torch.full_like(j, T - 1))
    first_net = torch.where(in_net.any(1), in_net.to(torch.int8).argmax(1), torch.full_like(j, T))
    end = torch.minimum(last, first_net)
    upto = t_idx <= end.unsqueeze(1)
    lowest = torch.where(upto, clear, torch.full_like(clear, math.inf)).amin(1)
    hit = lowest <= 0
    netted = (first_net <= last) & ~hit
    return {"SR": torch.where(hit, torch.zeros_like(sr), sr), "collision": hit.to(pose.dtype), "min_clearance": lowest,
            "captured": netted.to(pose.dtype)}


def sim_to_real_gap(a: dict[str, torch.Tensor], b: dict[str, torch.Tensor], metrics=METRICS) -> dict[str, float]:
    """G = (1/n) sum_i |Psi_a^i - Psi_b^i| per metric, over matched trials (same order)."""
    out = {}
    for m in metrics:
        x, y = torch.as_tensor(a[m], dtype=torch.float64), torch.as_tensor(b[m], dtype=torch.float64)
        if x.shape != y.shape:
            raise ValueError(f"{m}: unmatched trials, shapes {tuple(x.shape)} vs {tuple(y.shape)}")
        out[m] = float((x - y).abs().mean()) if x.numel() else math.nan
    return out
