"""CleanRL-style PPO on ``gymnasium.make_vec("asvrl/KingfisherCapture-v0")``: one file, NumPy env.

Shows the gymnasium surface working with a plain PyTorch PPO that knows nothing of torchrl or
asvrl's trainer: a vector env of N boats (``SAME_STEP`` autoreset: time-outs bootstrap from
``info["final_observation"]``), GAE, clipped surrogate and value loss, advantage normalisation,
the paper's network size and hyperparameters. Prints one progress line per iteration and writes
``train_log.csv`` (iteration, env steps, seconds, success rate of the episodes that ended) and
``config.yaml`` into ``--out``.

    python recipes/gym_ppo.py --out runs/gym_ppo [--condition 01-Ideal] [--num-envs 1024] [--iterations 150]
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import gymnasium as gym
import torch
from torch import nn

import asvrl.envs  # noqa: F401  (registers asvrl/KingfisherCapture-v0)
from asvrl.spec.io import save_yaml


def mlp(out: int, hidden: int = 64) -> nn.Sequential:
    return nn.Sequential(nn.Linear(8, hidden), nn.ELU(), nn.Linear(hidden, hidden), nn.ELU(), nn.Linear(hidden, out))


class Agent(nn.Module):
    def __init__(self):
        super().__init__()
        self.actor, self.critic = mlp(2), mlp(1)
        self.log_std = nn.Parameter(torch.zeros(2))

    def dist(self, obs: torch.Tensor) -> torch.distributions.Normal:
        return torch.distributions.Normal(self.actor(obs), self.log_std.exp())


def gae_advantages(buf: dict, next_val: torch.Tensor, gamma: float, lam: float) -> torch.Tensor:
    """GAE over the rollout ``[T, N]`` (done rows do not bootstrap; time-outs were folded into the reward)."""
    t_len = buf["rew"].shape[0]
    adv, gae = torch.zeros_like(buf["rew"]), torch.zeros_like(next_val)
    for t in reversed(range(t_len)):
        nv = next_val if t == t_len - 1 else buf["val"][t + 1]
        nonterminal = 1.0 - buf["done"][t]
        delta = buf["rew"][t] + gamma * nv * nonterminal - buf["val"][t]
        gae = delta + gamma * lam * nonterminal * gae
        adv[t] = gae
    return adv


def ppo_update(agent, opt, buf: dict, adv: torch.Tensor, ret: torch.Tensor, epochs: int, minibatches: int,
               clip: float) -> None:  # fmt: skip
    """Clipped PPO with a clipped value loss over ``epochs`` x ``minibatches`` of the flat rollout."""
    size = adv.numel()
    b = {k: v.reshape(size, *v.shape[2:]) for k, v in buf.items()}
    b_adv, b_ret = adv.reshape(-1), ret.reshape(-1)
    b_adv = (b_adv - b_adv.mean()) / (b_adv.std() + 1e-8)
    mb = size // minibatches
    for _ in range(epochs):
        perm = torch.randperm(size)
        for i in range(minibatches):
            idx = perm[i * mb:(i + 1) * mb]
            d = agent.dist(b["obs"][idx])
            ratio = (d.log_prob(b["act"][idx]).sum(-1) - b["logp"][idx]).exp()
            a = b_adv[idx]
            pg = -torch.min(ratio * a, ratio.clamp(1 - clip, 1 + clip) * a).mean()
            v = agent.critic(b["obs"][idx]).squeeze(-1)
            v_clip = b["val"][idx] + (v - b["val"][idx]).clamp(-clip, clip)
            vl = torch.max((v - b_ret[idx]) ** 2, (v_clip - b_ret[idx]) ** 2).mean()
            opt.zero_grad()
            (pg + vl).backward()
            nn.utils.clip_grad_norm_(agent.parameters(), 1.0)
            opt.step()


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/gym_ppo")
    ap.add_argument("--condition", default="01-Ideal")
    ap.add_argument("--num-envs", type=int, default=1024)
    ap.add_argument("--steps-per-env", type=int, default=48, help="steps per env per iteration")
    ap.add_argument("--iterations", type=int, default=150)
    ap.add_argument("--epochs", type=int, default=5)
    ap.add_argument("--minibatches", type=int, default=4)
    ap.add_argument("--lr", type=float, default=5e-4)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    save_yaml(vars(args), out / "config.yaml")
    torch.manual_seed(args.seed)
    n, t_len, gamma, lam, clip = args.num_envs, args.steps_per_env, 0.99, 0.95, 0.2

    envs = gym.make_vec("asvrl/KingfisherCapture-v0", num_envs=n, condition=args.condition)
    agent = Agent()
    opt = torch.optim.Adam(agent.parameters(), lr=args.lr)
    obs_np, _ = envs.reset(seed=args.seed)
    obs = torch.from_numpy(obs_np)
    buf = {k: torch.zeros(t_len, n, *s) for k, s in (("obs", (8,)), ("act", (2,)), ("logp", ()), ("rew", ()),
                                                       ("done", ()), ("val", ()))}  # fmt: skip
    log, t0 = [], time.perf_counter()
    for it in range(1, args.iterations + 1):
        ended, won = 0, 0
        with torch.no_grad():
            for t in range(t_len):
                d = agent.dist(obs)
                act = d.sample()
                buf["obs"][t], buf["act"][t], buf["logp"][t] = obs, act, d.log_prob(act).sum(-1)
                buf["val"][t] = agent.critic(obs).squeeze(-1)
                obs_np, rew, term, trunc, info = envs.step(act.numpy())
                rew = torch.from_numpy(rew).float()
                if trunc.any():  # a time-out is not a failure: bootstrap from the pre-reset observation
                    final = torch.from_numpy(info["final_observation"][trunc])
                    rew[torch.from_numpy(trunc)] += gamma * agent.critic(final).squeeze(-1)
                buf["rew"][t], buf["done"][t] = rew, torch.from_numpy(term | trunc).float()
                ended += int((term | trunc).sum())
                won += int(info["success"].sum())
                obs = torch.from_numpy(obs_np)
            adv = gae_advantages(buf, agent.critic(obs).squeeze(-1), gamma, lam)
            ret = adv + buf["val"]
        ppo_update(agent, opt, buf, adv, ret, args.epochs, args.minibatches, clip)
        sr = won / ended if ended else float("nan")
        row = {"iteration": it, "env_steps": it * n * t_len, "wall_s": round(time.perf_counter() - t0, 2),
               "episodes": ended, "success_rate": sr}  # fmt: skip
        log.append(row)
        print(f"it {it:4d}/{args.iterations}  steps {row['env_steps']:>10,}  {row['wall_s']:7.1f} s  "
              f"episodes {ended:6d}  success {sr:.3f}", flush=True)  # fmt: skip
        with open(out / "train_log.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(row))
            w.writeheader()
            w.writerows(log)
    envs.close()
    torch.save(agent.state_dict(), out / "agent.pt")
    return {"log": log, "agent": agent}


if __name__ == "__main__":
    main()
