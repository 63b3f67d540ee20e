"""rl_games checkpoints, the library the authors trained their Kingfisher policies with, as
controllers of this library (see :mod:`asvrl.deploy.adapters` for the others)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from asvrl.deploy.adapters import ObservationMap, _finite_state, _linear, _tensor

__all__ = ["RlGamesController", "RL_GAMES_ACTIVATIONS", "load_plain"]


#: what an rl_games checkpoint may hold besides tensors and plain values: NumPy scalars
#: (``last_mean_rewards``, written by rl_games' ``torch_ext.save_checkpoint``) and their dtypes,
#: under NumPy 1's module name and NumPy 2's; nothing else is ever unpickled
def _numpy_scalar_globals() -> list:
    scalar = np._core.multiarray.scalar if hasattr(np, "_core") else np.core.multiarray.scalar
    dtypes = [getattr(np.dtypes, n) for n in ("Float16DType", "Float32DType", "Float64DType", "Int8DType", "Int16DType",
                                              "Int32DType", "Int64DType", "UInt8DType", "BoolDType")
              if hasattr(np, "dtypes") and hasattr(np.dtypes, n)]  # fmt: skip
    return [(scalar, "numpy.core.multiarray.scalar"), (scalar, "numpy._core.multiarray.scalar"), np.dtype, *dtypes]


def load_plain(path: str | Path):
    """``torch.load(weights_only=True)`` with NumPy scalars allowed (:func:`_numpy_scalar_globals`),
    the explicit allow-list rl_games files need: a checkpoint naming any other global (a class, a
    function: code) is refused by torch's restricted unpickler."""
    import pickle

    import torch

    allowed = _numpy_scalar_globals()
    try:
        with torch.serialization.safe_globals(allowed):
            return torch.load(str(path), map_location="cpu", weights_only=True)
    except pickle.UnpicklingError:
        try:
            names = set(torch.serialization.get_unsafe_globals_in_checkpoint(str(path)))
        except Exception:  # noqa: BLE001 - not even a torch archive: torch's own error stands
            raise
        names -= {n if isinstance(n, str) else f"{n.__module__}.{n.__qualname__}"
                  for g in allowed for n in (g if isinstance(g, tuple) else (g,))}  # fmt: skip
        raise pickle.UnpicklingError(f"refused: the file names code to run when loaded ({', '.join(sorted(names)) or '?'}); "
                                     "only tensors, plain values and NumPy scalars are read") from None  # fmt: skip


#: rl_games' activation names (its ``network_builder`` factory) -> torch.nn classes
RL_GAMES_ACTIVATIONS = {"relu": "ReLU", "tanh": "Tanh", "sigmoid": "Sigmoid", "elu": "ELU", "selu": "SELU",
                        "swish": "SiLU", "gelu": "GELU", "softplus": "Softplus", "None": "Identity"}  # fmt: skip


class RlGamesController:
    """An rl_games continuous-A2C checkpoint (``<name>.pth`` as ``torch_ext.save_checkpoint``
    writes it: ``{"model": state_dict, "epoch", "frame", "last_mean_rewards", ...}``), the library
    the authors trained their Kingfisher policies with, as a controller: its input normaliser as
    rl_games applies it (``(x - running_mean) / sqrt(running_var + 1e-5)``, clipped to [-5, 5]), its
    ``actor_mlp`` and ``mu`` head, and the deterministic action as rl_games' player gives it (``mu``
    clamped to [-1, 1] and rescaled to ``[action_low, action_high]``), through ``obs_map``.

    Read with :func:`load_plain`: tensors, plain values and NumPy scalars only, never a general
    unpickle. The activations are not in the checkpoint (they are in the training YAML:
    ``network.mlp.activation``, ``space.continuous.mu_activation``); rl_games' names are given
    (``"elu"``, ``"tanh"``, ``"relu"``, ..., ``"None"``). Only the plain MLP network is read (no
    CNN, RNN, D2RL or layer norm: each is refused, naming its keys)."""

    def __init__(self, path: str | Path, obs_map: ObservationMap | None = None, activation: str = "elu",
                 mu_activation: str = "None", action_low: float = -1.0, action_high: float = 1.0,
                 eps: float = 1e-5, obs_clip: float = 5.0):  # fmt: skip
        import torch

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"rl_games checkpoint not found: {path}")
        for what, name in (("activation", activation), ("mu_activation", mu_activation)):
            if name not in RL_GAMES_ACTIVATIONS:
                raise ValueError(f"RlGamesController: unknown {what} {name!r}; rl_games names: {list(RL_GAMES_ACTIVATIONS)}")
        for what, v in (("action_low", action_low), ("action_high", action_high), ("eps", eps), ("obs_clip", obs_clip)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"RlGamesController: {what} must be a finite number, got {v!r}")
        if not action_low < action_high or eps <= 0 or obs_clip <= 0:
            raise ValueError(f"RlGamesController: need action_low < action_high, eps > 0 and obs_clip > 0 (got "
                             f"{action_low}, {action_high}, {eps}, {obs_clip})")  # fmt: skip
        try:
            ck = load_plain(path)
        except Exception as e:  # noqa: BLE001 - a pickle with code in it, or no checkpoint at all
            raise ValueError(f"{path.name}: not a plain rl_games checkpoint ({type(e).__name__}: {e})") from e
        if not isinstance(ck, dict) or not isinstance(ck.get("model"), dict):
            raise ValueError(f"{path.name}: no 'model' state dict (an rl_games checkpoint has one)")
        sd = ck["model"]
        _finite_state(path.name, sd)
        pre = "a2c_network."
        unsupported = sorted({k.split(".")[1] for k in sd if isinstance(k, str) and k.startswith(pre)
                              and k.split(".")[1] in ("actor_cnn", "rnn", "a_rnn", "layer_norm", "a_layer_norm", "logits")})
        if unsupported:
            raise ValueError(f"{path.name}: the network has {unsupported} (only rl_games' plain continuous MLP is read)")
        if f"{pre}mu.weight" not in sd:
            raise ValueError(f"{path.name}: no a2c_network.mu head (not a continuous-action rl_games model)")
        keys = [k[len(pre):].split(".") for k in sd if isinstance(k, str) and k.startswith(pre + "actor_mlp.")]
        if any(len(k) != 3 or not k[1].isdigit() or k[2] not in ("weight", "bias") for k in keys):
            raise ValueError(f"{path.name}: unexpected a2c_network.actor_mlp keys (a D2RL or normalised MLP is not read)")
        act = getattr(torch.nn, RL_GAMES_ACTIVATIONS[activation])
        layers = []
        for i in sorted({int(k[1]) for k in keys}):
            w = _tensor(path.name, sd, f"{pre}actor_mlp.{i}.weight", 2)
            b = _tensor(path.name, sd, f"{pre}actor_mlp.{i}.bias", 1)
            layers += [_linear(w, b), act()]
        layers += [_linear(_tensor(path.name, sd, f"{pre}mu.weight", 2), _tensor(path.name, sd, f"{pre}mu.bias", 1)),
                   getattr(torch.nn, RL_GAMES_ACTIVATIONS[mu_activation])()]  # fmt: skip
        self.net = torch.nn.Sequential(*layers).eval()
        width = layers[0].in_features
        try:
            self.net(torch.zeros(1, width))
        except RuntimeError as e:
            raise ValueError(f"{path.name}: the actor's layer shapes do not chain ({e})") from None
        # the normaliser: in the model (rl_games >= 1.1) or beside it (older files)
        rms = {k.split(".", 1)[1]: v for k, v in sd.items() if isinstance(k, str) and k.startswith("running_mean_std.")}
        if not rms and isinstance(ck.get("running_mean_std"), dict):
            rms = ck["running_mean_std"]
            _finite_state(path.name, rms)
        self.mean = self.var = None
        if rms:
            if not {"running_mean", "running_var"} <= set(rms):
                raise ValueError(f"{path.name}: the input normaliser lacks running_mean or running_var")
            self.mean = _tensor(path.name, rms, "running_mean", 1).double().numpy()
            self.var = _tensor(path.name, rms, "running_var", 1).double().numpy()
            if self.mean.shape != (width,) or self.var.shape != (width,) or (self.var < 0).any():
                raise ValueError(f"{path.name}: the input normaliser must have {width} means and {width} variances >= 0")
        self.eps, self.obs_clip = float(eps), float(obs_clip)
        self.low, self.high = float(action_low), float(action_high)
        self.epoch, self.frame = ck.get("epoch"), ck.get("frame")
        self.map = obs_map if obs_map is not None else ObservationMap()
        self.map.check_outputs(path.name, layers[-2].out_features)
        if width != len(self.map.inputs):
            raise ValueError(f"{path.name}: the actor reads {width} inputs, the map gives {len(self.map.inputs)}")

    def __call__(self, obs) -> np.ndarray:
        import torch

        x = self.map.model_input(obs).astype(np.float64)
        if self.mean is not None:
            x = np.clip((x - self.mean) / np.sqrt(self.var + self.eps), -self.obs_clip, self.obs_clip)
        with torch.no_grad():
            mu = self.net(torch.from_numpy(x.astype(np.float32))[None]).double().numpy()[0]
        half, mid = (self.high - self.low) / 2.0, (self.high + self.low) / 2.0
        return self.map.command(np.clip(mu, -1.0, 1.0) * half + mid)
