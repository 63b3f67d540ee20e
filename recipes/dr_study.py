"""How the 03/04 degradation depends on the domain-randomization variant, over several seeds.

Trains the policy WITHOUT the rate limiter under both DR variants (the paper's text: observation
and action noise, u0 ~ U[-0.7, 0.7]; the authors' code: no noise, u0 ~ U[0, 0.7], speed window
from -0.05) for each seed, and evaluates each on conditions 03-NoRateLim and 04-LDandNRL in both
stages. Writes ``dr_study.csv`` (one row per variant, seed, condition, stage) and prints the
per-seed spread.

    python recipes/dr_study.py [--seeds 0 1 2] [--iterations 120] [--out runs/dr_study]
"""

from __future__ import annotations

import argparse
import csv
import statistics
from pathlib import Path

import torch

from asvrl.deploy import export_controller
from asvrl.evaluation import paper_goals, run_stage1, run_stage2
from asvrl.training import PPOConfig, train


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--iterations", type=int, default=120)
    ap.add_argument("--num-envs", type=int, default=4096)
    ap.add_argument("--out", default="runs/dr_study")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for variant, cond in (("paper", "train-norate"), ("authors", "train-authors-norate")):
        for seed in args.seeds:
            cfg = PPOConfig(condition=cond, seed=seed, iterations=args.iterations, num_envs=args.num_envs)
            res = train(cfg, run_dir=out / f"{variant}_seed{seed}", progress=False)
            policy = export_controller(res.actor, out / f"{variant}_seed{seed}" / "policy.pt")
            torch.set_num_threads(1)
            for c in ("03-NoRateLim", "04-LDandNRL"):
                keys = ("NT", "NE_20Hz", "ER", "FD", "PD", "SR")
                m1 = run_stage1(policy, c, paper_goals()).metrics
                m2 = run_stage2(policy, c, paper_goals()).metrics
                means = {
                    1: {k: float(m1[k].mean()) for k in keys},
                    2: {k: float(m2[k].mean()) for k in keys},
                }
                for stage, vals in means.items():
                    rows.append({"variant": variant, "seed": seed, "condition": c, "stage": stage,
                                 **{k: round(v, 4) for k, v in vals.items()}})  # fmt: skip
                    print(rows[-1], flush=True)
            torch.set_num_threads(2)
    with open(out / "dr_study.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for variant in ("paper", "authors"):
        for c in ("03-NoRateLim", "04-LDandNRL"):
            for stage in (1, 2):
                er = [r["ER"] for r in rows if (r["variant"], r["condition"], r["stage"]) == (variant, c, stage)]
                sr = [r["SR"] for r in rows if (r["variant"], r["condition"], r["stage"]) == (variant, c, stage)]
                sd = statistics.stdev(er) if len(er) > 1 else float("nan")
                print(f"{variant:8s} {c} stage {stage}: ER per seed {er} (mean {statistics.mean(er):.2f} +- {sd:.2f}), "
                      f"SR {statistics.mean(sr):.2f}")


if __name__ == "__main__":
    main()
