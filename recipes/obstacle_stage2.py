"""Obstacles, stage 2: the policies of ``recipes/obstacle_study.py`` on the twin's own obstacles and lidar.

Each seed's obstacle-aware policy and the classical ``LOSAvoidController`` on ``--layouts`` held-out
layouts x ``--goals`` of the paper's 15 goals (a layout per trial, drawn from the training
sampler around its goal with the layout seed: the same layout in both stages), under O1-Beams: the twin's hull
(6-DOF, its own collision check) and its lidar (360 beams at 10 Hz, 2 cm noise, 1 % dropouts,
50 ms latency) read through the boat's own scan-to-beams path, beside the same trials in stage 1.

    python recipes/obstacle_stage2.py --policies runs/reproduce/obstacles --seeds 0 1 2 3 4 --out docs/obstacles_stage2
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import numpy as np
import torch

from asvrl.baselines import LOSAvoidController
from asvrl.deploy import load_policy
from asvrl.evaluation import run_stage1, run_stage2
from asvrl.evaluation.goals import GoalSet, paper_goals
from asvrl.evaluation.stage2 import trial_layout
from asvrl.geometry.rays import beam_angles
from asvrl.spec.conditions import OBSTACLE_SENSOR, OBSTACLE_TASK
from asvrl.transforms import Condition

METRICS = ("captured", "SR", "collision", "min_clearance", "NT")


def _row(metrics: list[dict], controller: str, seed: int, stage: int) -> dict:
    row = {"seed": seed, "controller": controller, "stage": stage, "trials": len(metrics)}
    for k in METRICS:
        v = np.array([m[k] for m in metrics], dtype=float)
        v = v[np.isfinite(v)]
        row[k] = round(float(v.mean()), 4) if len(v) else ""
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policies", default="runs/obstacles", help="the obstacle study's policies (obstacles-seed<k>/policy.pt)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--layouts", type=int, default=4, help="held-out layouts, each with --goals of the paper's goals")
    ap.add_argument("--goals", type=int, default=15)
    ap.add_argument("--layout-seed", type=int, default=9000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default="runs/obstacle_stage2")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    paper = paper_goals()
    pick = np.linspace(0, len(paper) - 1, args.goals).round().astype(int)
    ranges = tuple(float(paper.ranges[i]) for i in pick) * args.layouts
    bearings = tuple(float(paper.bearings_deg[i]) for i in pick) * args.layouts
    goals = GoalSet(ranges, bearings)
    sampler = Condition("drawn", rate_limit=1.0, task=OBSTACLE_TASK, ranges=OBSTACLE_SENSOR)
    # a layout per trial, drawn once around its goal: the very same one in both stages
    layouts = [trial_layout(sampler, None, goals, i, args.layout_seed * 1000 + i) for i in range(len(goals))]
    ctrls = [("LOS + gap filter", -1, LOSAvoidController(beam_angles(32, 2 * math.pi), OBSTACLE_SENSOR.max_range))]
    ctrls += [("policy", s, load_policy(Path(args.policies) / f"obstacles-seed{s}" / "policy.pt")) for s in args.seeds]
    rows = []
    for name, seed, ctrl in ctrls:
        for stage, run in ((1, run_stage1), (2, run_stage2)):
            ms = [run(ctrl, "O1-Beams", goals=GoalSet((goals.ranges[i],), (goals.bearings_deg[i],)), layout=lay,
                      seed=args.layout_seed + i).summary() for i, lay in enumerate(layouts)]  # fmt: skip
            rows.append(_row(ms, name, seed, stage))
            print(f"{name:18s} seed {seed:2d} stage {stage}: captured {rows[-1]['captured']} collision {rows[-1]['collision']}",
                  flush=True)  # fmt: skip
    with (out / "rows.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"wrote {out / 'rows.csv'}")


if __name__ == "__main__":
    main()
