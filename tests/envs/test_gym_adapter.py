import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import check_env

import asvrl.envs  # noqa: F401  (registers the id)


def test_registered_env_passes_gymnasium_checker():
    env = gym.make("asvrl/KingfisherCapture-v0")
    check_env(env.unwrapped, skip_render_check=True)


def test_options_set_start_state_and_step_runs():
    env = gym.make("asvrl/KingfisherCapture-v0").unwrapped
    obs, info = env.reset(seed=0, options={"pose": [0, 0, 0], "goal": [3, 0], "velocity": [0.5, 0, 0]})
    np.testing.assert_allclose(obs, [0, 0, 0.5, 0, 0, 1, 0, 3], atol=1e-6)
    obs, reward, term, trunc, info = env.step(np.array([0.5, 0.5], dtype=np.float32))
    assert obs.shape == (8,) and obs[7] < 3.0 and not term and not trunc
    assert {"reward_energy", "reward_success"} <= set(info)
