"""TorchScript export of the trained controller: observation -> clamped mean action.

The exported module is plain torch (Linear/ELU, a clip of the distance input, a clamp of the
output), loadable with ``torch.jit.load`` in a process that never imports asvrl.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

import torch
from torch import nn

__all__ = ["DeployedPolicy", "export_controller", "mean_network_from_state_dict"]

_LAYER = re.compile(r"^(?:.*\.)?net\.(\d+)\.(weight|bias)$")


class DeployedPolicy(nn.Module):
    """``obs [..., 8] -> action [..., 2]``: d clipped at ``max_distance`` (as on the boat), the
    mean network, then a clamp to the command range [-1, 1]."""

    def __init__(self, net: nn.Sequential, max_distance: float = 9.0, distance_index: int = 7, obs_dim: int = 8):
        super().__init__()
        self.net = net
        self.max_distance = float(max_distance)
        limit = torch.full((obs_dim,), float("inf"))
        limit[distance_index] = self.max_distance
        self.register_buffer("limit", limit)  # one elementwise min clips d and nothing else

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.net(torch.minimum(obs, self.limit)).clamp(-1.0, 1.0)


def mean_network_from_state_dict(state: Mapping[str, torch.Tensor]) -> nn.Sequential:
    """Rebuilds the Linear/ELU mean network from an actor state dict (keys ``[...]net.<i>.weight``).

    Raises ``ValueError`` when the keys do not describe a chain of Linear layers.
    """
    layers: dict[int, dict[str, torch.Tensor]] = {}
    for key, val in state.items():
        m = _LAYER.match(key)
        if m:
            layers.setdefault(int(m.group(1)), {})[m.group(2)] = val
    if not layers:
        raise ValueError("no 'net.<i>.weight' entries in the actor state dict")
    idx = sorted(layers)
    mods: list[nn.Module] = []
    prev_out = None
    for j, i in enumerate(idx):
        w, b = layers[i].get("weight"), layers[i].get("bias")
        if w is None or b is None or w.dim() != 2:
            raise ValueError(f"layer net.{i} needs a 2-D weight and a bias")
        if prev_out is not None and w.shape[1] != prev_out:
            raise ValueError(f"layer net.{i} expects {w.shape[1]} inputs, previous layer gives {prev_out}")
        lin = nn.Linear(w.shape[1], w.shape[0])
        with torch.no_grad():
            lin.weight.copy_(w)
            lin.bias.copy_(b)
        mods.append(lin)
        if j < len(idx) - 1:
            mods.append(nn.ELU())
        prev_out = w.shape[0]
    return nn.Sequential(*mods)


def export_controller(
    actor: nn.Module | Mapping[str, torch.Tensor] | str | Path,
    path: str | Path,
    max_distance: float = 9.0,
) -> torch.jit.ScriptModule:
    """Scripts the controller and saves it to ``path`` (``policy.pt``).

    Args:
        actor: the trained actor (an ``nn.Module`` with a ``net`` Linear/ELU chain), its state dict,
            or a training ``checkpoint.pt`` (read with ``weights_only=True``).
        path: output file.
        max_distance: the deployed clip of the distance input d [m].
    """
    if isinstance(actor, (str, Path)):
        ck = torch.load(actor, weights_only=True, map_location="cpu")
        state = ck["actor"] if "actor" in ck else ck
    elif isinstance(actor, nn.Module):
        state = actor.state_dict()
    else:
        state = actor
    state = {k: v.detach().cpu().float() for k, v in state.items()}
    net = mean_network_from_state_dict(state)
    module = DeployedPolicy(net, max_distance, obs_dim=net[0].in_features).eval()
    # freezing inlines the weights as constants (a few microseconds less per call on one thread)
    scripted = torch.jit.freeze(torch.jit.script(module))
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    scripted.save(str(path))
    return scripted
