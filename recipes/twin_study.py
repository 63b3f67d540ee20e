"""Policies under variants of the evaluation: the 03/04 study, and the twin's sensitivity to its models.

The 03/04 study asks what makes a policy trained without the rate limiter weave on the
rate-limited boat.
The paper's strongest result: the no-rate-limit policy on the rate-limited boat reaches ER 2.2
(simulation) / 2.15 (field) and SR 0.93 / 0.73 in 03-NoRateLim. This recipe evaluates groups of
such policies (one per training seed; e.g. the sweep's ``no_rate_limit`` and
``no_rate_limit_paperdr`` variants, which differ in the training randomization) in 03 and 04 in
stage 1 and, in stage 2, under variants of the twin that are candidate causes: the sensor error
model (Gauss-Markov, white, none), the MCU's tick phase against the command stream, and the Otter
added mass. Per (group, variant, condition): the mean over the 15 paper goals per policy, then
mean ± std over the group's policies.

    python recipes/twin_study.py --group no_rate_limit runs/sweep_results/trials/no_rate_limit-seed*/policy.pt \\
        --group paper_dr runs/sweep_results/trials/no_rate_limit_paperdr-seed*/policy.pt --out docs/norate_study
"""

from __future__ import annotations

import argparse
import csv
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from asvrl.envs.twin import MCUConfig, SensorConfig, TwinConfig, WeatherConfig

METRICS = ("ER", "SR", "NE_20Hz", "FD", "NT")


#: the stage-1 variants (everything else runs stage 2 on the TwinConfig given)
STAGE1 = {"stage 1": False, "stage 1, rate limit ramped per 0.02 s substep (authors' code)": True}


#: zero errors, same sensor rates and (in 04) the same localization delay
_NO_SENSOR_ERRORS = SensorConfig(position_std=0.0, velocity_std=0.0, attitude_std_deg=0.0, roll_pitch_std_deg=0.0)


def variants() -> dict[str, TwinConfig | None]:
    t = TwinConfig()
    return {
        **{k: None for k in STAGE1},
        "stage 2 (default twin)": t,
        "stage 2, white sensor noise (pre-issue-11 model)": replace(t, sensors=SensorConfig(error_model="white")),
        "stage 2, no sensor errors": replace(t, sensors=_NO_SENSOR_ERRORS),
        "stage 2, MCU ticks 25 ms after each command": replace(t, mcu=MCUConfig(phase_s=0.025)),
        "stage 2, Otter added mass": replace(t, added_mass=True),
        "stage 2, position error at 1.5 rad/s (velocity error 0.03 m/s)": replace(t, sensors=SensorConfig(position_omega=1.5)),
        # the direction of the sim-to-real gap: the twin's weather and MCU taken out one at a time
        "stage 2, calm water (no weather)": replace(t, weather=WeatherConfig(enabled=False)),
        "stage 2, MCU ticking at 10 Hz with the commands (stage 1's limiter)": replace(t, mcu=MCUConfig(tick_hz=10.0)),
        "stage 2, calm water, MCU at 10 Hz": replace(t, weather=WeatherConfig(enabled=False), mcu=MCUConfig(tick_hz=10.0)),
        "stage 2, calm water, MCU at 10 Hz, no sensor errors": replace(
            t, weather=WeatherConfig(enabled=False), mcu=MCUConfig(tick_hz=10.0), sensors=_NO_SENSOR_ERRORS),
    }


#: what ``--variants`` runs by default (the 03/04 study's set; the gap-direction ones are asked by name)
DEFAULT_VARIANTS = ("stage 1", "stage 1, rate limit ramped per 0.02 s substep (authors' code)", "stage 2 (default twin)",
                    "stage 2, white sensor noise (pre-issue-11 model)", "stage 2, no sensor errors",
                    "stage 2, MCU ticks 25 ms after each command", "stage 2, Otter added mass",
                    "stage 2, position error at 1.5 rad/s (velocity error 0.03 m/s)")  # fmt: skip


def _job(args) -> dict:
    import torch

    from asvrl.evaluation import run_stage1, run_stage2
    from asvrl.spec.conditions import get_condition

    torch.set_num_threads(1)
    group, path, variant, condition = args
    policy = torch.jit.load(path)
    cfg = variants()[variant]
    if cfg is None:
        res = run_stage1(policy, replace(get_condition(condition), rate_limit_substeps=STAGE1[variant]))
    else:
        res = run_stage2(policy, condition, base_config=cfg)
    means = {m: float(np.nanmean([float(tr["metrics"][m][0]) for tr in res.trials])) for m in METRICS}  # ER: crossings
    return {"group": group, "policy": path, "variant": variant, "condition": condition, **means}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--group", nargs="+", action="append", metavar=("NAME", "POLICY"),
                    help="a group name and its policies (one per training seed)")  # fmt: skip
    ap.add_argument("--merge", nargs="+", type=Path, metavar="ROWS_CSV",
                    help="instead of evaluating, tabulate the rows.csv of earlier runs together")  # fmt: skip
    ap.add_argument("--conditions", nargs="+", default=["03-NoRateLim", "04-LDandNRL"])
    ap.add_argument("--variants", nargs="+", default=list(DEFAULT_VARIANTS), choices=list(variants()),
                    metavar="VARIANT")  # fmt: skip
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="runs/twin_study", help="the shipped study: --out docs/norate_study")
    args = ap.parse_args(argv)
    if args.merge:
        rows = [r for p in args.merge for r in csv.DictReader(p.open())]
        write_outputs(rows, args.variants, args.conditions, Path(args.out))
        return
    if not args.group:
        ap.error("give --group NAME POLICY... (or --merge)")
    jobs = [(g[0], p, v, c) for g in args.group for p in g[1:] for v in args.variants for c in args.conditions]
    if args.workers < 1:
        ap.error(f"--workers must be >= 1, got {args.workers}")
    if args.workers == 1:  # in this process: no pool to start
        rows = [_job(j) for j in tqdm(jobs, desc="twin study")]
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            rows = list(tqdm(pool.map(_job, jobs), total=len(jobs), desc="twin study"))
    write_outputs(rows, args.variants, args.conditions, Path(args.out))


def write_outputs(rows: list[dict], variants_: list[str], conditions: list[str], out: Path) -> None:
    """``rows.csv`` and ``table.md`` (per group, variant and condition: mean ± std over policies)."""
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "rows.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    lines = ["| training group (seeds) | evaluation | condition | ER | SR | NE₂₀ | paper (sim / field) ER, SR |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    paper = {"01-Ideal": "0.21 / 0.18, 1.00 / 1.00", "03-NoRateLim": "2.22 / 2.15, 0.93 / 0.73",
             "04-LDandNRL": "2.31 / 2.06, 0.67 / 0.60"}  # fmt: skip
    for g in dict.fromkeys(r["group"] for r in rows):
        for v in variants_:
            for c in conditions:
                sel = [r for r in rows if r["group"] == g and r["variant"] == v and r["condition"] == c]
                if not sel:
                    continue
                pm = {m: (np.mean([float(r[m]) for r in sel]), np.std([float(r[m]) for r in sel], ddof=1) if len(sel) > 1 else 0.0)
                      for m in ("ER", "SR", "NE_20Hz")}  # fmt: skip
                lines.append(f"| {g} ({len(sel)}) | {v} | {c} | " + " | ".join(f"{a:.2f} ± {b:.2f}" for a, b in pm.values())
                             + f" | {paper.get(c, '')} |")  # fmt: skip
    (out / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
