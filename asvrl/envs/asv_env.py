"""Stage 1: the batched, TensorDict-native Kingfisher point-goal capture environment."""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from asvrl.envs import dynamics as fd
from asvrl.envs.autoreset import NativeAutoReset
from asvrl.envs.capture import (
    REWARD_TERMS,
    CapturePhysics,
    CaptureState,
    capture_observation_from,
    capture_step,
    goal_in_body,
    reward_bearing,
)
from asvrl.envs.obstacles import _OBSTACLE_KEYS, OBSTACLE_TERMS, ObstacleSlots
from asvrl.spec import PARAM_KEYS, TaskParams, VesselParams

__all__ = ["ASVEnv", "PARAM_KEYS", "capture_step", "CaptureState", "CapturePhysics", "OBSTACLE_TERMS"]

_INIT_KEYS: dict[str, int] = {"pose": 3, "velocity": 3, "goal": 2, "prev_action": 2}


class ASVEnv(ObstacleSlots, NativeAutoReset, EnvBase):
    """Batched planar Kingfisher capture task (stage 1 of the paper's two-stage methodology).

    The vessel follows the 3-DOF Fossen model of :mod:`asvrl.envs.dynamics`, integrated with
    semi-implicit Euler at ``task.physics_dt`` for ``task.decimation`` substeps per policy step
    (10 Hz policy). Each episode starts at the origin with a heading U[-pi, pi] (``task.spawn_heading``) and a goal at
    range U[1, 10] m and bearing U[-pi, pi] from the start pose; reaching d < 0.1 m terminates
    with success, 60 s truncates.

    =================  ========  ===================================================
    key                shape     meaning
    =================  ========  ===================================================
    ``action``         [N, 2]    thruster commands (left, right) in [-1, 1]
    ``pose``           [N, 3]    measured world (x, y, psi) (a copy of the true pose)
    ``velocity``       [N, 3]    measured body (u, v, r)
    ``goal``           [N, 2]    measured world goal (x, y)
    ``prev_action``    [N, 2]    the policy's previous action
    ``observation``    [N, 8]    ``[a_L, a_R, u, v, r, cos beta, sin beta, d]``
    ``reward_terms``   [N, 1]s   the seven unweighted terms, by name (for logging)
    ``reward``         [N, 1]    sum of the weighted terms
    ``terminated``     [N, 1]    success (d < success_distance); with ``task.first_approach``
                                 also the first crossing of the goal line (a miss)
    ``truncated``      [N, 1]    time limit
    =================  ========  ===================================================

    Optional step inputs (read from the tensordict passed to ``step``, held over the period;
    :class:`~asvrl.transforms.WaterCurrent` and :class:`~asvrl.transforms.Wind` provide them):

    =================  ========  ===================================================
    ``current``        [N, 2]    world water velocity (x, y) [m/s] (damping on nu_r)
    ``wind``           [N, 2]    world air velocity [m/s] (``vessel.windage`` loads)
    ``goal_velocity``  [N, 2]    world velocity of the goal [m/s] (a drifting bottle)
    =================  ========  ===================================================

    The measurements stay over ground (``velocity`` is nu, what the RTK measures).

    **Obstacles** (``obstacle_slots=(K, M)`` or ``task.obstacles``; :mod:`asvrl.envs.obstacles`): up
    to K discs and M wall segments per env, drawn at each reset from ``task.obstacles`` or given as
    reset entries ``("obstacles", "discs" | "segments")`` [N, K, 3] / [N, M, 4] (or via
    :meth:`set_reset_state`). The 1.35 m x 0.98 m hull touching one ends the episode
    (``terminated``, ``collision``, no success); such an env adds ``clearance`` [N, 1],
    ``collision`` [N, 1], the terms of :data:`OBSTACLE_TERMS` and :meth:`ranges` (beams from the
    true pose). Without slots the paper's task, its keys and its reward are unchanged.

    Start states and per-env physics are chosen at reset through optional entries of the reset
    tensordict (only rows being reset are read): ``("init", k)`` for k in ``pose``, ``velocity``,
    ``goal``, ``prev_action`` and, for k in :data:`PARAM_KEYS`, ``("params", k)`` (absolute),
    ``("param_factor", k)`` and ``("param_offset", k)``: the episode runs on
    ``(absolute or nominal) * factor + offset``. Parameters not given return to the nominal
    ``VesselParams`` at every reset (randomization never accumulates). Non-finite entries, a
    non-positive mass or inertia, negative damping or thrust gains raise ``ValueError``.
    Through a ``TransformedEnv`` (which filters reset inputs) use :meth:`set_reset_state`.

    Commands outside [-1, 1] saturate at full scale, as the ESC does; a non-finite command raises
    ``ValueError`` naming the envs (it would poison the state for the rest of the episode).

    Args:
        num_envs: batch size N.
        device: torch device; everything stays on it, ``_step`` makes no host syncs.
        seed: seed of the env's own ``torch.Generator`` (random when ``None``).
        vessel: vessel parameters (Kingfisher defaults).
        task: timing, goal distribution and reward weights.
        compile_step: run the step's arithmetic (:func:`capture_step`) through ``torch.compile`` as
            one fused kernel (the same model up to float rounding; the first step of each flow
            combination compiles for ~10 s; needs a C++ compiler on a CPU). (torchrl's own
            ``compile=`` kwarg compiles its generic step chain instead and bypasses the native
            auto-reset.)

    Examples:
        >>> env = ASVEnv(num_envs=4, seed=0)
        >>> td = env.rollout(10)
        >>> td["next", "observation"].shape
        torch.Size([4, 10, 8])
    """

    batch_locked = True

    def __init__(
        self,
        num_envs: int = 1,
        device: str | torch.device = "cpu",
        seed: int | None = None,
        vessel: VesselParams | None = None,
        task: TaskParams | None = None,
        compile_step: bool = False,
        obstacle_slots: tuple[int, int] | None = None,
    ):
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        super().__init__(device=torch.device(device), batch_size=torch.Size([num_envs]))
        self.vessel = vessel if vessel is not None else VesselParams()
        self.task = task if task is not None else TaskParams()
        self.num_envs = num_envs
        n, dev = num_envs, self.device
        f32 = dict(dtype=torch.float32, device=dev)
        self._table = torch.tensor(self.vessel.thrusters.table_array(), **f32)
        self._thruster_xy = torch.tensor(self.vessel.thrusters.positions, **f32)
        self._windage = fd.windage_coefficients(self.vessel.windage)
        self._nominal = self._nominal_params()
        self._params = self._nominal.clone()
        self._params_nominal = True  # every row's parameters are the nominal ones
        self._coef = self._coefficients()
        self._eta = torch.zeros(n, 3, **f32)
        self._nu = torch.zeros(n, 3, **f32)
        self._goal = torch.zeros(n, 2, **f32)
        self._prev_action = torch.zeros(n, 2, **f32)
        self._d_prev = torch.zeros(n, **f32)
        self._cos_beta_prev = torch.zeros(n, **f32)
        self._steps = torch.zeros(n, dtype=torch.int64, device=dev)
        self._start = torch.zeros(n, 2, **f32)  # episode start position (the first-approach line)
        self._pending: TensorDictBase | None = None
        self.compiled = bool(compile_step)
        # one graph per flow combination; ~10 s to compile the first step of each
        self._kernel = torch.compile(capture_step, dynamic=False) if compile_step else capture_step
        self._init_obstacles(obstacle_slots, compile_step)
        self._make_specs()
        if seed is None:
            seed = int(torch.empty((), dtype=torch.int64).random_().item())
        self.set_seed(seed)

    def _make_specs(self) -> None:
        n, dev = self.num_envs, self.device
        self.action_spec = Bounded(-1.0, 1.0, shape=(n, 2), device=dev)
        terms = Composite(
            {k: Unbounded(shape=(n, 1), device=dev) for k in self.reward_term_names}, shape=(n,), device=dev
        )
        extra = {}
        if self.has_obstacles:
            extra = dict(clearance=Unbounded(shape=(n, 1), device=dev),
                         collision=Categorical(2, shape=(n, 1), dtype=torch.bool, device=dev))  # fmt: skip
        self.observation_spec = Composite(
            pose=Unbounded(shape=(n, 3), device=dev),
            velocity=Unbounded(shape=(n, 3), device=dev),
            goal=Unbounded(shape=(n, 2), device=dev),
            prev_action=Bounded(-1.0, 1.0, shape=(n, 2), device=dev),
            observation=Unbounded(shape=(n, 8), device=dev),
            reward_terms=terms,
            **extra,
            shape=(n,),
            device=dev,
        )
        self.reward_spec = Unbounded(shape=(n, 1), device=dev)
        self.done_spec = Composite(
            done=Categorical(2, shape=(n, 1), dtype=torch.bool, device=dev),
            terminated=Categorical(2, shape=(n, 1), dtype=torch.bool, device=dev),
            truncated=Categorical(2, shape=(n, 1), dtype=torch.bool, device=dev),
            shape=(n,),
            device=dev,
        )

    def _nominal_params(self) -> TensorDict:
        v, n, dev = self.vessel, self.num_envs, self.device

        def rep(x) -> torch.Tensor:
            t = torch.as_tensor(x, dtype=torch.float32, device=dev)
            return t.expand(n, *t.shape).clone()

        return TensorDict(
            mass=rep(v.mass),
            izz=rep(v.izz),
            cog=rep(v.cog[:2]),
            linear_damping=rep(v.planar_linear_damping),
            quadratic_damping=rep(v.planar_quadratic_damping),
            thrust_gain=rep(v.thrust_gain),
            external_wrench=rep((0.0, 0.0, 0.0)),
            batch_size=[n],
            device=dev,
        )

    def _coefficients(self) -> fd.PlanarCoefficients:
        p = self._params
        return fd.planar_coefficients(
            p["mass"], p["izz"], p["cog"][:, 0].contiguous(), p["cog"][:, 1].contiguous(),
            p["linear_damping"], p["quadratic_damping"],
        )  # fmt: skip

    def nominal_params(self) -> TensorDict:
        """A copy of the nominal per-env parameters ``[N]`` (see :data:`PARAM_KEYS`)."""
        return self._nominal.clone()

    def nominal_param(self, key: str) -> torch.Tensor:
        """The nominal ``[N, ...]`` tensor of one parameter (read-only view; do not modify)."""
        return self._nominal[key]

    @property
    def params(self) -> TensorDict:
        """A copy of the per-env physical parameters in use."""
        return self._params.clone()

    def state(self) -> TensorDict:
        """A copy of the true state: ``eta`` [N, 3], ``nu`` [N, 3], ``goal`` [N, 2]."""
        return TensorDict(
            eta=self._eta.clone(), nu=self._nu.clone(), goal=self._goal.clone(),
            batch_size=self.batch_size, device=self.device,
        )  # fmt: skip

    @property
    def last_command(self) -> torch.Tensor:
        """The (saturated) command the thrusters received at the last step, ``[N, 2]``."""
        return self._prev_action.clone()

    _SNAPSHOT = ("_eta", "_nu", "_goal", "_prev_action", "_d_prev", "_cos_beta_prev", "_steps", "_start", "_discs",
                 "_segments")  # fmt: skip

    def state_dict_full(self) -> dict:
        """Everything needed to continue exactly: true state, parameters and generator state."""
        out = {k: getattr(self, k).clone() for k in self._SNAPSHOT}
        out["params"] = self._params.to_dict()
        out["rng"] = self.rng.get_state()
        return out

    def load_state_dict_full(self, state: dict) -> None:
        """Restores :meth:`state_dict_full` (shapes must match this env)."""
        for k in self._SNAPSHOT:
            if k == "_start" and k not in state:  # a snapshot from before first_approach: episodes began at reset poses
                state = {**state, k: self._start}
            if k in ("_discs", "_segments") and k not in state:  # a snapshot from before obstacles: open water
                state = {**state, k: getattr(self, k)}
            if state[k].shape != getattr(self, k).shape:
                raise ValueError(f"snapshot {k} has shape {tuple(state[k].shape)}, env has {tuple(getattr(self, k).shape)}")
            setattr(self, k, state[k].to(self.device).clone())
        for k, v in state["params"].items():
            self._params.set_(k, v.to(self.device))
        self._params_nominal = False
        self._coef = self._coefficients()
        self.rng.set_state(state["rng"])

    def set_reset_state(self, env_mask: torch.Tensor | None = None, **entries) -> None:
        """Queues start states or parameters for the next reset of the envs in ``env_mask``.

        Keyword names are the ``init`` keys (``pose``, ``velocity``, ``goal``, ``prev_action``),
        the :data:`PARAM_KEYS` and, with obstacle slots, ``discs`` and ``segments``; values are ``[N, ...]`` tensors (rows outside the mask are
        ignored). Consumed by the next reset; useful through a ``TransformedEnv``.
        """
        n = self.num_envs
        mask = torch.ones(n, dtype=torch.bool, device=self.device) if env_mask is None else env_mask
        td = TensorDict(batch_size=[n], device=self.device)
        for k, val in entries.items():
            group = "init" if k in _INIT_KEYS else "params" if k in PARAM_KEYS else "obstacles" if k in _OBSTACLE_KEYS else None
            if group is None:
                raise KeyError(f"unknown reset entry {k!r}; use {list(_INIT_KEYS)}, {list(PARAM_KEYS)} or {list(_OBSTACLE_KEYS)}")
            val = torch.as_tensor(val, dtype=torch.float32, device=self.device)
            if not bool(torch.isfinite(val).all()):
                raise ValueError(f"set_reset_state: {k} is not finite")
            td[group, k] = val
        td["mask"] = mask.to(self.device).reshape(n)
        self._pending = td

    # ------------------------------------------------------------------ torchrl hooks
    def _set_seed(self, seed: int | None) -> None:
        self.rng = torch.Generator(device=self.device)
        self.rng.manual_seed(int(seed) if seed is not None else 0)

    def _rand(self, *shape: int, low: float = 0.0, high: float = 1.0) -> torch.Tensor:
        u = torch.rand(*shape, generator=self.rng, device=self.device)
        return low + (high - low) * u

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        n, task = self.num_envs, self.task
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict["_reset"].reshape(n)
        else:
            mask = torch.ones(n, dtype=torch.bool, device=self.device)
        given = tensordict if tensordict is not None else TensorDict(batch_size=[n])
        if self._pending is not None:
            pend, self._pending = self._pending, None
            pmask = pend.pop("mask") & mask
            merged = given.clone(False)
            for key in pend.keys(True, True):
                old = merged.get(key, None)
                new = pend[key]
                if old is not None:
                    new = torch.where(pmask.view(-1, *[1] * (new.dim() - 1)), new, old)
                elif not pmask.all():
                    raise ValueError("a queued reset entry without a value for every env needs a full mask")
                merged.set(key, new)
            given = merged

        # fresh episode: start at the origin, heading U[task.spawn_heading] (the paper: U[-pi, pi]),
        # goal relative to the start pose
        heading = self._rand(n, low=task.spawn_heading[0], high=task.spawn_heading[1])
        eta0 = torch.stack((torch.zeros_like(heading), torch.zeros_like(heading), heading), -1)
        rng_ = self._rand(n, low=task.goal_range[0], high=task.goal_range[1])
        brg = self._rand(n, low=task.goal_bearing[0], high=task.goal_bearing[1])
        goal0 = torch.stack((rng_ * torch.cos(heading + brg), rng_ * torch.sin(heading + brg)), -1)
        init = {
            "pose": eta0,
            "velocity": torch.zeros_like(self._nu),
            "goal": goal0,
            "prev_action": torch.zeros_like(self._prev_action),
        }
        for k, width in _INIT_KEYS.items():
            val = given.get(("init", k), None)
            if val is not None:
                init[k] = self._check_entry(("init", k), val, (width,), mask)

        params, changed = self._reset_params(given, mask)
        m = mask.unsqueeze(-1)
        self._eta = torch.where(m, init["pose"], self._eta)
        self._nu = torch.where(m, init["velocity"], self._nu)
        self._goal = torch.where(m, init["goal"], self._goal)
        self._start = torch.where(m, init["pose"][:, :2], self._start)
        self._prev_action = torch.where(m, init["prev_action"], self._prev_action)
        self._steps = torch.where(mask, torch.zeros_like(self._steps), self._steps)
        if self.has_obstacles:
            self._reset_obstacles(given, mask)
        if changed or not self._params_nominal:  # else: every row stays nominal, nothing to write
            for k, val in params.items():
                old = self._params[k]
                self._params.set_(k, torch.where(mask.view(-1, *[1] * (old.dim() - 1)), val, old))
            self._coef = self._coefficients()
            self._params_nominal = not changed and bool(mask.all())
        d, beta_bow = goal_in_body(self._eta, self._goal)
        beta = reward_bearing(beta_bow, self._nu, task.rewards.bearing_reference)
        self._d_prev = torch.where(mask, d, self._d_prev)
        self._cos_beta_prev = torch.where(mask, torch.cos(beta), self._cos_beta_prev)

        zeros = torch.zeros(n, 1, device=self.device)
        out = self._measurements(d, beta_bow)
        out["reward_terms"] = TensorDict(
            {k: zeros for k in self.reward_term_names}, batch_size=[n], device=self.device
        )
        false = torch.zeros(n, 1, dtype=torch.bool, device=self.device)
        out.update({"done": false, "terminated": false, "truncated": false.clone()})
        if self.has_obstacles:
            out.update(clearance=self.clearance().unsqueeze(-1), collision=false.clone())
        return out

    def _check_entry(self, key, val: torch.Tensor, trailing: tuple[int, ...], mask: torch.Tensor) -> torch.Tensor:
        expected = (self.num_envs, *trailing)
        if tuple(val.shape) != expected:
            raise ValueError(f"reset entry {key} has shape {tuple(val.shape)}, expected {expected}")
        val = val.to(device=self.device, dtype=torch.float32)
        bad = ~torch.isfinite(val).reshape(self.num_envs, -1).all(-1) & mask
        if bool(bad.any()):
            raise ValueError(f"reset entry {key} is not finite for env(s) {bad.nonzero().flatten()[:8].tolist()}")
        return val

    #: physical lower bounds checked at every reset: (key, bound, strict)
    _BOUNDS = (("mass", 0.0, True), ("izz", 0.0, True), ("linear_damping", 0.0, False),
               ("quadratic_damping", 0.0, False), ("thrust_gain", 0.0, False))  # fmt: skip

    def _reset_params(self, given: TensorDictBase, mask: torch.Tensor) -> tuple[dict[str, torch.Tensor], set]:
        """Each parameter of the rows being reset: ``(absolute or nominal) * factor + offset``
        from the ``("params" | "param_factor" | "param_offset", k)`` reset entries; validated.
        Also returns the keys that differ from nominal."""
        params, changed = {}, set()
        for k, shape in PARAM_KEYS.items():
            val = given.get(("params", k), None)
            val = self._nominal[k] if val is None else self._check_entry(("params", k), val, shape, mask)
            factor = given.get(("param_factor", k), None)
            if factor is not None:
                val = val * self._check_entry(("param_factor", k), factor, shape, mask)
            offset = given.get(("param_offset", k), None)
            if offset is not None:
                val = val + self._check_entry(("param_offset", k), offset, shape, mask)
            if val is not self._nominal[k]:
                changed.add(k)
            params[k] = val
        bounds = [(k, b, strict) for k, b, strict in self._BOUNDS if k in changed]  # nominal: checked at init
        bad = {k: ((params[k].reshape(self.num_envs, -1) <= b) if strict else (params[k].reshape(self.num_envs, -1) < b)
                   ).any(-1) & mask for k, b, strict in bounds}  # fmt: skip
        if bad and bool(torch.stack(list(bad.values())).any()):  # one host sync for all the bounds
            k, b, strict = next((k, b, st) for k, b, st in bounds if bool(bad[k].any()))
            i = int(bad[k].nonzero()[0])
            raise ValueError(f"parameter {k!r} must be {'>' if strict else '>='} {b} "
                             f"(got {params[k][i].tolist()} for env {i})")  # fmt: skip
        return params, changed

    def _measurements(self, d: torch.Tensor, beta: torch.Tensor) -> TensorDict:
        """The measurement entries and the observation (``d``, ``beta``: the goal's distance and
        bearing from the bow in the current state)."""
        return self._td(self._measurement_entries(capture_observation_from(d, beta, self._nu, self._prev_action)))

    def _measurement_entries(self, obs: torch.Tensor) -> dict[str, torch.Tensor]:
        return {"pose": self._eta.clone(), "velocity": self._nu.clone(), "goal": self._goal.clone(),
                "prev_action": self._prev_action.clone(), "observation": obs}  # fmt: skip

    def _td(self, entries: dict) -> TensorDict:
        """A TensorDict of entries this env built: fresh ``[N, ...]`` tensors on its device (nested
        dicts too), so tensordict's per-key validation has nothing to check (~3 us a key a step)."""
        return TensorDict._new_unsafe(entries, batch_size=self.batch_size, device=self.device)

    #: optional step inputs: world water velocity, air velocity and goal velocity, each [N, 2]
    _FLOW_KEYS = ("current", "wind", "goal_velocity")

    def _raise_not_finite(self, action: torch.Tensor, given: dict) -> None:
        for name, v in (("action", action), *given.items()):
            bad = ~torch.isfinite(v).reshape(self.num_envs, -1).all(-1)
            if bool(bad.any()):
                raise ValueError(f"{name} is not finite for env(s) {bad.nonzero().flatten()[:8].tolist()}")

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        action = tensordict.get("action")
        keys = tensordict.keys()
        flow = {k: (tensordict.get(k) if k in keys else None) for k in self._FLOW_KEYS}
        given = {k: v for k, v in flow.items() if v is not None}
        ok = torch.isfinite(action).all()
        for v in given.values():
            ok = ok & torch.isfinite(v).all()
        if not bool(ok):  # one host sync: a NaN would poison the state for good
            self._raise_not_finite(action, given)
        p = self._params
        state = CaptureState(self._eta, self._nu, self._goal, self._start, self._d_prev, self._cos_beta_prev, self._steps)
        physics = CapturePhysics(self._coef, p["thrust_gain"], p["external_wrench"], self._table, self._thruster_xy,
                                 self._windage)  # fmt: skip
        k = self._kernel(action, state, physics, self.task, current=flow["current"], wind=flow["wind"],
                         goal_velocity=flow["goal_velocity"])  # fmt: skip
        # plain tensors, never registered as buffers: skip nn.Module.__setattr__ (~3 us each)
        self.__dict__.update(_eta=k["eta"], _nu=k["nu"], _goal=k["goal"], _prev_action=k["action"],
                             _steps=k["steps"], _d_prev=k["d"], _cos_beta_prev=k["cos_beta"])  # fmt: skip
        out = self._measurement_entries(capture_observation_from(k["d"], k["beta_bow"], self._nu, self._prev_action))
        terms = {name: k[name].unsqueeze(-1) for name in REWARD_TERMS}
        reward, terminated, truncated = k["reward"], k["terminated"], k["truncated"]
        if self.has_obstacles:
            reward, terminated, truncated = self._obstacle_step(k["success"], terms, out, reward, terminated, truncated)
        out["reward_terms"] = self._td(terms)
        terminated, truncated = terminated.unsqueeze(-1), truncated.unsqueeze(-1)
        out.update(reward=reward.unsqueeze(-1), terminated=terminated, truncated=truncated,
                   done=terminated | truncated)  # fmt: skip
        return self._td(out)
