"""Figures of a finished sweep: learning curves over seeds and per-condition metrics with spread.

    python recipes/sweep_figures.py runs/sweep_results --out docs/figures [--summary docs/sweep_summary.csv]
        [--gap-table docs/gap_table.md] [--trials docs/sweep_trials.csv]

Writes ``sweep_learning_curves.png`` (mean episode return and success per training variant, mean ±
std over seeds) and ``sweep_metrics.png`` (NE₂₀, ER and SR per condition and stage, mean ± std over
seeds, beside the paper's simulation and field values), and prints the 15-goal check of every
rate-limited seed (stage 1, 01-Ideal, final distance ≤ 0.15 m). ``--summary`` takes another
summary (e.g. the sweep's with the classical baseline's rows, ``recipes/baseline_ablation.py``);
``--gap-table`` writes per condition and metric our gap G (mean ± std over seeds) beside the
paper's |sim − field|, with PD against the excess path length the paper's PD values match.
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from asvrl.evaluation.ablation import PAPER_TABLE_PATH, load_paper_table  # noqa: E402


def learning_curves(sweep: Path, out: Path) -> None:
    curves = defaultdict(list)
    for log in sorted(sweep.glob("trials/*/train_log.csv")):
        if not (log.parent / "trial.json").exists():  # a trial still running (or interrupted)
            continue
        variant = log.parent.name.rsplit("-seed", 1)[0]
        rows = list(csv.DictReader(log.open()))
        curves[variant].append((np.array([float(r["mean_return"]) for r in rows]),
                                np.array([float(r["success_rate"]) for r in rows])))  # fmt: skip
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.8))
    for variant, runs in curves.items():
        for ax, k in ((a, 0), (b, 1)):
            y = np.stack([r[k] for r in runs])
            it = np.arange(1, y.shape[1] + 1)
            m, s = np.nanmean(y, 0), np.nanstd(y, 0)
            ax.plot(it, m, label=f"{variant} ({len(runs)} seeds)")
            ax.fill_between(it, m - s, m + s, alpha=0.2)
    a.set_ylabel("mean episode return")
    b.set_ylabel("episode success rate")
    for ax in (a, b):
        ax.set_xlabel("PPO iteration")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "sweep_learning_curves.png", dpi=120)
    plt.close(fig)


def _cells(summary: Path) -> dict:
    return {(r["variant"], r["condition"], r["stage"], r["metric"]): r for r in csv.DictReader(summary.open())}


def gap_table(summary: Path, path: Path) -> None:
    """Markdown: per (policy, condition) our G per metric (mean ± std over seeds) and the paper's gap."""
    cells, paper = _cells(summary), load_paper_table(PAPER_TABLE_PATH)
    ms = (("NT", "NT"), ("NE_20Hz", "NE"), ("ER", "ER"), ("FD", "FD"), ("PD_path", "PD"), ("SR", "SR"))
    lines = ["| condition | policy | " + " | ".join(f"G {p} (paper)" for _, p in ms) + " |", "|---|---|" + "---|" * len(ms)]
    for v, c in dict.fromkeys((v, c) for v, c, _, _ in cells):
        vals = []
        for m, pm in ms:
            cell = cells.get((v, c, "gap", m))
            ours = f"{float(cell['mean']):.2f} ± {float(cell['std']):.2f}" if cell else "–"
            ref = paper.get(c, {}).get(f"gap_{pm}")
            vals.append(f"{ours} ({ref:.2f})" if ref is not None else ours)
        lines.append(f"| {c} | {v} | " + " | ".join(vals) + " |")
    lines += ["", "G: per seed the mean over the 15 matched goals of |stage 1 − stage 2|, then mean ± std over seeds;",
              "the paper's gap (in brackets) is |sim − field| of its condition means. PD: ours is the excess path",
              "length (`PD_path`), the variant the paper's PD values match."]  # fmt: skip
    path.write_text("\n".join(lines) + "\n")


def metric_bars(sweep: Path, out: Path, summary: Path | None = None) -> None:
    cells = _cells(summary or sweep / "summary.csv")
    keys = list(dict.fromkeys((v, c) for v, c, _, _ in cells))
    paper = load_paper_table(PAPER_TABLE_PATH)
    fig, axes = plt.subplots(3, 1, figsize=(13, 9), sharex=True)
    x = np.arange(len(keys))
    for ax, (m, pm) in zip(axes, (("NE_20Hz", "NE"), ("ER", "ER"), ("SR", "SR"))):
        for j, (stage, ref) in enumerate((("1", "sim"), ("2", "field"))):
            mean = [float(cells[(v, c, stage, m)]["mean"]) if (v, c, stage, m) in cells else np.nan for v, c in keys]
            std = [float(cells[(v, c, stage, m)]["std"]) if (v, c, stage, m) in cells else np.nan for v, c in keys]
            ax.bar(x + (j - 0.5) * 0.35, mean, 0.35, yerr=std, capsize=2, label=f"stage {stage} (mean ± std)")
            ax.plot(x + (j - 0.5) * 0.35, [paper.get(c, {}).get(f"{ref}_{pm}", np.nan) for _, c in keys],
                    "k_" if stage == "1" else "rx", markersize=9, linestyle="none",
                    label=f"paper {ref}" if m == "NE_20Hz" else None)  # fmt: skip
        ax.set_ylabel("NE₂₀" if m == "NE_20Hz" else m)
    axes[0].legend(fontsize=8, ncol=4)
    axes[-1].set_xticks(x, [c if v in ("rate_limited", "no_rate_limit") else f"{c}\n({v})" for v, c in keys],
                        rotation=60, ha="right", fontsize=8)  # fmt: skip
    fig.tight_layout()
    fig.savefig(out / "sweep_metrics.png", dpi=120)
    plt.close(fig)


def trials_table(sweep: Path, path: Path) -> None:
    """One row per complete trial (``trial.json``): id, variant, seed, wall times, final return."""
    import json

    cols = ["id", "variant", "seed", "train_s", "eval_s", "reevaluated_s", "final_return", "pid"]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        for p in sorted(sweep.glob("trials/*/trial.json")):
            w.writerow(json.loads(p.read_text()))


def goal_check(sweep: Path) -> None:
    for path in sorted(sweep.glob("trials/rate_limited-seed*/metrics.csv")):
        if not (path.parent / "trial.json").exists():
            continue
        rows = [r for r in csv.DictReader(path.open()) if r["condition"] == "01-Ideal" and r["stage"] == "1"]
        fd = [float(r["FD"]) for r in rows]
        print(f"{path.parent.name}: {sum(f <= 0.15 for f in fd)}/{len(fd)} paper goals, largest FD {max(fd):.3f} m")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", type=Path)
    ap.add_argument("--out", type=Path, default=Path("runs/sweep_figures"), help="the shipped figures: --out docs/figures")
    ap.add_argument("--summary", type=Path, help="summary CSV to plot (default SWEEP/summary.csv)")
    ap.add_argument("--gap-table", type=Path, help="write the gap table (Markdown) here")
    ap.add_argument("--trials", type=Path, help="write one row per trial (CSV) here")
    ap.add_argument("--rows", type=Path, help="write every trial's per-goal rows here (.csv.gz: compressed), from "
                                              "which the summary can be recomputed")
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    learning_curves(args.sweep, args.out)
    metric_bars(args.sweep, args.out, args.summary)
    if args.trials:
        trials_table(args.sweep, args.trials)
    if args.rows:
        from asvrl.sweep import load_trial_rows, write_trial_rows

        write_trial_rows(load_trial_rows(args.sweep), args.rows)
    if args.gap_table:
        gap_table(args.summary or args.sweep / "summary.csv", args.gap_table)
    goal_check(args.sweep)


if __name__ == "__main__":
    main()
