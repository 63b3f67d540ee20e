import pytest
import torch
from torchrl.envs.utils import check_env_specs

from asvrl.transforms import CONDITIONS, NO_RATE_LIMIT, PAPER_CONDITIONS, Condition, make_env, register_condition


def test_fourteen_paper_conditions_in_order():
    assert len(PAPER_CONDITIONS) == 14
    assert PAPER_CONDITIONS[0] == "01-Ideal" and PAPER_CONDITIONS[-1] == "14-CombPertStr"
    assert {c for c in PAPER_CONDITIONS if CONDITIONS[c].policy == NO_RATE_LIMIT} == {"03-NoRateLim", "04-LDandNRL"}


@pytest.mark.parametrize("name", list(CONDITIONS))
def test_every_condition_builds_and_passes_specs(name):
    env = make_env(name, num_envs=3, seed=0)
    check_env_specs(env)


def test_condition_effects():
    env = make_env("09-DynPertStr", num_envs=2, seed=0)
    env.reset()
    assert env.base_env.params["mass"].tolist() == [41.25, 41.25]
    env = make_env("train-norate", num_envs=2, seed=0)
    td = env.reset()
    assert "applied_action" not in td.keys()
    env = make_env("train-authors", num_envs=2, seed=0)
    assert env.base_env.task.rewards.speed_min == -0.05


def test_unknown_condition_and_registration():
    with pytest.raises(KeyError, match="unknown condition"):
        make_env("99-Nope")
    cond = register_condition(Condition("my-cond", "none", "test", "rate_limited", lambda seed: []))
    assert make_env("my-cond", num_envs=2, seed=0).rollout(3).shape == torch.Size([2, 3])
    with pytest.raises(KeyError, match="already"):
        register_condition(cond)
    del CONDITIONS["my-cond"]
