"""State-side transforms: localization delay."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from asvrl.transforms._common import StatefulTransform, reset_mask, rows

__all__ = ["LocalizationDelay"]


class LocalizationDelay(StatefulTransform):
    """The policy sees the ``pose`` and ``velocity`` of ``delay`` seconds earlier.

    An exact shift by k = delay / control_dt policy steps (100 ms at 10 Hz is one step). The
    history ``loc_delay_buffer`` [.., k, 6] is carried in the tensordict; at reset the rows being
    reset are filled with the reset state, never with another episode's data. A delay that is not a
    whole number of policy periods raises ``ValueError`` (no silent rounding).

    Args:
        delay: delay [s] (> 0).
        control_dt: policy period [s].
    """

    def __init__(self, delay: float = 0.1, control_dt: float = 0.1):
        k = round(delay / control_dt)
        if delay <= 0 or k < 1 or abs(k * control_dt - delay) > 1e-9:
            raise ValueError(
                f"delay {delay} s must be a positive multiple of the policy period {control_dt} s"
            )
        super().__init__(in_keys=["pose", "velocity"], out_keys=["pose", "velocity"])
        self.delay, self.control_dt, self.steps = float(delay), float(control_dt), int(k)
        self.state_shapes = {"loc_delay_buffer": (self.steps, 6)}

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
        fill = now.unsqueeze(-2).expand(*now.shape[:-1], self.steps, 6).clone()
        prev = tensordict.get("loc_delay_buffer", None) if tensordict is not None else None
        if prev is not None:
            mask = reset_mask(tensordict, now.shape[:-1], now.device)
            fill = torch.where(rows(mask, fill), fill, prev)
        tensordict_reset.set("loc_delay_buffer", fill)
        return tensordict_reset
