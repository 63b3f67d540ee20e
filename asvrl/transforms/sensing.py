"""State-side transforms: localization delay."""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase

from asvrl.transforms._common import StatefulTransform, Timed, reset_mask, rows

__all__ = ["LocalizationDelay"]


class LocalizationDelay(Timed, StatefulTransform):
    """The policy sees the ``pose`` and ``velocity`` of ``delay`` seconds earlier.

    An exact shift by k = delay / control_dt policy steps (100 ms at 10 Hz is one step). The
    history ``loc_delay_buffer`` [.., k, 6] is carried in the tensordict; at reset the rows being
    reset are filled with the reset state, never with another episode's data. A delay that is not a
    whole number of policy periods raises ``ValueError`` (no silent rounding).

    Args:
        delay: delay [s] (> 0).
        control_dt: policy period [s]; by default the period of the env it wraps, so the delay stays
            ``delay`` seconds whatever the task's decimation (a delay that is not a whole number of
            that env's periods raises when the env is built).
    """

    def __init__(self, delay: float = 0.1, control_dt: float | None = None):
        if not math.isfinite(delay) or delay <= 0:
            raise ValueError(f"delay must be positive and finite, got {delay}")
        super().__init__(in_keys=["pose", "velocity"], out_keys=["pose", "velocity"])
        self.delay, self._control_dt_arg = float(delay), control_dt
        if control_dt is not None:
            self._check_timing(control_dt)

    def _check_timing(self, dt: float) -> None:
        k = round(self.delay / dt)
        if k < 1 or abs(k * dt - self.delay) > 1e-9:
            raise ValueError(f"delay {self.delay} s must be a positive multiple of the policy period {dt} s")

    @property
    def steps(self) -> int:
        """The delay in policy steps."""
        return int(round(self.delay / self.control_dt))

    @property
    def state_shapes(self) -> dict[str, tuple[int, ...]]:
        return {"loc_delay_buffer": (self.steps, 6)}

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        now = torch.cat((next_tensordict.get("pose"), next_tensordict.get("velocity")), -1)
        buf = tensordict.get("loc_delay_buffer")
        seen = buf[..., 0, :]
        next_tensordict.set("loc_delay_buffer", torch.cat((buf[..., 1:, :], now.unsqueeze(-2)), -2))
        next_tensordict.set("pose", seen[..., :3].clone())
        next_tensordict.set("velocity", seen[..., 3:].clone())
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        now = torch.cat((tensordict_reset.get("pose"), tensordict_reset.get("velocity")), -1)
        k = tensordict_reset.get("loc_delay_buffer").shape[-2] if "loc_delay_buffer" in tensordict_reset.keys() else self.steps
        fill = now.unsqueeze(-2).expand(*now.shape[:-1], k, 6).clone()
        prev = tensordict.get("loc_delay_buffer", None) if tensordict is not None else None
        if prev is not None:
            mask = reset_mask(tensordict, now.shape[:-1], now.device)
            fill = torch.where(rows(mask, fill), fill, prev)
        tensordict_reset.set("loc_delay_buffer", fill)
        return tensordict_reset
