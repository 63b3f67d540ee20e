"""Time to a solving policy: wall time and env steps until the deterministic policy first reaches
all 15 paper goals, per trainer, training configuration and seed.

    python benchmarks/time_to_policy.py --trainer asvrl rsl_rl --preset paper --seeds 0 1 2 3 4
    python benchmarks/time_to_policy.py --trainer asvrl --preset fast --seeds 0 1 2 3 4 --eval-every 2
    python benchmarks/time_to_policy.py --preset fast --num-envs 512 --lr 1e-3   # a point of a search
    python benchmarks/time_to_policy.py --grad-clip per_network --tag paper-per-network  # rsl_rl 5.x's clip

Trainers: asvrl's PPO (:func:`asvrl.training.train`) and rsl_rl's ``OnPolicyRunner`` (the authors'
library, ``pip install -e '.[bench]'``) on the same torchrl stack (``benchmarks/train_vs_rsl_rl.py``).
Every ``--eval-every`` iterations the deterministic policy runs the 15 paper goals in stage 1
(01-Ideal); that check is timed apart and left out of the training time, so "time to 15/15" is
training time only. A run stops at its first 15/15 (``--stop-at-solve``, default) or after its
iterations; its final policy then runs the 15 goals in both stages (NT, NE at 20 Hz, ER, SR).
One thread per run (``--threads``). Writes ``OUT/runs.csv`` (one row per run), ``OUT/curves.csv``
(goals reached against training time), ``OUT/time_to_policy.png`` and ``OUT/config.yaml``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _final_metrics(policy) -> dict:
    from asvrl.evaluation import paper_goals, run_stage1, run_stage2

    out = {}
    for stage, fn in ((1, run_stage1), (2, run_stage2)):
        m = fn(policy, "01-Ideal", paper_goals()).metrics
        for k in ("NT", "NE_20Hz", "ER", "SR"):
            out[f"s{stage}_{k}"] = round(float(m[k].double().nanmean()), 4)
    return out


def run_asvrl(cfg, eval_every: int, stop: bool, curve: list) -> dict:
    from train_vs_rsl_rl import goals_reached

    from asvrl.deploy import export_controller
    from asvrl.training import train
    from asvrl.transforms import make_env

    env = make_env(cfg.condition, cfg.num_envs, seed=cfg.seed)
    state = {"solved": None}

    def cb(it, row, actor):
        if it % eval_every and it != cfg.iterations:
            return False
        g = goals_reached(export_controller(actor, Path("/tmp/ttp_policy.pt")))
        curve.append({"iteration": it, "train_s": round(row["wall_s"], 2), "env_steps": int(row["env_steps"]), "goals": g})
        if g == 15 and state["solved"] is None:
            state["solved"] = curve[-1]
        return stop and g == 15

    res = train(cfg, env=env, progress=False, callback=cb)
    policy = export_controller(res.actor, Path("/tmp/ttp_policy.pt"))
    its = res.log[-1]["iteration"]
    return {"solved": state["solved"], "iterations": its, "train_s": res.log[-1]["wall_s"], "policy": policy}


def run_rsl(cfg, eval_every: int, stop: bool, curve: list) -> dict:
    import contextlib
    import io

    import torch
    from train_vs_rsl_rl import ClippedPolicy, _rsl_rl, goals_reached, make_vec_env, rsl_config

    from asvrl.transforms import make_env

    _, OnPolicyRunner = _rsl_rl()
    torch.manual_seed(cfg.seed)
    env = make_env(cfg.condition, cfg.num_envs, seed=cfg.seed)
    vec = make_vec_env(env, env.base_env.task.max_steps)
    with contextlib.redirect_stdout(io.StringIO()):
        runner = OnPolicyRunner(vec, rsl_config(cfg), log_dir=None, device="cpu")
    runner.logger.log = lambda **kw: None
    policy = ClippedPolicy(runner.alg.actor, rsl=True)
    solved, train_s, it = None, 0.0, 0
    for it in range(1, cfg.iterations + 1):
        t = time.perf_counter()
        runner.learn(1)
        train_s += time.perf_counter() - t
        if it % eval_every == 0 or it == cfg.iterations:
            runner.alg.actor.eval()
            g = goals_reached(policy)
            runner.alg.actor.train()
            curve.append({"iteration": it, "train_s": round(train_s, 2), "env_steps": it * cfg.num_envs * cfg.steps_per_env,
                          "goals": g})  # fmt: skip
            if g == 15 and solved is None:
                solved = curve[-1]
                if stop:
                    break
    runner.alg.actor.eval()
    return {"solved": solved, "iterations": it, "train_s": train_s, "policy": policy}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trainer", nargs="+", choices=("asvrl", "rsl_rl"), default=["asvrl"])
    ap.add_argument("--preset", default="paper", help="a PPOConfig preset (asvrl.training.config.PRESETS)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--condition", default="train-authors", help="the training condition (default: the sweep's)")
    for flag, typ in (("--num-envs", int), ("--steps-per-env", int), ("--epochs", int), ("--minibatches", int),
                      ("--lr", float), ("--iterations", int), ("--desired-kl", float)):  # fmt: skip
        ap.add_argument(flag, type=typ, default=None, help="override the preset")
    ap.add_argument("--grad-clip", choices=("joint", "per_network"), default=None,
                    help="asvrl's PPOConfig.grad_clip (rsl_rl 5.x clips per network; the paper's rsl_rl jointly)")
    ap.add_argument("--backward", choices=("autograd", "tall", "tall-reorder"), default=None,
                    help="asvrl's PPOConfig.backward")
    ap.add_argument("--eval-every", type=int, default=5, help="iterations between goal checks (not timed)")
    ap.add_argument("--no-stop-at-solve", dest="stop", action="store_false", help="run every iteration")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--tag", default="", help="a name for this configuration in the CSV (default: the preset)")
    ap.add_argument("--out", default="runs/time_to_policy")
    args = ap.parse_args()
    import torch

    from asvrl.training.config import preset

    torch.set_num_threads(args.threads)
    over = {f: getattr(args, f) for f in ("num_envs", "steps_per_env", "epochs", "minibatches", "lr", "iterations",
                                          "desired_kl", "grad_clip", "backward") if getattr(args, f) is not None}  # fmt: skip
    base = dataclasses.replace(preset(args.preset), condition=args.condition, checkpoint_every=10**6, **over)
    tag = args.tag or args.preset
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs_path, curves_path = out / "runs.csv", out / "curves.csv"
    rows = []
    for trainer in args.trainer:
        for seed in args.seeds:
            cfg = dataclasses.replace(base, seed=seed)
            curve: list = []
            t0 = time.perf_counter()
            r = (run_asvrl if trainer == "asvrl" else run_rsl)(cfg, args.eval_every, args.stop, curve)
            s = r["solved"]
            row = {"trainer": trainer, "config": tag, "seed": seed, "num_envs": cfg.num_envs,
                   "steps_per_env": cfg.steps_per_env, "epochs": cfg.epochs, "minibatches": cfg.minibatches,
                   "lr": cfg.lr, "grad_clip": cfg.grad_clip if trainer == "asvrl" else "per_network",
                   "backward": cfg.backward if trainer == "asvrl" else "autograd", "solve_iteration": s["iteration"] if s else "", "solve_train_s": s["train_s"] if s else "",
                   "solve_env_steps": s["env_steps"] if s else "", "iterations": r["iterations"],
                   "s_per_iteration": round(r["train_s"] / r["iterations"], 4), **_final_metrics(r["policy"]),
                   "wall_with_checks_s": round(time.perf_counter() - t0, 1)}  # fmt: skip
            rows.append(row)
            print({k: row[k] for k in ("trainer", "config", "seed", "solve_iteration", "solve_train_s", "s_per_iteration",
                                       "s1_SR", "s2_SR", "s1_ER")}, flush=True)  # fmt: skip
            for path, recs in ((runs_path, [row]), (curves_path, [{"trainer": trainer, "config": tag, "seed": seed, **c}
                                                                   for c in curve])):  # fmt: skip
                new = not path.exists()
                with path.open("a", newline="") as f:
                    w = csv.DictWriter(f, fieldnames=list(recs[0]))
                    if new:
                        w.writeheader()
                    w.writerows(recs)
    for trainer in args.trainer:
        times = [r["solve_train_s"] for r in rows if r["trainer"] == trainer and r["solve_train_s"] != ""]
        n = sum(r["trainer"] == trainer for r in rows)
        med = f"median {statistics.median(times):.1f} s" if times else "never solved"
        print(f"{trainer} {tag}: 15/15 in {len(times)} of {n} seeds; {med} of training to the first 15/15")
    plot(out)


def plot(out: Path) -> None:
    """Goals reached against training time, one line per run, from everything in ``OUT/curves.csv``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(csv.DictReader((out / "curves.csv").open()))
    groups = list(dict.fromkeys((r["trainer"], r["config"]) for r in rows))
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, (trainer, config) in enumerate(groups):
        color = f"C{i}"
        for seed in dict.fromkeys(r["seed"] for r in rows if (r["trainer"], r["config"]) == (trainer, config)):
            pts = [r for r in rows if (r["trainer"], r["config"], r["seed"]) == (trainer, config, seed)]
            ax.plot([float(r["train_s"]) for r in pts], [int(r["goals"]) / 15 for r in pts], color=color, alpha=0.7)
        ax.plot([], [], color=color, label=f"{trainer}, {config}")
    ax.set_xlabel("training time [s] (goal checks excluded)")
    ax.set_ylabel("paper goals reached (of 15)")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "time_to_policy.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
