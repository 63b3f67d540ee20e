"""Capture in water current and wind: the paper policy against the current-trained one, both stages.

    python recipes/flow_study.py \\
        --group paper runs/sweep_results/trials/rate_limited-seed{0,1,2,3,4}/policy.pt \\
        --group robust runs/current/seed{0,1,2,3,4}/policy.pt --out runs/flow_study

Each ``--group LABEL POLICY...`` is one policy kind, one policy file per training seed. Every policy
runs the 15 paper goals under 01-Ideal, the flow conditions 15-20 and a grid of steady currents
(``--speeds`` x ``--directions``) in stage 1 and stage 2. Writes ``rows.csv`` (one row per policy,
stage and condition), ``summary.csv`` (mean / std / min / max over seeds), ``report.md``,
``flow_polar.png`` and ``config.yaml``; where a seed did not learn the task (stage-1 01-Ideal
SR < 0.9) also the same over the seeds that did (``summary_converged.csv``,
``flow_polar_converged.png``). ``--from-rows`` rebuilds everything from a ``rows.csv``.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

import yaml

from asvrl.evaluation.flow import (
    FLOW_METRICS,
    TWIN_VARIANTS,
    aggregate,
    flow_grid,
    jobs_for,
    plot_flow_polar,
    run_flow_jobs,
)
from asvrl.spec.conditions import CONDITIONS, FLOW_CONDITIONS

TABLE_METRICS = FLOW_METRICS


def parse() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--from-rows", default=None, help="rebuild the report and figure from a study's rows.csv (no runs)")
    ap.add_argument("--group", nargs="+", action="append", required=True, metavar=("LABEL", "POLICY"),
                    help="a label and its policy files (one per seed); give it once per policy kind")  # fmt: skip
    ap.add_argument("--named", nargs="*", default=["01-Ideal", *FLOW_CONDITIONS],
                    help="registered conditions for the table (default 01-Ideal and the flow conditions 15-20)")
    ap.add_argument("--speeds", type=float, nargs="*", default=[0.1, 0.2, 0.3], help="grid speeds [m/s] (none: no grid)")
    ap.add_argument("--directions", type=float, nargs="+", default=list(range(0, 360, 45)))
    ap.add_argument("--stages", type=int, nargs="+", default=[1, 2], choices=(1, 2))
    ap.add_argument("--twins", nargs="+", default=["full"], choices=TWIN_VARIANTS,
                    help="stage-2 twin variants (otter-added-mass: the twin with Fossen's Otter added mass)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/flow_study")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args()
    for g in args.group:
        if len(g) < 2:
            ap.error(f"--group {g[0]} needs at least one policy file")
        for path in g[1:]:
            if not args.from_rows and not Path(path).is_file():
                ap.error(f"policy not found: {path}")
    unknown = [c for c in args.named if c not in CONDITIONS]
    if unknown:
        ap.error(f"unknown condition(s) {unknown}")
    return args


def _pm(r: dict, m: str, digits: int = 2) -> str:
    return f"{r[f'{m}_mean']:.{digits}f} ± {r[f'{m}_std']:.{digits}f}"


def per_seed(rows: list[dict], groups: list[str], stages: list[str]) -> list[str]:
    """One line per (group, seed): 01-Ideal SR and the grid's mean / worst-direction SR per speed and stage."""
    speeds = sorted({r["current_speed"] for r in rows if r["condition"].startswith("cur")})
    cols = [(s, sp) for s in stages for sp in speeds]
    lines = ["", "## Per seed (SR: 01-Ideal; grid mean / worst direction per speed)", "",
             "| group | seed | 01-Ideal SR per stage | " + " | ".join(f"stage {s}, {sp:.2f} m/s" for s, sp in cols) + " |",
             "|" + "---|" * (len(cols) + 3)]  # fmt: skip
    for g in groups:
        for seed in sorted({r["seed"] for r in rows if r["group"] == g}):
            mine = [r for r in rows if r["group"] == g and r["seed"] == seed]
            ideal = " / ".join(f"{r['SR']:.2f}" for s in stages for r in mine if r["condition"] == "01-Ideal" and r["stage"] == s)
            cells = []
            for s, sp in cols:
                sr = [r["SR"] for r in mine if r["stage"] == s and r["condition"].startswith("cur") and r["current_speed"] == sp]
                cells.append(f"{sum(sr) / len(sr):.2f} / {min(sr):.2f}" if sr else "–")
            lines.append(f"| {g} | {seed} | {ideal} | " + " | ".join(cells) + " |")
    return lines


def converged(rows: list[dict], threshold: float = 0.9) -> list[dict]:
    """The rows of the seeds whose policy learned the task: stage-1 01-Ideal SR >= ``threshold``."""
    ok = {(r["group"], r["seed"]) for r in rows if r["condition"] == "01-Ideal" and r["stage"] == "1" and r["SR"] >= threshold}
    return [r for r in rows if (r["group"], r["seed"]) in ok]


def report(summary: list[dict], groups: list[str], stages: list[str], seeds: dict[str, int], named: list[str],
           title: str = "# Capture in water current and wind", figure: str = "flow_polar.png") -> str:  # fmt: skip
    by = {(r["group"], r["stage"], r["condition"]): r for r in summary}
    lines = [title, ""]
    lines += [f"Policies per group: {', '.join(f'{g} {seeds[g]} seeds' for g in groups)}; mean ± std over seeds of the",
              "15-goal means. NE is the 20 Hz equivalent. Directions: where the water flows toward, relative",
              "to the start heading (90 = to port).", ""]  # fmt: skip
    # 1. the named conditions
    lines += ["## 01-Ideal and the flow conditions", "", "| condition | stage | group | " + " | ".join(TABLE_METRICS) + " |",
              "|" + "---|" * (len(TABLE_METRICS) + 3)]  # fmt: skip
    for c in named:
        for s in stages:
            for g in groups:
                r = by.get((g, s, c))
                if r is not None:
                    lines.append(f"| {c} | {s} | {g} | " + " | ".join(_pm(r, m) for m in TABLE_METRICS) + " |")
    # 2. 01-Ideal: the robust policies against the first group
    if len(groups) > 1:
        ref = groups[0]
        lines += ["", f"## 01-Ideal: each group against {ref} (relative difference of the seed means)", "",
                  "| stage | group | " + " | ".join(TABLE_METRICS) + " |", "|" + "---|" * (len(TABLE_METRICS) + 2)]  # fmt: skip
        for s in stages:
            base = by.get((ref, s, "01-Ideal"))
            for g in groups[1:]:
                r = by.get((g, s, "01-Ideal"))
                if base is None or r is None:
                    continue
                cells = []
                for m in TABLE_METRICS:
                    b, v = base[f"{m}_mean"], r[f"{m}_mean"]
                    cells.append(f"{(v - b) / abs(b) * 100:+.0f} %" if abs(b) > 1e-9 else f"{v - b:+.3f}")
                lines.append(f"| {s} | {g} | " + " | ".join(cells) + " |")
    # 3. the grid
    grid = [r for r in summary if r["condition"].startswith("cur")]
    if grid:
        lines += ["", "## Steady-current grid", "",
                  "| stage | group | speed [m/s] | mean SR over directions | worst direction: SR (seed mean) | mean FD [m] | worst FD (seed mean) |",
                  "|---|---|---|---|---|---|---|"]  # fmt: skip
        for s in stages:
            for g in groups:
                for sp in sorted({r["current_speed"] for r in grid}):
                    rs = [r for r in grid if r["group"] == g and r["stage"] == s and r["current_speed"] == sp]
                    if not rs:
                        continue
                    worst = min(rs, key=lambda r: r["SR_mean"])
                    far = max(rs, key=lambda r: r["FD_mean"])
                    lines.append(f"| {s} | {g} | {sp:.2f} | {sum(r['SR_mean'] for r in rs) / len(rs):.2f} | "
                                 f"{worst['current_toward_deg']:.0f}°: {worst['SR_mean']:.2f} | "
                                 f"{sum(r['FD_mean'] for r in rs) / len(rs):.3f} | {far['current_toward_deg']:.0f}°: "
                                 f"{far['FD_mean']:.3f} |")  # fmt: skip
    lines += ["", f"![polar]({figure})", ""]
    return "\n".join(lines)


def _read_rows(path: str) -> list[dict]:
    text = {"group", "stage", "condition"}
    with open(path, newline="") as f:
        return [{k: v if k in text else int(v) if k == "seed" else float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _write_csv(path: Path, data: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(data[0]))
        w.writeheader()
        w.writerows({k: (f"{v:.5f}" if isinstance(v, float) and math.isfinite(v) else v) for k, v in r.items()} for r in data)


def main() -> None:
    args = parse()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    groups = {g[0]: g[1:] for g in args.group}
    conditions = [*args.named, *flow_grid(args.speeds, args.directions)]
    (out / "config.yaml").write_text(yaml.safe_dump({"groups": groups, "speeds": args.speeds, "directions": args.directions,
                                                     "stages": args.stages, "twins": args.twins, "conditions": [c if isinstance(c, str) else c.name for c in conditions]},
                                                    sort_keys=False))  # fmt: skip
    jobs = jobs_for(groups, conditions, args.stages, args.twins)
    rows = _read_rows(args.from_rows) if args.from_rows else run_flow_jobs(jobs, workers=args.workers, progress=not args.no_progress)
    _write_csv(out / "rows.csv", rows)  # first: whatever follows, the runs are kept (--from-rows rebuilds the rest)
    summary = aggregate(rows)
    _write_csv(out / "summary.csv", summary)
    if args.speeds:
        plot_flow_polar(summary, out / "flow_polar.png", list(groups))
    labels = list(dict.fromkeys(j.stage_label for j in jobs))
    text = report(summary, list(groups), labels, {g: len(p) for g, p in groups.items()}, args.named)
    text += "\n".join(per_seed(rows, list(groups), labels)) + "\n"
    good = converged(rows)
    if 1 in args.stages and len(good) < len(rows):
        kept = {g: len({r["seed"] for r in good if r["group"] == g}) for g in groups}
        title = ("\n# The seeds that learned the task (stage-1 01-Ideal SR >= 0.9): "
                 + ", ".join(f"{g} {n} of {len(groups[g])}" for g, n in kept.items()))  # fmt: skip
        learned = [g for g in groups if kept[g]]
        summary_ok = aggregate(good)
        if args.speeds:
            plot_flow_polar(summary_ok, out / "flow_polar_converged.png", learned)
        _write_csv(out / "summary_converged.csv", summary_ok)
        text += report(summary_ok, learned, labels, kept, args.named, title=title, figure="flow_polar_converged.png")
    (out / "report.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
