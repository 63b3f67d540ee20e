"""The gymnasium surface: make / make_vec for any condition, the checkers, the scalar single-env
step against the torch stack, and SAME_STEP autoreset."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

import asvrl.envs  # noqa: F401  (registers the ids)
from asvrl.envs import TaskParams
from asvrl.envs.capture import REWARD_TERMS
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
    assert gym.make(ID, condition="07-ThrLoE50").unwrapped.scalar and gym.make(ID, condition="20-CurWind").unwrapped.scalar
    from dataclasses import replace

    from asvrl.spec.conditions import CONDITIONS

    ramp = replace(CONDITIONS["01-Ideal"], name="ramped", rate_limit_substeps=True)
    assert not CaptureGymEnv(ramp).scalar
    with pytest.raises(ValueError, match="torch stack"):
        CaptureGymEnv(ramp, scalar=True)


def _pilot(obs):
    """Steers to hold the goal about 17 deg to the left (sin beta = 0.3; more right thrust turns
    left): in the camera's view, never dead ahead where the bearing terms have their cusp."""
    s = float(obs[6]) - 0.3
    return np.array([0.8 - 0.4 * s, 0.8 + 0.4 * s])


def _same_run(a_env, b_env, episodes, rng, options=None, atol=3e-4):
    """Steps both envs with the same actions; every output agrees (float32 stack vs float64 Python)."""
    o1, i1 = a_env.reset(seed=3, options=options)
    o2, i2 = b_env.reset(seed=3, options=options)
    np.testing.assert_allclose(o1, o2, atol=1e-5)
    ended = 0
    for ep in range(episodes):
        if ep:
            o1, _ = a_env.reset(options=options)
            o2, _ = b_env.reset(options=options)
            np.testing.assert_allclose(o1, o2, atol=1e-5)
        for i in range(600):
            a = rng.uniform(-1.2, 1.2, 2) if i % 4 == 0 else _pilot(o1)
            r1, r2 = a_env.step(a.astype(np.float32)), b_env.step(a.astype(np.float32))
            np.testing.assert_allclose(r1[0], r2[0], atol=atol, rtol=1e-4, err_msg=f"episode {ep} step {i}")
            assert r1[1] == pytest.approx(r2[1], abs=atol)
            assert r1[2:4] == r2[2:4], (ep, i)
            for k in ("pose", "velocity", "goal"):
                np.testing.assert_allclose(r1[4][k], r2[4][k], atol=atol, err_msg=k)
            assert set(r1[4]) == set(r2[4]) == {"pose", "velocity", "goal", "is_success", *(f"reward_{k}" for k in REWARD_TERMS)}
            assert r1[4]["is_success"] == r2[4]["is_success"] == (r1[2] and r1[4]["reward_success"] > 0)
            for k in REWARD_TERMS:
                assert r1[4][f"reward_{k}"] == pytest.approx(r2[4][f"reward_{k}"], abs=atol), k
            o1 = r1[0]
            if r1[2] or r1[3]:
                ended += 1
                break
    assert ended == episodes


@pytest.mark.parametrize("condition", ["01-Ideal", "04-LDandNRL", "14-CombPertStr", "20-CurWind", "train",
                                       "train-current"])  # fmt: skip
def test_scalar_step_is_the_torch_stack_key_for_key(condition):
    """Same seed, same actions, two episodes: the plain-Python step draws the stack's own random
    numbers (start states, domain randomization, camera noise, the MCU's initial command).

    Every transform of the evaluation and training conditions is in one of these: the delay and
    the missing rate limit (04), loss of effectiveness, dynamics perturbation and 50 px camera
    noise together (14), a fixed current and wind (20), the paper's domain randomization (train)
    and randomized flow (train-current)."""
    fast, stack = CaptureGymEnv(condition), CaptureGymEnv(condition, scalar=False)
    assert fast.scalar and not stack.scalar
    _same_run(fast, stack, 2, np.random.default_rng(0))


def test_scalar_step_keeps_each_thruster_on_its_own_table():
    """A boat whose right thruster has its own (weaker, asymmetric) table: the plain-Python step
    reads each side's table, as the stack does (the default boat's tables are equal, so a step
    that reads the left one twice passes every other test)."""
    from dataclasses import replace

    from asvrl.spec import VesselParams

    v = VesselParams()
    right = tuple(0.6 * x if x < 0 else 0.8 * x for x in v.thrusters.table)
    boat = replace(v, thrusters=replace(v.thrusters, table_right=right))
    fast, stack = CaptureGymEnv("01-Ideal", vessel=boat), CaptureGymEnv("01-Ideal", vessel=boat, scalar=False)
    assert fast.scalar
    _same_run(fast, stack, 1, np.random.default_rng(2))


def test_the_camera_sees_the_goal_in_the_matched_runs():
    """The pilot of the matched runs keeps the goal in view, so the camera's frames (and the
    perception noise of 14-CombPertStr) are compared, not only their absence."""
    env = CaptureGymEnv("14-CombPertStr")
    o, _ = env.reset(seed=3)
    rng, seen = np.random.default_rng(0), []
    for i in range(300):
        a = rng.uniform(-1.2, 1.2, 2) if i % 4 == 0 else _pilot(o)
        o, _, term, trunc, info = env.step(a.astype(np.float32))
        seen.append(info["goal"].copy())
        if term or trunc:
            break
    assert len({tuple(np.round(g, 6)) for g in seen}) > 3  # the perceived goal moved with fresh noisy frames


@pytest.mark.parametrize("reference", ["heading", "course"])
def test_scalar_step_matches_the_torch_stack_from_a_given_start(reference):
    from asvrl.envs import RewardWeights

    task = TaskParams(rewards=RewardWeights(bearing_reference=reference), first_approach=reference == "course")
    start = {"pose": [0.5, -0.2, 0.3], "velocity": [0.2, 0.05, -0.1], "goal": [4.0, 2.5]}
    fast, stack = CaptureGymEnv("02-LocDelay", task=task), CaptureGymEnv("02-LocDelay", task=task, scalar=False)
    _same_run(fast, stack, 2, np.random.default_rng(1), options=start)


def test_scalar_supported_is_every_registered_condition_but_the_as_ran_ones():
    from asvrl.spec.conditions import CONDITIONS

    # none ramps its limiter per substep; the authors'-code quirks and the obstacle conditions (range beams,
    # collisions) run on the torch stack only
    unsupported = [k for k, c in CONDITIONS.items() if not scalar_supported(c)]
    assert unsupported == ["train-authors-asran", "train-authors-norate-asran", "train-obstacles", "O1-Beams",
                           "O2-RangeNoise", "O3-RangeDropout", "O4-RangeLatency"]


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
    for scalar in (True, False):  # a finite start no boat has: refused, never NaN observations
        e = CaptureGymEnv("01-Ideal", scalar=scalar)
        for opts, name in (({"velocity": [1e20, 0, 0]}, "velocity"), ({"pose": [3e5, 0, 0]}, "pose"),
                           ({"goal": [0.0, -2e4]}, "goal"), ({"velocity": "fast"}, "velocity")):  # fmt: skip
            with pytest.raises(ValueError, match=f"reset option '{name}' must"):
                e.reset(seed=0, options=opts)
        o, _ = e.reset(seed=0, options={"velocity": [9.0, -9.0, 9.0]})
        assert np.isfinite(o).all() and np.isfinite(e.step(np.zeros(2, np.float32))[0]).all()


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


def test_sync_make_vec_takes_wrappers_and_gymnasiums_next_step_wrappers():
    """Per-env wrappers and NEXT_STEP autoreset: ``vectorization_mode="sync"`` over the fast single env."""
    from gymnasium.vector import AutoresetMode
    from gymnasium.wrappers.vector import NormalizeObservation

    seen = []

    def mark(env):
        seen.append(env)
        return gym.wrappers.ClipAction(env)

    envs = gym.make_vec(ID, num_envs=3, vectorization_mode="sync", wrappers=[mark], condition="train")
    assert len(seen) == 3 and envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    envs = NormalizeObservation(envs)
    obs, _ = envs.reset(seed=0)
    ends = 0
    for _ in range(650):  # past the 600-step time limit: every env ends once and restarts
        obs, _, term, trunc, info = envs.step(np.full((3, 2), 2.0, np.float32))  # clipped to 1 by the wrapper
        ends += int((term | trunc).sum())
        assert np.isfinite(obs).all()
    assert ends >= 3
    assert abs(float(obs.mean())) < 3.0  # normalised by the running statistics


def test_torchrl_gymenv_runs_the_registered_id_with_several_envs():
    from torchrl.envs import GymEnv

    env = GymEnv(f"asvrl:{ID}", num_envs=2)  # "module:id": each worker process imports asvrl first
    td = env.rollout(4)
    assert td.batch_size == (2, 4)
    assert td["next", "observation"].shape == (2, 4, 8)
    assert ("next", "reward_success") in td.keys(True)
    env.close()


@pytest.mark.parametrize("scalar", [True, False])
def test_rgb_array_frames_show_the_boat_where_it_is(scalar):
    """The frame of the true state: the hull's pixels sit at the boat's pose, the goal's ring at
    the goal, both by the view's own world-to-pixel map; a frame per step of an episode."""
    from gymnasium.utils.env_checker import check_env

    from asvrl.envs.view import TopDownView

    env = CaptureGymEnv("01-Ideal", scalar=scalar, render_mode="rgb_array")
    assert env.metadata["render_modes"] == ["rgb_array"] and env.metadata["render_fps"] == 10
    obs, _ = env.reset(seed=0, options={"pose": [0.0, 0.0, 0.0], "velocity": [0.0, 0.0, 0.0], "goal": [4.0, 2.0]})
    frames = [env.render()]
    for _ in range(30):
        obs, *_ = env.step(np.array([0.9, 0.9], np.float32))
        frames.append(env.render())
    assert all(f.shape == (480, 480, 3) and f.dtype == np.uint8 for f in frames)
    pose, goal = env._true()
    view = env._view
    c, r = np.round(view.to_px(pose[:2])).astype(int)
    assert tuple(frames[-1][r, c]) in ((235, 235, 235), (255, 170, 40))  # the hull or its net at the boat's centre
    assert tuple(frames[0][r, c]) not in ((235, 235, 235), (255, 170, 40)) and np.hypot(*pose[:2]) > 1.0  # not there at the start
    gc, gr = np.round(view.to_px(goal + [view.success_radius, 0.0])).astype(int)
    assert np.abs(frames[-1][gr, gc - 1 : gc + 2].astype(int) - (240, 70, 70)).sum(-1).min() < 60  # the goal's ring
    assert isinstance(view, TopDownView) and not np.array_equal(frames[0], frames[-1])
    with pytest.raises(ValueError, match="render_mode must be one of"):
        CaptureGymEnv(render_mode="human")
    check_env(CaptureGymEnv(scalar=scalar, render_mode="rgb_array"), skip_render_check=False)


def test_observations_stay_in_the_bounded_space_and_both_envs_share_info_keys():
    env = CaptureGymEnv("14-CombPertStr")
    assert env.observation_space.low[[0, 1, 5, 6, 7]].tolist() == [-1, -1, -1, -1, 0]
    o, info0 = env.reset(seed=1)
    rng = np.random.default_rng(1)
    for _ in range(400):
        o, _, term, trunc, info = env.step(rng.uniform(-1.5, 1.5, 2).astype(np.float32))
        assert env.observation_space.contains(o), o
        if term or trunc:
            o, _ = env.reset()
    venv = gym.make_vec(ID, num_envs=3, condition="14-CombPertStr")
    venv.reset(seed=0)
    _, _, _, _, vinfo = venv.step(np.zeros((3, 2), np.float32))
    assert set(info) <= set(vinfo) and set(info0) == set(info)
    assert vinfo["pose"].shape == (3, 3) and vinfo["is_success"].dtype == bool and vinfo["reward_energy"].shape == (3,)


def test_an_obstacle_condition_appends_its_beams_to_the_gym_observation():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("asvrl/KingfisherCapture-v0", condition="train-obstacles")
    assert env.observation_space.shape == (40,) and not env.unwrapped.scalar  # 8 + 32 beams, on the torch stack
    obs, info = env.reset(seed=0)
    assert env.observation_space.contains(obs) and (obs[8:] <= 1).all()
    obs, *_, info = env.step(np.zeros(2, np.float32))
    assert "reward_collision" in info and env.observation_space.contains(obs)
    check_env(env.unwrapped, skip_render_check=True)
    vec = gym.make_vec("asvrl/KingfisherCapture-v0", num_envs=2, condition="train-obstacles")
    assert vec.reset(seed=1)[0].shape == (2, 40)
