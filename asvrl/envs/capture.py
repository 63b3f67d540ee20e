"""The point-goal capture task: goal geometry, observation and the seven reward terms.

Pure batched functions, shared by the stage-1 env (on its true state) and by
:class:`asvrl.transforms.CaptureObservation` (on the perturbed measurements), so the two can
never disagree on the formula. Reward terms follow the paper's table (`RewardWeights`).
"""

from __future__ import annotations

import torch

from asvrl import geometry
from asvrl.geometry.tensor import wrap_angle as wrap_angle_tensor
from asvrl.spec import RewardWeights

__all__ = [
    "goal_in_body",
    "capture_observation",
    "capture_observation_from",
    "distance_progress",
    "bearing_progress",
    "bearing_bonus",
    "energy",
    "speed_window",
    "time_penalty",
    "success_bonus",
    "REWARD_TERMS",
]


def goal_in_body(pose: torch.Tensor, goal: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Distance d [m] and bearing beta [rad] of a world-frame goal seen from ``pose``.

    Args:
        pose: ``[..., 3]`` world (x, y, psi).
        goal: ``[..., 2]`` world (x, y).

    Returns:
        ``(d, beta)``, each ``[...]``; beta = atan2(y_b, x_b) of the goal in the body frame.
    """
    return geometry.goal_in_body(pose, goal)


def capture_observation(
    pose: torch.Tensor, velocity: torch.Tensor, goal: torch.Tensor, prev_action: torch.Tensor
) -> torch.Tensor:
    """The 8-dim policy input ``[a_L, a_R, u, v, r, cos beta, sin beta, d]``, ``[..., 8]``."""
    d, beta = goal_in_body(pose, goal)
    return capture_observation_from(d, beta, velocity, prev_action)


def capture_observation_from(
    d: torch.Tensor, beta: torch.Tensor, velocity: torch.Tensor, prev_action: torch.Tensor
) -> torch.Tensor:
    """:func:`capture_observation` from an already computed goal distance and bearing ``[...]``."""
    # filling a preallocated tensor is ~5x cheaper than cat/stack at N = 4096
    out = torch.empty(*d.shape, 8, dtype=velocity.dtype, device=velocity.device)
    out[..., 0:2] = prev_action
    out[..., 2:5] = velocity
    torch.cos(beta, out=out[..., 5])
    torch.sin(beta, out=out[..., 6])
    out[..., 7] = d
    return out


# --- reward terms: each f(...) -> Tensor[...], unweighted; weights live in RewardWeights ---


def distance_progress(d_prev: torch.Tensor, d: torch.Tensor) -> torch.Tensor:
    """rho_1 = d(t-1) - d(t)."""
    return d_prev - d


def bearing_progress(cos_beta_prev: torch.Tensor, cos_beta: torch.Tensor) -> torch.Tensor:
    """rho_2 = cos beta(t) - cos beta(t-1)."""
    return cos_beta - cos_beta_prev


def bearing_bonus(beta: torch.Tensor, threshold: float) -> torch.Tensor:
    """rho_3 = max(0, 1 - (beta / delta_thr)^2)."""
    return (1.0 - (beta / threshold) ** 2).clamp_min(0.0)


def energy(action: torch.Tensor, dt: float, energy_max: float) -> torch.Tensor:
    """rho_4 = (a_L^2 + a_R^2) dt / E_max."""
    return (action * action).sum(-1).mul_(dt / energy_max)


def speed_window(u: torch.Tensor, v_min: float, v_max: float, kappa: float) -> torch.Tensor:
    """rho_5 = exp(kappa max(0, u - v_max, v_min - u)) - 1 (zero inside the window, < 0 outside)."""
    excess = torch.maximum((u - v_max).clamp_min(0.0), (v_min - u).clamp_min(0.0))
    return torch.expm1(kappa * excess)


def time_penalty(d: torch.Tensor) -> torch.Tensor:
    """rho_6 = 1 (shaped like ``d``)."""
    return torch.ones_like(d)


def success_bonus(d: torch.Tensor, threshold: float) -> torch.Tensor:
    """rho_7 = 1 when d < d_thr (the episode terminates there, so it is paid once)."""
    return (d < threshold).to(d.dtype)


#: Term names in the order of the paper's table, with the ``RewardWeights`` field of each weight.
REWARD_TERMS: tuple[str, ...] = (
    "distance_progress",
    "bearing_progress",
    "bearing_bonus",
    "energy",
    "speed_window",
    "time",
    "success",
)


def reward_bearing(beta: torch.Tensor, nu: torch.Tensor, reference: str, full_speed: float = 0.2) -> torch.Tensor:
    """The bearing the two bearing terms reward, ``[N]``.

    ``"heading"`` (the paper): beta, the goal's bearing from the bow. ``"course"``: the goal's
    bearing from the velocity over ground, beta - s atan2(v, u), blended in with the forward
    surge (s = clamp(u / full_speed, 0, 1)), so it is the paper's beta when the boat is slow or
    backing and, in still water, nearly the same at speed (sway is small); in a current it rewards
    crabbing toward the goal instead of pointing the bow at it.
    """
    if reference == "heading":
        return beta
    if reference != "course":
        raise ValueError(f"bearing reference must be 'heading' or 'course', got {reference!r}")
    # row-major nu (the integrator hands out column-major views): the layout atan2 saw when the
    # stored course-bearing results were made, which keeps them bit-for-bit reproducible
    nu = nu.contiguous()
    u, v = nu[..., 0], nu[..., 1]
    s = (u / full_speed).clamp(0.0, 1.0)
    b = beta - s * torch.atan2(v, u.clamp_min(1e-6))
    return wrap_angle_tensor(b)


def reward_terms(
    w: RewardWeights,
    action: torch.Tensor,
    u: torch.Tensor,
    d_prev: torch.Tensor,
    d: torch.Tensor,
    cos_beta_prev: torch.Tensor,
    beta: torch.Tensor,
    dt: float,
    success_distance: float,
) -> dict[str, torch.Tensor]:
    """All seven unweighted terms by name (see :data:`REWARD_TERMS`)."""
    return {
        "distance_progress": distance_progress(d_prev, d),
        "bearing_progress": bearing_progress(cos_beta_prev, torch.cos(beta)),
        "bearing_bonus": bearing_bonus(beta, w.bearing_threshold),
        "energy": energy(action, dt, w.energy_max),
        "speed_window": speed_window(u, w.speed_min, w.speed_max, w.speed_kappa),
        "time": time_penalty(d),
        "success": success_bonus(d, success_distance),
    }
