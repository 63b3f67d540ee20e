"""The plain multilayer perceptron both training and deployment build (torch only)."""

from __future__ import annotations

from torch import nn

__all__ = ["mlp", "ACTIVATIONS"]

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
