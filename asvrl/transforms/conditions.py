"""The 14 evaluation conditions of the paper and the training stacks, as transform recipes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import torch
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.transforms import Transform

from asvrl.envs import ASVEnv, TaskParams, VesselParams
from asvrl.transforms.actuation import ActuatorRateLimit, ThrusterLoE
from asvrl.transforms.observation import CaptureObservation
from asvrl.transforms.perception import PerceptionNoise
from asvrl.transforms.randomization import (
    DomainRandomization,
    DomainRandomizationConfig,
    DynamicsPerturbation,
)
from asvrl.transforms.sensing import LocalizationDelay

__all__ = ["Condition", "CONDITIONS", "register_condition", "make_env", "RATE_LIMITED", "NO_RATE_LIMIT"]

RATE_LIMITED = "rate_limited"
NO_RATE_LIMIT = "no_rate_limit"


@dataclass(frozen=True)
class Condition:
    """A named evaluation (or training) setting.

    Attributes:
        name: e.g. ``"07-ThrLoE50"``.
        kind: the paper's perturbation type (none, states, actions, transitions, combined, train).
        description: one line.
        policy: which trained policy it evaluates (``"rate_limited"`` or ``"no_rate_limit"``).
        transforms: builds the stack, nearest the env first, from a seed; ``CaptureObservation``
            is appended by :func:`make_env`.
        task: task parameters of the env (``None``: defaults).
        loe: (side, alpha) of a thruster loss of effectiveness, for the stage-2 twin.
        delay: localization delay [s], for the stage-2 twin.
        perception_px: image-plane noise radius [px], for the stage-2 twin.
        dynamics: vessel-parameter overrides, for the stage-2 twin.
    """

    name: str
    kind: str
    description: str
    policy: str
    transforms: Callable[[int], list[Transform]]
    task: TaskParams | None = None
    loe: tuple[str, float] | None = None
    delay: float = 0.0
    perception_px: float = 0.0
    dynamics: dict | None = None


CONDITIONS: dict[str, Condition] = {}


def register_condition(cond: Condition, overwrite: bool = False) -> Condition:
    """Adds a condition to :data:`CONDITIONS` (researchers' own conditions too)."""
    if cond.name in CONDITIONS and not overwrite:
        raise KeyError(f"condition {cond.name!r} already registered")
    CONDITIONS[cond.name] = cond
    return cond


_DYN = {
    "08": dict(mass=41.25, cog_y=-0.10, surge_quad_damping=25.89),
    "09": dict(mass=41.25, cog_y=-0.20, surge_quad_damping=34.52),
}


def _eval_stack(delay=0.0, loe=None, dyn=None, px=0.0):
    def build(seed: int) -> list[Transform]:
        ts: list[Transform] = []
        if dyn:
            ts.append(DynamicsPerturbation(**dyn))
        if px:
            ts.append(PerceptionNoise(radius_px=px, seed=seed + 11))
        if delay:
            ts.append(LocalizationDelay(delay))
        ts.append(ActuatorRateLimit())
        if loe:
            ts.append(ThrusterLoE(loe[1], side=loe[0]))
        return ts

    return build


def _cond(name, kind, desc, policy=RATE_LIMITED, delay=0.0, loe=None, dyn=None, px=0.0):
    register_condition(
        Condition(name, kind, desc, policy, _eval_stack(delay, loe, dyn, px), loe=loe, delay=delay,
                  perception_px=px, dynamics=dyn)  # fmt: skip
    )


_cond("01-Ideal", "none", "nominal")
_cond("02-LocDelay", "states", "fixed 100 ms delay of the localization fed to the policy", delay=0.1)
_cond("03-NoRateLim", "actions", "policy trained without the rate limiter, on the rate-limited boat",
      policy=NO_RATE_LIMIT)  # fmt: skip
_cond("04-LDandNRL", "states + actions", "02 + 03", policy=NO_RATE_LIMIT, delay=0.1)
_cond("05-ThrLoE10", "actions", "right thruster command x (1 - 0.10)", loe=("right", 0.10))
_cond("06-ThrLoE30", "actions", "right thruster command x (1 - 0.30) (the paper's table says 20)",
      loe=("right", 0.30))  # fmt: skip
_cond("07-ThrLoE50", "actions", "right thruster command x (1 - 0.50)", loe=("right", 0.50))
_cond("08-DynPert", "transitions", "mass 41.25 kg, cog_y -0.10 m, surge D_q 25.89", dyn=_DYN["08"])
_cond("09-DynPertStr", "transitions", "mass 41.25 kg, cog_y -0.20 m, surge D_q 34.52", dyn=_DYN["09"])
_cond("10-PNoise05px", "states", "image-plane goal noise, radius 5 px at 2 Hz", px=5.0)
_cond("11-PNoise25px", "states", "image-plane goal noise, radius 25 px at 2 Hz", px=25.0)
_cond("12-PNoise50px", "states", "image-plane goal noise, radius 50 px at 2 Hz", px=50.0)
_cond("13-CombPert", "combined", "05 + 08 + 10", loe=("right", 0.10), dyn=_DYN["08"], px=5.0)
_cond("14-CombPertStr", "combined", "06 + 09 + 12", loe=("right", 0.30), dyn=_DYN["09"], px=50.0)

#: The 14 paper conditions, in order.
PAPER_CONDITIONS: tuple[str, ...] = tuple(CONDITIONS)

_AUTHORS_TASK = TaskParams()
_AUTHORS_TASK = replace(_AUTHORS_TASK, rewards=replace(_AUTHORS_TASK.rewards, speed_min=-0.05))


def _train_stack(rate_limit: bool, cfg: DomainRandomizationConfig):
    def build(seed: int) -> list[Transform]:
        ts: list[Transform] = [DomainRandomization(cfg, seed=seed + 7)]
        if rate_limit:
            ts.append(ActuatorRateLimit())
        return ts

    return build


for _name, _rl, _cfg, _task, _desc in (
    ("train", True, DomainRandomizationConfig(), None, "paper DR, rate limiter"),
    ("train-norate", False, DomainRandomizationConfig(), None, "paper DR, no rate limiter"),
    ("train-authors", True, DomainRandomizationConfig.authors_code(), _AUTHORS_TASK,
     "authors' code DR (no obs/action noise, u0 in [0, 0.7], v_min -0.05), rate limiter"),
    ("train-authors-norate", False, DomainRandomizationConfig.authors_code(), _AUTHORS_TASK,
     "authors' code DR, no rate limiter"),
):  # fmt: skip
    register_condition(
        Condition(_name, "train", _desc, RATE_LIMITED if _rl else NO_RATE_LIMIT, _train_stack(_rl, _cfg), task=_task)
    )


def make_env(
    condition: str = "01-Ideal",
    num_envs: int = 1,
    device: str | torch.device = "cpu",
    seed: int | None = None,
    vessel: VesselParams | None = None,
    task: TaskParams | None = None,
) -> TransformedEnv:
    """The stage-1 env of a named condition: ``ASVEnv`` + the condition's transforms +
    :class:`CaptureObservation`.

    Args:
        condition: a key of :data:`CONDITIONS` (``"01-Ideal"`` ... ``"14-CombPertStr"``, ``"train"``,
            ``"train-norate"``, ``"train-authors"``, ``"train-authors-norate"``).
        num_envs, device, seed: as :class:`ASVEnv`; transforms draw from seeds derived from ``seed``.
        vessel, task: override the env's parameters (``task`` wins over the condition's).
    """
    if condition not in CONDITIONS:
        raise KeyError(f"unknown condition {condition!r}; known: {list(CONDITIONS)}")
    cond = CONDITIONS[condition]
    if seed is None:
        seed = int(torch.randint(0, 2**31 - 1, ()).item())
    base = ASVEnv(num_envs=num_envs, device=device, seed=seed, vessel=vessel, task=task or cond.task)
    return TransformedEnv(base, Compose(*cond.transforms(seed), CaptureObservation()))
