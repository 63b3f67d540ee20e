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


def make_generator(seed: int | None, device) -> torch.Generator:
    g = torch.Generator(device=device)
    if seed is None:
        seed = int(torch.empty((), dtype=torch.int64).random_().item())
    g.manual_seed(int(seed))
    return g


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
