"""The main job (``make demo``): train -> export -> evaluate -> report, on embedded defaults.

1. trains the rate-limited policy and the policy without the rate limiter (PPO, 4096 envs;
   120 iterations of the paper preset by default, ``--full`` for the paper's 200, ``--preset fast`` for the
   fast one), each exported as TorchScript and
   checked on the 15 paper goals in stage 1;
2. runs the 14-condition ablation in stage 1 and stage 2 with both policies;
3. runs the paper's E2 search-and-capture mission in the Small area on the twin (the rate-limited
   policy, the paper's arbiter and the tracking arbiter);
4. exports the deployment bundle of the rate-limited policy (``runs/main/bundle``);
5. writes ``runs/main/REPORT.md`` with the training figures, the ablation table and the mission.

    asvrl reproduce [--out runs/main] [--full] [--iterations N] [--dr authors|paper] [--seed 0]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from asvrl.cli._common import add_out, add_seed, positive_int

T0 = time.perf_counter()
STAGES = 5


def stage(k: int, what: str, estimate: str) -> None:
    """One line per stage: where the job is, how long it has run, how long this stage takes."""
    print(f"\n[{k}/{STAGES}] {what} (about {estimate} on 2 cores; {time.perf_counter() - T0:.0f} s elapsed)", flush=True)


def command(*args: str) -> None:
    """One ``asvrl`` command in its own process (each shows its own progress bar with an ETA)."""
    print("+ asvrl", " ".join(args), flush=True)
    subprocess.run([sys.executable, "-m", "asvrl", *args], check=True)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    add_out(ap, "runs/main")
    ap.add_argument("--full", action="store_true", help="the paper's 200 iterations")
    ap.add_argument("--iterations", type=positive_int, default=None,
                    help="PPO iterations of both runs (default 120 with the paper preset, the fast preset's own)")
    ap.add_argument("--dr", choices=("paper", "authors"), default="authors",
                    help="domain randomization: the authors' training code (default) or the paper's text")  # fmt: skip
    add_seed(ap, 0, " of both training runs")
    ap.add_argument("--num-envs", type=positive_int, default=None, help="PPO envs of both runs (default the preset's)")
    ap.add_argument("--preset", choices=("paper", "fast"), default="paper",
                    help="the training configuration of both runs (asvrl.training.config.PRESETS; default paper)")
    ap.add_argument("--force", action="store_true", help="replace the runs already in OUT (without it they are refused)")


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> None:
    from datetime import datetime, timezone

    out = Path(args.out)
    from asvrl.training.config import PRESETS

    iters = "200" if args.full else str(args.iterations if args.iterations is not None else
                                         PRESETS[args.preset].get("iterations", 120))  # fmt: skip
    from asvrl.cli.train import RUN_FILES

    held = [str(out / d / f) for d in ("rate_limited", "no_rate_limit") for f in RUN_FILES if (out / d / f).exists()]
    if held and not args.force:
        ap.error(f"{held[0]} exists: {out} holds a finished main job; --force replaces it, or give --out a new folder")
    common = ["--preset", args.preset, "--iterations", iters, "--dr", args.dr, "--seed", str(args.seed)]
    if args.force:
        common.append("--force")
    if args.num_envs is not None:
        common += ["--num-envs", str(args.num_envs)]
    per_it = 1.8 if args.preset == "paper" else 0.3  # s per iteration on 2 cores (RESULTS.md)
    minutes = f"{max(1, round(int(iters) * per_it / 60))} min"
    started = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    wall: dict[str, float] = {}
    print(f"asvrl main job -> {out}: train 2 policies, ablation, bundle, mission, report", flush=True)
    policy = str(out / "rate_limited" / "policy.pt")
    jobs = [
        ("train rate-limited", f"training the rate-limited policy ({iters} PPO iterations)", minutes,
         ("train", "--out", str(out / "rate_limited"), *common)),
        ("train no rate limiter", f"training the policy without the rate limiter ({iters} iterations)", minutes,
         ("train", "--out", str(out / "no_rate_limit"), "--no-rate-limit", *common)),
        ("ablation", "the 14-condition ablation, stage 1 and stage 2, both policies", "3 min",
         ("ablation", "--policy", policy, "--policy-norate", str(out / "no_rate_limit" / "policy.pt"),
          "--out", str(out / "ablation"))),
        ("bundle", "exporting the deployment bundle", "10 s", ("export", str(out / "rate_limited" / "checkpoint.pt"),
                                                               "--out", str(out / "export"))),
        ("mission", "search and capture, E2 in the Small area on the twin", "1 min",
         ("mission", "--policy", policy, "--experiment", "E2", "--area", "small", "--out", str(out / "search_and_capture"))),
    ]  # fmt: skip
    for k, (key, what, estimate, cmd) in enumerate(jobs, 1):
        stage(k, what, estimate)
        t0 = time.perf_counter()
        command(*cmd)
        wall[key] = time.perf_counter() - t0
    from asvrl.cli.report import write_main_report

    dr = "the authors' training code" if args.dr == "authors" else "the paper's text"
    p = {"num_envs": 4096, "steps_per_env": 48, **PRESETS[args.preset]}  # the paper preset: the defaults
    settings = (f"Two policies, with and without the actuator rate limiter: PPO, the `{args.preset}` preset, {iters} "
                f"iterations ({args.num_envs or p['num_envs']} envs x {p['steps_per_env']} steps), domain randomization "
                f"of {dr}, training seed {args.seed}. "
                "**One training seed per policy**: the spreads here are over the 15 goals, not over seeds "
                "(`asvrl sweep` gives five).")  # fmt: skip
    given = sys.argv[2:] if sys.argv[1:2] == ["reproduce"] else sys.argv[1:]
    md, html = write_main_report(out, settings, " ".join(["asvrl reproduce", *given]), started, wall)
    print(f"report: {md} and {html} (done in {time.perf_counter() - T0:.0f} s)")
