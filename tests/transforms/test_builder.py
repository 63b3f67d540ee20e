import pytest
import torch
from torchrl.envs.utils import check_env_specs

from asvrl.envs import TaskParams
from asvrl.transforms import (
    CONDITIONS,
    ActuatorRateLimit,
    Condition,
    DomainRandomization,
    DynamicsPerturbation,
    LocalizationDelay,
    PerceptionNoise,
    ThrusterLoE,
    condition_transforms,
    make_env,
)


@pytest.mark.parametrize("name", list(CONDITIONS))
def test_every_condition_builds_and_passes_specs(name):
    env = make_env(name, num_envs=3, seed=0)
    check_env_specs(env)


def test_stacks_of_the_paper_conditions():
    kinds = lambda name: [type(t) for t in condition_transforms(name, 0)]  # noqa: E731
    assert kinds("01-Ideal") == [ActuatorRateLimit]
    assert kinds("04-LDandNRL") == [LocalizationDelay, ActuatorRateLimit]
    assert kinds("14-CombPertStr") == [DynamicsPerturbation, PerceptionNoise, ActuatorRateLimit, ThrusterLoE]
    assert kinds("train") == [DomainRandomization, ActuatorRateLimit]
    assert kinds("train-norate") == [DomainRandomization]


def test_condition_effects():
    env = make_env("09-DynPertStr", num_envs=2, seed=0)
    env.reset()
    p = env.base_env.params
    assert p["mass"].tolist() == [41.25, 41.25]
    assert p["cog"][:, 1].tolist() == pytest.approx([-0.2, -0.2])
    assert p["quadratic_damping"][:, 0].tolist() == pytest.approx([34.52, 34.52])
    env = make_env("train-norate", num_envs=2, seed=0)
    td = env.reset()
    assert "applied_action" not in td.keys()
    env = make_env("train-authors", num_envs=2, seed=0)
    assert env.base_env.task.rewards.speed_min == -0.05


def test_unknown_condition_and_an_unregistered_condition_object():
    with pytest.raises(KeyError, match="unknown condition"):
        make_env("99-Nope")
    mine = Condition("mine", dynamics={"izz": 12.0, "external_wrench": [0.0, 1.0, 0.0]}, delay_s=0.2)
    env = make_env(mine, num_envs=2, seed=0)
    assert env.rollout(3).shape == torch.Size([2, 3])
    assert env.base_env.params["izz"].tolist() == [12.0, 12.0]
    assert env.base_env.params["external_wrench"][:, 1].tolist() == [1.0, 1.0]


def test_a_delay_that_the_task_period_cannot_hold_raises_at_build():
    with pytest.raises(ValueError, match="multiple of the policy period 0.2"):
        make_env("02-LocDelay", num_envs=2, seed=0, task=TaskParams(decimation=10))
