"""ASVEnv: specs, resets, seeding, termination and rewards."""

import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from asvrl.envs import ASVEnv, RewardWeights, TaskParams


@pytest.mark.parametrize("n", [1, 3, 16])
def test_check_env_specs(n):
    check_env_specs(ASVEnv(num_envs=n, seed=0))


def _actions(steps, n, seed=0):
    g = torch.Generator().manual_seed(seed)
    return torch.rand(steps, n, 2, generator=g) * 2 - 1


def _roll(env, actions, td=None):
    td = env.reset() if td is None else td
    out = []
    for a in actions:
        td["action"] = a
        td, nxt = env.step_and_maybe_reset(td)
        out.append(td["next"].select("pose", "velocity", "goal", "reward", "done").clone())
        td = nxt
    return torch.stack(out, 1)


def test_same_seed_same_rollout_different_seed_differs():
    acts = _actions(50, 4)
    a = _roll(ASVEnv(num_envs=4, seed=7), acts)
    b = _roll(ASVEnv(num_envs=4, seed=7), acts)
    c = _roll(ASVEnv(num_envs=4, seed=8), acts)
    assert (a == b).all()
    assert not torch.equal(a["goal"], c["goal"])


def test_staggered_dones_leave_other_envs_untouched():
    """Env 0 succeeds within a few steps and auto-resets; envs 1, 2 must not notice."""
    task = TaskParams(episode_length_s=3.0)  # 30 steps: env 1, 2 truncate too, at a known step
    big = ASVEnv(num_envs=3, seed=0, task=task)
    small = ASVEnv(num_envs=2, seed=1, task=task)
    start = torch.tensor([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -2.0]])
    goal = torch.tensor([[0.3, 0.0], [5.0, 1.0], [-3.0, -4.0]])
    vel = torch.tensor([[0.5, 0.0, 0.0], [0.2, 0.0, 0.0], [0.0, 0.1, 0.0]])
    big.set_reset_state(pose=start, goal=goal, velocity=vel)
    small.set_reset_state(pose=start[1:], goal=goal[1:], velocity=vel[1:])
    acts = _actions(25, 3)
    rb = _roll(big, acts)
    rs = _roll(small, acts[:, 1:])
    assert rb["done"][0].any(), "env 0 should have finished and been reset"
    for k in ("pose", "velocity", "goal", "reward"):
        torch.testing.assert_close(rb[k][1:], rs[k], rtol=0, atol=0)


def test_explicit_partial_reset_mask():
    env = ASVEnv(num_envs=3, seed=0)
    td = env.reset()
    for _ in range(5):
        td["action"] = torch.ones(3, 2)
        td = env.step(td)["next"]
    before = env.state()
    out = env.reset(TensorDict({"_reset": torch.tensor([[False], [True], [False]])}, batch_size=[3]))
    after = env.state()
    for k in ("eta", "nu", "goal"):
        torch.testing.assert_close(after[k][[0, 2]], before[k][[0, 2]], rtol=0, atol=0)
    assert not torch.equal(after["goal"][1], before["goal"][1])
    assert after["nu"][1].abs().max() == 0
    assert not out["done"].any()


def test_goal_distribution_relative_to_start_pose():
    env = ASVEnv(num_envs=4000, seed=3)
    td = env.reset()
    obs = td["observation"]
    d = obs[:, 7]
    beta = torch.atan2(obs[:, 6], obs[:, 5])
    assert d.min() >= 1.0 and d.max() <= 10.0
    assert d.mean().item() == pytest.approx(5.5, abs=0.15)
    assert beta.min() < -3.0 and beta.max() > 3.0
    assert (beta > 0).float().mean().item() == pytest.approx(0.5, abs=0.03)
    heading = td["pose"][:, 2]
    assert heading.min() < -3.0 and heading.max() > 3.0  # spawn heading covers the full circle


def test_success_terminates_and_pays_bonus_once():
    w = RewardWeights()
    env = ASVEnv(num_envs=1, seed=0)
    env.set_reset_state(pose=torch.zeros(1, 3), goal=torch.tensor([[0.12, 0.0]]),
                        velocity=torch.tensor([[0.5, 0.0, 0.0]]))  # fmt: skip
    td = env.reset()
    td["action"] = torch.zeros(1, 2)
    out = env.step(td)["next"]
    assert out["terminated"].item() and out["done"].item() and not out["truncated"].item()
    assert out["reward_terms", "success"].item() == 1.0
    terms = {k: v.item() for k, v in out["reward_terms"].items()}
    total = sum(getattr(w, k) * v for k, v in terms.items())
    assert out["reward"].item() == pytest.approx(total, rel=1e-5)
    assert out["reward"].item() > 9.0
    # the auto-reset starts a new episode: the bonus is not paid again on the next step
    td, nxt = env.step_and_maybe_reset(td)
    nxt["action"] = torch.zeros(1, 2)
    again = env.step(nxt)["next"]
    assert again["reward_terms", "success"].item() == 0.0


def test_time_limit_truncates():
    env = ASVEnv(num_envs=2, seed=0, task=TaskParams(episode_length_s=1.0))
    td = env.reset()
    for i in range(10):
        td["action"] = torch.zeros(2, 2)
        out = env.step(td)["next"]
        td = out
        assert out["truncated"].all().item() == (i == 9)
    assert not out["terminated"].any()


def test_reward_matches_hand_computed_first_step():
    env = ASVEnv(num_envs=1, seed=0)
    env.set_reset_state(pose=torch.zeros(1, 3), goal=torch.tensor([[4.0, 3.0]]))
    td = env.reset()
    td["action"] = torch.tensor([[0.5, 0.5]])
    out = env.step(td)["next"]
    d1 = out["observation"][0, 7].item()
    cb = out["observation"][0, 5].item()
    beta = math.atan2(out["observation"][0, 6].item(), cb)
    u = out["velocity"][0, 0].item()
    expected = {
        "distance_progress": 5.0 - d1,
        "bearing_progress": cb - 0.8,
        "bearing_bonus": max(0.0, 1 - (beta / 0.1) ** 2),
        "energy": 0.5 * 0.1 / 2.0,
        "speed_window": math.expm1(-10 * max(0.0, u - 0.6, -u)),
        "time": 1.0,
        "success": 0.0,
    }
    for k, v in expected.items():
        assert out["reward_terms", k].item() == pytest.approx(v, abs=1e-6), k


def test_reset_entries_through_tensordict_and_errors():
    env = ASVEnv(num_envs=2, seed=0)
    td = TensorDict(batch_size=[2])
    td["init", "pose"] = torch.tensor([[1.0, 2.0, 0.5], [0.0, 0.0, 0.0]])
    td["params", "mass"] = torch.tensor([41.25, 35.0])
    out = env.reset(td)
    torch.testing.assert_close(out["pose"][0], torch.tensor([1.0, 2.0, 0.5]))
    assert env.params["mass"].tolist() == [41.25, 35.0]
    env.reset()
    assert env.params["mass"].tolist() == [35.0, 35.0]  # back to nominal: never accumulates
    bad = TensorDict(batch_size=[2])
    bad["init", "pose"] = torch.zeros(2, 2)
    with pytest.raises(ValueError, match="shape"):
        env.reset(bad)
    with pytest.raises(KeyError, match="unknown reset entry"):
        env.set_reset_state(heading=torch.zeros(2))


def test_measurements_are_copies():
    env = ASVEnv(num_envs=2, seed=0)
    td = env.reset()
    td["pose"].add_(100.0)
    assert env.state()["eta"].abs().max() < 20


def test_invalid_num_envs():
    with pytest.raises(ValueError, match="num_envs"):
        ASVEnv(num_envs=0)


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_reset_inputs_raise_naming_the_input(bad):
    env = ASVEnv(num_envs=3, seed=0)
    with pytest.raises(ValueError, match="set_reset_state: goal is not finite"):
        env.set_reset_state(goal=torch.tensor([[1.0, 0.0], [bad, 0.0], [2.0, 2.0]]))
    td = TensorDict({"params": {"mass": torch.tensor([35.0, bad, 35.0])}}, batch_size=[3])
    with pytest.raises(ValueError, match=r"reset entry \('params', 'mass'\) is not finite for env\(s\) \[1\]"):
        env.reset(td)


@pytest.mark.parametrize("key, value, match", [
    ("mass", [35.0, 0.0, 35.0], "'mass' must be > 0"),
    ("izz", [-1.0, 8.0, 8.0], "'izz' must be > 0"),
    ("quadratic_damping", [[17.0, 99.0, 17.0], [17.0, -1.0, 17.0], [17.0, 99.0, 17.0]], "'quadratic_damping' must be >= 0"),
])
def test_unphysical_parameters_raise(key, value, match):
    env = ASVEnv(num_envs=3, seed=0)
    env.set_reset_state(**{key: torch.tensor(value)})
    with pytest.raises(ValueError, match=match):
        env.reset()


@pytest.mark.parametrize("kwargs, match", [
    (dict(linear_damping=(0.0, -1.0, 99.99, 13.0, 13.0, 5.83)), "damping coefficients must be >= 0"),
    (dict(mass=float("nan")), "finite"),
    (dict(ixx=0.0), "ixx and iyy must be positive"),
])
def test_vessel_params_are_checked_so_nominal_parameters_need_no_reset_check(kwargs, match):
    from asvrl.envs import VesselParams

    with pytest.raises(ValueError, match=match):
        VesselParams(**kwargs)


def _straight_run(first_approach: bool, goal):
    from asvrl.envs import TaskParams

    env = ASVEnv(num_envs=1, seed=0, task=TaskParams(first_approach=first_approach))
    env.set_reset_state(pose=torch.zeros(1, 3), velocity=torch.tensor([[0.5, 0.0, 0.0]]), goal=torch.tensor([goal]))
    td = env.reset()
    for t in range(200):
        td["action"] = torch.full((1, 2), 0.6)
        out = env.step(td)["next"]
        if bool(out["done"]):
            return t, out, env.state()["eta"]
        td = out
    return None, out, env.state()["eta"]


def test_first_approach_ends_a_missed_pass_at_the_goal_line():
    """Driving straight along +x past a goal at (3, 0.5): with ``first_approach`` the episode
    terminates, without success, at the first sample past the line through the goal orthogonal to
    the start-goal segment; the paper's task goes on."""
    goal = (3.0, 0.5)
    t, out, eta = _straight_run(True, goal)
    assert t is not None and bool(out["terminated"]) and not bool(out["truncated"])
    assert float(out["reward_terms", "success"]) == 0.0
    g = torch.tensor(goal)
    s = float(((eta[0, :2] - g) * g).sum())  # past the line: (p - g) . (g - start) >= 0, start at the origin
    assert s >= 0
    assert s < float(g.norm()) * 0.1  # the first sample past it: less than one step (< 0.1 m) beyond
    t2, out2, _ = _straight_run(False, goal)
    assert t2 is None  # the paper's task: no end on a miss (the time limit comes later)


def test_first_approach_keeps_success_before_the_line():
    t, out, _ = _straight_run(True, (3.0, 0.0))
    assert t is not None and float(out["reward_terms", "success"]) == 1.0 and bool(out["terminated"])
