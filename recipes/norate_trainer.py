"""Why the no-rate-limit policy does not weave here, candidate 1: does rsl_rl's PPO (the authors' trainer) give a no-rate-limit policy that
weaves on the rate-limited boat where asvrl's does not?

    python recipes/norate_trainer.py --trainer rsl_rl --seeds 0 1 --iterations 120 --out runs/norate_trainer

Trains on ``train-authors-norate`` (the sweep's ``no_rate_limit`` variant: the authors' DR, no
limiter) with the paper's PPO configuration, then runs the 15 paper goals under 03-NoRateLim and
04-LDandNRL (the boat keeps its limiter) in both stages: ER, NE at 20 Hz, SR, the mean |command|
the policy sends, and the fraction of thruster-steps where the MCU's limiter changed the command
(|sent - applied| > 1e-6). Per seed a row of ``OUT/rows.csv`` (a rerun replaces its own
(trainer, seed) rows and keeps the others, so both trainers share one file); the sweep's five asvrl seeds
(``docs/sweep_summary.csv``) are the asvrl side. Needs the ``bench`` extra for rsl_rl.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))


def command_stats(res) -> tuple[float, float]:
    """Mean |command| over every thruster-step, and the fraction the limiter changed."""
    import numpy as np

    sent = np.concatenate([np.abs(np.asarray(t["command"], dtype=float)).reshape(-1) for t in res.trials])
    diff = np.concatenate([np.abs(np.asarray(t["command"], dtype=float) - np.asarray(t["applied_command"], dtype=float)
                           ).reshape(-1) for t in res.trials])  # fmt: skip
    return float(np.nanmean(sent)), float(np.nanmean(diff > 1e-6))


def score(policy) -> dict:
    """ER, NE at 20 Hz, SR and the command statistics of ``policy`` on the 15 paper goals under
    03-NoRateLim and 04-LDandNRL in both stages, keyed ``03_s1_ER`` ... ``04_s2_limiter_binds``."""
    from asvrl.evaluation import paper_goals, run_stage1, run_stage2

    row = {}
    for cond in ("03-NoRateLim", "04-LDandNRL"):
        for stage, fn in ((1, run_stage1), (2, run_stage2)):
            res = fn(policy, cond, paper_goals())
            m = res.metrics
            mean_cmd, binds = command_stats(res)
            pre = f"{cond[:2]}_s{stage}"
            row.update({f"{pre}_ER": round(float(m["ER"].double().nanmean()), 4),
                        f"{pre}_NE20": round(float(m["NE_20Hz"].double().mean()), 3),
                        f"{pre}_SR": round(float(m["SR"].double().mean()), 3),
                        f"{pre}_mean_abs_command": round(mean_cmd, 4), f"{pre}_limiter_binds": round(binds, 4)})  # fmt: skip
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trainer", choices=("asvrl", "rsl_rl"), default="rsl_rl")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    ap.add_argument("--iterations", type=int, default=120, help="the sweep's 120 by default")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="runs/norate_trainer")
    args = ap.parse_args()
    import torch
    from time_to_policy import run_asvrl, run_rsl

    from asvrl.training import PPOConfig

    torch.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "rows.csv"
    # rows of other (trainer, seed) pairs already there are kept: both trainers share one file
    rows = list(csv.DictReader(path.read_text().splitlines())) if path.exists() else []
    for seed in args.seeds:
        rows = [r for r in rows if (r["trainer"], int(r["seed"])) != (args.trainer, seed)]
        cfg = dataclasses.replace(PPOConfig(condition="train-authors-norate", iterations=args.iterations,
                                            checkpoint_every=10**6), seed=seed)  # fmt: skip
        t0 = time.perf_counter()
        trained = (run_asvrl if args.trainer == "asvrl" else run_rsl)(cfg, 10**6, False, [])
        policy = trained["policy"]
        row = {"trainer": args.trainer, "seed": seed, "iterations": trained["iterations"],
               "train_s": round(trained["train_s"], 1), **score(policy)}  # fmt: skip
        row["wall_s"] = round(time.perf_counter() - t0, 1)
        rows.append(row)
        print(row, flush=True)
        with path.open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(row))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()
