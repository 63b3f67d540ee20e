"""PPO with the paper's hyperparameters on torchrl's loss and advantage estimator.

rsl_rl semantics where they matter: 48 steps per env per iteration; values computed once, during
collection (for the observation and the pre-reset next observation); GAE with time-outs
bootstrapped (truncation is not termination); advantages normalised once per rollout; one shuffle
reused across 5 epochs x 4 minibatches; grad-norm clip 1.0; the adaptive-KL learning rate fed
the analytic Gaussian KL of each minibatch before its step.
"""

from __future__ import annotations

import csv
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import torch
from tensordict import TensorDict
from torchrl.envs import EnvBase
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm.auto import tqdm

from asvrl.config import save_yaml, to_dict
from asvrl.envs.capture import REWARD_TERMS
from asvrl.training.checkpoint import env_restore, env_snapshot
from asvrl.training.networks import make_actor_critic
from asvrl.training.schedule import adaptive_lr, gaussian_kl

__all__ = ["PPOConfig", "TrainResult", "train", "LOG_COLUMNS"]

LOG_COLUMNS = [
    "iteration", "env_steps", "wall_s", "mean_return", "mean_step_reward", "success_rate", "mean_episode_length",
    "lr", "kl", "clip_fraction", "explained_variance", "value_loss", "policy_loss", "action_std",
    "collect_s", "update_s",
    *[f"term_{k}" for k in REWARD_TERMS],
]  # fmt: skip


@dataclass
class PPOConfig:
    """PPO hyperparameters (defaults: the paper, rsl_rl style).

    Attributes:
        condition: the training stack of :func:`asvrl.transforms.make_env` (``"train"``: paper DR
            with the rate limiter; ``"train-norate"``; ``"train-authors"``, ``"train-authors-norate"``).
        num_envs: parallel envs. iterations: PPO iterations. steps_per_env: horizon per iteration.
        epochs, minibatches: passes over each rollout and minibatches per pass.
        clip: PPO ratio clip epsilon (also the value clip).
        value_coef: critic loss coefficient (L2). entropy_coef: entropy bonus (authors' final: 0).
        gamma, lam: discount and GAE lambda.
        lr: initial learning rate. schedule: ``"adaptive"`` (KL) or ``"fixed"``.
        desired_kl: KL target of the adaptive schedule.
        max_grad_norm: gradient-norm clip.
        init_std: initial action std. hidden: hidden layer widths of both networks.
        seed: seeds torch, the env and its transforms.
        device: ``"cpu"`` or ``"cuda"``.
        checkpoint_every: iterations between checkpoints (and one at the end).
        threads: torch intra-op threads (0: leave torch's default).
        compile: ``torch.compile`` the networks used in the update (~10 s once, ~30 % faster).
        update_chunks: each minibatch's gradient is accumulated over this many equal chunks before
            its single optimizer step: the same update (up to float rounding), but the 64-wide
            activations of a chunk stay in cache on a CPU (~10 % faster at 49k samples).
    """

    condition: str = "train"
    num_envs: int = 4096
    iterations: int = 200
    steps_per_env: int = 48
    epochs: int = 5
    minibatches: int = 4
    clip: float = 0.2
    value_coef: float = 1.0
    entropy_coef: float = 0.0
    gamma: float = 0.99
    lam: float = 0.95
    lr: float = 5e-4
    schedule: str = "adaptive"
    desired_kl: float = 0.01
    max_grad_norm: float = 1.0
    init_std: float = 1.0
    hidden: tuple[int, ...] = (64, 64)
    seed: int = 0
    device: str = "cpu"
    checkpoint_every: int = 50
    threads: int = 0
    compile: bool = True
    update_chunks: int = 2

    def __post_init__(self) -> None:
        if self.schedule not in ("adaptive", "fixed"):
            raise ValueError(f"schedule must be 'adaptive' or 'fixed', got {self.schedule!r}")
        for name in ("num_envs", "iterations", "steps_per_env", "epochs", "minibatches"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1")
        if (self.num_envs * self.steps_per_env) % self.minibatches:
            raise ValueError("num_envs * steps_per_env must be divisible by minibatches")
        if self.update_chunks < 1 or (self.num_envs * self.steps_per_env // self.minibatches) % self.update_chunks:
            raise ValueError("the minibatch size must be divisible by update_chunks (>= 1)")


@dataclass
class TrainResult:
    actor: torch.nn.Module
    critic: torch.nn.Module
    log: list[dict] = field(default_factory=list)
    wall_s: float = 0.0


def _explained_variance(pred: torch.Tensor, target: torch.Tensor) -> float:
    var = target.var()
    return float(1.0 - (target - pred).var() / var) if var > 0 else float("nan")


def train(
    cfg: PPOConfig,
    env: EnvBase | None = None,
    run_dir: str | Path | None = None,
    resume: bool = False,
    progress: bool = True,
    callback: Callable[[int, dict, torch.nn.Module], None] | None = None,
) -> TrainResult:
    """Trains a capture policy; returns the actor, critic and the per-iteration log.

    Args:
        cfg: hyperparameters.
        env: your own env stack (batched, emitting ``observation`` [N, 8]); by default
            ``make_env(cfg.condition, cfg.num_envs, cfg.device, cfg.seed)``.
        run_dir: where ``config.yaml``, ``train_log.csv`` and ``checkpoint.pt`` go (nothing written
            when ``None``).
        resume: continue exactly from ``run_dir/checkpoint.pt``.
        progress: show a tqdm bar with the live return and success rate.
        callback: called as ``callback(iteration, log_row, actor)`` after every iteration; its time is
            excluded from the logged ``wall_s``.
    """
    from asvrl.transforms import make_env  # training sits above transforms

    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    device = torch.device(cfg.device)
    torch.manual_seed(cfg.seed)
    if env is None:
        env = make_env(cfg.condition, num_envs=cfg.num_envs, device=device, seed=cfg.seed)
    n = env.batch_size[0]
    actor, critic, policy_module, value_module, recorder = make_actor_critic(
        hidden=cfg.hidden, init_std=cfg.init_std, compile=cfg.compile
    )
    actor.to(device)
    critic.to(device)
    loss_fn = ClipPPOLoss(
        policy_module, value_module, clip_epsilon=cfg.clip, entropy_bonus=cfg.entropy_coef > 0,
        entropy_coeff=cfg.entropy_coef, critic_coeff=cfg.value_coef, loss_critic_type="l2",
        clip_value=True, normalize_advantage=False,
    )  # fmt: skip
    gae = GAE(gamma=cfg.gamma, lmbda=cfg.lam, value_network=None)
    optim = torch.optim.Adam(list(actor.parameters()) + list(critic.parameters()), lr=cfg.lr)
    lr = cfg.lr

    run = Path(run_dir) if run_dir is not None else None
    log: list[dict] = []
    start_it, wall0 = 0, 0.0
    ep_ret = torch.zeros(n, device=device)
    ep_len = torch.zeros(n, device=device)
    td = env.reset()
    if run is not None:
        run.mkdir(parents=True, exist_ok=True)
        if resume:
            ck = torch.load(run / "checkpoint.pt", weights_only=True, map_location=device)
            actor.load_state_dict(ck["actor"])
            critic.load_state_dict(ck["critic"])
            optim.load_state_dict(ck["optim"])
            lr, start_it, wall0 = ck["lr"], ck["iteration"], ck["wall_s"]
            env_restore(env, ck["env"])
            td = TensorDict.from_dict(ck["td"], batch_size=[n], device=device)
            ep_ret, ep_len = ck["ep_ret"].to(device), ck["ep_len"].to(device)
            torch.set_rng_state(ck["torch_rng"])
            with open(run / "train_log.csv") as f:
                log = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)][:start_it]
        else:
            save_yaml(cfg, run / "config.yaml")
        with open(run / "train_log.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=LOG_COLUMNS)
            w.writeheader()
            w.writerows(log)

    T, mb_size = cfg.steps_per_env, n * cfg.steps_per_env // cfg.minibatches
    chunk = mb_size // cfg.update_chunks
    log_2pi = math.log(2 * math.pi)
    t_start = time.perf_counter() - wall0
    bar = tqdm(range(start_it, cfg.iterations), disable=not progress, desc="PPO", initial=start_it,
               total=cfg.iterations)  # fmt: skip
    for it in bar:
        # ------------------------------------------------------------------ collect
        t_iter = time.perf_counter()
        obs_b, act_b, logp_b, loc_b, scale_b, v_b, nv_b = ([] for _ in range(7))
        rew_b, done_b, term_b = [], [], []
        term_sums = {k: torch.zeros((), device=device) for k in REWARD_TERMS}
        finished_ret, finished_len, finished_succ = [], [], []
        with torch.no_grad():
            v_obs = critic(td["observation"])
            for _ in range(T):
                obs = td["observation"]
                loc, scale = actor(obs)
                noise = torch.randn_like(loc)
                action = loc + scale * noise
                logp = (-0.5 * noise * noise - scale.log() - 0.5 * log_2pi).sum(-1, keepdim=True)
                td["action"] = action
                full, td = env.step_and_maybe_reset(td)
                nxt = full["next"]
                reward, done, terminated = nxt["reward"], nxt["done"], nxt["terminated"]
                obs_b.append(obs)
                act_b.append(action)
                logp_b.append(logp)
                loc_b.append(loc)
                scale_b.append(scale)
                v_b.append(v_obs)
                v_next = critic(nxt["observation"])
                nv_b.append(v_next)
                rew_b.append(reward)
                done_b.append(done)
                term_b.append(terminated)
                if "reward_terms" in nxt.keys():
                    for k in REWARD_TERMS:
                        term_sums[k] = term_sums[k] + nxt["reward_terms", k].mean()
                ep_ret += reward.squeeze(-1)
                ep_len += 1
                d = done.squeeze(-1)
                # the value of the next observation is that of the next step's, except where the
                # env was reset: evaluate the critic only on those rows
                v_obs = v_next
                if d.any():
                    idx = d.nonzero().squeeze(-1)
                    v_obs = v_next.index_copy(0, idx, critic(td["observation"][idx]))
                    finished_ret.append(ep_ret[d])
                    finished_len.append(ep_len[d])
                    finished_succ.append(terminated.squeeze(-1)[d].float())
                    ep_ret = torch.where(d, torch.zeros_like(ep_ret), ep_ret)
                    ep_len = torch.where(d, torch.zeros_like(ep_len), ep_len)
        batch = TensorDict(
            {
                "observation": torch.stack(obs_b, 1),
                "action": torch.stack(act_b, 1),
                "action_log_prob": torch.stack(logp_b, 1).squeeze(-1),
                "old_loc": torch.stack(loc_b, 1),
                "old_scale": torch.stack(scale_b, 1),
                "state_value": torch.stack(v_b, 1),
                "next": {
                    "state_value": torch.stack(nv_b, 1),
                    "reward": torch.stack(rew_b, 1),
                    "done": torch.stack(done_b, 1),
                    "terminated": torch.stack(term_b, 1),
                },
            },
            batch_size=[n, T],
            device=device,
        )
        with torch.no_grad():
            gae(batch)
        adv = batch["advantage"]
        batch["advantage"] = (adv - adv.mean()) / (adv.std() + 1e-8)
        # one shuffle, gathered once and reused by every epoch (rsl_rl): minibatches are slices
        flat = batch.reshape(-1)[torch.randperm(n * T, device=device)]
        t_collect = time.perf_counter() - t_iter
        # ------------------------------------------------------------------ update
        kls, clips, vlosses, plosses = [], [], [], []
        for _ in range(cfg.epochs):
            for i in range(cfg.minibatches):
                mb = flat[i * mb_size : (i + 1) * mb_size]
                optim.zero_grad(set_to_none=True)
                kl = clip_f = v_l = p_l = 0.0
                for c in range(cfg.update_chunks):
                    part = mb[c * chunk : (c + 1) * chunk] if cfg.update_chunks > 1 else mb
                    out = loss_fn(part)
                    total = out["loss_objective"] + out["loss_critic"]
                    if "loss_entropy" in out.keys():
                        total = total + out["loss_entropy"]
                    (total / cfg.update_chunks).backward()
                    # analytic KL between rollout-time and current (pre-step) policy, from the
                    # loss's own actor forward
                    loc_new, scale_new = (x.detach() for x in recorder.last)
                    kl += float(gaussian_kl(part["old_loc"], part["old_scale"], loc_new, scale_new).mean())
                    clip_f += float(out["clip_fraction"])
                    v_l += float(out["loss_critic"].detach())
                    p_l += float(out["loss_objective"].detach())
                kl /= cfg.update_chunks
                kls.append(kl)
                clips.append(clip_f / cfg.update_chunks)
                vlosses.append(v_l / cfg.update_chunks)
                plosses.append(p_l / cfg.update_chunks)
                if cfg.schedule == "adaptive":  # the lr of this minibatch's step, from its KL
                    lr = adaptive_lr(lr, kl, cfg.desired_kl)
                    for g in optim.param_groups:
                        g["lr"] = lr
                torch.nn.utils.clip_grad_norm_(list(actor.parameters()) + list(critic.parameters()), cfg.max_grad_norm)
                optim.step()
        # ------------------------------------------------------------------ log
        fr = torch.cat(finished_ret) if finished_ret else torch.empty(0)
        row = {
            "iteration": it + 1,
            "env_steps": (it + 1) * n * T,
            "wall_s": time.perf_counter() - t_start,
            "mean_return": float(fr.mean()) if fr.numel() else float("nan"),
            "mean_step_reward": float(batch["next", "reward"].mean()),
            "success_rate": float(torch.cat(finished_succ).mean()) if finished_succ else float("nan"),
            "mean_episode_length": float(torch.cat(finished_len).mean()) if finished_len else float("nan"),
            "lr": lr,
            "kl": sum(kls) / len(kls) if kls else float("nan"),
            "clip_fraction": sum(clips) / len(clips),
            "explained_variance": _explained_variance(flat["state_value"], flat["value_target"]),
            "value_loss": sum(vlosses) / len(vlosses),
            "policy_loss": sum(plosses) / len(plosses),
            "action_std": float(actor.log_std.detach().exp().mean()),
            "collect_s": t_collect,
            "update_s": time.perf_counter() - t_iter - t_collect,
            **{f"term_{k}": float(v) / T for k, v in term_sums.items()},
        }
        log.append(row)
        bar.set_postfix(ret=f"{row['mean_return']:.2f}", succ=f"{row['success_rate']:.2f}")
        if run is not None:
            with open(run / "train_log.csv", "a", newline="") as f:
                csv.DictWriter(f, fieldnames=LOG_COLUMNS).writerow(row)
            if (it + 1) % cfg.checkpoint_every == 0 or it + 1 == cfg.iterations:
                torch.save(
                    {
                        "actor": actor.state_dict(),
                        "critic": critic.state_dict(),
                        "optim": optim.state_dict(),
                        "lr": lr,
                        "iteration": it + 1,
                        "wall_s": row["wall_s"],
                        "env": env_snapshot(env),
                        "td": td.to_dict(),
                        "ep_ret": ep_ret,
                        "ep_len": ep_len,
                        "torch_rng": torch.get_rng_state(),
                        "config": to_dict(cfg),
                    },
                    run / "checkpoint.pt",
                )
        if callback is not None:
            t_cb = time.perf_counter()
            callback(it + 1, row, actor)
            t_start += time.perf_counter() - t_cb  # evaluation callbacks do not count as training time
    bar.close()
    return TrainResult(actor, critic, log, time.perf_counter() - t_start)
