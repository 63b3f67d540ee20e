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


def _paper_ppo(**kw):
    from asvrl.training import PPO, PPOConfig

    return PPO.from_config(PPOConfig(num_envs=1, steps_per_env=2, minibatches=1, compile=False, **kw))


def test_the_configured_gae_matches_the_paper_constants_by_hand():
    # two non-terminal steps, rewards 1, values 0: A_1 = 1, A_0 = 1 + gamma lambda = 1 + 0.99 * 0.95
    td = TensorDict(
        {"state_value": torch.zeros(1, 2, 1),
         "next": {"state_value": torch.zeros(1, 2, 1), "reward": torch.ones(1, 2, 1),
                  "done": torch.zeros(1, 2, 1, dtype=torch.bool), "terminated": torch.zeros(1, 2, 1, dtype=torch.bool)}},
        batch_size=[1, 2],
    )  # fmt: skip
    _paper_ppo().gae(td)
    assert td["advantage"].view(-1).tolist() == pytest.approx([1.9405, 1.0], abs=1e-6)


class _Obs2Value(torch.nn.Module):
    """A critic whose value is the observation's first entry: values known by construction."""

    def forward(self, obs):
        return obs[..., :1]


@pytest.mark.parametrize("terminated", [False, True])
def test_the_batch_ppo_builds_bootstraps_a_time_out_from_the_pre_reset_observation(terminated):
    algo = _paper_ppo()
    algo._critic_run = _Obs2Value()
    obs0, obs1, obs_reset = torch.full((1, 8), 0.5), torch.full((1, 8), 2.0), torch.full((1, 8), -7.0)
    algo.act(obs0)
    nxt = TensorDict({"observation": obs1, "reward": torch.ones(1, 1), "done": torch.ones(1, 1, dtype=torch.bool),
                      "terminated": torch.full((1, 1), terminated)}, batch_size=[1])  # fmt: skip
    algo.process_env_step(nxt, obs_reset)
    batch = algo.compute_returns()
    assert batch["state_value"].item() == 0.5
    assert batch["next", "state_value"].item() == 2.0  # the final observation's value, not the reset one's
    # truncated: r + gamma V(final obs) = 1 + 0.99 * 2; terminated: r alone
    assert batch["value_target"].item() == pytest.approx(1.0 if terminated else 1.0 + 0.99 * 2.0, abs=1e-6)
