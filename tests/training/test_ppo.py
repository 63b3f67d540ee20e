import csv
import dataclasses

import pytest
import torch

from asvrl.training import PPOConfig, train


def small(**kw):
    base = dict(num_envs=128, iterations=4, steps_per_env=24, minibatches=4, epochs=2, compile=False,
                checkpoint_every=2, condition="train", seed=3)  # fmt: skip
    base.update(kw)
    return PPOConfig(**base)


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


def test_config_yaml_holds_everything_and_reproduces_the_run(tmp_path):
    from asvrl.spec.conditions import CONDITIONS
    from asvrl.training import load_run_config

    cfg = small(iterations=2)
    a = train(cfg, run_dir=tmp_path / "a", progress=False)
    cfg2, cond = load_run_config(tmp_path / "a" / "config.yaml")
    assert cfg2 == cfg and cond == CONDITIONS["train"]
    assert cond.randomization.thrust_gain == (0.9, 1.1)  # the DR ranges are in the file, not just a name
    b = train(cfg2, run_dir=tmp_path / "b", progress=False, condition=cond)
    for k, v in a.actor.state_dict().items():
        torch.testing.assert_close(b.actor.state_dict()[k], v, rtol=0, atol=0)


def test_resume_refuses_a_different_configuration_but_allows_more_iterations(tmp_path):
    train(small(iterations=2), run_dir=tmp_path, progress=False)
    for change in (dict(lr=1e-3), dict(gamma=0.95), dict(steps_per_env=12), dict(condition="train-norate")):
        with pytest.raises(ValueError, match="cannot resume .* the configuration changed"):
            train(small(iterations=3, **change), run_dir=tmp_path, resume=True, progress=False)
    res = train(small(iterations=3, checkpoint_every=1), run_dir=tmp_path, resume=True, progress=False)
    assert [r["iteration"] for r in res.log] == [1, 2, 3]


def test_resume_tolerates_a_half_written_last_log_row(tmp_path):
    train(small(iterations=2), run_dir=tmp_path, progress=False)
    log = tmp_path / "train_log.csv"
    log.write_text(log.read_text() + "3,1234,5.")  # a crash in the middle of writing row 3
    res = train(small(iterations=3), run_dir=tmp_path, resume=True, progress=False)
    rows = list(csv.DictReader(open(log)))
    assert [int(float(r["iteration"])) for r in rows] == [1, 2, 3] and len(res.log) == 3


def test_a_killed_run_resumes_from_its_last_checkpoint(tmp_path):
    import os
    import signal
    import subprocess
    import sys

    code = (
        "import sys\nfrom asvrl.training import PPOConfig, train\n"
        "cfg = PPOConfig(num_envs=64, iterations=1000, steps_per_env=8, minibatches=2, epochs=1, compile=False,"
        " checkpoint_every=1, seed=0, threads=1)\n"
        "def cb(it, row, actor):\n    print(it, flush=True)\n"
        "train(cfg, run_dir=sys.argv[1], progress=False, callback=cb)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        while int(proc.stdout.readline()) < 3:
            pass
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    cfg = PPOConfig(num_envs=64, iterations=6, steps_per_env=8, minibatches=2, epochs=1, compile=False,
                    checkpoint_every=1, seed=0, threads=1)  # fmt: skip
    res = train(cfg, run_dir=tmp_path, resume=True, progress=False)
    assert res.log[-1]["iteration"] == 6
    assert [r["iteration"] for r in res.log] == list(range(1, 7))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(max_grad_norm=-1.0), "max_grad_norm must be > 0"),
        (dict(gamma=0.0), r"gamma must be in \(0, 1\]"),
        (dict(gamma=1.5), r"gamma must be in \(0, 1\]"),
        (dict(lam=-0.1), r"lam must be in \[0, 1\]"),
        (dict(clip=0.0), "clip must be > 0"),
        (dict(checkpoint_every=0), "checkpoint_every must be an integer >= 1"),
        (dict(init_std=0.0), "init_std must be > 0"),
        (dict(lr=float("nan")), "lr must be a finite number"),
        (dict(num_envs=8.5), "num_envs must be an integer"),
        (dict(threads=-1), "threads must be an integer >= 0"),
        (dict(hidden=(64, 0)), "hidden must be layer widths"),
        (dict(device="tpu"), "device must be"),
        (dict(entropy_coef=-0.01), "entropy_coef must be >= 0"),
    ],
)
def test_every_bad_field_is_an_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PPOConfig(**kwargs)


def test_yaml_types_are_checked(tmp_path):
    from asvrl.spec.io import load_yaml

    for text, match in (("lr: '0.001'\n", "lr: expected a number"), ("compile: 'no'\n", "compile: expected true or false"),
                        ("num_envs: 8.5\n", "num_envs: expected an integer"), ("lr: 5e-4\n", "write 5.0e-4"),
                        ("hidden: 64\n", "hidden: expected a list")):  # fmt: skip
        (tmp_path / "c.yaml").write_text(text)
        with pytest.raises(TypeError, match=match):
            load_yaml(tmp_path / "c.yaml", PPOConfig)
    (tmp_path / "c.yaml").write_text("lr: 1.0e-3\nhidden: [32, 32]\ncompile: false\n")
    cfg = load_yaml(tmp_path / "c.yaml", PPOConfig)
    assert cfg.lr == 1e-3 and cfg.hidden == (32, 32) and cfg.compile is False


@pytest.mark.slow
def test_short_training_improves_return_and_bf16_follows_the_fp32_learning():
    # fp32, 10 iterations of 128 boats at lr 1e-3: from the speed-window penalty toward progress
    # (-0.42 -> -0.10 on seed 0)
    cfg = small(num_envs=128, iterations=10, steps_per_env=24, epochs=4, minibatches=2, lr=1e-3, seed=0)
    fp32 = [r["mean_step_reward"] for r in train(cfg, progress=False).log]
    assert sum(fp32[-3:]) / 3 > sum(fp32[:3]) / 3 + 0.2, fp32
    # bf16 on the same seed: a bf16 update that did not learn would stay near the start and one
    # that broke would leave the curve (measured: within 0.006 of fp32 throughout)
    bf16 = [r["mean_step_reward"] for r in train(dataclasses.replace(cfg, precision="bf16"), progress=False).log]
    assert max(abs(a - b) for a, b in zip(fp32, bf16)) < 0.1, (fp32, bf16)
    assert sum(bf16[-3:]) / 3 > sum(bf16[:3]) / 3 + 0.2, bf16  # it learned, as fp32 did


def test_a_callback_that_stops_the_run_leaves_the_checkpoint_of_that_iteration(tmp_path):
    from asvrl.checkpoint import load_checkpoint

    res = train(small(iterations=4, checkpoint_every=10), run_dir=tmp_path / "r", progress=False,
                callback=lambda it, row, actor: it == 2)  # fmt: skip
    assert [r["iteration"] for r in res.log] == [1, 2]
    assert load_checkpoint(tmp_path / "r" / "checkpoint.pt")["iteration"] == 2
    resumed = train(small(iterations=4, checkpoint_every=10), run_dir=tmp_path / "r", resume=True, progress=False)
    assert [r["iteration"] for r in resumed.log] == [1, 2, 3, 4]  # it continues from where it stopped
