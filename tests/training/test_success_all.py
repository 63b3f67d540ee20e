"""The learning curve's success rate over every episode (not only those that ended early)."""

import math

import pytest
import torch
from tensordict import TensorDict

from asvrl.envs.capture import REWARD_TERMS
from asvrl.training.ppo import _Episodes


def _step(done, success):
    n = len(done)
    terms = {k: torch.zeros(n, 1) for k in REWARD_TERMS}
    terms["success"] = torch.tensor(success, dtype=torch.float32).view(n, 1)
    return TensorDict({"reward": torch.zeros(n, 1), "done": torch.tensor(done).view(n, 1),
                       "reward_terms": TensorDict(terms, batch_size=[n])}, batch_size=[n])  # fmt: skip


def test_success_all_counts_every_episode_of_a_closed_window_by_hand():
    # two envs, episodes of at most 4 steps: env 0 succeeds after 1 step, every time; env 1 runs out
    # its 4 steps and fails (truncated), every time
    eps = _Episodes(2, "cpu", horizon=4)
    rows = []
    for k in range(1, 13):
        eps.add(_step([True, k % 4 == 0], [1.0, 0.0]))
        rows.append(eps.row(1))
    # the old rate, over the episodes that ended in the step: 1.0 while only env 0's quick wins have ended
    assert [r["success_rate"] for r in rows[:3]] == [1.0, 1.0, 1.0] and rows[3]["success_rate"] == 0.5
    # success_all: NaN until a window of 4 steps has closed 4 steps ago (step 8); then the window
    # [step - 8, step - 4) holds env 0's four 1-step episodes and env 1's one 4-step episode: 4/5
    assert all(math.isnan(r["success_all"]) for r in rows[:4])
    assert rows[7]["success_all"] == pytest.approx(0.8)  # window [0, 4): env 0 began at 0, 1, 2, 3; env 1 at 0
    assert rows[11]["success_all"] == pytest.approx(0.8)  # window [4, 8)


def test_success_all_survives_a_resume_exactly():
    a = _Episodes(3, "cpu", horizon=2)
    for k in range(5):
        a.add(_step([k % 2 == 0, True, False], [1.0, 0.0, 0.0]))
        a.row(1)
    b = _Episodes(3, "cpu", horizon=2)
    b.load(a.state(), "cpu")
    for k in range(5, 9):
        for e in (a, b):
            e.add(_step([k % 2 == 0, True, k % 3 == 0], [1.0, 0.0, 1.0]))
        ra, rb = a.row(1), b.row(1)
        assert ra["success_all"] == rb["success_all"] or (math.isnan(ra["success_all"]) and math.isnan(rb["success_all"]))
