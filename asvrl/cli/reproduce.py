"""The main job (``make demo``): train -> export -> evaluate -> report, on embedded defaults.

1. trains the rate-limited policy and the policy without the rate limiter (PPO, 4096 envs;
   120 iterations by default, ``--full`` for the paper's 200), each exported as TorchScript and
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

from asvrl.cli._common import add_out, add_seed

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
    ap.add_argument("--iterations", type=int, default=120)
    ap.add_argument("--dr", choices=("paper", "authors"), default="authors",
                    help="domain randomization: the authors' training code (default) or the paper's text")  # fmt: skip
    add_seed(ap, 0, " of both training runs")
    ap.add_argument("--num-envs", type=int, default=None, help="PPO envs of both runs (default the paper's 4096)")


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> None:
    from datetime import datetime, timezone

    out = Path(args.out)
    iters = "200" if args.full else str(args.iterations)
    common = ["--iterations", iters, "--dr", args.dr, "--seed", str(args.seed)]
    if args.num_envs is not None:
        common += ["--num-envs", str(args.num_envs)]
    minutes = f"{max(1, round(int(iters) * 1.8 / 60))} min"  # ~1.5-2 s per iteration here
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
    settings = (f"Two policies, with and without the actuator rate limiter: PPO, {iters} iterations "
                f"({args.num_envs or 4096} envs x 48 steps), domain randomization of {dr}, training seed {args.seed}. "
                "**One training seed per policy**: the spreads here are over the 15 goals, not over seeds "
                "(`asvrl sweep` gives five).")  # fmt: skip
    md, html = write_main_report(out, settings, "asvrl reproduce " + " ".join(sys.argv[2:] if sys.argv[1:2] == ["reproduce"]
                                                                             else sys.argv[1:]), started, wall)  # fmt: skip
    print(f"report: {md} and {html} (done in {time.perf_counter() - T0:.0f} s)")
