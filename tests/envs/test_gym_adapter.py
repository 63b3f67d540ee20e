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


def test_the_twins_reset_options_are_checked_naming_the_entry():
    import pytest

    env = gym.make("asvrl/KingfisherTwin-v0").unwrapped
    for opts, match in (({"velocity": [1e20, 0, 0]}, "reset option 'velocity' must lie within"),
                        ({"pose": [0, 0]}, "reset option 'pose' must be 3 finite"),
                        ({"command": [2.0, 0.0]}, "reset option 'command' must lie within"),
                        ({"goal_range": -3.0}, "reset option 'goal_range' must lie within .* be > 0"),
                        ({"goal_bearing": float("nan")}, "reset option 'goal_bearing' must be 1 finite"),
                        ({"heading": 1.0}, "unknown reset options \\['heading'\\]")):  # fmt: skip
        with pytest.raises(ValueError, match=match):
            env.reset(seed=0, options=opts)
    obs, _ = env.reset(seed=0, options={"pose": [0, 0, 0], "goal_range": 4.0, "goal_bearing": 0.0})
    assert np.isfinite(obs).all() and abs(obs[7] - 4.0) < 0.5
