"""The matched 14-condition ablation in both stages: per-trial records, summary, report, figures."""

from __future__ import annotations

import csv
import math
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from asvrl.evaluation.goals import GoalSet, paper_goals
from asvrl.evaluation.metrics import METRICS, PAPER_COLUMNS, episode_metrics
from asvrl.evaluation.stage1 import run_stage1
from asvrl.evaluation.stage2 import run_stage2
from asvrl.spec.conditions import get_condition

__all__ = ["METRIC_COLUMNS", "PAPER_TABLE_PATH", "run_ablation", "summarize", "write_metrics_csv", "write_summary_csv",
           "load_paper_table", "write_report"]  # fmt: skip

#: The paper's results table, shipped with the package.
PAPER_TABLE_PATH = Path(__file__).resolve().parent / "data" / "paper_table_metrics.csv"

#: metrics.csv columns: the design's schema, then the documented variants.
METRIC_COLUMNS = ["stage", "condition", "goal_range", "goal_bearing_deg", *METRICS, "NE_20Hz", "NE_applied",
                  "PD_path", "PD_measured", "crossed"]  # fmt: skip


def _trial_rows(res, success_radius: float) -> list[dict]:
    rows = []
    for i, tr in enumerate(res.trials):
        m = tr["metrics"]
        applied = episode_metrics({**tr, "command": tr["applied_command"]}, success_radius=success_radius)
        measured = episode_metrics(tr, success_radius=success_radius, distance_key="measured_distance")
        rows.append({
            "stage": res.stage, "condition": res.condition, "goal_range": res.goals.ranges[i],
            "goal_bearing_deg": res.goals.bearings_deg[i],
            **{k: float(m[k][0]) for k in METRICS}, "NE_20Hz": float(m["NE_20Hz"][0]), "NE_applied": float(applied["NE"][0]),
            "PD_path": float(m["PD_path"][0]),
            "PD_measured": float(measured["PD"][0]), "crossed": int(m["crossed"][0]),
            "_traj": tr,
        })  # fmt: skip
    return rows


def run_ablation(
    policies: dict[str, Callable],
    conditions: Sequence[str],
    goals: GoalSet | None = None,
    stages: Sequence[int] = (1, 2),
    seed: int = 0,
    success_radius: float = 0.15,
    progress: bool = True,
) -> list[dict]:
    """Runs every condition on every goal in each stage; one row per (stage, condition, goal).

    Args:
        policies: ``{"rate_limited": policy, "no_rate_limit": policy}``: controllers as the stage
            runners take them (a TorchScript ``policy.pt`` or a NumPy callable); each condition
            uses the one its definition names.
    """
    goals = goals or paper_goals()
    rows: list[dict] = []
    bar = tqdm(total=len(conditions) * len(stages), desc="ablation", disable=not progress)
    for cond in conditions:
        kind = get_condition(cond).policy
        if kind not in policies:
            raise KeyError(f"condition {cond} needs the {kind!r} policy; given: {list(policies)}")
        for stage, runner in ((1, run_stage1), (2, run_stage2)):
            if stage in stages:
                rows += _trial_rows(runner(policies[kind], cond, goals, seed=seed, success_radius=success_radius),
                                    success_radius)  # fmt: skip
                bar.update()
        bar.set_postfix(condition=cond)
    bar.close()
    return rows


def _mean(values: list[float]) -> float:
    """The mean over the trials where the metric is defined (ER is NaN for a trial that never
    crossed: it counts as a failure in SR and is left out of ER's mean); NaN when none is."""
    v = np.asarray(values, dtype=float)
    return float(v[np.isfinite(v)].mean()) if np.isfinite(v).any() else math.nan


def summarize(rows: list[dict]) -> list[dict]:
    """Per condition: the stage means (``s1_*``, ``s2_*``) and the matched-trial gap ``gap_*``."""
    conds = list(dict.fromkeys(r["condition"] for r in rows))
    out = []
    for c in conds:
        s1 = [r for r in rows if r["condition"] == c and r["stage"] == 1]
        s2 = [r for r in rows if r["condition"] == c and r["stage"] == 2]
        row = {"experiment": c}
        for name, rs in (("s1", s1), ("s2", s2)):
            for k in (*METRICS, "NE_20Hz", "PD_path"):
                row[f"{name}_{k}"] = _mean([r[k] for r in rs])
        for k in (*METRICS, "NE_20Hz", "PD_path"):
            if s1 and s2:
                pairs = {(r["goal_range"], r["goal_bearing_deg"]): r[k] for r in s2}
                row[f"gap_{k}"] = _mean([abs(r[k] - pairs[(r["goal_range"], r["goal_bearing_deg"])]) for r in s1])
            else:
                row[f"gap_{k}"] = math.nan
        out.append(row)
    return out


def write_metrics_csv(rows: list[dict], path: Path, extra: Sequence[str] = ()) -> None:
    """``metrics.csv``: the design's columns (:data:`METRIC_COLUMNS`), then ``extra`` ones."""
    cols = [*METRIC_COLUMNS, *extra]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.5f}" if isinstance(v, float) else v) for k, v in r.items() if k in cols})


def write_summary_csv(summary: list[dict], path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(summary[0]))
        w.writeheader()
        for r in summary:
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})


def load_paper_table(path: str | Path) -> dict[str, dict[str, float]]:
    """The paper's results table (``table-metrics-results.csv``) by experiment name."""
    with open(path) as f:
        return {r["experiment"]: {k: float(v) for k, v in r.items() if k != "experiment"} for r in csv.DictReader(f)}


def _fmt(x: float) -> str:
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.2f}"


def write_report(summary: list[dict], path: Path, paper: dict | None = None, notes: Sequence[str] = ()) -> None:
    """Markdown: our stage 1 / stage 2 / gap beside the paper's sim / field / gap, and a reading."""
    ms = ("NT", "NE", "ER", "FD", "PD", "SR")
    lines = ["# Robustness ablation: 14 conditions x 15 goals, stage 1 and stage 2", ""]
    lines += ["Our columns beside the paper's, one mapping everywhere (`asvrl.evaluation.metrics.PAPER_COLUMNS`): NE is",
              "`NE_20Hz`, the 20 Hz equivalent of the policy's commands (`NE` in metrics.csv counts them at 10 Hz, half);",
              "PD is `PD_path`, the excess path length (`PD` in metrics.csv is the paper's printed formula, ~0 by",
              "construction). Stage 1 plays the paper's simulation column, stage 2 (the twin, with simulated",
              "perception) its field column.", ""]  # fmt: skip
    head = "| condition | stage | " + " | ".join(ms) + " |"
    lines += [head, "|" + "---|" * (len(ms) + 2)]
    for r in summary:
        c = r["experiment"]
        for label, pre, ppre in (("ours s1", "s1", "sim"), ("ours s2", "s2", "field"), ("ours gap", "gap", "gap")):
            vals = [r[f"{pre}_{PAPER_COLUMNS[m]}"] for m in ms]
            lines.append(f"| {c} | {label} | " + " | ".join(_fmt(v) for v in vals) + " |")
            if paper and c in paper:
                pv = [paper[c][f"{ppre}_{m}"] for m in ms]
                lines.append(f"| | paper {ppre} | " + " | ".join(_fmt(v) for v in pv) + " |")
                diff = [a - b for a, b in zip(vals, pv)]
                lines.append("| | difference | " + " | ".join(("+" if d >= 0 else "") + _fmt(d) for d in diff) + " |")
    lines += ["", "## Automatic reading", ""]
    base = next((r for r in summary if r["experiment"].startswith("01")), None)
    if base is not None:
        for stage, pre in (("stage 1", "s1"), ("stage 2", "s2")):
            worst = {}
            for m, sign in ((PAPER_COLUMNS[k], -1 if k == "SR" else 1) for k in ms):
                deltas = [(sign * (r[f"{pre}_{m}"] - base[f"{pre}_{m}"]), r["experiment"]) for r in summary]
                d, c = max(deltas)
                worst[m] = (c, d)
            lines.append(f"- {stage}: most degraded per metric (vs 01-Ideal): "
                         + "; ".join(f"**{m}** {c} ({'+' if d >= 0 else ''}{d:.2f})" for m, (c, d) in worst.items()))  # fmt: skip
            fails = [r["experiment"] for r in summary if r[f"{pre}_SR"] < 1.0]
            lines.append(f"- {stage}: success below 1.0 in: {', '.join(fails) if fails else 'none'}")
    lines += ["", *notes]
    Path(path).write_text("\n".join(lines) + "\n")
