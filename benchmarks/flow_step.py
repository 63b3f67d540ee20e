"""What water current and wind cost on the hot path (stage 1, one run, ratios to still water).

    python benchmarks/flow_step.py [--num-envs 4096] [--steps 200] [--threads 2] [--csv OUT.csv]

Rows: the base env in still water, with a current, with current + wind (the step inputs given
directly), and the training stacks ``train-authors`` vs ``train-current`` (rate limit, DR, and the
WaterCurrent / Wind transforms with OU updates and drifting goals) through
``step_and_maybe_reset``.
"""

from __future__ import annotations

import argparse
import time

import torch

from asvrl.envs import ASVEnv
from asvrl.transforms import make_env


def _base(n: int, steps: int, current: bool, wind: bool) -> float:
    env = ASVEnv(num_envs=n, seed=0)
    td = env.reset()
    act = torch.rand(n, 2) * 2 - 1
    flow = {}
    if current:
        flow["current"] = torch.rand(n, 2) * 0.4 - 0.2
    if wind:
        flow["wind"] = torch.rand(n, 2) * 8 - 4
    for i in range(steps + 20):
        if i == 20:
            t0 = time.perf_counter()
        td["action"] = act
        td.update(flow)
        td = env.step(td)["next"]
    return n * steps / (time.perf_counter() - t0)


def _stack(name: str, n: int, steps: int) -> float:
    env = make_env(name, num_envs=n, seed=0)
    td = env.reset()
    act = torch.rand(n, 2) * 2 - 1
    for i in range(steps + 20):
        if i == 20:
            t0 = time.perf_counter()
        td["action"] = act
        _, td = env.step_and_maybe_reset(td)
    return n * steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--num-envs", type=int, default=4096)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=3, help="best of R per row")
    ap.add_argument("--csv", default=None, help="also write the rows here (row, steps_per_s, reference, ratio)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    rows = [
        ("base env, still water", lambda: _base(args.num_envs, args.steps, False, False)),
        ("base env, current", lambda: _base(args.num_envs, args.steps, True, False)),
        ("base env, current + wind", lambda: _base(args.num_envs, args.steps, True, True)),
        ("train-authors stack", lambda: _stack("train-authors", args.num_envs, args.steps)),
        ("train-current stack", lambda: _stack("train-current", args.num_envs, args.steps)),
    ]
    res = {name: max(fn() for _ in range(args.repeats)) for name, fn in rows}
    print(f"N = {args.num_envs}, {args.threads} threads, best of {args.repeats}")
    print("| row | steps/s | ratio |")
    print("|---|---|---|")
    out = []
    for name, v in res.items():
        ref = "base env, still water" if name.startswith("base") else "train-authors stack"
        print(f"| {name} | {v / 1e6:.2f} M | {v / res[ref]:.2f} |")
        out.append({"row": name, "steps_per_s": round(v), "reference": ref, "ratio": round(v / res[ref], 4),
                    "num_envs": args.num_envs, "threads": args.threads, "repeats": args.repeats})  # fmt: skip
    if args.csv:
        import csv
        from pathlib import Path

        Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
        with open(args.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(out[0]))
            w.writeheader()
            w.writerows(out)


if __name__ == "__main__":
    main()
