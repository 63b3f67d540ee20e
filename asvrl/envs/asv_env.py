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
from asvrl.geometry.rays import hull_clearance, ray_cast
from asvrl.spec import PARAM_KEYS, TaskParams, VesselParams
from asvrl.spec.obstacles import FAR
from asvrl.spec.vessel import HULL_FOOTPRINT

__all__ = ["ASVEnv", "PARAM_KEYS", "capture_step", "CaptureState", "CapturePhysics", "OBSTACLE_TERMS"]

_INIT_KEYS: dict[str, int] = {"pose": 3, "velocity": 3, "goal": 2, "prev_action": 2}
#: reset entries ``("obstacles", k)`` of an env with obstacle slots: discs [N, K, 3], segments [N, M, 4]
_OBSTACLE_KEYS: dict[str, int] = {"discs": 3, "segments": 4}
#: the reward terms an env with obstacle slots adds (weights ``RewardWeights.collision`` and ``.proximity``)
OBSTACLE_TERMS: tuple[str, ...] = ("collision", "proximity")


class ASVEnv(NativeAutoReset, EnvBase):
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

    **Obstacles** (``obstacle_slots=(K, M)``, or ``task.obstacles`` set): each env holds up to K
    discs and M wall segments (:mod:`asvrl.spec.obstacles`), drawn at every reset from
    ``task.obstacles`` (a :class:`~asvrl.spec.obstacles.LayoutSampler`) or given as reset entries
    ``("obstacles", "discs")`` [N, K, 3] and ``("obstacles", "segments")`` [N, M, 4] (padded with
    :meth:`~asvrl.spec.obstacles.ObstacleLayout.padded`; :meth:`set_reset_state` takes them too).
    The hull footprint (1.35 m x 0.98 m) touching one ends the episode (``terminated``, with
    ``collision`` true; no success that step). Such an env adds ``clearance`` [N, 1] (the hull's
    distance to the nearest obstacle [m]), ``collision`` [N, 1] and the reward terms of
    :data:`OBSTACLE_TERMS`; :meth:`ranges` casts range beams from the true pose (what
    :class:`~asvrl.transforms.RangeBeams` reads). Without slots nothing of this exists: the paper's
    task, its keys and its reward are unchanged.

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
        self.obstacle_slots = self._slots(obstacle_slots)
        k_slots, m_slots = self.obstacle_slots
        self._discs = torch.zeros(n, k_slots, 3, **f32)
        self._discs[..., :2] = FAR
        self._segments = torch.full((n, m_slots, 4), FAR, **f32)
        self._np_rng = None
        self.compiled = bool(compile_step)
        # one graph per flow combination; ~10 s to compile the first step of each
        self._kernel = torch.compile(capture_step, dynamic=False) if compile_step else capture_step
        # the obstacle geometry too: fused, the 32-beam cast at N = 4096 runs ~13x faster on a CPU
        self._cast = torch.compile(ray_cast, dynamic=False) if compile_step and self.has_obstacles else ray_cast
        self._clear = torch.compile(hull_clearance, dynamic=False) if compile_step and self.has_obstacles else hull_clearance
        self._make_specs()
        if seed is None:
            seed = int(torch.empty((), dtype=torch.int64).random_().item())
        self.set_seed(seed)

    def _slots(self, slots) -> tuple[int, int]:
        sampler = self.task.obstacles
        if slots is None:
            return (sampler.max_discs, sampler.max_segments) if sampler is not None else (0, 0)
        if (isinstance(slots, (str, bytes)) or len(slots) != 2
                or not all(isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in slots)):  # fmt: skip
            raise ValueError(f"obstacle_slots must be two integers >= 0 (discs, segments), got {slots!r}")
        if sampler is not None and (slots[0] < sampler.max_discs or slots[1] < sampler.max_segments):
            raise ValueError(f"obstacle_slots {tuple(slots)} hold fewer than task.obstacles draws "
                             f"({sampler.max_discs}, {sampler.max_segments})")  # fmt: skip
        return int(slots[0]), int(slots[1])

    @property
    def has_obstacles(self) -> bool:
        """Whether this env holds obstacle slots (and so its collision keys and terms)."""
        return sum(self.obstacle_slots) > 0

    def obstacles(self) -> tuple[torch.Tensor, torch.Tensor]:
        """Copies of the current layouts: discs ``[N, K, 3]`` and segments ``[N, M, 4]`` (world)."""
        return self._discs.clone(), self._segments.clone()

    def ranges(self, angles: torch.Tensor, max_range: float, rows: torch.Tensor | None = None) -> torch.Tensor:
        """True ranges ``[N, B]`` [m] of beams at body angles ``angles [B]`` from the true pose to
        the nearest obstacle, ``max_range`` where none is within it (``rows``: only those envs, ``[R, B]``)."""
        if rows is None:
            return self._cast(self._eta, angles.to(self.device), self._discs, self._segments, float(max_range))
        return ray_cast(self._eta[rows], angles.to(self.device), self._discs[rows], self._segments[rows], float(max_range))

    def clearance(self) -> torch.Tensor:
        """The hull's distance ``[N]`` [m] to the nearest obstacle (<= 0: touching; inf: none)."""
        return self._clear(self._eta, self._discs, self._segments, *HULL_FOOTPRINT)

    # ------------------------------------------------------------------ specs and params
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

    @property
    def reward_term_names(self) -> tuple[str, ...]:
        """The terms under ``reward_terms``: the paper's seven, and :data:`OBSTACLE_TERMS` with obstacles."""
        return REWARD_TERMS + OBSTACLE_TERMS if self.has_obstacles else REWARD_TERMS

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

    def _reset_obstacles(self, given: TensorDictBase, mask: torch.Tensor) -> None:
        """The layouts of the rows being reset: given as reset entries, else drawn from
        ``task.obstacles`` around each start and goal (a NumPy generator seeded from the env's own),
        else open water; a start whose hull touches an obstacle is refused."""
        import numpy as np

        (k_slots, m_slots), dev = self.obstacle_slots, self.device
        rows = mask.nonzero().flatten()  # only these are drawn and checked (partial resets come nearly every step)
        r = len(rows)
        if r == 0:
            return
        sampler = self.task.obstacles
        discs = torch.zeros(r, k_slots, 3, device=dev)
        discs[..., :2] = FAR
        segs = torch.full((r, m_slots, 4), FAR, device=dev)
        if sampler is not None:
            seed = int(torch.randint(0, 2**62, (), generator=self.rng, device=dev))
            start = self._start[rows].cpu().double().numpy()
            d_np, s_np = sampler.sample(np.random.default_rng(seed), self._goal[rows].cpu().double().numpy() - start)
            d_np[..., :2] += np.where(d_np[..., 2:3] > 0, start[:, None, :], 0.0)
            s_np += np.where(s_np[..., :1] < FAR / 2, np.tile(start, 2)[:, None, :], 0.0)
            discs[:, : d_np.shape[1]] = torch.as_tensor(d_np, dtype=torch.float32, device=dev)
            segs[:, : s_np.shape[1]] = torch.as_tensor(s_np, dtype=torch.float32, device=dev)
        for key, width in _OBSTACLE_KEYS.items():
            val = given.get(("obstacles", key), None)
            if val is None:
                continue
            val = self._check_entry(("obstacles", key), val, (k_slots if key == "discs" else m_slots, width), mask)[rows]
            if key == "discs":
                if bool((val[..., 2] < 0).any()):
                    raise ValueError("reset entry ('obstacles', 'discs') has a negative radius")
                discs = val
            else:
                segs = val
        clear = hull_clearance(self._eta[rows], discs, segs, *HULL_FOOTPRINT)
        if bool((clear <= 0).any()):
            bad = rows[clear <= 0]
            raise ValueError(f"the start of env(s) {bad[:8].tolist()} is inside an obstacle (the hull touches it at reset)")
        self._discs = self._discs.index_copy(0, rows, discs)
        self._segments = self._segments.index_copy(0, rows, segs)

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
            w = self.task.rewards
            clear = self.clearance()
            hit = clear <= 0
            near = (1.0 - clear / w.proximity_margin).clamp_min(0.0)
            # a collision ends the episode and is never a success (the bonus that step is taken back)
            reward = reward + w.collision * hit + w.proximity * near - w.success * (hit & (k["success"] > 0))
            terms["success"] = torch.where(hit, 0.0, k["success"]).unsqueeze(-1)
            terms.update(collision=hit.float().unsqueeze(-1), proximity=near.unsqueeze(-1))
            terminated, truncated = terminated | hit, truncated & ~hit
            out.update(clearance=clear.unsqueeze(-1), collision=hit.unsqueeze(-1))
        out["reward_terms"] = self._td(terms)
        terminated, truncated = terminated.unsqueeze(-1), truncated.unsqueeze(-1)
        out.update(reward=reward.unsqueeze(-1), terminated=terminated, truncated=truncated,
                   done=terminated | truncated)  # fmt: skip
        return self._td(out)
