import csv

import pytest
import torch

from asvrl.training import PPOConfig, train


def small(**kw):
    base = dict(num_envs=128, iterations=4, steps_per_env=24, minibatches=4, epochs=2, compile=False,
                checkpoint_every=2, condition="train", seed=3)  # fmt: skip
    base.update(kw)
    return PPOConfig(**base)


def test_short_training_improves_return():
    cfg = small(num_envs=256, iterations=40, steps_per_env=48, epochs=5, seed=0)
    res = train(cfg, progress=False)
    first = sum(r["mean_step_reward"] for r in res.log[:3]) / 3
    last = sum(r["mean_step_reward"] for r in res.log[-3:]) / 3
    assert last > first + 0.2, (first, last)  # from the speed-window penalty toward progress


def test_run_dir_artifacts_and_exact_resume(tmp_path):
    full = train(small(), run_dir=tmp_path / "a", progress=False)
    part = train(small(iterations=2), run_dir=tmp_path / "b", progress=False)
    assert (tmp_path / "b" / "checkpoint.pt").exists() and (tmp_path / "b" / "config.yaml").exists()
    resumed = train(small(), run_dir=tmp_path / "b", resume=True, progress=False)
    for k, v in full.actor.state_dict().items():
        torch.testing.assert_close(resumed.actor.state_dict()[k], v, rtol=0, atol=0)
    rows = list(csv.DictReader(open(tmp_path / "b" / "train_log.csv")))
    assert [int(float(r["iteration"])) for r in rows] == [1, 2, 3, 4]
    assert float(rows[-1]["mean_step_reward"]) == pytest.approx(full.log[-1]["mean_step_reward"])
    del part


def test_config_validation():
    with pytest.raises(ValueError, match="divisible"):
        PPOConfig(num_envs=10, steps_per_env=3, minibatches=4)
    with pytest.raises(ValueError, match="schedule"):
        PPOConfig(schedule="cosine")


def test_chunked_gradient_accumulation_is_the_same_update():
    a = train(small(iterations=2, update_chunks=1), progress=False)
    b = train(small(iterations=2, update_chunks=3), progress=False)
    for k, v in a.actor.state_dict().items():
        torch.testing.assert_close(b.actor.state_dict()[k], v, rtol=0, atol=1e-4)
    assert a.log[-1]["kl"] == pytest.approx(b.log[-1]["kl"], rel=1e-3)
    with pytest.raises(ValueError, match="update_chunks"):
        PPOConfig(num_envs=10, steps_per_env=4, minibatches=4, update_chunks=3)
