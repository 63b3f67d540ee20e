"""The point-goal capture task: goal geometry, observation and the seven reward terms.

Pure batched functions, shared by the stage-1 env (on its true state) and by
:class:`asvrl.transforms.CaptureObservation` (on the perturbed measurements), so the two can
never disagree on the formula. Reward terms follow the paper's table (`RewardWeights`).
"""

from __future__ import annotations

from typing import NamedTuple

import torch

from asvrl import geometry
from asvrl.envs import dynamics as fd
from asvrl.geometry.tensor import wrap_angle as wrap_angle_tensor
from asvrl.spec import RewardWeights, TaskParams
from asvrl.spec.vessel import NET_OPENING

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
    "CaptureState",
    "CapturePhysics",
    "capture_step",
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


class CaptureState(NamedTuple):
    """The per-env state :func:`capture_step` advances, each ``[N, ...]``: ``eta`` (x, y, psi) and
    ``nu`` (u, v, r) true, the ``goal`` and episode ``start`` (x, y), the previous step's goal
    distance ``d_prev`` and ``cos_beta_prev``, and the policy ``steps`` taken."""

    eta: torch.Tensor
    nu: torch.Tensor
    goal: torch.Tensor
    start: torch.Tensor
    d_prev: torch.Tensor
    cos_beta_prev: torch.Tensor
    steps: torch.Tensor


class CapturePhysics(NamedTuple):
    """The per-env physics of :func:`capture_step`: the planar model's coefficients, per-thruster
    ``thrust_gain`` [N, 2], the ``external_wrench`` [N, 3], the bollard-pull ``table``, the thrusters'
    body positions ``thruster_xy`` and the ``windage`` coefficients."""

    coef: fd.PlanarCoefficients
    thrust_gain: torch.Tensor
    external_wrench: torch.Tensor
    table: torch.Tensor
    thruster_xy: torch.Tensor
    windage: fd.WindageCoefficients


def capture_step(action: torch.Tensor, state: CaptureState, physics: CapturePhysics, task: TaskParams, *,
                 current: torch.Tensor | None = None, wind: torch.Tensor | None = None,
                 goal_velocity: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
    """One policy step of the capture task as a pure function of ``[N, ...]`` tensors.

    Saturation, thrust table, wrench, ``task.decimation`` substeps of :func:`~asvrl.envs.dynamics.integrate`,
    the goal drift, the seven reward terms and their weighted sum, success / first-approach
    termination and the time limit. Returns the new ``eta``, ``nu``, ``goal``, the saturated
    ``action``, ``steps``, ``d``, ``beta_bow`` (the goal's bearing from the bow), ``cos_beta`` (of
    the rewarded bearing), each term by name, ``reward``, ``terminated`` and ``truncated`` (``[N]``).
    This is what ``ASVEnv(compile_step=True)`` hands to ``torch.compile`` as one graph.
    """
    eta, nu, goal, start, d_prev, cos_beta_prev, steps = state
    ph = physics
    action = action.clamp(-1.0, 1.0)
    thrust = fd.thrust_from_command(action, ph.table) * ph.thrust_gain
    tau = fd.thruster_wrench(thrust, ph.thruster_xy) + ph.external_wrench
    eta, nu = fd.integrate(eta, nu, tau, ph.coef, task.physics_dt, task.decimation,
                           current=current, wind=wind, windage=ph.windage)  # fmt: skip
    if goal_velocity is not None:
        goal = torch.add(goal, goal_velocity, alpha=task.control_dt)
    steps = steps + 1
    d, beta_bow = goal_in_body(eta, goal)
    w: RewardWeights = task.rewards
    beta = reward_bearing(beta_bow, nu, w.bearing_reference)
    terms = reward_terms(w, action, nu[:, 0], d_prev, d, cos_beta_prev, beta, task.control_dt, task.success_distance)
    if task.capture == "net":  # the bottle between the hulls, inside the net opening (body frame)
        xb, yb = d * torch.cos(beta_bow), d * torch.sin(beta_bow)
        inside = (xb >= NET_OPENING["x_min"]) & (xb <= NET_OPENING["x_max"]) & (yb.abs() <= NET_OPENING["half_width"])
        terms["success"] = inside.to(d.dtype)
    reward = sum(getattr(w, name) * t for name, t in terms.items())
    terminated = terms["success"] > 0 if task.capture == "net" else d < task.success_distance
    if task.first_approach:  # past the line through the goal orthogonal to start -> goal
        crossed = ((eta[:, :2] - goal) * (goal - start)).sum(-1) >= 0
        terminated = terminated | crossed
    truncated = (steps >= task.max_steps) & ~terminated
    return {"eta": eta, "nu": nu, "goal": goal, "action": action, "steps": steps, "d": d, "beta_bow": beta_bow,
            "cos_beta": torch.cos(beta), **terms, "reward": reward, "terminated": terminated,
            "truncated": truncated}  # fmt: skip
