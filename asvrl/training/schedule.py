"""The rsl_rl adaptive-KL learning-rate rule and the analytic Gaussian KL it is fed."""

from __future__ import annotations

import torch

__all__ = ["gaussian_kl", "adaptive_lr"]


def gaussian_kl(
    loc_old: torch.Tensor, scale_old: torch.Tensor, loc_new: torch.Tensor, scale_new: torch.Tensor
) -> torch.Tensor:
    """KL(old || new) of diagonal Gaussians, summed over the last (action) dim, ``[...]``."""
    var_ratio = (scale_old / scale_new) ** 2
    return (
        torch.log(scale_new / scale_old) + 0.5 * (var_ratio + ((loc_old - loc_new) / scale_new) ** 2) - 0.5
    ).sum(-1)


def adaptive_lr(
    lr: float, kl: float, desired_kl: float = 0.01, factor: float = 1.5, min_lr: float = 1e-5, max_lr: float = 1e-2
) -> float:
    """KL > 2 desired: lr / factor (floor ``min_lr``); 0 < KL < desired / 2: lr x factor (cap ``max_lr``)."""
    if kl > 2.0 * desired_kl:
        return max(min_lr, lr / factor)
    if 0.0 < kl < 0.5 * desired_kl:
        return min(max_lr, lr * factor)
    return lr
