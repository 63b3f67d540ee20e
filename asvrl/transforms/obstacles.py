"""Obstacle sensing: a fan of range beams appended to the observation, with its own disturbances.

Stack them as the other sensing transforms, :class:`BeamObservation` after
:class:`~asvrl.transforms.CaptureObservation` (which rebuilds the first 8 entries)::

    env = TransformedEnv(ASVEnv(num_envs=64, task=TaskParams(obstacles=LayoutSampler())), Compose(
        RangeBeams(32), RangeNoise(std=0.05, dropout=0.02), RangeLatency(0.1),
        CaptureObservation(), BeamObservation()))

:class:`RangeBeams` writes ``ranges`` [N, B] from the base env's true pose and obstacles
(:meth:`asvrl.envs.ASVEnv.ranges`: a body-mounted sensor measures from where the boat is, not from
where localization thinks it is); the disturbances change ``ranges``; :class:`BeamObservation`
appends ``ranges / max_range`` to ``observation`` ([N, 8 + B]). Without these transforms the
observation is the paper's [N, 8], unchanged.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase
from torchrl.data import Unbounded
from torchrl.envs.transforms import Transform

from asvrl.geometry.rays import beam_angles
from asvrl.transforms._common import OwnGenerator, StatefulTransform, Timed, reset_mask, rows

__all__ = ["RangeBeams", "RangeNoise", "RangeLatency", "BeamObservation", "range_transforms"]


class _OnOutput(Transform):
    """A transform that applies :meth:`_sense` to the env's output at reset and at every step."""

    def _sense(self, td: TensorDictBase) -> TensorDictBase:
        raise NotImplementedError

    def _step(self, tensordict, next_tensordict):
        return self._sense(next_tensordict)

    def _reset(self, tensordict, tensordict_reset):
        return self._sense(tensordict_reset)

    def _reset_env_preprocess(self, tensordict):
        return tensordict

    def forward(self, tensordict):  # outside an env (stored data): nothing to sense
        return tensordict


def _range_sensor(transform: Transform) -> RangeBeams:
    """The :class:`RangeBeams` below ``transform`` in its stack (``ValueError`` if none)."""
    parent = transform.parent
    stack = list(getattr(parent, "transform", [])) if parent is not None else []
    for t in stack:
        if isinstance(t, RangeBeams):
            return t
    raise ValueError(f"{type(transform).__name__} needs a RangeBeams transform before it in the stack")


class RangeBeams(Transform):
    """``ranges`` [N, num_beams] [m]: beams evenly over ``fov`` [rad] centred on the bow, cast from
    the true pose against the base env's obstacles, ``max_range`` where nothing is within it. With
    ``rays_per_beam`` k > 1 each beam is the minimum of k rays spread evenly over its sector
    (centred on the beam), so what lies between two beams is not missed.

    The base env must hold obstacle slots (``ASVEnv(obstacle_slots=...)`` or ``task.obstacles``)."""

    def __init__(self, num_beams: int = 32, fov: float = 2 * math.pi, max_range: float = 10.0, rays_per_beam: int = 1):
        if not (math.isfinite(max_range) and max_range > 0):
            raise ValueError(f"RangeBeams.max_range must be finite and > 0, got {max_range}")
        if isinstance(rays_per_beam, bool) or not isinstance(rays_per_beam, int) or rays_per_beam < 1:
            raise ValueError(f"RangeBeams.rays_per_beam must be an integer >= 1, got {rays_per_beam!r}")
        self.angles = beam_angles(int(num_beams), float(fov))
        self.num_beams, self.fov, self.max_range, self.k = int(num_beams), float(fov), float(max_range), int(rays_per_beam)
        spacing = (2 * math.pi / num_beams) if fov >= 2 * math.pi - 1e-9 else (fov / max(num_beams - 1, 1))
        offsets = (torch.arange(self.k, dtype=torch.float32) + 0.5) / self.k - 0.5  # within (-1/2, 1/2) of a sector
        self._rays = (self.angles[:, None] + spacing * offsets[None, :]).reshape(-1)  # [B * k], beam-major
        super().__init__(in_keys=[], out_keys=["ranges"])

    def _ranges(self, base, rows=None):
        r = base.ranges(self._rays, self.max_range, rows=rows)
        return r if self.k == 1 else r.view(*r.shape[:-1], self.num_beams, self.k).amin(-1)

    def _base(self):
        base = getattr(self.parent, "base_env", None)
        if base is None or not getattr(base, "has_obstacles", False):
            raise ValueError("RangeBeams needs an ASVEnv with obstacle slots (obstacle_slots=(K, M) or task.obstacles)")
        return base

    def _cast(self, td: TensorDictBase) -> TensorDictBase:
        td.set("ranges", self._ranges(self._base()))
        return td

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        return self._cast(next_tensordict)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        mask = reset_mask(tensordict, tensordict_reset.batch_size, tensordict_reset.device)
        prev = tensordict.get("ranges", None) if tensordict is not None else None
        if prev is None or bool(mask.all()):
            return self._cast(tensordict_reset)
        # a partial reset (nearly every step in training): only the reset rows are cast, the others keep theirs
        out = prev.clone()
        rows_ = mask.nonzero().flatten()
        out[rows_] = self._ranges(self._base(), rows_)
        tensordict_reset.set("ranges", out)
        return tensordict_reset

    def _reset_env_preprocess(self, tensordict):
        return tensordict

    def transform_observation_spec(self, observation_spec):
        observation_spec["ranges"] = Unbounded(shape=(*observation_spec.shape, self.num_beams),
                                               device=observation_spec.device)  # fmt: skip
        return observation_spec

    def forward(self, tensordict):
        return tensordict


class RangeNoise(OwnGenerator, _OnOutput):
    """Range noise: Gaussian ``std`` [m] on every beam (the reading kept in [0, max_range], as a
    sensor reports it) and, with probability ``dropout`` per beam and step, no return (the beam
    reads ``max_range``: nothing seen, the failure a lidar has on dark or wet surfaces)."""

    def __init__(self, std: float = 0.0, dropout: float = 0.0, seed: int | None = None):
        if not (math.isfinite(std) and std >= 0):
            raise ValueError(f"RangeNoise.std must be finite and >= 0, got {std}")
        if not (math.isfinite(dropout) and 0 <= dropout < 1):
            raise ValueError(f"RangeNoise.dropout must be in [0, 1), got {dropout}")
        self.std, self.dropout, self._seed = float(std), float(dropout), seed
        super().__init__(in_keys=["ranges"], out_keys=["ranges"])

    def _sense(self, td: TensorDictBase) -> TensorDictBase:
        r = td.get("ranges")
        top = _range_sensor(self).max_range
        g = self._g(r.device)
        if self.std > 0:
            r = (r + self.std * torch.randn(r.shape, generator=g, device=r.device)).clamp(0.0, top)
        if self.dropout > 0:
            r = torch.where(torch.rand(r.shape, generator=g, device=r.device) < self.dropout, top, r)
        td.set("ranges", r)
        return td


class RangeLatency(Timed, StatefulTransform):
    """The policy sees the ranges of ``delay`` seconds earlier (a whole number of policy periods;
    the history ``range_delay_buffer`` [N, k, B] is carried in the tensordict; a reset row is filled
    with its reset reading, never another episode's)."""

    def __init__(self, delay: float = 0.1, control_dt: float | None = None):
        if not math.isfinite(delay) or delay <= 0:
            raise ValueError(f"RangeLatency.delay must be positive and finite, got {delay}")
        super().__init__(in_keys=["ranges"], out_keys=["ranges"])
        self.delay, self._control_dt_arg = float(delay), control_dt
        if control_dt is not None:
            self._check_timing(control_dt)

    def _check_timing(self, dt: float) -> None:
        k = round(self.delay / dt)
        if k < 1 or abs(k * dt - self.delay) > 1e-9:
            raise ValueError(f"RangeLatency: delay {self.delay} s must be a positive multiple of the policy period {dt} s")

    @property
    def state_shapes(self) -> dict[str, tuple[int, ...]]:
        return {"range_delay_buffer": (int(round(self.delay / self.control_dt)), _range_sensor(self).num_beams)}

    def _step(self, tensordict, next_tensordict):
        buf = tensordict.get("range_delay_buffer")
        now = next_tensordict.get("ranges")
        next_tensordict.set("range_delay_buffer", torch.cat((buf[..., 1:, :], now.unsqueeze(-2)), -2))
        next_tensordict.set("ranges", buf[..., 0, :].clone())
        return next_tensordict

    def _reset(self, tensordict, tensordict_reset):
        now = tensordict_reset.get("ranges")
        k = self.state_shapes["range_delay_buffer"][0]
        fill = now.unsqueeze(-2).expand(*now.shape[:-1], k, now.shape[-1]).clone()
        prev = tensordict.get("range_delay_buffer", None) if tensordict is not None else None
        if prev is not None:
            fill = torch.where(rows(reset_mask(tensordict, now.shape[:-1], now.device), fill), fill, prev)
        tensordict_reset.set("range_delay_buffer", fill)
        return tensordict_reset


class BeamObservation(_OnOutput):
    """Appends ``ranges / max_range`` (in [0, 1]) to ``observation``: [N, 8] -> [N, 8 + B]. Put it
    after :class:`~asvrl.transforms.CaptureObservation`."""

    def __init__(self):
        super().__init__(in_keys=["observation", "ranges"], out_keys=["observation"])

    def _sense(self, td: TensorDictBase) -> TensorDictBase:
        obs = td.get("observation")
        if obs.shape[-1] != 8:
            raise ValueError(f"BeamObservation: the observation has {obs.shape[-1]} entries, expected the capture "
                             "task's 8 (one BeamObservation, after CaptureObservation)")  # fmt: skip
        td.set("observation", torch.cat((obs, td.get("ranges") / _range_sensor(self).max_range), -1))
        return td

    def transform_observation_spec(self, observation_spec):
        b = observation_spec["ranges"].shape[-1]
        observation_spec["observation"] = Unbounded(shape=(*observation_spec.shape, 8 + b), device=observation_spec.device)
        return observation_spec


def range_transforms(spec, seed: int) -> tuple[list[Transform], list[Transform]]:
    """The transforms of a :class:`~asvrl.spec.obstacles.RangeSensorSpec`: those before
    ``CaptureObservation`` (beams, noise ``seed + 23``, latency) and the one after it."""
    near: list[Transform] = [RangeBeams(spec.num_beams, math.radians(spec.fov_deg), spec.max_range, spec.rays_per_beam)]
    if spec.noise_std > 0 or spec.dropout > 0:
        near.append(RangeNoise(spec.noise_std, spec.dropout, seed=seed + 23))
    if spec.latency_s > 0:
        near.append(RangeLatency(spec.latency_s))
    return near, [BeamObservation()]
