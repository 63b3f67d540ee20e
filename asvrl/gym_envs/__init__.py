"""The gymnasium surface of stage 1: ``asvrl/KingfisherCapture-v0`` for any condition, single or vector.

``gymnasium.make("asvrl/KingfisherCapture-v0", condition="07-ThrLoE50")`` gives one boat
(:class:`CaptureGymEnv`); ``gymnasium.make_vec("asvrl/KingfisherCapture-v0", num_envs=N,
condition=...)`` gives a gymnasium 1.x :class:`~gymnasium.vector.VectorEnv` backed by the batched
torch stack of :func:`asvrl.transforms.make_env` (:class:`CaptureVectorEnv`). The default
condition is ``"01-Ideal"``, the paper's undisturbed evaluation condition (MCU rate limiter on, no
other disturbance); pass ``condition="train"`` for the paper's training stack.

Observation ``float32[8]`` ``[a_L, a_R, u, v, r, cos beta, sin beta, d]``; action ``float32[2]``
thruster commands in [-1, 1]; reward, termination (d < 0.1 m) and truncation (60 s) as the torch
env. The vector env auto-resets in gymnasium's ``SAME_STEP`` mode (``metadata["autoreset_mode"]``):
a finished env's step returns the first observation of its next episode, and the last one of the
finished episode is in ``info["final_obs"]`` (gymnasium's object array, with the mask
``info["_final_obs"]``) and, as one dense ``[N, 8]`` array, ``info["final_observation"]``.

The single env steps one boat of the torch stack in plain Python (:mod:`asvrl.gym_envs.scalar`: the
stack resets it and lends its generators, so a seeded run is the stack's, key for key) in every
condition without the per-substep limiter ramp (:func:`scalar_supported`), because at N = 1
torch's per-op cost dominates; such a condition runs the torch stack with N = 1.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from asvrl.envs.capture import REWARD_TERMS
from asvrl.gym_envs.scalar import ScalarCapture, scalar_supported
from asvrl.spec import TaskParams, VesselParams
from asvrl.spec.conditions import Condition, get_condition
from asvrl.spec.task import check_start_options

__all__ = ["CaptureGymEnv", "CaptureVectorEnv", "scalar_supported", "DEFAULT_CONDITION"]

#: the condition ``gymnasium.make("asvrl/KingfisherCapture-v0")`` runs without ``condition=``
DEFAULT_CONDITION = "01-Ideal"

#: the observation [a_L, a_R, u, v, r, cos beta, sin beta, d]: the previous commands in [-1, 1]
#: (clipped by the env), cos / sin in [-1, 1], the distance >= 0; the velocities unbounded
_OBS = gym.spaces.Box(np.array([-1, -1, -np.inf, -np.inf, -np.inf, -1, -1, 0], np.float32),
                      np.array([1, 1, np.inf, np.inf, np.inf, 1, 1, np.inf], np.float32), dtype=np.float32)  # fmt: skip
_ACT = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)


def observation_space(condition: Condition) -> gym.spaces.Box:
    """The observation space of a condition: the 8 capture inputs, then, with a range sensor, its
    beams as range / max range in [0, 1]."""
    if condition.ranges is None:
        return _OBS
    b = condition.ranges.num_beams
    return gym.spaces.Box(np.concatenate([_OBS.low, np.zeros(b, np.float32)]),
                          np.concatenate([_OBS.high, np.ones(b, np.float32)]), dtype=np.float32)  # fmt: skip


class CaptureGymEnv(gym.Env):
    """One Kingfisher on the stage-1 capture task under a condition (see the module docstring).

    Args:
        condition: a :class:`~asvrl.spec.conditions.Condition` or registered name (default ``"01-Ideal"``).
        vessel, task: override the vessel and the condition's task.
        scalar: use the plain-Python step (default: wherever :func:`scalar_supported`); ``False``
            forces the torch stack, ``True`` raises where the condition needs it.

    ``info`` carries the ``pose``, ``velocity`` and ``goal`` as the policy sees them (after the
    condition's delay, noise and perception; the true ones where it has none), each unweighted
    reward term as ``reward_<term>`` (flat keys: gymnasium's vector envs and torchrl's ``GymEnv``
    read them as they are) and ``is_success`` (the goal reached: Stable-Baselines3 logs it);
    ``reset(options={"pose": ..., "velocity": ..., "goal": ...})`` sets the start
    state. Episodes end at ``terminated`` or ``truncated``; the next ``reset()`` starts a new one.

    ``render_mode="rgb_array"``: :meth:`render` returns a top-down RGB frame of the true state
    (:class:`asvrl.envs.view.TopDownView`: the boat, its net, its trail, the goal). There is no
    ``"human"`` mode: OpenCV here is the headless build; write the frames with
    :func:`asvrl.envs.view.write_mp4` and watch the file.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, condition: str | Condition = DEFAULT_CONDITION, vessel: VesselParams | None = None,
                 task: TaskParams | None = None, scalar: bool | None = None, render_mode: str | None = None):  # fmt: skip
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self._trail: list[tuple[float, float]] = []
        self._view = None
        self.condition = get_condition(condition)
        self.observation_space, self.action_space = observation_space(self.condition), _ACT
        ok = scalar_supported(self.condition)
        if scalar and not ok:
            raise ValueError(f"condition {self.condition.name!r} needs the torch stack (scalar=False)")
        self.scalar = ok if scalar is None else bool(scalar)
        self._vessel, self._task = vessel or VesselParams(), task or self.condition.task or TaskParams()
        self._core: ScalarCapture | None = None
        self._env = None
        self._td = None
        self._stepped = False

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = {k: np.asarray(v, dtype=np.float64)
                   for k, v in check_start_options(dict(options or {}), ("pose", "velocity", "goal")).items()}
        if self._env is None or seed is not None:
            from asvrl.transforms import make_env

            s = int(self.np_random.integers(0, 2**31 - 1))
            self._env = make_env(self.condition, 1, seed=s, vessel=self._vessel, task=self._task)
            self._core = ScalarCapture(self._env, self._task) if self.scalar else None
        if self._core is not None:
            self._core.reset(options)
            self._stepped = True
            obs, info = self._core.obs.copy(), {**self._core.info({k: 0.0 for k in REWARD_TERMS}), "is_success": False}
        else:
            if options:
                self._env.base_env.set_reset_state(
                    **{k: torch.as_tensor(v, dtype=torch.float32).reshape(1, -1) for k, v in options.items()})
            self._td = self._env.reset()
            obs, info = self._td["observation"][0].numpy().copy(), {**self._info_td(self._td), "is_success": False}
        if self.render_mode is not None:  # the trail is only for render(): no state copy otherwise
            self._trail = [tuple(self._true()[0][:2])]
            self._view = None
        return obs, info

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a}")
        if self._core is not None:
            if not self._stepped:
                raise RuntimeError("call reset() before step()")
            reward, term, trunc, terms = self._core.step(a)
            out = (self._core.obs.copy(), float(reward), term, trunc, self._core.info(terms))
        else:
            if self._td is None:
                raise RuntimeError("call reset() before step()")
            self._td["action"] = torch.from_numpy(a).reshape(1, 2)
            nxt = self._env.step(self._td)["next"]  # no auto-reset: reset() starts the next episode, as the fast path
            self._td = nxt.exclude("reward", "done", "terminated", "truncated")
            out = (nxt["observation"][0].numpy().copy(), float(nxt["reward"][0, 0]), bool(nxt["terminated"][0, 0]),
                   bool(nxt["truncated"][0, 0]), self._info_td(nxt))  # fmt: skip
        out[4]["is_success"] = bool(out[4]["reward_success"] > 0)
        if self.render_mode is not None:
            self._trail.append(tuple(self._true()[0][:2]))
        return out

    def _true(self) -> tuple[np.ndarray, np.ndarray]:
        """The true pose (x, y, psi) and goal (x, y) (what :meth:`render` draws)."""
        if self._core is not None:
            return np.asarray(self._core.eta, float), np.asarray(self._core.goal, float)
        st = self._env.base_env.state()
        return st["eta"][0].double().numpy(), st["goal"][0].double().numpy()

    def render(self):
        """The top-down RGB frame ``uint8 [480, 480, 3]`` of the true state (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: make the env with render_mode='rgb_array'")
            return None
        if self._env is None:
            raise RuntimeError("call reset() before render()")
        from asvrl.envs.view import TopDownView

        pose, goal = self._true()
        if self._view is None:  # one window per episode: the start and the goal in view
            start = np.asarray(self._trail[0])
            self._view = TopDownView(center=(start + goal) / 2, half_width_m=max(4.0, 0.6 * float(np.hypot(*(goal - start))) + 2.0),
                                     success_radius=self._task.success_distance)  # fmt: skip
        prev = self._core.policy_prev if self._core is not None else self._td["prev_action"][0].numpy()
        return self._view.frame(pose, goal, self._trail, command=prev, t=(len(self._trail) - 1) * self._task.control_dt)

    @staticmethod
    def _info_td(td) -> dict[str, Any]:
        info = {k: td[k][0].numpy().copy() for k in ("pose", "velocity", "goal")}
        info.update({f"reward_{k}": float(v[0, 0]) for k, v in td["reward_terms"].items()})
        return info


class CaptureVectorEnv(VectorEnv):
    """``num_envs`` boats in one batched torch stack, NumPy in and out (gymnasium 1.x ``VectorEnv``).

    Args:
        num_envs: N.
        condition: as :class:`CaptureGymEnv` (default ``"01-Ideal"``).
        device: torch device of the stack (``"cuda"`` on a GPU machine; NumPy still in and out).
        compile_step: ``ASVEnv(compile_step=True)`` (a fused step; ~10 s to compile once).
        vessel, task: overrides, as :func:`asvrl.transforms.make_env`.

    ``reset(seed=s)`` rebuilds the stack with seed ``s`` (the env and every transform generator),
    so a seeded reset reproduces the whole run. ``info`` of a step holds ``final_obs`` /
    ``_final_obs`` (gymnasium's ``SAME_STEP`` convention), ``final_observation`` (dense ``[N, 8]``,
    the pre-reset observation of every env), the single env's keys batched (``pose``, ``velocity``,
    ``goal`` ``[N, .]`` as seen before any reset, ``reward_<term>`` ``[N]``, ``is_success`` ``[N]``)
    and ``success`` (``is_success`` by its older name).
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, condition: str | Condition = DEFAULT_CONDITION, device: str = "cpu",
                 compile_step: bool = False, vessel: VesselParams | None = None,
                 task: TaskParams | None = None, max_episode_steps: int | None = None):  # fmt: skip
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if max_episode_steps is not None:  # gymnasium's make_vec passes the registered limit: the episode length
            if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, int) or max_episode_steps < 1:
                raise ValueError(f"max_episode_steps must be an integer >= 1, got {max_episode_steps!r}")
            base = task if task is not None else TaskParams()
            task = replace(base, episode_length_s=max_episode_steps * base.control_dt)
        self.num_envs = num_envs
        self.condition = get_condition(condition)
        self.single_observation_space, self.single_action_space = observation_space(self.condition), _ACT
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(_ACT, num_envs)
        self._kw = dict(device=device, vessel=vessel, task=task, compile_step=compile_step)
        self._env, self._td = None, None

    def _build(self, seed: int | None) -> None:
        from asvrl.transforms import make_env

        if seed is None:
            seed = int(np.random.SeedSequence().generate_state(1)[0] % (2**31 - 1))
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        if seed >= 2**63:  # any seed gymnasium's single env takes; torch's generators stop at 2**63
            seed = int(np.random.SeedSequence(int(seed)).generate_state(1, np.uint64)[0] % 2**63)
        self._env = make_env(self.condition, self.num_envs, seed=int(seed), **self._kw)

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None):
        if isinstance(seed, (list, tuple)):
            seed = seed[0] if seed else None  # one stack, one seed: the first one seeds it all
        if options:
            raise ValueError("CaptureVectorEnv.reset takes no options; set start states on .torch_env")
        if self._env is None or seed is not None:
            self._build(seed)
        self._td = self._env.reset()
        return self._td["observation"].cpu().numpy(), {}

    @property
    def torch_env(self):
        """The underlying torchrl stack (built by the first ``reset``)."""
        return self._env

    def step(self, actions):
        if self._td is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions, dtype=np.float32)
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2), got {a.shape}")
        self._td["action"] = torch.from_numpy(a).to(self._env.device)
        full, self._td = self._env.step_and_maybe_reset(self._td)
        nxt = full["next"]
        term = nxt["terminated"].squeeze(-1).cpu().numpy()
        trunc = nxt["truncated"].squeeze(-1).cpu().numpy()
        final = nxt["observation"].cpu().numpy()
        success = nxt["reward_terms", "success"].squeeze(-1).cpu().numpy() > 0
        # the single env's keys, batched (pose, velocity, goal as seen; each reward term; is_success), and the vector's own
        info: dict[str, Any] = {**{k: nxt[k].cpu().numpy() for k in ("pose", "velocity", "goal")},
                                **{f"reward_{k}": v.squeeze(-1).cpu().numpy() for k, v in nxt["reward_terms"].items()},
                                "is_success": success, "final_observation": final, "success": success}  # fmt: skip
        done = term | trunc
        if done.any():
            objs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done):
                objs[i] = final[i]
            info["final_obs"], info["_final_obs"] = objs, done
        return (self._td["observation"].cpu().numpy(), nxt["reward"].squeeze(-1).cpu().numpy(), term, trunc, info)

    def close_extras(self, **kwargs):
        self._env, self._td = None, None
