"""torchrl's GAE as we configure it, against a hand-computed example with a truncation and a termination."""

import pytest
import torch
from tensordict import TensorDict
from torchrl.objectives.value import GAE


def hand_gae(r, v, nv, done, term, gamma, lam):
    adv, a = [0.0] * len(r), 0.0
    for t in reversed(range(len(r))):
        not_term = 0.0 if term[t] else 1.0
        not_done = 0.0 if done[t] else 1.0
        delta = r[t] + gamma * nv[t] * not_term - v[t]
        a = delta + gamma * lam * not_done * a
        adv[t] = a
    return adv


def test_gae_bootstraps_truncation_not_termination():
    gamma, lam = 0.99, 0.95
    r = [1.0, 0.5, -0.2, 2.0, 0.3, 0.1]
    v = [0.4, 0.6, 0.1, 0.9, 0.2, 0.5]
    nv = [0.6, 0.1, 0.7, 0.0, 0.5, 0.8]  # step 2 truncates (next value of the terminal obs 0.7)
    done = [False, False, True, False, True, False]
    term = [False, False, False, False, True, False]  # step 4 terminates
    td = TensorDict(
        {
            "state_value": torch.tensor(v).view(1, 6, 1),
            "next": {
                "state_value": torch.tensor(nv).view(1, 6, 1),
                "reward": torch.tensor(r).view(1, 6, 1),
                "done": torch.tensor(done).view(1, 6, 1),
                "terminated": torch.tensor(term).view(1, 6, 1),
            },
        },
        batch_size=[1, 6],
    )
    GAE(gamma=gamma, lmbda=lam, value_network=None)(td)
    expected = hand_gae(r, v, nv, done, term, gamma, lam)
    assert td["advantage"].view(-1).tolist() == pytest.approx(expected, abs=1e-5)
    # the truncated step bootstraps with its next value; the terminated one does not
    assert expected[2] == pytest.approx(-0.2 + gamma * 0.7 - 0.1)
    assert expected[4] == pytest.approx(0.3 - 0.2)
    torch.testing.assert_close(td["value_target"], td["advantage"] + td["state_value"])
