"""Cost of each asvrl transform per step at N = 4096, and the training stack against the base env.

Each transform is measured in ``TransformedEnv(ASVEnv, Compose(T, CaptureObservation()))`` against
``TransformedEnv(ASVEnv, CaptureObservation())`` (the observation rebuild is the common floor),
both driven by ``step_and_maybe_reset`` as a collector would. Targets (shared/performance.md):
rate limit, LoE, delay, DR each <= 15 % of the base step; training stack >= 1.5 M steps/s.

    python benchmarks/transform_cost.py [--num-envs 4096] [--steps 150]
"""

from __future__ import annotations

import argparse
import time

import torch
from torchrl.envs import Compose, TransformedEnv

from asvrl.envs import ASVEnv
from asvrl.transforms import (
    ActuatorRateLimit,
    CaptureObservation,
    DomainRandomization,
    DynamicsPerturbation,
    LocalizationDelay,
    PerceptionNoise,
    ThrusterLoE,
    make_env,
)


def steps_per_s(env, n: int, steps: int) -> float:
    td = env.reset()
    act = torch.rand(n, 2) * 2 - 1
    for _ in range(10):
        td["action"] = act
        _, td = env.step_and_maybe_reset(td)
    t = time.perf_counter()
    for _ in range(steps):
        td["action"] = act
        _, td = env.step_and_maybe_reset(td)
    return steps / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--num-envs", type=int, default=4096)
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    n = args.num_envs
    base_env = ASVEnv(num_envs=n, seed=0)
    base = steps_per_s(base_env, n, args.steps)
    floor = steps_per_s(TransformedEnv(ASVEnv(num_envs=n, seed=0), CaptureObservation()), n, args.steps)
    print(f"base ASVEnv step: {1e6 / base:8.0f} us  ({base * n:,.0f} env-steps/s)")
    print(f"+ CaptureObservation: {1e6 / floor:8.0f} us  (+{100 * (base / floor - 1):.0f} % of base)")
    cases = {
        "ActuatorRateLimit": ActuatorRateLimit,
        "ThrusterLoE(0.3)": lambda: ThrusterLoE(0.3),
        "LocalizationDelay(0.1)": LocalizationDelay,
        "DomainRandomization": lambda: DomainRandomization(seed=0),
        "DynamicsPerturbation": lambda: DynamicsPerturbation(mass=41.25, cog_y=-0.1),
        "PerceptionNoise(25 px)": lambda: PerceptionNoise(25.0, seed=0),
    }
    print(f"{'transform':<24} {'us/step':>8} {'% of base step':>15}")
    for name, make in cases.items():
        env = TransformedEnv(ASVEnv(num_envs=n, seed=0), Compose(make(), CaptureObservation()))
        s = steps_per_s(env, n, args.steps)
        extra = 1e6 / s - 1e6 / floor
        print(f"{name:<24} {extra:8.0f} {100 * extra * base / 1e6:14.1f}%")
    for stack in ("train", "14-CombPertStr"):
        s = steps_per_s(make_env(stack, num_envs=n, seed=0), n, args.steps)
        print(f"stack {stack!r}: {s * n:,.0f} env-steps/s = {s / base:.2f} x base env")


if __name__ == "__main__":
    main()
