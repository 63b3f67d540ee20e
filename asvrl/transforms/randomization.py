"""Domain randomization (training) and fixed dynamics perturbations (conditions 08, 09)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.envs.transforms import Transform

from asvrl.transforms._common import make_generator

__all__ = ["DomainRandomizationConfig", "DomainRandomization", "DynamicsPerturbation"]


@dataclass
class DomainRandomizationConfig:
    """Ranges of the paper's domain randomization (uniform; defaults from the paper's text).

    Per reset:
        thrust_gain: multiplier of each thruster's thrust.
        initial_command: the command both thrusters start from (rate-limiter state).
        initial_surge: u at reset [m/s] (paper U[-0.7, 0.7]; authors' code U[0, 0.7]).
        initial_yaw_rate: r at reset [rad/s].
        cog_y_offset: lateral CoG offset [m], drawn around the nominal value every reset.
        force_x, force_y: constant external body force [N]; torque_z: moment [N m].
    Per step (uniform +-):
        obs_position_noise [m], obs_heading_noise [rad] on the measured pose,
        action_noise on the commands the thrusters receive.
    """

    thrust_gain: tuple[float, float] = (0.9, 1.1)
    initial_command: tuple[float, float] = (-0.35, 0.35)
    initial_surge: tuple[float, float] = (-0.7, 0.7)
    initial_yaw_rate: tuple[float, float] = (-1.0, 1.0)
    cog_y_offset: tuple[float, float] = (-0.05, 0.05)
    force_x: tuple[float, float] = (-0.3, 0.3)
    force_y: tuple[float, float] = (-0.3, 0.3)
    torque_z: tuple[float, float] = (-0.3, 0.3)
    obs_position_noise: float = 0.03
    obs_heading_noise: float = 0.025
    action_noise: float = 0.025

    def __post_init__(self) -> None:
        for name in ("thrust_gain", "initial_command", "initial_surge", "initial_yaw_rate",
                     "cog_y_offset", "force_x", "force_y", "torque_z"):  # fmt: skip
            lo, hi = getattr(self, name)
            if lo > hi:
                raise ValueError(f"{name}: low {lo} > high {hi}")
        for name in ("obs_position_noise", "obs_heading_noise", "action_noise"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0")

    @classmethod
    def authors_code(cls) -> DomainRandomizationConfig:
        """The authors' final training code: no observation or action noise, u0 ~ U[0, 0.7]."""
        return replace(cls(), initial_surge=(0.0, 0.7), obs_position_noise=0.0, obs_heading_noise=0.0,
                       action_noise=0.0)  # fmt: skip


def _nominal(transform: Transform, td: TensorDictBase, key: str) -> torch.Tensor:
    """The value a lower transform already chose for ``("params", key)``, else the nominal one."""
    val = td.get(("params", key), None)
    if val is not None:
        return val
    base = transform.parent.base_env
    if not hasattr(base, "nominal_param"):
        raise TypeError(f"{type(transform).__name__} needs an ASVEnv base env, got {type(base).__name__}")
    return base.nominal_param(key)


def _device(transform: Transform, td: TensorDictBase) -> torch.device:
    return td.device if td.device is not None else transform.parent.device


def _reset_input(transform: Transform, td: TensorDictBase | None) -> TensorDictBase:
    parent = transform.parent
    if td is None:
        return TensorDict(batch_size=parent.batch_size, device=parent.device)
    return td


class DomainRandomization(Transform):
    """The paper's domain randomization, every range a :class:`DomainRandomizationConfig` field.

    At every reset (for the envs being reset) it draws thrust gains, the initial command, the
    initial surge speed and yaw rate, a lateral CoG offset around the nominal CoG (never
    accumulated across resets) and a constant external wrench, and hands them to the base env as
    ``("params", k)`` / ``("init", k)`` reset entries. At every step it adds uniform noise to the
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
        self._gen: torch.Generator | None = None

    def _g(self, device) -> torch.Generator:
        if self._gen is None or self._gen.device != torch.device(device):
            self._gen = make_generator(self._seed, device)
        return self._gen

    def _reset_env_preprocess(self, tensordict):
        td = _reset_input(self, tensordict)
        c, shape, dev = self.cfg, td.batch_size, _device(self, td)
        u = torch.rand((*shape, 9), generator=self._g(dev), device=dev).unbind(-1)

        def draw(i: int, lo_hi) -> torch.Tensor:
            return lo_hi[0] + (lo_hi[1] - lo_hi[0]) * u[i]

        cog = _nominal(self, td, "cog")
        td.set(("params", "cog"), torch.stack((cog[..., 0], cog[..., 1] + draw(0, c.cog_y_offset)), -1))
        td.set(("params", "thrust_gain"), torch.stack((draw(1, c.thrust_gain), draw(2, c.thrust_gain)), -1))
        td.set(("params", "external_wrench"),
               torch.stack((draw(3, c.force_x), draw(4, c.force_y), draw(5, c.torque_z)), -1))  # fmt: skip
        cmd = draw(6, c.initial_command)
        td.set(("init", "prev_action"), torch.stack((cmd, cmd), -1))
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


class DynamicsPerturbation(Transform):
    """Fixed overrides of the vessel's physics at every reset (conditions 08 and 09).

    Each argument left ``None`` keeps the nominal value. Values are absolute.

    Args:
        mass: m [kg]. izz: yaw inertia about the CG [kg m^2].
        cog_x, cog_y: CG position [m].
        surge_quad_damping: D_q of u. sway_quad_damping: D_q of v. yaw_quad_damping: D_q of r.
        thrust_gain: (left, right) multipliers.
        external_wrench: constant (F_x, F_y, M_z).
    """

    def __init__(self, mass=None, izz=None, cog_x=None, cog_y=None, surge_quad_damping=None,
                 sway_quad_damping=None, yaw_quad_damping=None, thrust_gain=None, external_wrench=None):  # fmt: skip
        super().__init__(in_keys=[], out_keys=[])
        self.overrides = dict(
            mass=mass, izz=izz, cog_x=cog_x, cog_y=cog_y, surge_quad_damping=surge_quad_damping,
            sway_quad_damping=sway_quad_damping, yaw_quad_damping=yaw_quad_damping,
            thrust_gain=thrust_gain, external_wrench=external_wrench,
        )  # fmt: skip
        if mass is not None and mass <= 0:
            raise ValueError(f"mass must be positive, got {mass}")
        if izz is not None and izz <= 0:
            raise ValueError(f"izz must be positive, got {izz}")

    def _reset_env_preprocess(self, tensordict):
        td = _reset_input(self, tensordict)
        o, shape, dev = self.overrides, td.batch_size, _device(self, td)

        def full(x, trailing=()):
            return torch.as_tensor(x, dtype=torch.float32, device=dev).expand(*shape, *trailing).clone()

        for key in ("mass", "izz"):
            if o[key] is not None:
                td.set(("params", key), full(o[key]))
        if o["cog_x"] is not None or o["cog_y"] is not None:
            cog = _nominal(self, td, "cog").clone()
            for i, k in enumerate(("cog_x", "cog_y")):
                if o[k] is not None:
                    cog[..., i] = o[k]
            td.set(("params", "cog"), cog)
        damp = [o["surge_quad_damping"], o["sway_quad_damping"], o["yaw_quad_damping"]]
        if any(x is not None for x in damp):
            dq = _nominal(self, td, "quadratic_damping").clone()
            for i, x in enumerate(damp):
                if x is not None:
                    dq[..., i] = x
            td.set(("params", "quadratic_damping"), dq)
        if o["thrust_gain"] is not None:
            td.set(("params", "thrust_gain"), full(o["thrust_gain"], (2,)))
        if o["external_wrench"] is not None:
            td.set(("params", "external_wrench"), full(o["external_wrench"], (3,)))
        return td

    def forward(self, tensordict):
        return tensordict
