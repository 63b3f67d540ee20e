"""Obstacles, stage 1: the obstacle-aware policy against the classical baseline on held-out layouts.

For each seed: trains ``train-obstacles`` (``--preset fast``, 32 range beams, net capture, random
layouts) and the plain ``train`` policy (the paper's 8 inputs) with the same preset and seed, then
evaluates, in stage 1:

* ``layouts``: ``--layouts`` random layouts (``LayoutSampler`` defaults: a quay behind half the
  goals at 0.4-1.5 m, up to 8 buoys and moored boats) x the paper's 15 goals, drawn from layout
  seed ``--layout-seed`` (training draws its layouts from generators seeded by the training env's
  own; these are a separate stream); per condition O1-O4 (the sensor as trained, range noise,
  dropout, latency);
* ``near-wall``: the trials of ``layouts`` whose bottle lies within 1.5 m of the quay;
* ``open water``: the 15 paper goals with no obstacle (every beam at its maximum), beside the
  plain policy on the same goals (NT ratio: one policy for both jobs).

Controllers: the obstacle-aware policy, the classical ``LOSAvoidController`` (line of sight with
the gap filter on the same beams) and the plain ``LOSCaptureController`` (no avoidance), on the
same trials. A trial succeeds when the bottle entered the net before the first crossing without
a collision (``captured``); ``SR`` (the paper's: within 0.15 m of the bottle at the crossing, no
collision) is reported beside it. Stage 2 (the twin's own obstacles and lidar) is not in this
study yet.

    python recipes/obstacle_study.py --seeds 0 1 2 3 4 --out docs/obstacles   # what the results pipeline runs
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import torch

from asvrl.baselines import LOSAvoidController, LOSCaptureController
from asvrl.deploy import load_policy
from asvrl.evaluation import run_stage1
from asvrl.evaluation.goals import GoalSet, paper_goals
from asvrl.evaluation.result import batched
from asvrl.geometry.rays import beam_angles
from asvrl.spec.conditions import OBSTACLE_CONDITIONS, OBSTACLE_SENSOR, OBSTACLE_TASK, get_condition
from asvrl.spec.obstacles import FAR, ObstacleLayout
from asvrl.transforms import Condition

METRICS = ("captured", "SR", "collision", "min_clearance", "NT")


def _train(condition: str, seed: int, iterations: int, out: Path, threads: int) -> tuple[Path, float]:
    if (out / "policy.pt").exists():
        return out / "policy.pt", float("nan")
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "asvrl", "train", "--condition", condition, "--preset", "fast", "--iterations",
                    str(iterations), "--seed", str(seed), "--threads", str(threads), "--out", str(out), "--force",
                    "--no-progress"], check=True)  # fmt: skip
    return out / "policy.pt", time.perf_counter() - t0


def _wall_distance(trial) -> float:
    """The bottle's distance to the nearest wall segment of its layout [m] (inf without one)."""
    segs = trial["segments"][0].double().numpy()
    segs = segs[segs[:, 0] < FAR / 2]
    if not len(segs):
        return math.inf
    g = trial["goal"][0].double().numpy()
    a, e = segs[:, :2], segs[:, 2:] - segs[:, :2]
    t = np.clip(((g - a) * e).sum(1) / (e * e).sum(1), 0, 1)
    return float(np.linalg.norm(g - (a + t[:, None] * e), axis=1).min())


def _rows_of(result, controller: str, seed: int, condition: str, subset: str, keep=None) -> dict:
    m = result.numpy()
    idx = np.arange(len(result)) if keep is None else np.flatnonzero(keep)
    row = {"seed": seed, "controller": controller, "condition": condition, "set": subset, "trials": len(idx)}
    for k in METRICS:
        v = m[k][idx] if k in m else np.array([])
        v = v[np.isfinite(v)]  # min_clearance: the trials with an obstacle (open water reads inf); NT: those that crossed
        row[k] = round(float(v.mean()), 4) if len(v) else ""
    return row


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--iterations", type=int, default=600, help="PPO iterations of the obstacle-aware policy")
    ap.add_argument("--plain-iterations", type=int, default=300, help="PPO iterations of the plain policy")
    ap.add_argument("--layouts", type=int, default=200, help="held-out layouts (each with the 15 paper goals)")
    ap.add_argument("--layout-seed", type=int, default=9000)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--work", default="runs/obstacles", help="where the trained policies go")
    ap.add_argument("--out", default="runs/obstacle_study")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    out, runs = Path(args.out), Path(args.work)
    out.mkdir(parents=True, exist_ok=True)
    paper = paper_goals()
    many = GoalSet(tuple(paper.ranges) * args.layouts, tuple(paper.bearings_deg) * args.layouts)
    sampled = {c: Condition(f"{c} (held-out layouts)", "obstacles", get_condition(c).description, rate_limit=1.0,
                            task=OBSTACLE_TASK, ranges=get_condition(c).ranges) for c in OBSTACLE_CONDITIONS}  # fmt: skip
    open_water = ObstacleLayout(name="open water")
    angles = beam_angles(OBSTACLE_SENSOR.num_beams, math.radians(OBSTACLE_SENSOR.fov_deg))
    los = LOSCaptureController()
    classical = {"LOS + gap filter": LOSAvoidController(angles, OBSTACLE_SENSOR.max_range),
                 "LOS (no avoidance)": batched(lambda obs: los(obs[..., :8]))}  # fmt: skip
    rows, times = [], []
    baselines_done = False
    for seed in args.seeds:
        pol_path, t_obst = _train("train-obstacles", seed, args.iterations, runs / f"obstacles-seed{seed}", args.threads)
        plain_path, t_plain = _train("train", seed, args.plain_iterations, runs / f"plain-seed{seed}", args.threads)
        times.append({"seed": seed, "train_obstacles_s": round(t_obst, 1), "train_plain_s": round(t_plain, 1)})
        ctrls = {"policy": load_policy(pol_path)}
        if not baselines_done:  # deterministic controllers: once, on the same trials
            ctrls.update(classical)
        for name, ctrl in ctrls.items():
            for c, cond in sampled.items():
                r = run_stage1(ctrl, cond, goals=many, seed=args.layout_seed)
                near = np.array([_wall_distance(t) <= 1.5 for t in r.trials])
                for subset, keep in (("layouts", None), ("near-wall", near)):
                    rows.append(_rows_of(r, name, seed if name == "policy" else -1, c, subset, keep))
                print(f"seed {seed} {name:20s} {c:16s} captured {rows[-2]['captured']:.3f} collision "
                      f"{rows[-2]['collision']:.3f}", flush=True)  # fmt: skip
            r = run_stage1(ctrl, "O1-Beams", goals=paper, layout=open_water)
            rows.append(_rows_of(r, name, seed if name == "policy" else -1, "O1-Beams", "open water"))
        baselines_done = True
        plain = run_stage1(load_policy(plain_path), "01-Ideal", goals=paper)
        rows.append(_rows_of(plain, "plain policy", seed, "01-Ideal", "open water"))
    with (out / "rows.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    config = {"seeds": args.seeds, "iterations": args.iterations, "plain_iterations": args.plain_iterations,
              "layouts": args.layouts, "layout_seed": args.layout_seed, "preset": "fast", "train_times": times}  # fmt: skip
    (out / "config.json").write_text(json.dumps(config, indent=1) + "\n")
    print(f"wrote {out / 'rows.csv'}")


if __name__ == "__main__":
    main()
