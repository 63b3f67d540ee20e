"""Environment-side transforms: water current and wind, each a mean per episode plus a slow
Ornstein-Uhlenbeck deviation, carried in the tensordict and read by :class:`~asvrl.envs.ASVEnv`.

The base env takes the world-frame water velocity ``current``, air velocity ``wind`` and goal
velocity ``goal_velocity`` ([N, 2] each) from the tensordict it steps on (see its docstring); these
transforms keep them as per-env state, like torchrl's ``StepCounter`` keeps its count: declared in
the observation and state specs, so rollouts, collectors and partial resets carry them. The
policy's observation is untouched: the boat only feels the flow through its dynamics, and its
measurements stay over ground.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase

from asvrl.transforms._common import OwnGenerator, StatefulTransform, Timed, reset_mask, rows

__all__ = ["WaterCurrent", "Wind"]


def _range(name: str, lo_hi, low: float = -math.inf) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in lo_hi)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a (low, high) pair, got {lo_hi!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError(f"{name} must be finite, got {lo_hi!r}")
    if lo > hi or lo < low:
        raise ValueError(f"{name} must satisfy {low} <= low <= high, got {lo_hi!r}")
    return lo, hi


class _FlowProcess(OwnGenerator, Timed, StatefulTransform):
    """A world-frame velocity per env: at reset a mean of speed U[speed] toward direction
    U[direction] (and the deviation drawn from its stationary law), then every policy step the
    exact OU update x <- m + a (x - m) + std sqrt(1 - a^2) xi, a = exp(-dt / tau)."""

    key: str = ""

    def __init__(self, speed, direction, std: float, tau: float, seed: int | None):
        self.speed = _range(f"{type(self).__name__}.speed", speed, low=0.0)
        self.direction = _range(f"{type(self).__name__}.direction", direction)
        if not (math.isfinite(std) and std >= 0):
            raise ValueError(f"{type(self).__name__}.std must be finite and >= 0, got {std}")
        if not (math.isfinite(tau) and tau > 0):
            raise ValueError(f"{type(self).__name__}.tau must be positive and finite, got {tau}")
        self.std, self.tau = float(std), float(tau)
        super().__init__(in_keys=[], out_keys=list(self.state_shapes))
        self._seed = seed

    @property
    def state_shapes(self) -> dict[str, tuple[int, ...]]:
        return {self.key: (2,), f"{self.key}_mean": (2,)}

    def transform_observation_spec(self, observation_spec):
        if self.key in observation_spec.keys():
            raise ValueError(f"two transforms write {self.key!r}; use one {type(self).__name__} per env")
        return super().transform_observation_spec(observation_spec)

    def _draw_mean(self, shape, device) -> torch.Tensor:
        u = torch.rand((*shape, 2), generator=self._g(device), device=device)
        (s0, s1), (d0, d1) = self.speed, self.direction
        speed, direction = s0 + (s1 - s0) * u[..., 0], d0 + (d1 - d0) * u[..., 1]
        return torch.stack((speed * torch.cos(direction), speed * torch.sin(direction)), -1)

    def _noise(self, like: torch.Tensor) -> torch.Tensor:
        return torch.randn(like.shape, generator=self._g(like.device), device=like.device)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        shape, dev = tensordict_reset.batch_size, tensordict_reset.device or self.parent.device
        mean = self._draw_mean(shape, dev)
        now = mean + self.std * self._noise(mean) if self.std > 0 else mean.clone()
        fresh = {self.key: now, f"{self.key}_mean": mean, **self._reset_extra(shape, dev)}
        prev_td = tensordict if tensordict is not None and self.key in tensordict.keys() else None
        mask = reset_mask(tensordict, shape, dev)
        for k, val in fresh.items():
            if prev_td is not None and k in prev_td.keys():
                val = torch.where(rows(mask, val), val, prev_td.get(k))
            tensordict_reset.set(k, val)
        self._finish(tensordict_reset)
        return tensordict_reset

    def _reset_extra(self, shape, dev) -> dict[str, torch.Tensor]:
        return {}

    def _finish(self, td: TensorDictBase) -> None:
        """Derived entries of the new state (``goal_velocity``)."""

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        x, mean = tensordict.get(self.key), tensordict.get(f"{self.key}_mean")
        if self.std > 0:
            a = math.exp(-self.control_dt / self.tau)
            x = mean + a * (x - mean) + (self.std * math.sqrt(1.0 - a * a)) * self._noise(x)
        for k in self.state_shapes:
            if k != self.key:
                next_tensordict.set(k, tensordict.get(k))
        next_tensordict.set(self.key, x)
        self._finish(next_tensordict)
        return next_tensordict


class WaterCurrent(_FlowProcess):
    """A world-frame water current per env, and optionally goals that drift with it.

    At every reset (of the envs being reset) a mean current of speed U[``speed``] [m/s] flowing
    toward direction U[``direction``] [rad, world frame, counter-clockwise from +x] is drawn; the
    current then follows an OU process around it (stationary std ``std`` [m/s] per component,
    correlation time ``tau`` [s]; ``std=0``: steady). A fraction ``goal_drift`` of the episodes
    (drawn per env at reset) has its goal carried by the current, as a floating bottle is.

    State entries: ``current`` (the velocity the next step runs in), ``current_mean``,
    ``goal_drift`` [N, 1] (1 or 0) and ``goal_velocity`` (= current where the goal drifts, else 0).

    Examples:
        >>> from torchrl.envs import TransformedEnv
        >>> from asvrl.envs import ASVEnv
        >>> env = TransformedEnv(ASVEnv(4, seed=0), WaterCurrent(speed=(0.2, 0.2), direction=(1.57, 1.57)))
        >>> td = env.rollout(5)
    """

    key = "current"

    def __init__(self, speed=(0.0, 0.3), direction=(-math.pi, math.pi), std: float = 0.0, tau: float = 60.0,
                 goal_drift: float = 0.0, seed: int | None = None):  # fmt: skip
        if not (math.isfinite(goal_drift) and 0.0 <= goal_drift <= 1.0):
            raise ValueError(f"goal_drift is a probability in [0, 1], got {goal_drift}")
        self.goal_drift = float(goal_drift)
        super().__init__(speed, direction, std, tau, seed)

    @property
    def state_shapes(self) -> dict[str, tuple[int, ...]]:
        out = {"current": (2,), "current_mean": (2,)}
        if self.goal_drift > 0:
            out.update(goal_drift=(1,), goal_velocity=(2,))
        return out

    def _reset_extra(self, shape, dev) -> dict[str, torch.Tensor]:
        if self.goal_drift <= 0:
            return {}
        drift = (torch.rand((*shape, 1), generator=self._g(dev), device=dev) < self.goal_drift).float()
        return {"goal_drift": drift}

    def _finish(self, td: TensorDictBase) -> None:
        if self.goal_drift > 0:
            td.set("goal_velocity", td.get("current") * td.get("goal_drift"))


class Wind(_FlowProcess):
    """A world-frame wind per env: mean speed U[``speed``] [m/s] blowing toward direction
    U[``direction``] [rad] drawn at reset, plus OU gusts (``std`` [m/s] per component, ``tau`` [s]).
    The base env turns it into loads with ``vessel.windage`` (:class:`~asvrl.envs.WindageParams`).

    State entries: ``wind`` (the velocity of the next step) and ``wind_mean``.
    """

    key = "wind"

    def __init__(self, speed=(0.0, 5.0), direction=(-math.pi, math.pi), std: float = 0.0, tau: float = 10.0,
                 seed: int | None = None):  # fmt: skip
        super().__init__(speed, direction, std, tau, seed)
