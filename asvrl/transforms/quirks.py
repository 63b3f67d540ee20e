"""The authors' training code as it ran: opt-in reproduction switches (:class:`AuthorsCodeQuirks`).

Three small transforms, each one switch of :class:`~asvrl.spec.AuthorsCodeQuirks`, placed by
:func:`~asvrl.transforms.condition_transforms` where the authors' code applied the effect:

* :class:`ActionRescale` acts first on the policy's command (above the rate limiter);
* :class:`LegacyThrustLookup` acts last, on the command the thrusters get (nearest the env);
* :class:`CogRandomWalk` adds the accumulated CoG offset at reset.

None of them is part of any default or evaluation condition (the no-rate-limit study uses them to screen whether the
authors' training, defects included, explains their aggressive no-rate-limit policy).
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.envs.transforms import Transform

from asvrl.spec.disturbances import AuthorsCodeQuirks
from asvrl.transforms._common import OwnGenerator, reset_mask, rows
from asvrl.transforms.randomization import _device, _reset_input, contribute

__all__ = ["ActionRescale", "LegacyThrustLookup", "CogRandomWalk", "quirk_transforms"]


class _PerEnv(OwnGenerator, Transform):
    """Per-env state kept in the transform, redrawn for the rows a reset covers."""

    def __init__(self, seed: int | None):
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=["action"], out_keys_inv=["action"])
        self._seed = seed
        self._state: torch.Tensor | None = None

    def _rows(self, td: TensorDictBase, width: int, draws: int) -> tuple[torch.Tensor, torch.Tensor]:
        """(the reset mask, ``draws`` uniforms per env); the state ``[*batch, width]`` made on first use."""
        shape, dev = td.batch_size, _device(self, td)
        if self._state is None or self._state.shape[:-1] != shape:
            self._state = self._initial(shape, width, dev)
        return reset_mask(td, shape, dev), torch.rand((*shape, draws), generator=self._g(dev), device=dev)

    def forward(self, tensordict):
        return tensordict


class ActionRescale(_PerEnv):
    """The authors' per-episode action rescaler: at each reset a lower bound ``m ~ U[low, high]``
    and per thruster ``s ~ U[m, 1]``; for the episode the command is ``clamp(s * a, -1, 1)``.
    The policy's ``action`` is never modified in place."""

    def __init__(self, bounds: tuple[float, float], seed: int | None = None):
        lo, hi = (float(x) for x in bounds)
        if not 0.0 <= lo <= hi <= 1.0:
            raise ValueError(f"ActionRescale bounds must satisfy 0 <= low <= high <= 1, got {bounds}")
        super().__init__(seed)
        self.bounds = (lo, hi)

    @staticmethod
    def _initial(shape, width, dev):
        return torch.ones((*shape, width), device=dev)

    def _reset_env_preprocess(self, tensordict):
        td = _reset_input(self, tensordict)
        mask, u = self._rows(td, 2, 3)
        lo, hi = self.bounds
        m = lo + (hi - lo) * u[..., :1]
        scale = m + (1.0 - m) * u[..., 1:]
        self._state = torch.where(rows(mask, scale), scale, self._state)
        return td

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        if "action" in tensordict.keys():
            if self._state is None:
                raise RuntimeError("ActionRescale: reset the env before stepping it")
            a = tensordict.get("action")
            tensordict.set("action", (a * self._state.to(a.device)).clamp(-1.0, 1.0))
        return tensordict


class CogRandomWalk(_PerEnv):
    """The authors' CoG defect: at each reset an offset ``U[low, high]`` [m] is added to the env's
    *current* lateral CoG offset, so over training each env's offset is a random walk."""

    def __init__(self, step: tuple[float, float], seed: int | None = None):
        super().__init__(seed)
        self.step = (float(step[0]), float(step[1]))
        if not self.step[0] <= self.step[1]:
            raise ValueError(f"CogRandomWalk step must be (low, high) with low <= high, got {step}")

    @staticmethod
    def _initial(shape, width, dev):
        return torch.zeros((*shape, width), device=dev)

    def _reset_env_preprocess(self, tensordict):
        td = _reset_input(self, tensordict)
        mask, u = self._rows(td, 1, 1)
        lo, hi = self.step
        walked = self._state + lo + (hi - lo) * u
        self._state = torch.where(rows(mask, walked), walked, self._state)
        contribute(td, "param_offset", "cog", torch.cat((torch.zeros_like(self._state), self._state), -1))
        return td

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        return tensordict


class LegacyThrustLookup(Transform):
    """The older thrust lookup of the authors' code: a command within ``width`` of -1 read the
    table's *last* entry (full forward thrust). Emulated on the command the thrusters get: those
    commands become +1 (the table's last entry is the thrust at +1)."""

    def __init__(self, width: float = AuthorsCodeQuirks.LEGACY_LOOKUP_WIDTH):
        if not 0.0 < width < 1.0:
            raise ValueError(f"width must be in (0, 1), got {width}")
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=["action"], out_keys_inv=["action"])
        self.width = float(width)

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        if "action" in tensordict.keys():
            a = tensordict.get("action")
            tensordict.set("action", torch.where(a <= -1.0 + self.width, torch.ones_like(a), a))
        return tensordict

    def _reset_env_preprocess(self, tensordict):
        return tensordict

    def forward(self, tensordict):
        return tensordict


def quirk_transforms(q: AuthorsCodeQuirks, seed: int) -> tuple[list[Transform], list[Transform]]:
    """(transforms nearest the env, transforms on the policy's side) of the switches that are on.
    Seeds: the CoG walk ``seed + 23``, the rescaler ``seed + 29``."""
    near: list[Transform] = []
    far: list[Transform] = []
    if q.legacy_thrust_lookup:
        near.append(LegacyThrustLookup())
    if q.cog_random_walk is not None:
        near.append(CogRandomWalk(q.cog_random_walk, seed=seed + 23))
    if q.action_rescale is not None:
        far.append(ActionRescale(q.action_rescale, seed=seed + 29))
    return near, far
