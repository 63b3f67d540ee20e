"""The paper's robustness ablation: 14 conditions x 15 goals, in stage 1 and stage 2.

    asvrl ablation --policy runs/main/rate_limited/policy.pt \
        --policy-norate runs/main/no_rate_limit/policy.pt --out runs/main/ablation

Writes ``metrics.csv`` (one row per stage, condition, goal), ``summary.csv`` (per-condition means
of each stage and the matched gap, like the paper's table), ``report.md`` (beside the paper's
numbers, with an automatic reading), and figures: ``trajectories_stage1.png``,
``trajectories_stage2.png``, ``metrics.png``, ``worst_commands.png``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from asvrl.cli._common import add_out, add_progress, add_seed, add_threads, positive_float, start
from asvrl.spec.conditions import CONDITIONS, NO_RATE_LIMIT, PAPER_CONDITIONS, load_conditions

NOTES = [
    "## How the numbers are made",
    "",
    "- Trials start at 0.5 m/s: in stage 1 in that steady state; in stage 2 after a run-up that holds it",
    "  within 0.05 m/s for 2 s (the authors' harness). Metrics stop at the first crossing of the line through",
    "  the goal orthogonal to the start-goal segment; a trial that never crosses is a failure.",
    "- NE sums the policy's commands; the report shows its 20 Hz equivalent (2x the 10 Hz sum, the rate of the",
    "  authors' command stream). `metrics.csv` also has NE at 10 Hz and `NE_applied`, the commands the thrusters",
    "  ran on (after loss of effectiveness and the rate limit; in stage 2 the MCU output).",
    "- PD uses the true distance; `PD_measured` uses the distance the policy saw.",
    "- Stage 2 receives every goal through simulated perception (2 Hz, 100 ms delay, the condition's pixel",
    "  noise, the hull's live attitude), with sensor noise, current and wind, the MCU at 20 Hz.",
]


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--policy", required=True, help="policy.pt trained with the rate limiter")
    ap.add_argument("--policy-norate", help="policy.pt trained without it (conditions 03, 04)")
    add_out(ap, "runs/ablation")
    ap.add_argument("--conditions", nargs="+", default=None,
                    help="condition names (default: the paper's 14); your own from --conditions-file too")  # fmt: skip
    ap.add_argument("--conditions-file", help="a YAML list of conditions to register first (asvrl.spec.conditions)")
    ap.add_argument("--stages", nargs="+", type=int, choices=(1, 2), default=[1, 2])
    add_seed(ap, 0, " of the evaluation's noise and weather")
    ap.add_argument("--success-radius", type=positive_float, default=0.15)
    add_threads(ap, 1)
    add_progress(ap)


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> None:
    if args.conditions_file:
        load_conditions(args.conditions_file)
    explicit = args.conditions is not None
    args.conditions = args.conditions or list(PAPER_CONDITIONS)
    unknown = [c for c in args.conditions if c not in CONDITIONS]
    if unknown:
        ap.error(f"unknown condition(s) {unknown}; known: {list(CONDITIONS)}")
    needs_norate = [c for c in args.conditions if CONDITIONS[c].policy == NO_RATE_LIMIT]
    if needs_norate and not args.policy_norate:
        if explicit:
            ap.error(f"condition(s) {needs_norate} evaluate the policy trained without the rate limiter: "
                     "give it with --policy-norate")  # fmt: skip
        print(f"note: skipping {needs_norate} (they need --policy-norate)", flush=True)
    start(args)  # single-boat work: one thread (the default) is fastest

    from asvrl.deploy.export import load_policy

    policies = {"rate_limited": load_policy(args.policy)}  # before anything is written
    if args.policy_norate:
        policies["no_rate_limit"] = load_policy(args.policy_norate)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    from asvrl.evaluation import paper_goals
    from asvrl.evaluation.ablation import (
        PAPER_TABLE_PATH,
        load_paper_table,
        run_ablation,
        summarize,
        write_metrics_csv,
        write_report,
        write_summary_csv,
    )
    from asvrl.evaluation.plots import plot_metric_bars, plot_trajectories, plot_worst_commands

    conditions = [c for c in args.conditions if args.policy_norate or c not in needs_norate]
    t0 = time.perf_counter()
    rows = run_ablation(policies, conditions, paper_goals(), stages=args.stages, seed=args.seed,
                        success_radius=args.success_radius, progress=not args.no_progress)  # fmt: skip
    summary = summarize(rows)
    paper = load_paper_table(PAPER_TABLE_PATH)
    write_metrics_csv(rows, out / "metrics.csv")
    write_summary_csv(summary, out / "summary.csv")
    for s in args.stages:
        plot_trajectories(rows, out / f"trajectories_stage{s}.png", s)
    plot_metric_bars(summary, out / "metrics.png", paper)
    worst = plot_worst_commands(rows, out / "worst_commands.png")
    wall = time.perf_counter() - t0
    notes = [*NOTES, "", f"Run: {len(rows)} trials in {wall:.0f} s; worst trial (largest ER): stage {worst['stage']} "
             f"{worst['condition']} {worst['goal_range']:g} m {worst['goal_bearing_deg']:+g} deg."]  # fmt: skip
    write_report(summary, out / "report.md", paper, notes)
    (out / "config.json").write_text(json.dumps(vars(args), indent=2))
    print(f"{len(rows)} trials in {wall:.0f} s -> {out}")
