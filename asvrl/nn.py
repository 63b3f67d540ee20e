"""The plain multilayer perceptron both training and deployment build (torch only)."""

from __future__ import annotations

import torch
from torch import nn

__all__ = ["mlp", "ACTIVATIONS", "LineOfSightFeatures", "FEATURES", "policy_mlp"]

#: activations by the name a checkpoint's ``actor_spec`` stores
ACTIVATIONS: dict[str, type[nn.Module]] = {"ELU": nn.ELU, "ReLU": nn.ReLU, "Tanh": nn.Tanh, "SiLU": nn.SiLU}


def mlp(sizes: list[int], activation: str | type[nn.Module] = "ELU") -> nn.Sequential:
    """Linear layers with ``activation`` between them (none after the last)."""
    act = ACTIVATIONS[activation] if isinstance(activation, str) else activation
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2:
            layers.append(act())
    return nn.Sequential(*layers)


class LineOfSightFeatures(nn.Module):
    """Appends the velocity over ground along and across the line of sight to the goal.

    On the paper's 8-D observation ``[a_L, a_R, u, v, r, cos b, sin b, d]`` it returns 10 entries:
    the 8, then ``u cos b + v sin b`` (closing speed) and ``-u sin b + v cos b`` (the drift across
    the line to the goal, which a current makes non-zero). Both are functions of the observation,
    so the policy's input stays the paper's 8-D observation; the layer only hands the network the
    products it would otherwise have to learn.
    """

    extra: int = 2

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        u, v, c, s = obs[..., 2:3], obs[..., 3:4], obs[..., 5:6], obs[..., 6:7]
        return torch.cat((obs, u * c + v * s, v * c - u * s), dim=-1)


#: input feature layers by the name a checkpoint's ``actor_spec`` stores (``"none"``: the paper's)
FEATURES: dict[str, type[nn.Module] | None] = {"none": None, "los": LineOfSightFeatures}


def policy_mlp(obs_dim: int, hidden, out_dim: int, activation: str = "ELU", features: str = "none") -> nn.Sequential:
    """:func:`mlp` on the observation, preceded by the named feature layer (one flat Sequential)."""
    if features not in FEATURES:
        raise ValueError(f"unknown features {features!r}; known: {list(FEATURES)}")
    layer = FEATURES[features]
    if layer is None:
        return mlp([obs_dim, *hidden, out_dim], activation)
    return nn.Sequential(layer(), *mlp([obs_dim + layer.extra, *hidden, out_dim], activation))
