"""The main job (``make demo``): train -> export -> evaluate -> report, on embedded defaults.

1. trains the rate-limited policy and the policy without the rate limiter (PPO, 4096 envs;
   120 iterations by default, ``--full`` for the paper's 200), each exported as TorchScript and
   checked on the 15 paper goals in stage 1;
2. runs the 14-condition ablation in stage 1 and stage 2 with both policies;
3. runs the paper's E2 search-and-capture mission in the Small area on the twin (the rate-limited
   policy, the paper's arbiter and the tracking arbiter);
4. exports the deployment bundle of the rate-limited policy (``runs/main/bundle``);
5. writes ``runs/main/REPORT.md`` with the training figures, the ablation table and the mission.

    python recipes/main.py [--out runs/main] [--full] [--iterations N] [--dr authors|paper] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


T0 = time.perf_counter()
STAGES = 5


def stage(k: int, what: str, estimate: str) -> None:
    """One line per stage: where the job is, how long it has run, how long this stage takes."""
    print(f"\n[{k}/{STAGES}] {what} (about {estimate} on 2 cores; {time.perf_counter() - T0:.0f} s elapsed)", flush=True)


def run(*args: str) -> None:
    print("+", " ".join(args), flush=True)
    subprocess.run([sys.executable, *args], check=True)  # each job shows its own progress bar with an ETA


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/main")
    ap.add_argument("--full", action="store_true", help="the paper's 200 iterations")
    ap.add_argument("--iterations", type=int, default=120)
    ap.add_argument("--dr", choices=("paper", "authors"), default="authors",
                    help="domain randomization: the authors' training code (default) or the paper's text")  # fmt: skip
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    out = Path(args.out)
    iters = "200" if args.full else str(args.iterations)
    common = ["--iterations", iters, "--dr", args.dr, "--seeds", str(args.seed)]
    minutes = f"{max(1, round(int(iters) * 1.8 / 60))} min"  # ~1.5-2 s per iteration here
    print(f"asvrl main job -> {out}: train 2 policies, ablation, bundle, mission, report", flush=True)
    stage(1, f"training the rate-limited policy ({iters} PPO iterations)", minutes)
    run(str(HERE / "train_ppo.py"), "--out", str(out / "rate_limited"), *common)
    stage(2, f"training the policy without the rate limiter ({iters} iterations)", minutes)
    run(str(HERE / "train_ppo.py"), "--out", str(out / "no_rate_limit"), "--no-rate-limit", *common)
    stage(3, "the 14-condition ablation, stage 1 and stage 2, both policies", "3 min")
    run(str(HERE / "ablation.py"), "--policy", str(out / "rate_limited" / "policy.pt"),
        "--policy-norate", str(out / "no_rate_limit" / "policy.pt"), "--out", str(out / "ablation"))  # fmt: skip
    stage(4, "exporting the deployment bundle", "10 s")
    from asvrl.deploy import export_bundle, load_bundle

    bundle = export_bundle(out / "rate_limited" / "policy.pt", out / "bundle")  # the boat's files
    manifest = load_bundle(bundle)[1]
    print(f"bundle: {bundle} ({', '.join(manifest['files'])})", flush=True)
    stage(5, "search and capture, E2 in the Small area on the twin", "1 min")
    run(str(HERE / "search_and_capture.py"), "--policy", str(out / "rate_limited" / "policy.pt"), "--experiment", "E2",
        "--area", "small", "--out", str(out / "search_and_capture"))  # fmt: skip

    def num(x, fmt: str) -> str:
        return "–" if x is None else format(x, fmt)

    lines = ["# asvrl main run", ""]
    for name in ("rate_limited", "no_rate_limit"):
        s = json.loads((out / name / "summary.json").read_text())
        lines += [f"## Policy `{name}`", "",
                  f"- {s['env_steps']:,} env steps in {s['wall_s']:.0f} s ({s['env_steps_per_s']:,} steps/s), "
                  f"final return {num(s['final_return'], '.2f')}, episode success {num(s['final_success'], '.3f')}",
                  f"- 15 paper goals in stage 1 (01-Ideal): {s['goals_reached']}/15 within 0.15 m, "
                  f"largest final distance {num(s['max_final_distance'], '.3f')} m",
                  f"- ![curve]({name}/learning_curve.png)", ""]  # fmt: skip
    lines += ["## Deployment bundle", "", f"`{out / 'bundle'}`: " + ", ".join(f"`{k}` (SHA-256 {v[:12]}…)"
              for k, v in manifest["files"].items()) + " and `manifest.yaml`; run it with `recipes/hil.py`.", ""]  # fmt: skip
    lines += ["## Ablation", "", (out / "ablation" / "report.md").read_text()]
    sac = (out / "search_and_capture" / "report.md").read_text().replace("](", "](search_and_capture/")
    lines += ["", "## Search and capture (E2, Small area, twin)", "", sac.split("\n", 2)[2]]
    (out / "REPORT.md").write_text("\n".join(lines))
    print(f"report: {out / 'REPORT.md'} (done in {time.perf_counter() - T0:.0f} s)")


if __name__ == "__main__":
    main()
