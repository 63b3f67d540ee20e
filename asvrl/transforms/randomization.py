"""Domain randomization (training) and fixed dynamics perturbations (conditions 08, 09).

How reset contributions compose (any order of the two transforms gives the same parameters): each
parameter of the next episode is ``(absolute or nominal) * factor + offset``, where
:class:`DynamicsPerturbation` sets absolute values (``("params", k)``), and
:class:`DomainRandomization` multiplies factors (``("param_factor", k)``: thrust gains) and adds
offsets (``("param_offset", k)``: the lateral CoG, the external wrench). Factors multiply and
offsets add across transforms; two transforms setting the same absolute value is an error. The
base env (:class:`~asvrl.envs.ASVEnv`) applies the formula at reset.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs.transforms import Transform

from asvrl.spec import PARAM_KEYS
from asvrl.spec.conditions import DomainRandomizationConfig, check_dynamics
from asvrl.transforms._common import OwnGenerator

__all__ = ["DomainRandomizationConfig", "DomainRandomization", "DynamicsPerturbation"]


def contribute(td: TensorDictBase, group: str, key: str, value: torch.Tensor) -> None:
    """Adds one transform's reset contribution to ``td`` (see the module docstring)."""
    old = td.get((group, key), None)
    if old is None:
        td.set((group, key), value)
    elif group == "param_factor":
        td.set((group, key), old * value)
    elif group == "param_offset":
        td.set((group, key), old + value)
    else:
        raise ValueError(f"two transforms set the absolute value of {key!r} at reset; combine them into one")


def _base(transform: Transform):
    base = transform.parent.base_env
    if not hasattr(base, "nominal_param"):
        raise TypeError(f"{type(transform).__name__} needs an ASVEnv base env, got {type(base).__name__}")
    return base


def _device(transform: Transform, td: TensorDictBase) -> torch.device:
    return td.device if td.device is not None else transform.parent.device


def _reset_input(transform: Transform, td: TensorDictBase | None) -> TensorDictBase:
    parent = transform.parent
    if td is None:
        return TensorDict(batch_size=parent.batch_size, device=parent.device)
    return td


class DomainRandomization(OwnGenerator, Transform):
    """The paper's domain randomization, every range a :class:`DomainRandomizationConfig` field.

    At every reset (for the envs being reset) it draws thrust-gain factors, the initial command
    (only in ``initial_command_mode="shared_observed"``: by default the stack's
    :class:`~asvrl.transforms.ActuatorRateLimit` draws one per thruster), the initial surge speed and yaw rate, a lateral CoG offset and an external-wrench offset
    (around the nominal, or around a :class:`DynamicsPerturbation`'s values, in either order; never
    accumulated across resets), and hands them to the base env as ``("param_factor", k)``,
    ``("param_offset", k)`` and ``("init", k)`` reset entries. At every step it adds uniform noise to the
    measured pose and to the commands the thrusters receive (new tensors: the policy's ``action``
    is untouched).

    Args:
        cfg: ranges (paper text by default; ``DomainRandomizationConfig.authors_code()``).
        seed: seed of the transform's own generator.
    """

    def __init__(self, cfg: DomainRandomizationConfig | None = None, seed: int | None = None):
        super().__init__(in_keys=["pose"], out_keys=["pose"], in_keys_inv=["action"], out_keys_inv=["action"])
        self.cfg = cfg if cfg is not None else DomainRandomizationConfig()
        self._seed = seed

    def _reset_env_preprocess(self, tensordict):
        td = _reset_input(self, tensordict)
        c, shape, dev = self.cfg, td.batch_size, _device(self, td)
        u = torch.rand((*shape, 9), generator=self._g(dev), device=dev).unbind(-1)

        def draw(i: int, lo_hi) -> torch.Tensor:
            return lo_hi[0] + (lo_hi[1] - lo_hi[0]) * u[i]

        zero = torch.zeros_like(u[0])
        contribute(td, "param_offset", "cog", torch.stack((zero, draw(0, c.cog_y_offset)), -1))
        contribute(td, "param_factor", "thrust_gain", torch.stack((draw(1, c.thrust_gain), draw(2, c.thrust_gain)), -1))
        contribute(td, "param_offset", "external_wrench",
                   torch.stack((draw(3, c.force_x), draw(4, c.force_y), draw(5, c.torque_z)), -1))  # fmt: skip
        if c.initial_command_mode == "shared_observed":
            cmd = draw(6, c.initial_command)
            td.set(("init", "prev_action"), torch.stack((cmd, cmd), -1))
        # "per_thruster": the rate limiter draws each thruster's initial command itself (its own
        # state); the observation's previous-action slot stays at the reset's (zero)
        u0, r0 = draw(7, c.initial_surge), draw(8, c.initial_yaw_rate)
        td.set(("init", "velocity"), torch.stack((u0, torch.zeros_like(u0), r0), -1))
        return td

    def _pose_noise(self, pose: torch.Tensor) -> torch.Tensor:
        c = self.cfg
        if c.obs_position_noise == 0 and c.obs_heading_noise == 0:
            return pose
        amp = torch.tensor([c.obs_position_noise, c.obs_position_noise, c.obs_heading_noise], device=pose.device)
        noise = (2 * torch.rand(pose.shape, generator=self._g(pose.device), device=pose.device) - 1) * amp
        return pose + noise

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        if self.cfg.action_noise > 0 and "action" in tensordict.keys():
            a = tensordict.get("action")
            n = 2 * torch.rand(a.shape, generator=self._g(a.device), device=a.device) - 1
            tensordict.set("action", a + self.cfg.action_noise * n)
        return tensordict

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        next_tensordict.set("pose", self._pose_noise(next_tensordict.get("pose")))
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        tensordict_reset.set("pose", self._pose_noise(tensordict_reset.get("pose")))
        return tensordict_reset

    def forward(self, tensordict):
        return tensordict


_ALIASES = {
    "cog_x": ("cog", 0), "cog_y": ("cog", 1),
    "surge_quad_damping": ("quadratic_damping", 0), "sway_quad_damping": ("quadratic_damping", 1),
    "yaw_quad_damping": ("quadratic_damping", 2),
}  # fmt: skip


def dynamics_overrides(**kwargs) -> dict[str, list | float]:
    """Overrides by :data:`PARAM_KEYS` name from keywords that may use the component aliases
    (``cog_x``, ``cog_y``, ``surge/sway/yaw_quad_damping``); ``None`` entries keep the nominal."""
    out: dict[str, list | float] = {}
    for k, v in kwargs.items():
        if v is None:
            continue
        if k in _ALIASES:
            key, i = _ALIASES[k]
            vec = out.setdefault(key, [None] * PARAM_KEYS[key][0])
            vec[i] = v
        elif k in PARAM_KEYS:
            if PARAM_KEYS[k] and isinstance(out.get(k), list):
                raise ValueError(f"{k!r} given both whole and by component")
            out[k] = list(v) if PARAM_KEYS[k] else v
        else:
            raise KeyError(f"unknown dynamics override {k!r}; known: {list(PARAM_KEYS)} and {list(_ALIASES)}")
    return out


class DynamicsPerturbation(Transform):
    """Fixed absolute overrides of the vessel's physics at every reset (conditions 08 and 09).

    Keywords are the :data:`PARAM_KEYS` (``mass``, ``izz``, ``cog``, ``linear_damping``,
    ``quadratic_damping``, ``thrust_gain``, ``external_wrench``; a vector's ``None`` entries keep
    the nominal value) or the component aliases ``cog_x``, ``cog_y``, ``surge_quad_damping``,
    ``sway_quad_damping``, ``yaw_quad_damping``. Values are absolute; a :class:`DomainRandomization`
    in the same stack adds its offsets and factors on top, in either order. Non-finite values,
    a non-positive mass or inertia and negative damping or gains raise ``ValueError``.

    Examples:
        >>> DynamicsPerturbation(mass=41.25, cog_y=-0.10, surge_quad_damping=25.89).overrides
        {'mass': 41.25, 'cog': [None, -0.1], 'quadratic_damping': [25.89, None, None]}
    """

    def __init__(self, **overrides):
        super().__init__(in_keys=[], out_keys=[])
        self.overrides = dynamics_overrides(**overrides)
        check_dynamics(self.overrides)

    def _reset_env_preprocess(self, tensordict):
        td = _reset_input(self, tensordict)
        shape, dev = td.batch_size, _device(self, td)
        for key, val in self.overrides.items():
            if PARAM_KEYS[key] == ():
                value = torch.full(shape, float(val), dtype=torch.float32, device=dev)
            else:
                value = _base(self).nominal_param(key).to(dev).clone().expand(*shape, len(val)).clone()
                for i, x in enumerate(val):
                    if x is not None:
                        value[..., i] = float(x)
            contribute(td, "params", key, value)
        return td

    def forward(self, tensordict):
        return tensordict
