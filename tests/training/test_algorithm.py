"""The PPO class: one policy distribution (first ratio exactly 1), the rsl_rl method shape."""

import pytest
import torch

from asvrl.training import PPO, PPOConfig
from asvrl.transforms import make_env


def _collect(algo, env, steps):
    td = env.reset()
    for _ in range(steps):
        td["action"] = algo.act(td["observation"])
        full, td = env.step_and_maybe_reset(td)
        algo.process_env_step(full["next"], td["observation"])
    return algo.compute_returns()


def test_first_minibatch_ratio_is_exactly_one():
    torch.manual_seed(0)
    cfg = PPOConfig(num_envs=64, steps_per_env=8, minibatches=4, epochs=1, compile=False, update_chunks=1)
    algo = PPO.from_config(cfg)
    batch = _collect(algo, make_env("train", num_envs=64, seed=0), 8)
    mb = batch.reshape(-1)[torch.randperm(64 * 8)][:128]
    dist = algo.loss_fn.actor_network.get_dist(mb)
    ratio = (dist.log_prob(mb["action"]) - mb["action_log_prob"]).exp()
    assert torch.equal(ratio, torch.ones_like(ratio))
    # and the loss sees no clipping before the first step
    out = algo.loss_fn(mb)
    assert float(out["clip_fraction"]) == 0.0


def test_values_bootstrap_the_pre_reset_observation_and_the_class_round_trips():
    cfg = PPOConfig(num_envs=32, steps_per_env=6, minibatches=2, epochs=1, compile=False, update_chunks=1)
    algo = PPO.from_config(cfg)
    env = make_env("train", num_envs=32, seed=1)
    batch = _collect(algo, env, 6)
    # next-step value of step t is the recorded value of step t+1 wherever the env did not reset
    nv, v, done = batch["next", "state_value"], batch["state_value"], batch["next", "done"]
    keep = ~done[:, :-1]
    torch.testing.assert_close(nv[:, :-1][keep], v[:, 1:][keep])
    with torch.no_grad():
        torch.testing.assert_close(v, algo.critic(batch["observation"]))
    stats = algo.update()
    assert set(stats) >= {"kl", "clip_fraction", "value_loss", "policy_loss", "explained_variance"}
    other = PPO.from_config(cfg)
    other.load_state_dict(algo.state_dict())
    for k, t in algo.actor.state_dict().items():
        assert torch.equal(other.actor.state_dict()[k], t)
    assert other.lr == algo.lr and algo.state_dict()["actor_spec"]["hidden"] == [64, 64]


def test_bf16_precision_keeps_the_first_ratio_at_one_and_float32_outputs():
    torch.manual_seed(0)
    cfg = PPOConfig(num_envs=64, steps_per_env=8, minibatches=4, epochs=1, compile=False, update_chunks=1,
                    precision="bf16")  # fmt: skip
    algo = PPO.from_config(cfg)
    batch = _collect(algo, make_env("train", num_envs=64, seed=0), 8)
    assert batch["old_loc"].dtype == torch.float32 and batch["state_value"].dtype == torch.float32
    assert next(algo.actor.parameters()).dtype == torch.float32
    mb = batch.reshape(-1)[torch.randperm(64 * 8)][:128]
    dist = algo.loss_fn.actor_network.get_dist(mb)
    ratio = (dist.log_prob(mb["action"]) - mb["action_log_prob"]).exp()
    assert torch.equal(ratio, torch.ones_like(ratio))  # collection and update at the same precision
    # bf16 rounds the network outputs (~3 significant digits) but stays close to float32
    loc32, _ = algo.actor(mb["observation"])
    torch.testing.assert_close(mb["old_loc"], loc32, atol=0.05, rtol=0.05)
    assert not torch.equal(mb["old_loc"], loc32)
    stats = algo.update()
    assert all(torch.isfinite(torch.tensor(v)) for v in stats.values())


def _grad_norms_at_step(grad_clip: str, backward: str = "tall-reorder"):
    torch.manual_seed(0)
    cfg = PPOConfig(num_envs=64, steps_per_env=8, minibatches=1, epochs=1, compile=False, update_chunks=1,
                    grad_clip=grad_clip, backward=backward)  # fmt: skip
    algo = PPO.from_config(cfg)
    _collect(algo, make_env("train", num_envs=64, seed=0), 8)
    seen = {}
    step = algo.optimizer.step

    def spy():
        for name, net in (("actor", algo.actor), ("critic", algo.critic)):
            seen[name] = float(torch.linalg.vector_norm(torch.stack([p.grad.norm() for p in net.parameters()])))
        step()

    algo.optimizer.step = spy
    algo.update()
    return seen, torch.cat([p.detach().flatten() for p in algo.parameters])


def test_grad_clip_joint_bounds_the_whole_norm_and_per_network_each_network():
    joint, _ = _grad_norms_at_step("joint")
    apart, _ = _grad_norms_at_step("per_network")
    # the first step's value loss is large: its critic gradient exceeds max_grad_norm = 1 (the paper's)
    assert (joint["actor"] ** 2 + joint["critic"] ** 2) ** 0.5 == pytest.approx(1.0, rel=1e-5)
    assert apart["critic"] == pytest.approx(1.0, rel=1e-5)
    # per network the actor keeps its own gradient (rsl_rl >= 4); the joint clip shrank it by the
    # same factor as the critic's
    assert apart["actor"] > 3 * joint["actor"]
    assert apart["actor"] <= 1.0 + 1e-5


def test_the_tall_backward_is_the_same_update_bit_for_bit():
    _, autograd = _grad_norms_at_step("joint", backward="autograd")
    _, tall = _grad_norms_at_step("joint", backward="tall")
    _, reorder = _grad_norms_at_step("joint", backward="tall-reorder")
    assert torch.equal(autograd, tall)
    torch.testing.assert_close(autograd, reorder, rtol=0, atol=1e-6)


def test_the_recorded_log_prob_is_the_gaussians_by_hand_with_a_std_not_one():
    """The old log-prob PPO keeps is log N(a; mu, sigma) = -sum((a - mu)^2 / (2 sigma^2)) - sum(log sigma)
    - k/2 log(2 pi), by hand, with sigma = 0.4 (at the initial sigma = 1 a wrong sum(log sigma)
    term is invisible); and the first minibatch ratio is still exactly one."""
    import math

    torch.manual_seed(1)
    cfg = PPOConfig(num_envs=32, steps_per_env=4, minibatches=2, epochs=1, compile=False, update_chunks=1)
    algo = PPO.from_config(cfg)
    with torch.no_grad():
        algo.actor.log_std.fill_(math.log(0.4))
    batch = _collect(algo, make_env("train", num_envs=32, seed=1), 4).reshape(-1)
    a, mu, sigma = batch["action"], batch["old_loc"], batch["old_scale"]
    assert torch.allclose(sigma, torch.full_like(sigma, 0.4))
    want = (-((a - mu) ** 2) / (2 * sigma**2) - torch.log(sigma) - 0.5 * math.log(2 * math.pi)).sum(-1)
    torch.testing.assert_close(batch["action_log_prob"].reshape(-1), want, rtol=1e-5, atol=1e-5)
    dist = algo.loss_fn.actor_network.get_dist(batch)
    assert torch.allclose((dist.log_prob(batch["action"]) - batch["action_log_prob"]).exp(), torch.ones(len(batch)))
