"""asvrl's PPO against rsl_rl's (the authors' library), same env stack, configuration and seed.

One after the other in one process, on ``make_env("train", 4096)`` with the paper's PPO
configuration (48 steps x 4096 envs per iteration, 5 epochs x 4 minibatches, clip 0.2, lr 5e-4
adaptive on KL 0.01, gamma 0.99, lambda 0.95, 64x64 ELU actor and critic, learned std from 1.0,
no entropy bonus, time-outs bootstrapped): seconds per iteration split into collection and update,
and, every ``--eval-every`` iterations, how many of the 15 paper goals the deterministic policy
reaches in stage 1 (01-Ideal, 9 m distance clip as deployed), with the first iteration that
reaches all 15. Needs the ``bench`` extra: ``pip install -e '.[bench]'`` (``rsl-rl-lib``).
The summary gives the mean over every iteration and the median from the third on (the steady
state: the first two carry ``torch.compile``'s and the allocator's warm-up).

    python benchmarks/train_vs_rsl_rl.py [--iterations 200] [--num-envs 4096] [--eval-every 10] [--out runs/rsl_bench]
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import dataclasses
import io
import time
from pathlib import Path

import torch
from tensordict import TensorDict
from torch import nn

from asvrl.evaluation import paper_goals, run_stage1
from asvrl.training import PPOConfig, train
from asvrl.transforms import make_env


def _rsl_rl():
    try:
        from rsl_rl.env import VecEnv
        from rsl_rl.runners import OnPolicyRunner
    except ImportError as e:
        raise SystemExit("this benchmark needs rsl_rl: pip install -e '.[bench]'  (rsl-rl-lib)") from e
    return VecEnv, OnPolicyRunner


def make_vec_env(env, max_episode_length: int):
    """rsl_rl's ``VecEnv`` over a torchrl stack (observation group ``policy``; ``time_outs`` in extras)."""
    VecEnv, _ = _rsl_rl()

    class TorchRLVecEnv(VecEnv):
        def __init__(self):
            self.env, self.num_envs, self.num_actions = env, env.batch_size[0], 2
            self.max_episode_length, self.device, self.cfg = max_episode_length, env.device, {}
            self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long)
            self.td = env.reset()

        def get_observations(self) -> TensorDict:
            return TensorDict({"policy": self.td["observation"]}, batch_size=[self.num_envs])

        def step(self, actions):
            self.td["action"] = actions
            full, self.td = self.env.step_and_maybe_reset(self.td)
            nxt = full["next"]
            done = nxt["done"].squeeze(-1)
            self.episode_length_buf = torch.where(done, 0, self.episode_length_buf + 1)
            extras = {"time_outs": nxt["truncated"].squeeze(-1), "log": {}}
            return self.get_observations(), nxt["reward"].squeeze(-1), done.float(), extras

    return TorchRLVecEnv()


def rsl_config(cfg: PPOConfig) -> dict:
    mlp = {"class_name": "rsl_rl.models.MLPModel", "hidden_dims": list(cfg.hidden), "activation": "elu"}
    return {
        "num_steps_per_env": cfg.steps_per_env, "save_interval": 10**9, "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
        "actor": {**mlp, "distribution_cfg": {"class_name": "rsl_rl.modules.GaussianDistribution",
                                              "init_std": cfg.init_std, "std_type": "log"}},
        "critic": dict(mlp),
        "algorithm": {"class_name": "rsl_rl.algorithms.PPO", "num_learning_epochs": cfg.epochs,
                      "num_mini_batches": cfg.minibatches, "clip_param": cfg.clip, "gamma": cfg.gamma, "lam": cfg.lam,
                      "value_loss_coef": cfg.value_coef, "entropy_coef": cfg.entropy_coef, "learning_rate": cfg.lr,
                      "max_grad_norm": cfg.max_grad_norm, "schedule": cfg.schedule, "desired_kl": cfg.desired_kl,
                      "use_clipped_value_loss": True},
        "check_for_nan": False,
    }  # fmt: skip


class ClippedPolicy(nn.Module):
    """The deterministic policy on ``[B, 8]`` observations, distance clipped at 9 m as deployed."""

    def __init__(self, actor: nn.Module, rsl: bool):
        super().__init__()
        self.actor, self.rsl = actor, rsl

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        obs = torch.cat((obs[:, :7], obs[:, 7:].clamp_max(9.0)), -1)
        out = self.actor(TensorDict({"policy": obs}, batch_size=[obs.shape[0]])) if self.rsl else self.actor(obs)
        return out.clamp(-1.0, 1.0)


def goals_reached(policy: nn.Module) -> int:
    with torch.no_grad():
        m = run_stage1(policy, "01-Ideal", paper_goals()).metrics
    return int(m["SR"].sum())


def run_asvrl(cfg: PPOConfig, eval_every: int, compile_step: bool = False) -> list[dict]:
    rows = []
    env = make_env(cfg.condition, cfg.num_envs, seed=cfg.seed, compile_step=compile_step)

    def cb(it, row, actor):
        rec = {"iteration": it, "collect_s": row["collect_s"], "update_s": row["update_s"], "goals": ""}
        if it % eval_every == 0 or it == cfg.iterations:
            from asvrl.deploy import export_controller

            rec["goals"] = goals_reached(export_controller(actor, Path("/tmp/asvrl_bench_policy.pt")))
        rows.append(rec)

    train(cfg, env=env, progress=False, callback=cb)
    return rows


def run_rsl(cfg: PPOConfig, eval_every: int, compile_step: bool = False) -> list[dict]:
    _, OnPolicyRunner = _rsl_rl()
    torch.manual_seed(cfg.seed)
    env = make_env(cfg.condition, cfg.num_envs, seed=cfg.seed, compile_step=compile_step)
    vec = make_vec_env(env, env.base_env.task.max_steps)
    with contextlib.redirect_stdout(io.StringIO()):
        runner = OnPolicyRunner(vec, rsl_config(cfg), log_dir=None, device="cpu")
    rows, times = [], {}
    log = runner.logger.log

    def capture(**kw):
        times.update(collect_s=kw["collect_time"], update_s=kw["learn_time"])
        with contextlib.redirect_stdout(io.StringIO()):
            log(**kw)

    runner.logger.log = capture
    for it in range(1, cfg.iterations + 1):
        runner.learn(1)
        rec = {"iteration": it, **times, "goals": ""}
        if it % eval_every == 0 or it == cfg.iterations:
            runner.alg.actor.eval()
            rec["goals"] = goals_reached(ClippedPolicy(runner.alg.actor, rsl=True))
            runner.alg.actor.train()
        rows.append(rec)
    return rows


def update_ab(cfg: PPOConfig, backwards: list[str], rounds: int) -> list[dict]:
    """The update alone, interleaved: asvrl's PPO with each ``backward`` and rsl_rl's PPO, each on a
    rollout it collected from the same env stack, updated in turn ``rounds`` times (the first round
    is warm-up: ``torch.compile`` and the allocator). Interleaving cancels the machine's drift, which
    on these VMs moves back-to-back 70 s runs by 10 %."""
    import statistics

    from asvrl.training import PPO

    _, OnPolicyRunner = _rsl_rl()
    algos = {}
    for b in backwards:
        torch.manual_seed(cfg.seed)
        algos[f"asvrl backward={b}"] = PPO.from_config(dataclasses.replace(cfg, backward=b))
    env = make_env(cfg.condition, cfg.num_envs, seed=cfg.seed)
    first = next(iter(algos.values()))
    td = env.reset()
    with torch.no_grad():
        for _ in range(cfg.steps_per_env):
            td["action"] = first.act(td["observation"])
            full, td = env.step_and_maybe_reset(td)
            first.process_env_step(full["next"], td["observation"])
    batch = first.compute_returns()  # every asvrl variant starts from the same weights: the same batch
    torch.manual_seed(cfg.seed)
    vec = make_vec_env(make_env(cfg.condition, cfg.num_envs, seed=cfg.seed), env.base_env.task.max_steps)
    with contextlib.redirect_stdout(io.StringIO()):
        runner = OnPolicyRunner(vec, rsl_config(cfg), log_dir=None, device="cpu")
    obs = vec.get_observations()
    with torch.inference_mode():
        for _ in range(cfg.steps_per_env):
            obs, rew, dones, extras = vec.step(runner.alg.act(obs))
            runner.alg.process_env_step(obs, rew, dones, extras)
        runner.alg.compute_returns(obs)
    runs = {**{k: (lambda a=a: (setattr(a, "batch", batch.clone()), a.update())) for k, a in algos.items()},
            "rsl_rl": runner.alg.update}  # rsl_rl's update leaves its rollout in place (clear() rewinds)
    times: dict[str, list[float]] = {k: [] for k in runs}
    for r in range(rounds):
        for k, fn in runs.items():
            t = time.perf_counter()
            fn()
            if r:
                times[k].append(time.perf_counter() - t)
    ref = statistics.median(times["rsl_rl"])
    return [{"run": k, "median_update_s": round(statistics.median(v), 4), "min_update_s": round(min(v), 4),
             "rounds": len(v), "speed_vs_rsl_rl": round(ref / statistics.median(v), 4)} for k, v in times.items()]


def summary(name: str, rows: list[dict]) -> dict:
    import statistics

    c = sum(r["collect_s"] for r in rows) / len(rows)
    u = sum(r["update_s"] for r in rows) / len(rows)
    steady = rows[2:] or rows
    first = next((r["iteration"] for r in rows if r["goals"] == 15), None)
    best = max((r["goals"] for r in rows if r["goals"] != ""), default=0)
    return {"library": name, "s_per_iteration": c + u, "collect_s": c, "update_s": u,
            "median_s_per_iteration": statistics.median(r["collect_s"] + r["update_s"] for r in steady),
            "median_collect_s": statistics.median(r["collect_s"] for r in steady),
            "median_update_s": statistics.median(r["update_s"] for r in steady),
            "first_iteration_all_15": first, "best_goals": best}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--iterations", type=int, default=200)
    ap.add_argument("--num-envs", type=int, default=4096)
    ap.add_argument("--eval-every", type=int, default=10)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="runs/rsl_bench")
    ap.add_argument("--precision", choices=("fp32", "bf16"), default="fp32", help="asvrl's PPOConfig.precision")
    ap.add_argument("--compile-step", action="store_true", help="the compiled env step, for both libraries")
    ap.add_argument("--grad-clip", choices=("joint", "per_network"), default="joint",
                    help="asvrl's PPOConfig.grad_clip (rsl_rl 5.x clips per network)")
    ap.add_argument("--backward", nargs="+", choices=("autograd", "tall", "tall-reorder"), default=["tall-reorder"],
                    help="asvrl's PPOConfig.backward; several: one asvrl run each (levers measured in one run)")
    ap.add_argument("--update-rounds", type=int, default=0,
                    help="also time the update alone, interleaved over this many rounds (writes update_ab.csv)")
    ap.add_argument("--no-training", action="store_true", help="only the interleaved update timing")
    args = ap.parse_args()
    _rsl_rl()
    base = PPOConfig(iterations=args.iterations, num_envs=args.num_envs, seed=args.seed, checkpoint_every=10**6,
                     precision=args.precision, grad_clip=args.grad_clip)  # fmt: skip
    print(f"asvrl precision {args.precision}, compiled env step {args.compile_step}", flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs = [(f"asvrl backward={b}" if len(args.backward) > 1 else "asvrl", f"asvrl_{b}" if len(args.backward) > 1
             else "asvrl", run_asvrl, dataclasses.replace(base, backward=b)) for b in args.backward]
    runs.append(("rsl_rl", "rsl_rl", run_rsl, base))
    results = []
    for name, stem, fn, cfg in runs if not args.no_training else ():
        t = time.perf_counter()
        rows = fn(cfg, args.eval_every, args.compile_step)
        with open(out / f"{stem}_iterations.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        results.append(summary(name, rows))
        print(f"{name}: {args.iterations} iterations in {time.perf_counter() - t:.0f} s (with evaluations)", flush=True)
    if results:
        r = results[-1]
        print(f"\n{'library':<28} {'s/it mean':>10} {'s/it median':>12} {'collect':>8} {'update':>8} {'15/15 at':>9} "
              f"{'vs rsl_rl':>10}")  # fmt: skip
        for s in results:
            s["speed_vs_rsl_rl"] = round(r["median_s_per_iteration"] / s["median_s_per_iteration"], 4)
            print(f"{s['library']:<28} {s['s_per_iteration']:>10.3f} {s['median_s_per_iteration']:>12.3f} "
                  f"{s['median_collect_s']:>8.3f} {s['median_update_s']:>8.3f} {str(s['first_iteration_all_15']):>9} "
                  f"{s['speed_vs_rsl_rl']:>9.2f}x")  # fmt: skip
        with open(out / "summary.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(results[0]))
            w.writeheader()
            w.writerows(results)
    if args.update_rounds:
        ab = update_ab(base, args.backward, args.update_rounds)
        print(f"\nthe update alone, interleaved ({ab[0]['rounds']} rounds after one of warm-up):")
        for row in ab:
            print(f"{row['run']:<28} median {row['median_update_s']:.3f} s   {row['speed_vs_rsl_rl']:.2f} x rsl_rl")
        with open(out / "update_ab.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(ab[0]))
            w.writeheader()
            w.writerows(ab)

if __name__ == "__main__":
    main()
