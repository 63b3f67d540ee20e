"""Shared plumbing of the asvrl transforms: per-env state carried in the tensordict."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs.transforms import Transform


def reset_mask(tensordict: TensorDictBase | None, batch_shape: torch.Size, device) -> torch.Tensor:
    """Boolean ``[*batch]`` mask of the envs being reset (all when there is no ``_reset``)."""
    if tensordict is not None and "_reset" in tensordict.keys():
        return tensordict.get("_reset").reshape(batch_shape)
    return torch.ones(batch_shape, dtype=torch.bool, device=device)


def rows(mask: torch.Tensor, like: torch.Tensor) -> torch.Tensor:
    """``mask`` broadcast against the trailing dims of ``like``."""
    return mask.reshape(*mask.shape, *([1] * (like.dim() - mask.dim())))


def check_finite_tensor(name: str, value: torch.Tensor) -> None:
    """``ValueError`` naming ``name`` when ``value`` holds a NaN or an infinity (one host sync)."""
    if not bool(torch.isfinite(value).all()):
        raise ValueError(f"{name} must be finite, got non-finite entries: {value[~torch.isfinite(value)][:4].tolist()}")


#: The policy period a transform assumes when it wraps no env (the paper's 10 Hz).
DEFAULT_CONTROL_DT = 0.1


class Timed:
    """Mixin of the transforms whose behaviour depends on the policy period: they take it from the
    task of the env they wrap (``parent.base_env.task.control_dt``), so a ``TaskParams`` with
    another decimation keeps their rates and delays in seconds. A ``control_dt`` given explicitly
    must agree with the env's (``ValueError`` otherwise); without a parent env it is used as is
    (default 0.1 s)."""

    _control_dt_arg: float | None = None
    _control_dt_resolved: float | None = None

    @property
    def control_dt(self) -> float:
        if self._control_dt_resolved is not None:
            return self._control_dt_resolved
        try:
            parent = self.parent
        except AttributeError:  # not in an env yet
            parent = None
        task = getattr(getattr(parent, "base_env", None), "task", None) if parent is not None else None
        if task is None:
            return self._control_dt_arg if self._control_dt_arg is not None else DEFAULT_CONTROL_DT
        dt = float(task.control_dt)
        if self._control_dt_arg is not None and abs(self._control_dt_arg - dt) > 1e-12:
            raise ValueError(
                f"{type(self).__name__}: control_dt={self._control_dt_arg} s but the env it wraps runs its "
                f"policy at {dt} s; leave control_dt unset to take the env's"
            )
        self._control_dt_resolved = dt
        self._check_timing(dt)
        return dt

    def _check_timing(self, dt: float) -> None:
        """Raises when the transform's timing cannot be met at policy period ``dt``."""

    def set_container(self, container) -> None:
        super().set_container(container)
        self._control_dt_resolved = None


def make_generator(seed: int | None, device) -> torch.Generator:
    g = torch.Generator(device=device)
    if seed is None:
        seed = int(torch.empty((), dtype=torch.int64).random_().item())
    g.manual_seed(int(seed))
    return g


class OwnGenerator:
    """Mixin of the transforms that draw random numbers: their own ``torch.Generator``, seeded with
    ``self._seed`` and created on first use on the data's device (again if the device changes)."""

    _seed: int | None = None
    _gen: torch.Generator | None = None

    def _g(self, device) -> torch.Generator:
        if self._gen is None or self._gen.device != torch.device(device):
            self._gen = make_generator(self._seed, device)
        return self._gen


class StatefulTransform(Transform):
    """A transform whose per-env state lives in the tensordict under ``state_shapes`` keys.

    As torchrl's ``StepCounter``: each key is declared in the observation spec (it is output) and
    in the state spec (the next step reads it back), so rollouts, collectors and partial resets
    carry it like any other entry and nothing is hidden on the transform.
    """

    #: state key -> trailing shape
    state_shapes: dict[str, tuple[int, ...]] = {}

    def _add_state(self, spec: Composite) -> Composite:
        for key, shape in self.state_shapes.items():
            spec[key] = Unbounded(shape=(*spec.shape, *shape), device=spec.device)
        return spec

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        return self._add_state(observation_spec)

    def transform_input_spec(self, input_spec: Composite) -> Composite:
        state = input_spec.get("full_state_spec", None)
        if state is None:
            state = Composite(shape=input_spec.shape, device=input_spec.device)
        input_spec["full_state_spec"] = self._add_state(state)
        return input_spec

    def _reset_env_preprocess(self, tensordict):
        return tensordict

    def forward(self, tensordict):  # used outside an env (e.g. on stored data): no-op
        return tensordict
