"""Gymnasium interface of the twin: ``asvrl/KingfisherTwin-v0``."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from asvrl.envs.twin.episode import observation_from
from asvrl.envs.twin.sim import KingfisherTwin
from asvrl.spec.task import check_start_options
from asvrl.spec.twin import TwinConfig

__all__ = ["KingfisherTwinEnv"]


class KingfisherTwinEnv(gym.Env):
    """The twin as a gymnasium env with stage 1's observation (8) and action (2).

    A step is one control period (0.1 s). The goal is a world point (``options["goal"]`` at reset,
    or relative to the start pose via ``options["goal_range"]``/``["goal_bearing"]``, else random as
    in training). Reward: distance progress d(t-1) - d(t) (an evaluation env; the training reward
    lives in stage 1). Terminated when the true distance falls below ``success_distance``,
    truncated after ``episode_length_s``; a capsize or a submersion terminates with
    ``info["failure"]`` naming it. ``info`` carries the true state, the measured state and the
    applied thrust.
    """

    metadata = {"render_modes": []}

    def __init__(self, config: TwinConfig | None = None, success_distance: float = 0.1, episode_length_s: float = 60.0):
        self.twin = KingfisherTwin(config)
        self.success_distance, self.max_steps = success_distance, int(round(episode_length_s / self.twin.cfg.control_dt))
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(8,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.goal = np.zeros(2)
        self.prev = np.zeros(2)

    def _true_distance(self) -> float:
        e = self.twin.state.eta
        return math.hypot(self.goal[0] - e[0], self.goal[1] - e[1])

    def _obs(self) -> np.ndarray:
        m = self.twin.measured()
        return observation_from(m["pose"], m["velocity"], self.goal, self.prev)

    def _info(self) -> dict[str, Any]:
        s, m = self.twin.state, self.twin.measured()
        return {"eta": s.eta.copy(), "nu": s.nu.copy(), "t": s.t, "measured_pose": m["pose"], "measured_velocity": m["velocity"],
                "attitude": m["attitude"], "thrust": self.twin.thrust.copy(), "mcu_output": self.twin.mcu_output.copy(),
                "goal": self.goal.copy(), "failure": self.twin.failure}  # fmt: skip

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        o = check_start_options(dict(options or {}), ("pose", "velocity", "command", "goal", "goal_range", "goal_bearing"))
        o = {k: (v[0] if k in ("goal_range", "goal_bearing") else v) for k, v in o.items()}
        twin_seed = int(self.np_random.integers(0, 2**31 - 1))
        pose = np.asarray(o.get("pose", (0.0, 0.0, self.np_random.uniform(-math.pi, math.pi))), dtype=float)
        velocity = np.asarray(o.get("velocity", (0.0, 0.0, 0.0)), dtype=float)
        self.prev = np.asarray(o.get("command", (0.0, 0.0)), dtype=float)
        self.twin.reset(pose=pose, velocity=velocity, command=self.prev, seed=twin_seed)
        if "goal" in o:
            self.goal = np.asarray(o["goal"], dtype=float)
        else:
            rng_ = o.get("goal_range", self.np_random.uniform(1.0, 10.0))
            brg = o.get("goal_bearing", self.np_random.uniform(-math.pi, math.pi))
            self.goal = pose[:2] + rng_ * np.array([math.cos(pose[2] + brg), math.sin(pose[2] + brg)])
        self._d_prev, self._steps = self._true_distance(), 0
        return self._obs(), self._info()

    def step(self, action):
        a = np.asarray(action, dtype=float)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise ValueError(f"action must be a finite array of shape (2,), got {a}")
        a = np.clip(a, -1.0, 1.0)
        self.twin.step(a)
        self.prev = a
        self._steps += 1
        d = self._true_distance()
        reward, self._d_prev = self._d_prev - d, d
        info = self._info()
        terminated = d < self.success_distance or self.twin.failure is not None
        return self._obs(), float(reward), terminated, self._steps >= self.max_steps and not terminated, info
