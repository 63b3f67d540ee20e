"""Run a policy on goals under conditions, in stage 1 (the batched env) and/or stage 2 (the twin).

    asvrl evaluate --policy runs/ppo/policy.pt                                  # the 15 paper goals, 01-Ideal, both stages
    asvrl evaluate --policy runs/ppo/policy.pt --conditions 07-ThrLoE50 14-CombPertStr --stages 2
    asvrl evaluate --policy runs/ppo/checkpoint.pt --ranges 3 6 --bearings -60 0 60 --vessel vessel.yaml

The policy is any file ``asvrl.deploy.load_policy`` reads: a TorchScript ``policy.pt``, a training
``checkpoint.pt``, an ONNX model, a Stable-Baselines3 zip, an rsl_rl or an rl_games checkpoint.
Writes ``OUT/metrics.csv`` (one row per stage, condition and goal: NT, NE, ER, FD, PD, PD_path,
SR, ...), ``OUT/summary.csv`` (the means per stage and condition) and ``OUT/config.yaml``, and
prints the summary.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from asvrl.cli._common import add_out, add_progress, add_seed, add_threads, finite_float, positive_float, start
from asvrl.spec.conditions import CONDITIONS, load_conditions

#: the summary's columns (means over the goals)
SUMMARY = ("NT", "NE", "NE_20Hz", "ER", "FD", "PD", "PD_path", "SR", "captured", "collision", "min_clearance")


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--policy", required=True, help="policy.pt, checkpoint.pt, .onnx, an SB3 zip, an rsl_rl or rl_games checkpoint")
    ap.add_argument("--conditions", nargs="+", default=["01-Ideal"], metavar="CONDITION",
                    help="condition names (default 01-Ideal); your own from --conditions-file too")  # fmt: skip
    ap.add_argument("--conditions-file", help="a YAML list of conditions to register first")
    ap.add_argument("--stages", nargs="+", type=int, choices=(1, 2), default=[1, 2])
    ap.add_argument("--ranges", nargs="+", type=positive_float, default=None, metavar="M",
                    help="goal distances [m] (with --bearings; default: the paper's 15 goals)")  # fmt: skip
    ap.add_argument("--bearings", nargs="+", type=finite_float, default=None, metavar="DEG", help="goal bearings [deg]")
    ap.add_argument("--vessel", help="a VesselParams YAML (e.g. from asvrl identify) for both stages")
    ap.add_argument("--layout", help="obstacles for every goal, both stages: a named layout (asvrl list layouts) or an "
                    "ObstacleLayout YAML; adds captured, collision and min_clearance (a policy with range beams: "
                    "use an obstacle condition, e.g. O1-Beams)")  # fmt: skip
    ap.add_argument("--video", action="store_true",
                    help="also write OUT/videos/stage<S>_<condition>_goal<G>.mp4: each trial from above, in real time")
    ap.add_argument("--replay", action="store_true",
                    help="also write OUT/replays/stage<S>_<condition>_goal<G>.png: each trial's path and commands, with units")
    add_seed(ap, 0, " of the evaluation's noise and weather")
    add_out(ap, "runs/evaluate")
    add_progress(ap)
    add_threads(ap, 1)


def write_videos(res, folder: Path, success_radius: float = 0.15) -> list[Path]:
    """One MP4 per trial of a stage result (:class:`asvrl.envs.view.TopDownView`, real time)."""
    import numpy as np

    from asvrl.envs.view import TopDownView, write_mp4

    paths = []
    for i, tr in enumerate(res.trials):
        pose = np.asarray(tr["pose"]).reshape(-1, 3).astype(float)
        goal = np.asarray(tr["goal"]).reshape(-1, 2)[0].astype(float)
        cmd = np.asarray(tr["command"]).reshape(-1, 2) if "command" in tr else None
        dt = float(np.asarray(tr.get("dt", 0.1)).reshape(-1)[0])
        view = TopDownView(center=(pose[0, :2] + goal) / 2, success_radius=success_radius,
                           half_width_m=max(4.0, 0.6 * float(np.hypot(*(goal - pose[0, :2]))) + 2.0))  # fmt: skip
        frames = [view.frame(pose[k], goal, pose[: k + 1, :2], None if cmd is None else cmd[min(k, len(cmd) - 1)], k * dt)
                  for k in range(len(pose))]  # fmt: skip
        paths.append(write_mp4(frames, folder / f"stage{res.stage}_{res.condition}_goal{i:02d}.mp4", fps=1.0 / dt))
    return paths


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> Path:
    if args.conditions_file:
        load_conditions(args.conditions_file)
    unknown = [c for c in args.conditions if c not in CONDITIONS]
    if unknown:
        ap.error(f"unknown condition(s) {unknown}; known: {list(CONDITIONS)}")
    if (args.ranges is None) != (args.bearings is None):
        ap.error("give --ranges and --bearings together (or neither: the paper's 15 goals)")
    policy_path = Path(args.policy)
    if not policy_path.is_file():
        ap.error(f"policy not found: {policy_path}")
    start(args)

    from asvrl.evaluation import goal_set, paper_goals, run_stage1, run_stage2
    from asvrl.spec import VesselParams
    from asvrl.spec.io import save_yaml

    if policy_path.name.endswith("checkpoint.pt"):
        from asvrl.deploy import export_controller

        policy = export_controller(policy_path, Path(args.out) / "policy.pt")
    else:
        from asvrl.deploy.export import load_policy

        policy = load_policy(policy_path)
    goals = paper_goals() if args.ranges is None else goal_set(args.ranges, args.bearings)
    vessel = VesselParams.from_yaml(args.vessel) if args.vessel else None
    layout = None
    if args.layout:
        from asvrl.spec.io import load_yaml
        from asvrl.spec.obstacles import LAYOUTS, ObstacleLayout

        layout = LAYOUTS[args.layout] if args.layout in LAYOUTS else load_yaml(args.layout, ObstacleLayout)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows, summary = [], []
    from tqdm.auto import tqdm

    bar = tqdm(total=len(args.stages) * len(args.conditions), desc="evaluate", unit="run", disable=args.no_progress)
    for stage in args.stages:
        runner = run_stage1 if stage == 1 else run_stage2
        for cond in args.conditions:
            bar.set_postfix_str(f"stage {stage} {cond}")
            res = runner(policy, cond, goals, seed=args.seed, vessel=vessel, layout=layout)
            m = res.metrics
            if args.video:
                write_videos(res, out / "videos", success_radius=0.15)
            if args.replay:
                from asvrl.evaluation.plots import plot_replay

                for i, tr in enumerate(res.trials):
                    plot_replay(tr, out / "replays" / f"stage{stage}_{cond}_goal{i:02d}.png",
                                f"stage {stage}, {cond}: goal {goals.ranges[i]:g} m at {goals.bearings_deg[i]:g} deg")  # fmt: skip
            bar.update()
            for i in range(len(goals)):
                rows.append({"stage": stage, "condition": cond, "goal_range": goals.ranges[i],
                             "goal_bearing_deg": goals.bearings_deg[i],
                             **{k: round(float(v[i]), 6) for k, v in m.items()}})  # fmt: skip
            summary.append({"stage": stage, "condition": cond, "goals": len(goals),
                            **{k: round(float(m[k].double().nanmean()), 4) for k in SUMMARY if k in m}})  # ER: over crossings  # fmt: skip
    for name, table in (("metrics.csv", rows), ("summary.csv", summary)):
        with (out / name).open("w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(table[0]))
            w.writeheader()
            w.writerows(table)
    save_yaml({"policy": str(policy_path), "conditions": args.conditions, "stages": args.stages, "seed": args.seed,
               "goals": {"ranges": list(goals.ranges), "bearings_deg": list(goals.bearings_deg)},
               "vessel": args.vessel, "layout": args.layout}, out / "config.yaml")  # fmt: skip
    from asvrl.evaluation.metrics import PAPER_COLUMNS

    # printed: the columns set beside the paper's (NE at the authors' 20 Hz, PD as the excess path);
    # summary.csv keeps both variants, each under its own name
    cols = ["stage", "condition", *[PAPER_COLUMNS[k] for k in ("NT", "NE", "ER", "FD", "PD", "SR") if PAPER_COLUMNS[k] in summary[0]]]
    print(" ".join(f"{c:>14s}" for c in cols))
    for r in summary:
        print(" ".join(f"{r[c]:>14}" for c in cols))
    print(f"wrote {out / 'metrics.csv'} and {out / 'summary.csv'}")
    return out
