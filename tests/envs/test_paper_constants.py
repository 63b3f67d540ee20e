"""The task's constants as the paper states them, reached through the env with its defaults.

Expected values are the paper's (reward table: lambda_3 = 0.01, delta_thr = 0.1 rad; d_thr = 0.1 m)
and hand computations from them, never values read back from the code's defaults."""

import math

import pytest
import torch

from asvrl.envs import ASVEnv

PAPER_WEIGHTS = {"distance_progress": 1.0, "bearing_progress": 5.0, "bearing_bonus": 0.01, "energy": -0.1,
                 "speed_window": 1.0, "time": -0.05, "success": 10.0}  # fmt: skip


def _first_step(goal_xy, action=(0.0, 0.0)):
    env = ASVEnv(num_envs=1, seed=0)
    env.set_reset_state(pose=torch.zeros(1, 3), goal=torch.tensor([goal_xy]), velocity=torch.zeros(1, 3))
    td = env.reset()
    td["action"] = torch.tensor([action])
    return env.step(td)["next"]


def test_bearing_bonus_at_half_the_threshold_is_three_quarters_weighted_0_01():
    beta = 0.05  # rad: half the paper's delta_thr = 0.1
    out = _first_step([3.0 * math.cos(beta), 3.0 * math.sin(beta)])
    assert out["reward_terms", "bearing_bonus"].item() == pytest.approx(1.0 - (0.05 / 0.1) ** 2, abs=1e-5)  # 0.75
    terms = {k: v.item() for k, v in out["reward_terms"].items()}
    assert set(terms) == set(PAPER_WEIGHTS)
    # the reward is the paper's weighted sum: the bonus enters it with lambda_3 = 0.01
    without_bonus = sum(PAPER_WEIGHTS[k] * v for k, v in terms.items() if k != "bearing_bonus")
    assert out["reward"].item() - without_bonus == pytest.approx(0.01 * 0.75, abs=1e-6)


def test_no_bearing_bonus_at_the_threshold():
    out = _first_step([3.0 * math.cos(0.1), 3.0 * math.sin(0.1)])
    assert out["reward_terms", "bearing_bonus"].item() == pytest.approx(0.0, abs=1e-5)


def test_a_goal_0_15_m_ahead_of_a_boat_at_rest_is_not_a_success():
    out = _first_step([0.15, 0.0])  # the paper's d_thr = 0.1 m: 0.15 m is outside
    assert not out["terminated"].item()
    assert out["reward_terms", "success"].item() == 0.0


def test_a_goal_0_09_m_ahead_of_a_boat_at_rest_is_a_success():
    out = _first_step([0.09, 0.0])
    assert out["terminated"].item() and out["reward_terms", "success"].item() == 1.0
