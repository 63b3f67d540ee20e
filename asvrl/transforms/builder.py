"""Stage-1 builder of the conditions of :mod:`asvrl.spec.conditions`: the transform stack of ``ASVEnv``.

The condition data (the paper's 14, the training stacks, your own) live in :mod:`asvrl.spec.conditions`
and are re-exported here; this module only turns one into transforms.
"""

from __future__ import annotations

import math

import torch
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.transforms import Transform

from asvrl.envs import ASVEnv, TaskParams, VesselParams
from asvrl.envs.autoreset import NativeAutoReset
from asvrl.spec.conditions import (
    CONDITIONS,
    NO_RATE_LIMIT,
    PAPER_CONDITIONS,
    RATE_LIMITED,
    Condition,
    get_condition,
    load_conditions,
    register_condition,
)
from asvrl.transforms.actuation import ActuatorRateLimit, ThrusterLoE
from asvrl.transforms.flow import WaterCurrent, Wind
from asvrl.transforms.observation import CaptureObservation
from asvrl.transforms.obstacles import range_transforms
from asvrl.transforms.perception import PerceptionNoise
from asvrl.transforms.quirks import quirk_transforms
from asvrl.transforms.randomization import DomainRandomization, DynamicsPerturbation
from asvrl.transforms.sensing import LocalizationDelay

__all__ = [
    "Condition",
    "CONDITIONS",
    "PAPER_CONDITIONS",
    "RATE_LIMITED",
    "NO_RATE_LIMIT",
    "register_condition",
    "load_conditions",
    "condition_transforms",
    "make_env",
    "AutoResetTransformedEnv",
]


class AutoResetTransformedEnv(NativeAutoReset, TransformedEnv):
    """A ``TransformedEnv`` with the native auto-reset of :class:`~asvrl.envs.autoreset.NativeAutoReset`:
    ``step_and_maybe_reset`` calls the stack's own step and (masked) reset directly instead of
    torchrl's generic chain. Otherwise a plain ``TransformedEnv`` (``append_transform``,
    ``check_env_specs``, rollouts and collectors work as usual)."""


def condition_transforms(condition: str | Condition, seed: int) -> list[Transform]:
    """The transforms of a condition, nearest the env first (without :class:`CaptureObservation`).

    Order: dynamics overrides, perception noise (on the true pose), domain randomization (its pose
    noise and, on the inverse path, its action noise after the limiter), localization delay, the
    MCU rate limiter, loss of effectiveness (the command the MCU receives), the range beams and their
    disturbances (a condition with ``ranges``; :func:`make_env` appends their observation); the water current and
    wind first of all (they only hold the flow the base env reads). Seeds: domain randomization
    ``seed + 7``, perception ``seed + 11``, current ``seed + 13``, wind ``seed + 17``, the rate
    limiter's per-thruster initial command (under domain randomization) ``seed + 19``. A condition's
    :class:`~asvrl.spec.AuthorsCodeQuirks` (reproduction only) put the older thrust lookup and the CoG
    walk nearest the env and the action rescaler last (on the policy's command).
    """
    c = get_condition(condition)
    near, far = quirk_transforms(c.quirks, seed) if c.quirks is not None else ([], [])
    ts: list[Transform] = list(near)
    f = c.flow
    if f is not None and (f.has_current or f.goal_drift > 0):
        ts.append(WaterCurrent(f.current_speed, tuple(math.radians(a) for a in f.current_direction_deg),
                               std=f.current_std, tau=f.current_tau, goal_drift=f.goal_drift, seed=seed + 13))  # fmt: skip
    if f is not None and f.has_wind:
        ts.append(Wind(f.wind_speed, tuple(math.radians(a) for a in f.wind_direction_deg), std=f.wind_std,
                       tau=f.wind_tau, seed=seed + 17))  # fmt: skip
    if c.dynamics:
        ts.append(DynamicsPerturbation(**c.dynamics))
    if c.perception is not None:
        p = c.perception
        ts.append(PerceptionNoise(radius_px=p.radius_px, frame_rate=p.frame_rate, noise=p.noise,
                                  pitch_bias_deg=p.pitch_bias_deg, miss_model=p.miss_model, seed=seed + 11))  # fmt: skip
    if c.randomization is not None:
        ts.append(DomainRandomization(c.randomization, seed=seed + 7))
    if c.delay_s:
        ts.append(LocalizationDelay(c.delay_s))
    if c.rate_limit is not None:
        r = c.randomization
        init = dict(initial_command=r.initial_command, seed=seed + 19) if r is not None and \
            r.initial_command_mode == "per_thruster" else {}  # fmt: skip
        ts.append(ActuatorRateLimit(c.rate_limit, substeps=c.rate_limit_substeps, **init))
    if c.loe is not None and c.loe.alpha > 0:
        ts.append(ThrusterLoE(c.loe.alpha, side=c.loe.side))
    if c.ranges is not None:
        ts.extend(range_transforms(c.ranges, seed)[0])
    return ts + far


def make_env(
    condition: str | Condition = "01-Ideal",
    num_envs: int = 1,
    device: str | torch.device = "cpu",
    seed: int | None = None,
    vessel: VesselParams | None = None,
    task: TaskParams | None = None,
    compile_step: bool = False,
    obstacle_slots: tuple[int, int] | None = None,
) -> TransformedEnv:
    """The stage-1 env of a condition: ``ASVEnv`` + the condition's transforms +
    :class:`CaptureObservation`.

    Args:
        condition: a :class:`Condition` or a key of :data:`CONDITIONS` (``"01-Ideal"`` ...
            ``"14-CombPertStr"``, ``"train"``, ``"train-norate"``, ``"train-authors"``,
            ``"train-authors-norate"``, and any you registered).
        num_envs, device, seed: as :class:`ASVEnv`; transforms draw from seeds derived from ``seed``.
        vessel, task: override the env's parameters (``task`` wins over the condition's).
        compile_step: compile the base env's step arithmetic (``ASVEnv(compile_step=True)``).
        obstacle_slots: (discs, segments) the base env holds (default: what ``task.obstacles``
            draws; a condition with range beams and no sampler: one of each, open water until a
            layout is given at reset; an evaluation on fixed layouts gives room for them).

    The returned :class:`AutoResetTransformedEnv` resets done rows inside ``step_and_maybe_reset``
    (the native auto-reset; same result as torchrl's chain, less overhead).
    """
    cond = get_condition(condition)
    if seed is None:
        seed = int(torch.randint(0, 2**31 - 1, ()).item())
    task = task or cond.task
    if cond.ranges is not None and obstacle_slots is None and (task is None or task.obstacles is None):
        obstacle_slots = (1, 1)  # a sensor and nothing drawn: open water (every beam at its maximum) until a layout is given
    base = ASVEnv(num_envs=num_envs, device=device, seed=seed, vessel=vessel, task=task,
                  compile_step=compile_step, obstacle_slots=obstacle_slots)
    after = range_transforms(cond.ranges, seed)[1] if cond.ranges is not None else []
    env = AutoResetTransformedEnv(base, Compose(*condition_transforms(cond, seed), CaptureObservation(), *after))
    for t in env.transform:  # resolve every transform's timing against this env now, not mid-rollout
        if hasattr(t, "_check_timing"):
            _ = t.control_dt
    return env
