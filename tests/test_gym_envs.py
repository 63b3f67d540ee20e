"""The gymnasium surface: make / make_vec for any condition, the checkers, the scalar single-env
step against the torch stack, and SAME_STEP autoreset."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import asvrl.envs  # noqa: F401  (registers the ids)
from asvrl.envs import TaskParams
from asvrl.gym_envs import CaptureGymEnv, CaptureVectorEnv, scalar_supported
from asvrl.transforms import make_env

ID = "asvrl/KingfisherCapture-v0"


@pytest.mark.parametrize("condition", ["01-Ideal", "03-NoRateLim", "07-ThrLoE50", "train"])
def test_make_passes_the_gymnasium_checker(condition):
    env = gym.make(ID, condition=condition)
    assert env.unwrapped.condition.name == condition
    check_env(env.unwrapped, skip_render_check=True)


def test_default_condition_is_the_ideal_evaluation_condition_with_the_scalar_step():
    env = gym.make(ID).unwrapped
    assert env.condition.name == "01-Ideal" and env.condition.rate_limit == 1.0 and env.scalar
    assert not gym.make(ID, condition="07-ThrLoE50").unwrapped.scalar
    with pytest.raises(ValueError, match="torch stack"):
        CaptureGymEnv("07-ThrLoE50", scalar=True)


@pytest.mark.parametrize("condition", ["01-Ideal", "03-NoRateLim"])
@pytest.mark.parametrize("reference", ["heading", "course"])
def test_scalar_step_matches_the_torch_stack(condition, reference):
    from asvrl.envs import RewardWeights

    task = TaskParams(rewards=RewardWeights(bearing_reference=reference), first_approach=reference == "course")
    start = {"pose": [0.5, -0.2, 0.3], "velocity": [0.2, 0.05, -0.1], "goal": [4.0, 2.5]}
    scalar = CaptureGymEnv(condition, task=task)
    stack = CaptureGymEnv(condition, task=task, scalar=False)
    assert scalar.scalar and not stack.scalar
    o1, _ = scalar.reset(seed=0, options=start)
    o2, _ = stack.reset(seed=0, options=start)
    np.testing.assert_allclose(o1, o2, atol=1e-5)
    rng = np.random.default_rng(0)
    for i in range(120):
        a = rng.uniform(-1.2, 1.2, 2).astype(np.float32) if i % 3 else np.array([0.9, 0.7], np.float32)
        r1, r2 = scalar.step(a), stack.step(a)
        np.testing.assert_allclose(r1[0], r2[0], atol=2e-4, rtol=1e-4)
        assert r1[1] == pytest.approx(r2[1], abs=2e-4)
        assert r1[2:4] == r2[2:4]
        for k, v in r1[4]["reward_terms"].items():
            assert v == pytest.approx(r2[4]["reward_terms"][k], abs=2e-4), k
        if r1[2] or r1[3]:
            break


def test_scalar_supported_matches_the_conditions_without_disturbance():
    from asvrl.spec.conditions import CONDITIONS

    assert {n for n, c in CONDITIONS.items() if scalar_supported(c)} == {"01-Ideal", "03-NoRateLim"}


def test_bad_input_raises_naming_it():
    env = gym.make(ID).unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3, np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0], np.float32))
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"heading": 1.0})
    with pytest.raises(ValueError, match="'goal'"):
        env.reset(options={"goal": [1.0]})


def test_make_vec_is_a_same_step_vector_env_over_the_torch_stack():
    venv = gym.make_vec(ID, num_envs=6, condition="train")
    assert isinstance(venv.unwrapped, CaptureVectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    assert venv.observation_space.shape == (6, 8) and venv.action_space.shape == (6, 2)
    obs, info = venv.reset(seed=3)
    assert obs.shape == (6, 8) and obs.dtype == np.float32 and venv.observation_space.contains(obs)
    venv.action_space.seed(0)
    a = venv.action_space.sample()
    o, r, te, tr, inf = venv.step(a)
    assert o.shape == (6, 8) and r.shape == (6,) and te.dtype == bool and tr.dtype == bool
    # a seeded reset reproduces the run
    o1, _ = venv.reset(seed=3)
    np.testing.assert_array_equal(o1, obs)
    np.testing.assert_array_equal(venv.step(a)[0], o)
    venv.close()


def test_vector_env_autoreset_returns_the_next_episode_and_keeps_the_final_observation():
    task = TaskParams(episode_length_s=0.5)
    venv = CaptureVectorEnv(4, condition="01-Ideal", task=task)
    obs, _ = venv.reset(seed=0)
    for _ in range(5):
        o, r, te, tr, info = venv.step(np.full((4, 2), 0.8, np.float32))
    assert tr.all() and info["_final_obs"].all()
    final = np.stack(list(info["final_obs"]))
    np.testing.assert_array_equal(final, info["final_observation"])
    # the final observation is where the boats got to; the returned one a fresh start (prev action 0)
    assert (final[:, :2] > 0).all() and (o[:, :2] == 0).all()
    assert (o[:, 2:5] == 0).all() and not (final[:, 2] == 0).any()  # at rest again vs under way


def test_vector_env_equals_the_torch_stack_it_wraps():
    venv = CaptureVectorEnv(5, condition="05-ThrLoE10")
    obs, _ = venv.reset(seed=11)
    env = make_env("05-ThrLoE10", 5, seed=11)
    td = env.reset()
    np.testing.assert_array_equal(obs, td["observation"].numpy())
    rng = np.random.default_rng(1)
    for _ in range(30):
        a = rng.uniform(-1, 1, (5, 2)).astype(np.float32)
        o, r, te, tr, _ = venv.step(a)
        td["action"] = torch.from_numpy(a)
        full, td = env.step_and_maybe_reset(td)
        np.testing.assert_array_equal(o, td["observation"].numpy())
        np.testing.assert_array_equal(r, full["next", "reward"].squeeze(-1).numpy())


def test_the_vector_env_takes_every_seed_the_single_env_takes():
    import gymnasium as gym

    v = gym.make_vec("asvrl/KingfisherCapture-v0", num_envs=2)
    a, _ = v.reset(seed=2**64)  # before: "Overflow when unpacking long long"
    b, _ = v.reset(seed=2**64)
    np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="non-negative integer"):
        v.reset(seed=-1)


def test_import_asvrl_alone_registers_the_ids_with_their_episode_length():
    """Issue 30, item 4: ``import asvrl`` is enough for gym.make; spec.max_episode_steps is the
    60 s episode; make_vec's max_episode_steps sets the vector env's episode length."""
    import subprocess
    import sys

    code = ("import asvrl, gymnasium as gym\n"
            "e = gym.make('asvrl/KingfisherCapture-v0')\n"
            "print(e.spec.max_episode_steps, gym.spec('asvrl/KingfisherTwin-v0').max_episode_steps)\n")  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["600", "600"]
    import gymnasium as gym
    import numpy as np

    import asvrl  # noqa: F401

    v = gym.make_vec("asvrl/KingfisherCapture-v0", num_envs=2, max_episode_steps=5)
    v.reset(seed=0)
    trunc = [v.step(np.zeros((2, 2), np.float32))[3] for _ in range(5)]
    assert not any(t.any() for t in trunc[:4]) and trunc[4].all()
