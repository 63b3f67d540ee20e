"""Stage-1 throughput with obstacles and range beams against the obstacle-free env, same run.

At each N (default 4096; 2 threads) prints env-steps/s of the 01-Ideal stack without obstacles and
with a layout of 16 obstacles per env (15 discs and a quay wall, drawn by ``LayoutSampler`` at every
reset) with and without 32 all-round range beams appended to the observation, and their ratio to the
obstacle-free stack (eager, and with ``compile_step=True``, which fuses the beams and the clearance too), in interleaved blocks of 20 steps driven by the closed-loop pilot of
``env_throughput.py`` (the best block counts). Target (the obstacles issue): >= 0.5 x at N = 4096.

    python benchmarks/obstacle_step.py [--num-envs 4096] [--steps 200] [--beams 32]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))
from env_throughput import Blocks  # noqa: E402

from asvrl.spec import TaskParams  # noqa: E402
from asvrl.spec.obstacles import LayoutSampler, RangeSensorSpec  # noqa: E402
from asvrl.transforms import Condition, make_env  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--num-envs", type=int, nargs="+", default=[4096])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--beams", type=int, default=32)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--no-compile", action="store_true", help="skip the compiled variants (~10 s to compile)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    sampler = LayoutSampler(wall_probability=1.0, discs=(15, 15), max_discs=15)
    task = TaskParams(obstacles=sampler)
    for n in args.num_envs:
        variants = {
            "01-Ideal, open water": Blocks(make_env("01-Ideal", n, seed=0), n, "cpu", "steer"),
            "16 obstacles (collisions)": Blocks(make_env(Condition("obst", task=task), n, seed=0), n, "cpu", "steer"),
            f"16 obstacles + {args.beams} beams": Blocks(
                make_env(Condition("obst-beams", task=task, ranges=RangeSensorSpec(args.beams)), n, seed=0), n, "cpu", "steer"),
        }
        if not args.no_compile:  # compile_step=True compiles the obstacle geometry too (each variant against its own kind)
            variants["01-Ideal, open water, compiled"] = Blocks(make_env("01-Ideal", n, seed=0, compile_step=True), n, "cpu", "steer")
            variants[f"16 obstacles + {args.beams} beams, compiled"] = Blocks(make_env(
                Condition("obst-beams", task=task, ranges=RangeSensorSpec(args.beams)), n, seed=0, compile_step=True), n, "cpu", "steer")
        for _ in range(max(3, args.steps // 20)):
            for v in variants.values():
                v.run(20)
        print(f"\nthreads {args.threads}, N = {n} (best of interleaved blocks of 20 steps; ratios to the open-water "
              "stack of the same kind, eager or compiled)")
        print(f"{'variant':<44} {'env-steps/s':>13} {'x open water':>13}")
        for name, v in variants.items():
            base = variants["01-Ideal, open water" + (", compiled" if name.endswith("compiled") else "")].best
            print(f"{name:<44} {n / v.best:>13,.0f} {base / v.best:>13.2f}")


if __name__ == "__main__":
    main()
