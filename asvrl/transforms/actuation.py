"""Action-side transforms: the MCU slew-rate limiter and thruster loss of effectiveness."""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase
from torchrl.envs.transforms import Transform

from asvrl.envs.dynamics import thrust_from_command
from asvrl.transforms._common import OwnGenerator, StatefulTransform, Timed, check_finite_tensor, reset_mask, rows

__all__ = ["ActuatorRateLimit", "ThrusterLoE", "command_from_thrust"]


def command_from_thrust(thrust: torch.Tensor, table: torch.Tensor) -> torch.Tensor:
    """A command whose table thrust (:func:`~asvrl.envs.dynamics.thrust_from_command`) is ``thrust``:
    the table inverted by linear interpolation (on a flat stretch, its first command); thrusts
    beyond the table's ends give its end commands. ``table``: shared ``[n]`` or per thruster ``[k, n]``."""
    if table.dim() == 2:
        return torch.stack([command_from_thrust(thrust[..., i], table[i]) for i in range(table.shape[0])], -1)
    n = table.shape[-1] - 1
    grid = torch.linspace(-1.0, 1.0, n + 1, dtype=thrust.dtype, device=thrust.device)
    t = thrust.clamp(float(table[0]), float(table[-1]))
    hi = torch.searchsorted(table.contiguous(), t.contiguous()).clamp(1, n)
    lo = hi - 1
    t0, t1 = table[lo], table[hi]
    frac = torch.where(t1 > t0, (t - t0) / torch.where(t1 > t0, t1 - t0, torch.ones_like(t1)), torch.ones_like(t))
    return grid[lo] + frac * (grid[hi] - grid[lo])


class ActuatorRateLimit(OwnGenerator, Timed, StatefulTransform):
    """Slew-rate limit of the thruster commands, as the Kingfisher MCU applies it.

    Each command moves toward the (saturated) policy command by at most ``rate * control_dt``
    per policy step: 1.0 per second is 0.1 per 0.1 s step, so -1 -> +1 takes 2 s.

    By default it limits per control step: a transform acts at the policy rate and the env holds
    the command over its substeps. The authors' training code ramped per 0.02 s substep (its
    time-averaged command lags ours by up to 0.04); ``substeps=True`` emulates that: the command
    ramps by ``rate * physics_dt`` at each of the env's substeps, and the base env receives the
    command whose table thrust is the period's mean thrust of that ramp (exact in the mean wrench,
    which is linear in each thruster's thrust; the thrust table is inverted on its rising part).
    The real MCU ticks at 20 Hz (Delta 0.05), which the stage-2 twin emulates exactly.

    State ``applied_action`` [.., 2] (the command the thrusters got last) is carried in the
    tensordict. At reset it starts from the reset's ``prev_action`` or, with ``initial_command``
    given (domain randomization, the authors' env), from a command drawn uniformly per thruster
    in that range: the MCU starts mid-slew while the observation's previous-action slot keeps the
    reset's value. The policy's ``action`` is never modified in place.

    A non-finite policy command raises ``ValueError`` (it would poison the slew state).

    Args:
        rate: slew rate [1/s] of the normalised command.
        control_dt: policy period [s]; by default the period of the env it wraps (a task with
            decimation 10 keeps 1.0 per second, 0.2 per step).
        initial_command: ``(low, high)`` of the random initial command of each thruster, or
            ``None`` (start from ``prev_action``).
        seed: seed of the initial-command draws.
        substeps: ramp per physics substep of the env (above) instead of per control step.
    """

    state_shapes = {"applied_action": (2,)}

    def __init__(self, rate: float = 1.0, control_dt: float | None = None,
                 initial_command: tuple[float, float] | None = None, seed: int | None = None,
                 substeps: bool = False):  # fmt: skip
        if not math.isfinite(rate) or rate <= 0:
            raise ValueError(f"rate must be positive and finite, got {rate}")
        if initial_command is not None:
            lo, hi = (float(x) for x in initial_command)
            if not (math.isfinite(lo) and math.isfinite(hi) and -1.0 <= lo <= hi <= 1.0):
                raise ValueError(f"initial_command must be a finite (low, high) within [-1, 1], got {initial_command}")
            initial_command = (lo, hi)
        if control_dt is not None and (not math.isfinite(control_dt) or control_dt <= 0):
            raise ValueError(f"control_dt must be positive, got {control_dt}")
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=["action"], out_keys_inv=["action"])
        self.rate, self._control_dt_arg = float(rate), control_dt
        self.initial_command, self._seed, self.substeps = initial_command, seed, bool(substeps)

    @property
    def max_delta(self) -> float:
        """Largest command change per policy step."""
        return self.rate * self.control_dt

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        if "action" not in tensordict.keys():
            return tensordict
        prev = tensordict.get("applied_action", None)
        if prev is None:
            raise KeyError("ActuatorRateLimit: no 'applied_action' state in the input; reset the env first")
        action = tensordict.get("action")
        check_finite_tensor("ActuatorRateLimit: action", action)
        target = action.clamp(-1.0, 1.0)
        if self.substeps:
            sent, applied = self._substep_ramp(prev, target)
        else:
            step = self.max_delta
            applied = prev + (target - prev).clamp(-step, step)
            sent = applied
        tensordict.set("action", sent)
        tensordict.set("applied_action", applied)
        return tensordict

    def _substep_ramp(self, prev: torch.Tensor, target: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(the command of the period's mean ramp thrust, the command after the last substep)."""
        base = self.parent.base_env
        task = base.task
        table = torch.tensor(base.vessel.thrusters.table_array(), dtype=prev.dtype, device=prev.device)
        k = self.rate * task.physics_dt
        total, p = torch.zeros_like(prev), prev
        for _ in range(task.decimation):
            p = p + (target - p).clamp(-k, k)
            total = total + thrust_from_command(p, table)
        return command_from_thrust(total / task.decimation, table), p

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        next_tensordict.set("applied_action", tensordict.get("applied_action"))
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        init = tensordict_reset.get("prev_action")
        if self.initial_command is not None:
            lo, hi = self.initial_command
            u = torch.rand(init.shape, generator=self._g(init.device), device=init.device, dtype=init.dtype)
            init = lo + (hi - lo) * u
        prev = tensordict.get("applied_action", None) if tensordict is not None else None
        if prev is not None:
            mask = reset_mask(tensordict, init.shape[:-1], init.device)
            init = torch.where(rows(mask, init), init, prev)
        tensordict_reset.set("applied_action", init.clone())
        return tensordict_reset


class ThrusterLoE(Transform):
    """Loss of effectiveness of one thruster, applied to its command: u <- (1 - alpha) u.

    Conditions 05-07 use the right thruster with alpha = 0.1, 0.3, 0.5. Place it above
    :class:`ActuatorRateLimit` in a stack (later in the list) to scale the command the MCU
    receives, as a software fault injection on the boat does.

    Args:
        alpha: fraction of effectiveness lost, in [0, 1].
        side: ``"left"`` or ``"right"``.
    """

    def __init__(self, alpha: float, side: str = "right"):
        if not 0.0 <= alpha <= 1.0:
            raise ValueError(f"alpha must be in [0, 1], got {alpha}")
        if side not in ("left", "right"):
            raise ValueError(f"side must be 'left' or 'right', got {side!r}")
        super().__init__(in_keys=[], out_keys=[], in_keys_inv=["action"], out_keys_inv=["action"])
        self.alpha, self.side = float(alpha), side
        scale = [1.0, 1.0 - self.alpha] if side == "right" else [1.0 - self.alpha, 1.0]
        self.register_buffer("scale", torch.tensor(scale))

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        if "action" in tensordict.keys():
            a = tensordict.get("action")
            tensordict.set("action", a * self.scale.to(a.device))
        return tensordict

    def _reset_env_preprocess(self, tensordict):
        return tensordict

    def forward(self, tensordict):
        return tensordict
