"""The classical baseline (``asvrl.baselines.LOSCaptureController``) through the 14-condition ablation.

Same trials as the sweep's evaluation: the paper's 15 goals, both stages, every condition, one row
per trial in the sweep's ``metrics.csv`` format (variant ``los_baseline``). The controller has
no training seed; ``--seeds`` are evaluation seeds (stage-2 weather and sensor errors, the
perception noise of both stages), so its spread is that of the evaluation alone. Conditions 03
and 04 run the same boat as 01 and 02 (they differ only in the policy's training), so for the
baseline they repeat those rows.

    python recipes/baseline_ablation.py --out runs/baseline [--seeds 0 1 2 3 4]
        [--sweep runs/sweep_results --report docs/sweep_report.md --summary docs/sweep_summary.csv]

Writes ``OUT/metrics.csv`` and ``OUT/summary.csv``; with ``--sweep``, the sweep's summary and
report with the baseline's rows beside the policies' (``--report``, ``--summary``).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch
from tqdm.auto import tqdm

from asvrl.baselines import LOSCaptureController
from asvrl.evaluation.ablation import PAPER_TABLE_PATH, load_paper_table, run_ablation, write_metrics_csv
from asvrl.spec.conditions import PAPER_CONDITIONS
from asvrl.sweep.aggregate import aggregate, load_trial_rows, write_summary, write_sweep_report

VARIANT = "los_baseline"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/baseline")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--conditions", nargs="+", default=list(PAPER_CONDITIONS))
    ap.add_argument("--sweep", help="a finished sweep folder to report beside")
    ap.add_argument("--report", help="combined Markdown report (with --sweep)")
    ap.add_argument("--summary", help="combined summary CSV (with --sweep)")
    ap.add_argument("--aggregate-only", action="store_true", help="reuse OUT/metrics.csv instead of evaluating again")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if not args.aggregate_only:
        ctrl = torch.jit.script(LOSCaptureController())
        rows = []
        for s in tqdm(args.seeds, desc="baseline seeds"):
            rs = run_ablation({"rate_limited": ctrl, "no_rate_limit": ctrl}, args.conditions, seed=s, progress=False)
            for r in rs:
                r["variant"], r["seed"] = VARIANT, s
            rows += rs
        write_metrics_csv(rows, out / "metrics.csv", extra=("variant", "seed"))
    mine = load_metrics(out / "metrics.csv")
    write_summary(aggregate(mine), out / "summary.csv")
    if args.sweep:
        cells = aggregate(load_trial_rows(args.sweep) + mine)
        write_summary(cells, Path(args.summary or out / "combined_summary.csv"))
        write_sweep_report(cells, Path(args.report or out / "combined_report.md"), paper=load_paper_table(PAPER_TABLE_PATH),
                           notes=[f"`{VARIANT}`: the classical LOS controller (`asvrl.baselines`), no training; its ± is over "
                                  f"evaluation seeds {args.seeds}."])  # fmt: skip
    print(f"wrote {out / 'metrics.csv'} and {out / 'summary.csv'}")


def load_metrics(path: Path) -> list[dict]:
    """Rows of one ``metrics.csv`` in the form :func:`asvrl.sweep.aggregate.aggregate` takes."""
    import csv

    return [{k: (v if k in ("condition", "variant") else float(v)) for k, v in r.items()} for r in csv.DictReader(path.open())]


if __name__ == "__main__":
    main()
