"""Bring your own policy: a model trained elsewhere as a controller of this library.

A controller here maps this library's observation (8 numbers, :data:`OBS_FIELDS`) to the two
thruster commands. A policy trained elsewhere may read other inputs in another order, scaled and
normalised by its own running mean and std, and write its outputs in its own order and range.
:class:`ObservationMap` says all that as data (YAML-able: names, scales, mean / std, clip), and
:class:`OnnxController` runs an ONNX model (onnxruntime) behind it, :class:`SB3Controller` a
Stable-Baselines3 ``PPO`` zip and :class:`RslRlController` an rsl_rl checkpoint (both read without
unpickling anything), so the model goes through
:func:`asvrl.evaluation.run_stage1`, :func:`~asvrl.evaluation.run_stage2` and
:func:`asvrl.integration.run_mission` like a policy of this library.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["OBS_FIELDS", "DERIVED_FIELDS", "ObservationMap", "OnnxController", "SB3Controller", "RslRlController"]

#: this library's observation, in order (commands in [-1, 1], body velocity [m/s], yaw rate
#: [rad/s], the goal's bearing as cos / sin, its distance [m])
OBS_FIELDS = ("prev_left", "prev_right", "u", "v", "r", "cos_beta", "sin_beta", "d")
#: what a map may also ask for: the bearing itself [rad], the goal in the body frame [m], and constants
DERIVED_FIELDS = ("beta", "goal_x", "goal_y", "one", "zero")


def _field(obs: np.ndarray, name: str) -> float:
    if name in OBS_FIELDS:
        return float(obs[OBS_FIELDS.index(name)])
    c, s, d = float(obs[5]), float(obs[6]), float(obs[7])
    return {"beta": math.atan2(s, c), "goal_x": d * c, "goal_y": d * s, "one": 1.0, "zero": 0.0}[name]


@dataclass(frozen=True)
class ObservationMap:
    """How a foreign policy's input is made from this library's observation, and its output read.

    Attributes:
        inputs: the model's input, element by element: a name of :data:`OBS_FIELDS` or
            :data:`DERIVED_FIELDS`.
        scale: per input, a factor applied first (default 1).
        mean, std: the policy's observation normaliser, (x - mean) / std after scaling (default
            none); clip: then clipped to [-clip, clip] (rl_games and rsl_rl clip at 5 or 10).
        outputs: which model outputs are (left, right); output_scale: their factor (a model whose
            actions are in [-2, 2] for a [-1, 1] thruster: 0.5). The command is clipped to [-1, 1].
    """

    inputs: tuple[str, ...] = OBS_FIELDS
    scale: tuple[float, ...] | None = None
    mean: tuple[float, ...] | None = None
    std: tuple[float, ...] | None = None
    clip: float | None = None
    outputs: tuple[int, int] = (0, 1)
    output_scale: float = 1.0
    _arrays: dict = field(default_factory=dict, init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        if isinstance(self.inputs, str) or not all(isinstance(x, str) for x in self.inputs):
            raise ValueError(f"ObservationMap: inputs must be a list of field names, got {self.inputs!r}")
        object.__setattr__(self, "inputs", tuple(self.inputs))
        n = len(self.inputs)
        bad = [x for x in self.inputs if x not in OBS_FIELDS + DERIVED_FIELDS]
        if not n or bad:
            raise ValueError(f"ObservationMap: unknown input(s) {bad}; use {list(OBS_FIELDS + DERIVED_FIELDS)}")
        for key in ("scale", "mean", "std"):
            v = getattr(self, key)
            if v is None:
                continue
            try:
                a = np.asarray(v, dtype=np.float64) if not isinstance(v, str) else None
            except (TypeError, ValueError):
                a = None
            if a is None or a.shape != (n,) or not np.isfinite(a).all():
                raise ValueError(f"ObservationMap: {key} must be {n} finite numbers, got {v!r}")
            if key == "std" and (a <= 0).any():
                raise ValueError("ObservationMap: std must be positive")
            self._arrays[key] = a
        number = lambda x: isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)  # noqa: E731
        if self.clip is not None and not (number(self.clip) and math.isfinite(self.clip) and self.clip > 0):
            raise ValueError(f"ObservationMap: clip must be a positive number, got {self.clip!r}")
        outs = self.outputs
        if (isinstance(outs, str) or len(outs) != 2 or not all(isinstance(i, (int, np.integer)) and not isinstance(i, bool) and i >= 0 for i in outs)
                or outs[0] == outs[1]):  # fmt: skip
            raise ValueError(f"ObservationMap: outputs must be two different indices >= 0 (left, right), got {outs!r}")
        object.__setattr__(self, "outputs", (int(outs[0]), int(outs[1])))
        if not (number(self.output_scale) and math.isfinite(self.output_scale) and self.output_scale > 0):
            raise ValueError(f"ObservationMap: output_scale must be a positive number, got {self.output_scale!r}")

    def check_outputs(self, name: str, width: int) -> None:
        """Refuses a model with fewer outputs than the map reads (one output is never broadcast to both thrusters)."""
        if max(self.outputs) >= width:
            raise ValueError(f"{name}: the model writes {width} output(s), the map reads (left, right) from indices "
                             f"{list(self.outputs)}: a two-thruster policy needs both")  # fmt: skip

    def model_input(self, obs) -> np.ndarray:
        """The model's input ``[n]`` (float32) from this library's observation ``[8]``."""
        o = np.asarray(obs, dtype=np.float64).reshape(8)
        x = np.array([_field(o, name) for name in self.inputs])
        a = self._arrays
        if "scale" in a:
            x = x * a["scale"]
        if "mean" in a:
            x = x - a["mean"]
        if "std" in a:
            x = x / a["std"]
        if self.clip is not None:
            x = np.clip(x, -self.clip, self.clip)
        return x.astype(np.float32)

    def command(self, output) -> np.ndarray:
        """(left, right) in [-1, 1] from the model's output (a non-finite one: zero)."""
        y = np.asarray(output, dtype=np.float64).reshape(-1)
        c = np.array([y[self.outputs[0]], y[self.outputs[1]]]) * self.output_scale
        return np.clip(c, -1.0, 1.0) if np.isfinite(c).all() else np.zeros(2)


class OnnxController:
    """An ONNX policy (onnxruntime, CPU) as a controller: ``obs [8] -> command [2]`` through
    ``obs_map`` (default: this library's own observation, as :func:`asvrl.deploy.export_onnx`
    writes). The model's first input and first output are used; its batch must be 1."""

    def __init__(self, path: str | Path, obs_map: ObservationMap | None = None):
        try:
            import onnxruntime as ort
        except ImportError as e:  # pragma: no cover - the extra is installed by make test
            raise ImportError("OnnxController needs onnxruntime: pip install 'asvrl[onnx]'") from e
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"ONNX model not found: {path}")
        self.map = obs_map if obs_map is not None else ObservationMap()
        try:
            self.session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        except Exception as e:  # noqa: BLE001 - whatever onnxruntime raises, the file is named
            raise ValueError(f"{path.name}: not a loadable ONNX model ({type(e).__name__}: {e})") from e
        inp = self.session.get_inputs()[0]
        width = inp.shape[-1] if isinstance(inp.shape[-1], int) else None
        if width is not None and width != len(self.map.inputs):
            raise ValueError(f"{path.name}: the model reads {width} inputs, the map gives {len(self.map.inputs)}")
        self.input_name = inp.name
        out = self.session.get_outputs()[0]
        if out.shape and isinstance(out.shape[-1], int):
            self.map.check_outputs(path.name, out.shape[-1])

    def __call__(self, obs) -> np.ndarray:
        out = self.session.run(None, {self.input_name: self.map.model_input(obs)[None]})[0]
        return self.map.command(out)


def _finite_state(name: str, state: dict) -> None:
    """Refuses a checkpoint with a NaN or infinite tensor (a NaN normaliser zeroes the command for
    ever; a NaN weight drives with nothing), naming the tensor."""
    import torch

    for k, v in state.items():
        if isinstance(v, torch.Tensor) and v.is_floating_point() and not bool(torch.isfinite(v).all()):
            raise ValueError(f"{name}: {k} holds non-finite values (NaN or inf)")


def _tensor(name: str, state: dict, key: str, ndim: int):
    import torch

    v = state.get(key)
    if not isinstance(v, torch.Tensor) or v.ndim != ndim or not v.is_floating_point():
        raise ValueError(f"{name}: {key} is missing or not a {ndim}-D float tensor")
    return v


def _linear(weight, bias):
    """A ``torch.nn.Linear`` holding these weights (the adapters rebuild networks from state dicts)."""
    import torch

    lin = torch.nn.Linear(weight.shape[1], weight.shape[0])
    with torch.no_grad():
        lin.weight.copy_(weight), lin.bias.copy_(bias)
    return lin


class SB3Controller:
    """A Stable-Baselines3 ``PPO`` ``MlpPolicy`` zip as a controller (``obs_map`` as for
    :class:`OnnxController`; the deterministic action, clipped to the zip's action bounds).

    Loading never executes code: only the zip's ``data`` JSON (plain fields; the pickled ones
    are never read) and ``policy.pth`` (``torch.load(weights_only=True)``) are opened, and the
    policy network is rebuilt from the weights' names and shapes. The activation is pickled in
    the zip when it is not SB3's default, so it is given here (``"Tanh"``: the default)."""

    MEMBERS = ("data", "policy.pth")

    def __init__(self, path: str | Path, obs_map: ObservationMap | None = None, activation: str = "Tanh"):
        import io
        import json
        import zipfile

        import torch

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"SB3 model not found: {path}")
        try:
            with zipfile.ZipFile(path) as z:
                missing = [m for m in self.MEMBERS if m not in z.namelist()]
                if missing:
                    raise ValueError(f"{path.name}: not a Stable-Baselines3 zip (no {missing})")
                data = json.loads(z.read("data"))
                state = torch.load(io.BytesIO(z.read("policy.pth")), map_location="cpu", weights_only=True)
        except Exception as e:  # noqa: BLE001 - a broken zip, JSON, or a pickle with code in it: the file is named
            raise ValueError(f"{path.name}: not a readable Stable-Baselines3 zip ({type(e).__name__}: {e})") from e
        if not isinstance(data, dict) or not isinstance(state, dict):
            raise ValueError(f"{path.name}: not a Stable-Baselines3 zip (its data or policy.pth is not a mapping)")
        _finite_state(path.name, state)
        if not hasattr(torch.nn, activation):
            raise ValueError(f"SB3Controller: unknown activation {activation!r} (a torch.nn class name, e.g. 'Tanh')")
        self.map = obs_map if obs_map is not None else ObservationMap()
        self.net = self._policy_net(path.name, state, getattr(torch.nn, activation))
        space = data.get("action_space", {})
        def bound(v):  # SB3 writes the bounds as a list or as NumPy's repr, "[-1. -1.]"
            if isinstance(v, str):
                v = v.replace("[", " ").replace("]", " ").split()
            return np.asarray(v, dtype=np.float64).reshape(-1)

        try:
            self.low, self.high = bound(space["low"]), bound(space["high"])
        except (KeyError, TypeError, ValueError, AttributeError) as e:
            raise ValueError(f"{path.name}: no plain action-space bounds in its data ({e})") from None
        n_out = self.net[-1].out_features
        if self.low.shape != (n_out,) or self.high.shape != (n_out,):
            raise ValueError(f"{path.name}: the action bounds have {self.low.size} and {self.high.size} entries, action_net writes {n_out}")
        if not (np.isfinite(self.low).all() and np.isfinite(self.high).all() and (self.low < self.high).all()):
            raise ValueError(f"{path.name}: the action bounds must be finite with low < high, got low {self.low.tolist()}, "
                             f"high {self.high.tolist()}")  # fmt: skip
        self.map.check_outputs(path.name, n_out)
        width = self.net[0].in_features
        if width != len(self.map.inputs):
            raise ValueError(f"{path.name}: the policy reads {width} inputs, the map gives {len(self.map.inputs)}")

    @staticmethod
    def _policy_net(name: str, state: dict, act):
        import torch

        if any(k.startswith(("features_extractor.", "pi_features_extractor.")) and "flatten" not in k for k in state):
            raise ValueError(f"{name}: a features extractor with weights (not MlpPolicy's flatten) is not supported")
        keys = [k.split(".") for k in state if isinstance(k, str) and k.startswith("mlp_extractor.policy_net.")]
        if any(len(k) != 4 or not k[2].isdigit() for k in keys):
            raise ValueError(f"{name}: unexpected mlp_extractor.policy_net keys in policy.pth")
        hidden = sorted({int(k[2]) for k in keys})
        layers = []
        for i in hidden:
            pre = f"mlp_extractor.policy_net.{i}"
            layers += [_linear(_tensor(name, state, f"{pre}.weight", 2), _tensor(name, state, f"{pre}.bias", 1)), act()]
        if "action_net.weight" not in state:
            raise ValueError(f"{name}: no action_net in policy.pth")
        layers.append(_linear(_tensor(name, state, "action_net.weight", 2), _tensor(name, state, "action_net.bias", 1)))
        net = torch.nn.Sequential(*layers).eval()
        try:
            net(torch.zeros(1, layers[0].in_features))
        except RuntimeError as e:
            raise ValueError(f"{name}: the policy network's layer shapes do not chain ({e})") from None
        return net

    def __call__(self, obs) -> np.ndarray:
        import torch

        with torch.no_grad():
            y = self.net(torch.from_numpy(self.map.model_input(obs)[None])).double().numpy()[0]
        return self.map.command(np.clip(y, self.low, self.high))


class RslRlController:
    """An rsl_rl ``OnPolicyRunner`` checkpoint (``model_<it>.pt``: ``actor_state_dict`` of an
    ``MLPModel``) as a controller: its empirical observation normaliser ((x - mean) / (std + eps),
    eps 1e-2 as rsl_rl's ``EmpiricalNormalization``), its MLP and the Gaussian's deterministic
    output (the mean), through ``obs_map`` (which should not normalise again).

    Read with ``torch.load(weights_only=True)``: tensors and plain values only, never code (rsl_rl's
    own loader unpickles). The activation is not in the checkpoint: give the one it was trained
    with (``"ELU"``, rsl_rl's and this library's default)."""

    def __init__(self, path: str | Path, obs_map: ObservationMap | None = None, activation: str = "ELU",
                 eps: float = 1e-2):  # fmt: skip
        import torch

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"rsl_rl checkpoint not found: {path}")
        try:
            ck = torch.load(str(path), map_location="cpu", weights_only=True)
        except Exception as e:  # noqa: BLE001 - a pickle with code in it, or no checkpoint at all
            raise ValueError(f"{path.name}: not a plain rsl_rl checkpoint ({type(e).__name__}: {e})") from e
        if not isinstance(ck, dict) or not isinstance(ck.get("actor_state_dict"), dict):
            raise ValueError(f"{path.name}: no actor_state_dict (an rsl_rl OnPolicyRunner checkpoint has one)")
        if not hasattr(torch.nn, activation):
            raise ValueError(f"RslRlController: unknown activation {activation!r} (a torch.nn class name, e.g. 'ELU')")
        sd = ck["actor_state_dict"]
        _finite_state(path.name, sd)
        keys = [k.split(".") for k in sd if isinstance(k, str) and k.startswith("mlp.") and k.endswith(".weight")]
        if any(len(k) != 3 or not k[1].isdigit() for k in keys):
            raise ValueError(f"{path.name}: unexpected mlp.* keys in actor_state_dict")
        idx = sorted({int(k[1]) for k in keys})
        if not idx:
            raise ValueError(f"{path.name}: the actor has no mlp.* layers")
        layers = []
        for n, i in enumerate(idx):
            lin = _linear(_tensor(path.name, sd, f"mlp.{i}.weight", 2), _tensor(path.name, sd, f"mlp.{i}.bias", 1))
            layers += [lin] if n == len(idx) - 1 else [lin, getattr(torch.nn, activation)()]
        self.net = torch.nn.Sequential(*layers).eval()
        width = self.net[0].in_features
        try:
            self.net(torch.zeros(1, width))
        except RuntimeError as e:
            raise ValueError(f"{path.name}: the actor's layer shapes do not chain ({e})") from None
        self.mean = self.std = None
        if ("obs_normalizer._mean" in sd) != ("obs_normalizer._std" in sd):
            raise ValueError(f"{path.name}: the observation normaliser has a mean or a std, not both")
        if "obs_normalizer._mean" in sd:
            self.mean = sd["obs_normalizer._mean"].double().reshape(-1).numpy()
            self.std = sd["obs_normalizer._std"].double().reshape(-1).numpy()
            if self.mean.shape != (width,) or self.std.shape != (width,) or (self.std < 0).any():
                raise ValueError(f"{path.name}: the observation normaliser must have {width} means and {width} stds >= 0")
        if not (math.isfinite(eps) and eps > 0):
            raise ValueError(f"RslRlController: eps must be finite and > 0, got {eps}")
        self.eps, self.iteration = float(eps), ck.get("iter")
        self.map = obs_map if obs_map is not None else ObservationMap()
        self.map.check_outputs(path.name, self.net[-1].out_features)
        if width != len(self.map.inputs):
            raise ValueError(f"{path.name}: the actor reads {width} inputs, the map gives {len(self.map.inputs)}")

    def __call__(self, obs) -> np.ndarray:
        import torch

        x = self.map.model_input(obs).astype(np.float64)
        if self.mean is not None:
            x = (x - self.mean) / (self.std + self.eps)
        with torch.no_grad():
            y = self.net(torch.from_numpy(x.astype(np.float32))[None]).double().numpy()[0]
        return self.map.command(y)

