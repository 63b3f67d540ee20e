"""Export of the trained controller: observation -> clamped mean action.

:func:`export_controller` writes TorchScript (``policy.pt``): plain torch (Linear and the actor's
own activation, a clip of the distance input, a clamp of the output, a zero command for a
non-finite observation), loadable with ``torch.jit.load`` in a process that never imports asvrl.
:func:`export_onnx` writes the same function as the ONNX model the authors' ROS 2 agent
(``kingfisher_rl``) runs with onnxruntime: input ``obs`` float32 ``[1, 8]`` = (previous left and
right command, u, v, r, cos beta, sin beta, d), output ``action`` ``[1, 2]`` = (left, right).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from torch import nn

from asvrl.checkpoint import load_checkpoint
from asvrl.nn import policy_mlp

__all__ = ["DeployedPolicy", "POLICY_FORMATS", "check_finite_weights", "export_controller", "export_onnx", "load_policy",
           "mean_network_from_spec", "policy_kind", "policy_module",
           "ONNX_INPUT", "ONNX_OUTPUT"]  # fmt: skip

#: the authors' agent contract: one input of this name, float32 [1, 8]; the first output [1, 2]
ONNX_INPUT, ONNX_OUTPUT = "obs", "action"


class DeployedPolicy(nn.Module):
    """``obs [..., 8] -> action [..., 2]`` (float32; float64 input is cast): d clipped at
    ``max_distance`` (as on the boat), the mean network, then a clamp to the command range
    [-1, 1]. An observation with a NaN or an infinity gives the zero command (thrusters off), and
    so does a finite one the network overflows on (u = 3e38: an infinite or NaN output): the output
    is never NaN."""

    def __init__(self, net: nn.Sequential, max_distance: float = 9.0, distance_index: int = 7, obs_dim: int = 8):
        super().__init__()
        self.net = net
        self.max_distance = float(max_distance)
        limit = torch.full((obs_dim,), float("inf"))
        limit[distance_index] = self.max_distance
        self.register_buffer("limit", limit)  # one elementwise min clips d and nothing else

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        obs = obs.float()  # float64 observations too (a no-op for float32)
        out = self.net(torch.minimum(obs, self.limit))
        # the usual path, one check for both ends: the sum of a finite observation and of a finite
        # output is finite (a NaN or an infinity anywhere, or an overflow, makes it NaN or inf)
        if bool(torch.isfinite(obs.sum() + out.sum())):
            return out.clamp(-1.0, 1.0)
        safe = torch.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
        out = self.net(torch.minimum(safe, self.limit))
        ok = torch.isfinite(obs).all(-1, keepdim=True) & torch.isfinite(out).all(-1, keepdim=True)
        return torch.where(ok, out.clamp(-1.0, 1.0), 0.0)


def _obs_dim(net: nn.Sequential) -> int:
    """The observation width a mean network reads (8, or 8 + beams; a feature layer in front adds
    inputs the observation does not hold)."""
    first = next(m for m in net.modules() if isinstance(m, nn.Linear))
    return first.in_features - getattr(net[0], "extra", 0)


def check_finite_weights(module: nn.Module, what: str) -> None:
    """Refuses a network with a NaN or infinite weight, naming the tensor (it would drive the boat
    with NaN, or with nothing)."""
    for name, t in module.named_parameters():
        if t.is_floating_point() and not bool(torch.isfinite(t).all()):
            n = int((~torch.isfinite(t)).sum())
            raise ValueError(f"{what}: {name} holds {n} non-finite value(s) (NaN or inf); a policy with them is not exported")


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
    if isinstance(actor, (str, Path)) and policy_kind(actor) == "torchscript":  # already a policy.pt: re-saved as is
        scripted = policy_module(actor)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        if Path(path).resolve() != Path(actor).resolve():
            scripted.save(str(path))
        return scripted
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
    check_finite_weights(net, str(actor) if isinstance(actor, (str, Path)) else "the actor")
    module = DeployedPolicy(net, max_distance, obs_dim=_obs_dim(net)).eval()
    # freezing inlines the weights as constants and optimize_for_inference fuses what it can
    # (together ~4 us less per call on one thread)
    scripted = torch.jit.optimize_for_inference(torch.jit.freeze(torch.jit.script(module)))
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    scripted.save(str(path))
    return scripted


class _BranchFree(nn.Module):
    """:class:`DeployedPolicy` without its data-dependent branch (a plain ONNX graph): non-finite
    entries are zeroed before the network and a row with any gives the zero command."""

    def __init__(self, deployed: DeployedPolicy):
        super().__init__()
        self.net = deployed.net
        self.register_buffer("limit", deployed.limit.clone())

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        finite = torch.isfinite(obs)
        out = self.net(torch.minimum(torch.where(finite, obs, torch.zeros_like(obs)), self.limit))
        ok = finite.all(-1, keepdim=True) & torch.isfinite(out).all(-1, keepdim=True)
        return torch.where(ok, out.clamp(-1.0, 1.0), torch.zeros_like(out))


#: what :func:`load_policy` reads, for its error message
POLICY_FORMATS = ("a TorchScript policy.pt", "an asvrl training checkpoint.pt", "an ONNX model (.onnx)",
                  "a Stable-Baselines3 PPO zip", "an rsl_rl checkpoint (model_<it>.pt)",
                  "an rl_games checkpoint (<name>.pth)")  # fmt: skip


def policy_kind(path: str | Path) -> str:
    """What a policy file is, from its content (never by executing it): ``"torchscript"``,
    ``"checkpoint"`` (asvrl's or another torch.save file), ``"sb3"``, ``"onnx"``; ``ValueError``
    naming the file and what is accepted otherwise."""
    import zipfile

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"policy not found: {path}")
    if zipfile.is_zipfile(path):
        try:
            with zipfile.ZipFile(path) as z:
                names = z.namelist()
        except (zipfile.BadZipFile, OSError) as e:
            raise ValueError(f"{path}: an unreadable zip ({e})") from None
        if {"data", "policy.pth"} <= set(names):
            return "sb3"
        if any(n.split("/", 1)[-1].startswith("code/") for n in names):
            return "torchscript"
        if any(n.endswith("data.pkl") for n in names):
            return "checkpoint"
    else:
        with path.open("rb") as f:
            head = f.read(2)
        if path.suffix == ".onnx" or head[:1] == b"\x08":  # an ONNX ModelProto starts with field 1 (ir_version)
            return "onnx"
    raise ValueError(f"{path} is not a policy asvrl can load; expected {', '.join(POLICY_FORMATS[:-1])} or {POLICY_FORMATS[-1]}")


def load_policy(path: str | Path, obs_map=None):
    """The one policy loader: any file of :data:`POLICY_FORMATS`, chosen by content, as a
    controller of this library (``obs [.., 8] -> command [.., 2]``). asvrl's own files give a torch
    module (TorchScript as loaded, a checkpoint as :class:`DeployedPolicy`); ONNX, SB3, rsl_rl and
    rl_games files give their adapter (:mod:`asvrl.deploy.adapters`, through ``obs_map``; rl_games
    with its usual activations, ``elu`` and a linear ``mu``: build
    :class:`~asvrl.deploy.rl_games.RlGamesController` directly for others). Nothing loaded
    executes code (checkpoints with ``weights_only=True``)."""
    kind, path = policy_kind(path), Path(path)
    if kind == "torchscript":
        try:
            return torch.jit.load(str(path), map_location="cpu")
        except RuntimeError as e:
            raise ValueError(f"{path}: a broken TorchScript archive ({str(e).splitlines()[0]})") from None
    if kind == "onnx":
        from asvrl.deploy.adapters import OnnxController

        return OnnxController(path, obs_map)
    if kind == "sb3":
        from asvrl.deploy.adapters import SB3Controller

        return SB3Controller(path, obs_map)
    from asvrl.checkpoint import CheckpointError

    try:
        ck = load_checkpoint(path)
    except CheckpointError:
        from asvrl.deploy.rl_games import load_plain

        try:
            raw = load_plain(path)  # tensors, plain values and NumPy scalars: never code
        except Exception:  # noqa: BLE001 - unreadable as plain tensors: not a policy we load
            raw = None
        if isinstance(raw, dict) and "actor_state_dict" in raw:
            from asvrl.deploy.adapters import RslRlController

            return RslRlController(path, obs_map)
        if isinstance(raw, dict) and isinstance(raw.get("model"), dict) and any(
                isinstance(k, str) and k.startswith("a2c_network.") for k in raw["model"]):  # fmt: skip
            from asvrl.deploy.rl_games import RlGamesController

            return RlGamesController(path, obs_map)
        raise ValueError(f"{path} is not a policy asvrl can load; expected {', '.join(POLICY_FORMATS[:-1])} or "
                         f"{POLICY_FORMATS[-1]}") from None  # fmt: skip
    if "actor_spec" not in ck:
        raise ValueError(f"{path}: an asvrl checkpoint without 'actor_spec' (not a training checkpoint of this version)")
    net = mean_network_from_spec(ck["actor_spec"], ck["actor"])
    check_finite_weights(net, str(path))
    return DeployedPolicy(net, obs_dim=_obs_dim(net)).eval()


def policy_module(policy) -> nn.Module:
    """A ``policy.pt`` path, a loaded ScriptModule, a ``checkpoint.pt`` or an actor -> the deployed
    policy module (TorchScript as loaded, else a :class:`DeployedPolicy`); another kind of file is
    refused, naming what is accepted (a foreign model is run through :func:`load_policy`, not exported)."""
    if isinstance(policy, torch.jit.ScriptModule):
        return policy
    if isinstance(policy, (str, Path)):
        mod = load_policy(policy)
        if not isinstance(mod, nn.Module):
            raise ValueError(f"{policy}: a {policy_kind(policy)} model runs as a controller (load_policy) but is not "
                             "exported; export from a TorchScript policy.pt or a training checkpoint.pt")  # fmt: skip
        return mod
    if hasattr(policy, "mean_network"):
        net = policy.mean_network().cpu().float()
        return DeployedPolicy(net, obs_dim=_obs_dim(net)).eval()
    if isinstance(policy, nn.Module):
        return policy
    raise TypeError(f"cannot export a {type(policy).__name__} as the policy")


def _width(mod: nn.Module) -> int:
    """How many inputs a policy module reads: 8, else probed up to 8 + 360 beams."""
    if isinstance(mod, DeployedPolicy):
        return int(mod.limit.shape[0])
    for n in (8, *range(9, 8 + 361)):
        try:
            with torch.no_grad():
                mod(torch.zeros(1, n))
            return n
        except RuntimeError:
            continue
    raise ValueError("export_onnx: the policy reads none of 8 .. 368 inputs")


def export_onnx(policy, path: str | Path, opset: int = 17) -> Path:
    """Writes ``policy`` (anything :func:`policy_module` takes) as the ONNX model of the authors'
    ROS 2 agent: input :data:`ONNX_INPUT` float32 ``[1, 8]``, output :data:`ONNX_OUTPUT`
    ``[1, 2]``, the distance input clipped at the policy's 9 m and the output clamped to [-1, 1]
    as their agent does (both idempotent, so their clipping and ours agree). A policy that reads
    range beams (8 + B inputs) is written with input ``[1, 8 + B]``: the 8, then the beams as range
    / max range (the bundle's manifest states them). The file is checked with ``onnx.checker``
    before it is kept (``onnx`` needed: ``pip install asvrl[onnx]``)."""
    try:
        import onnx
    except ImportError as e:  # pragma: no cover - the extra is installed by make test
        raise ImportError("export_onnx needs the onnx package: pip install 'asvrl[onnx]'") from e
    import warnings

    mod = policy_module(policy)
    check_finite_weights(mod, str(policy) if isinstance(policy, (str, Path)) else "the policy")
    width = _width(mod)
    if isinstance(mod, DeployedPolicy):
        mod = _BranchFree(mod).eval()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the legacy exporter's deprecation notice; it is the one for ScriptModules
        torch.onnx.export(mod, (torch.zeros(1, width),), str(tmp), dynamo=False, opset_version=opset,
                          input_names=[ONNX_INPUT], output_names=[ONNX_OUTPUT])  # fmt: skip
    model = onnx.load(str(tmp))
    onnx.checker.check_model(model, full_check=True)
    (inp,), out = model.graph.input, model.graph.output
    dims = [d.dim_value for d in inp.type.tensor_type.shape.dim]
    if inp.name != ONNX_INPUT or dims != [1, width] or inp.type.tensor_type.elem_type != onnx.TensorProto.FLOAT:
        tmp.unlink()
        raise ValueError(f"export_onnx: the model's input is {inp.name!r} {dims}, not 'obs' [1, {width}] float32")
    if [d.dim_value for d in out[0].type.tensor_type.shape.dim] != [1, 2]:
        tmp.unlink()
        raise ValueError("export_onnx: the model's first output is not [1, 2] (left, right)")
    tmp.replace(path)
    return path
