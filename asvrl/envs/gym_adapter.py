"""A single-env gymnasium view of :class:`ASVEnv` (``asvrl/KingfisherCapture-v0``).

torchrl's own ``register_gym`` keeps the batch dimension and its reset does not seed through
``gymnasium.Env.reset``, so ``gymnasium.utils.env_checker.check_env`` rejects it; this adapter
drops the batch dimension and passes the checker.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDict

from asvrl.envs.asv_env import ASVEnv
from asvrl.spec import TaskParams, VesselParams

__all__ = ["KingfisherCaptureGym"]


class KingfisherCaptureGym(gym.Env):
    """Stage-1 capture task for one boat, with numpy observations and actions.

    Observation: ``float32[8]`` ``[a_L, a_R, u, v, r, cos beta, sin beta, d]``.
    Action: ``float32[2]`` thruster commands in [-1, 1].
    ``info`` carries the true ``pose``, ``velocity``, ``goal`` and the unweighted ``reward_terms``.
    ``reset(options={"pose": ..., "velocity": ..., "goal": ...})`` sets the start state.
    """

    metadata = {"render_modes": []}

    def __init__(self, vessel: VesselParams | None = None, task: TaskParams | None = None):
        self._env = ASVEnv(num_envs=1, vessel=vessel, task=task, seed=0)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(8,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._td: TensorDict | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._env.set_seed(seed)
        inp = None
        if options:
            inp = TensorDict(batch_size=[1])
            for k, val in options.items():
                inp["init", k] = torch.as_tensor(np.asarray(val, dtype=np.float32)).reshape(1, -1)
        self._td = self._env.reset(inp)
        return self._td["observation"][0].numpy().copy(), self._info(self._td)

    def step(self, action):
        if self._td is None:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (2,):
            raise ValueError(f"action must have shape (2,), got {a.shape}")
        self._td["action"] = torch.from_numpy(a).reshape(1, 2)
        nxt = self._env.step(self._td)["next"]
        self._td = nxt.exclude("reward", "done", "terminated", "truncated")
        obs = nxt["observation"][0].numpy().copy()
        return (
            obs,
            float(nxt["reward"][0, 0]),
            bool(nxt["terminated"][0, 0]),
            bool(nxt["truncated"][0, 0]),
            self._info(nxt),
        )

    @staticmethod
    def _info(td: TensorDict) -> dict[str, Any]:
        info = {k: td[k][0].numpy().copy() for k in ("pose", "velocity", "goal")}
        info["reward_terms"] = {k: float(v[0, 0]) for k, v in td["reward_terms"].items()}
        return info
