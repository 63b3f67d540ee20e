"""TorchScript export of the trained controller: observation -> clamped mean action.

The exported module is plain torch (Linear and the actor's own activation, a clip of the distance
input, a clamp of the output, a zero command for a non-finite observation), loadable with
``torch.jit.load`` in a process that never imports asvrl.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from torch import nn

from asvrl.checkpoint import load_checkpoint
from asvrl.nn import policy_mlp

__all__ = ["DeployedPolicy", "export_controller", "mean_network_from_spec"]


class DeployedPolicy(nn.Module):
    """``obs [..., 8] -> action [..., 2]``: d clipped at ``max_distance`` (as on the boat), the
    mean network, then a clamp to the command range [-1, 1]. An observation with a NaN or an
    infinity gives the zero command (thrusters off), never NaN."""

    def __init__(self, net: nn.Sequential, max_distance: float = 9.0, distance_index: int = 7, obs_dim: int = 8):
        super().__init__()
        self.net = net
        self.max_distance = float(max_distance)
        limit = torch.full((obs_dim,), float("inf"))
        limit[distance_index] = self.max_distance
        self.register_buffer("limit", limit)  # one elementwise min clips d and nothing else

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        if bool(torch.isfinite(obs).all()):  # the usual path: one check, then the network
            return self.net(torch.minimum(obs, self.limit)).clamp(-1.0, 1.0)
        safe = torch.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
        out = self.net(torch.minimum(safe, self.limit)).clamp(-1.0, 1.0)
        return torch.where(torch.isfinite(obs).all(-1, keepdim=True), out, 0.0)


def mean_network_from_spec(spec: Mapping[str, Any], actor_state: Mapping[str, torch.Tensor]) -> nn.Sequential:
    """The mean network of a checkpoint: built from its ``actor_spec`` (sizes and activation), then
    loaded with the actor's ``net.*`` weights (strict: a mismatch is an error naming the keys)."""
    net = policy_mlp(spec["obs_dim"], spec["hidden"], spec["act_dim"], spec.get("activation", "ELU"), spec.get("features", "none"))
    prefix = "net."
    weights = {k[len(prefix):]: v for k, v in actor_state.items() if k.startswith(prefix)}
    net.load_state_dict(weights, strict=True)
    return net


def export_controller(
    actor: nn.Module | str | Path,
    path: str | Path,
    max_distance: float = 9.0,
) -> torch.jit.ScriptModule:
    """Scripts the controller and saves it to ``path`` (``policy.pt``).

    Args:
        actor: the trained actor (a module with ``mean_network()``, e.g.
            :class:`asvrl.training.GaussianActor`) or a training ``checkpoint.pt`` (verified, read
            with ``weights_only=True``; its ``actor_spec`` says how to rebuild the network).
        path: output file.
        max_distance: the deployed clip of the distance input d [m].
    """
    if isinstance(actor, (str, Path)):
        ck = load_checkpoint(actor)
        if "actor_spec" not in ck:
            raise ValueError(f"{actor} has no 'actor_spec': not a training checkpoint of this asvrl version")
        net = mean_network_from_spec(ck["actor_spec"], ck["actor"])
    elif hasattr(actor, "mean_network"):
        net = actor.mean_network()
    else:
        raise TypeError(f"cannot export a {type(actor).__name__}: give an actor with mean_network() or a checkpoint")
    net = net.cpu().float().eval()
    first = next(m for m in net if isinstance(m, nn.Linear))
    extra = getattr(net[0], "extra", 0)  # a feature layer in front adds inputs the observation does not hold
    module = DeployedPolicy(net, max_distance, obs_dim=first.in_features - extra).eval()
    # freezing inlines the weights as constants and optimize_for_inference fuses what it can
    # (together ~4 us less per call on one thread)
    scripted = torch.jit.optimize_for_inference(torch.jit.freeze(torch.jit.script(module)))
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    scripted.save(str(path))
    return scripted
