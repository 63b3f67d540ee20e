""":mod:`asvrl.geometry` for torch tensors alone: the forms TorchScript can script and
``torch.compile`` traces without a type dispatch (the controllers in a bundle, the stage-1 step,
the metrics, system identification). Same definitions, same operations, bit for bit."""

from __future__ import annotations

import torch

__all__ = ["wrap_angle"]


def wrap_angle(a: torch.Tensor) -> torch.Tensor:
    """``a`` wrapped to (-pi, pi]: atan2(sin a, cos a)."""
    return torch.atan2(torch.sin(a), torch.cos(a))
