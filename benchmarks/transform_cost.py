"""Cost of each asvrl transform per step at N = 4096, and the training stack against the base env.

Each transform is measured in ``TransformedEnv(ASVEnv, Compose(T, CaptureObservation()))`` against
``TransformedEnv(ASVEnv, CaptureObservation())`` (the observation rebuild is the common floor),
both driven by ``step_and_maybe_reset`` as a collector would. Targets (the project's performance notes):
rate limit, LoE, delay, DR each <= 15 % of the base step; training stack >= 1.5 M steps/s.

    python benchmarks/transform_cost.py [--num-envs 4096] [--steps-per-env 150]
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


class Runner:
    """Steps an env in blocks; the best block is the figure (robust to a noisy machine)."""

    def __init__(self, env, n: int):
        self.env, self.td, self.act = env, env.reset(), torch.rand(n, 2) * 2 - 1
        self.block(10)
        self.best = float("inf")

    def block(self, steps: int) -> None:
        t = time.perf_counter()
        for _ in range(steps):
            self.td["action"] = self.act
            _, self.td = self.env.step_and_maybe_reset(self.td)
        self.best = min(getattr(self, "best", float("inf")), (time.perf_counter() - t) / steps)


def interleaved(runners: list[Runner], steps: int, rounds: int) -> list[float]:
    """Best per-step seconds of each runner, measured in alternating blocks."""
    for _ in range(rounds):
        for r in runners:
            r.block(steps)
    return [r.best for r in runners]


CASES = {
    "ActuatorRateLimit": ActuatorRateLimit,
    "ThrusterLoE(0.3)": lambda: ThrusterLoE(0.3),
    "LocalizationDelay(0.1)": LocalizationDelay,
    "DomainRandomization": lambda: DomainRandomization(seed=0),
    "DynamicsPerturbation": lambda: DynamicsPerturbation(mass=41.25, cog_y=-0.1),
    "PerceptionNoise(25 px)": lambda: PerceptionNoise(25.0, seed=0),
}


def measure(n: int = 4096, steps_per_env: int = 300, threads: int = 2) -> dict:
    """Best per-step seconds in interleaved blocks of 20: ``base`` (ASVEnv), ``floor`` (+ the
    observation rebuild), ``transforms`` (each on the floor) and ``stacks`` (``train``,
    ``14-CombPertStr``); ``rounds`` blocks each."""
    torch.set_num_threads(threads)
    base = Runner(ASVEnv(num_envs=n, seed=0), n)
    floor = Runner(TransformedEnv(ASVEnv(num_envs=n, seed=0), CaptureObservation()), n)
    runners = {k: Runner(TransformedEnv(ASVEnv(num_envs=n, seed=0), Compose(f(), CaptureObservation())), n)
               for k, f in CASES.items()}  # fmt: skip
    stacks = {k: Runner(make_env(k, num_envs=n, seed=0), n) for k in ("train", "14-CombPertStr")}
    rounds = max(3, steps_per_env // 20)
    interleaved([base, floor, *runners.values(), *stacks.values()], 20, rounds)
    return {"base": base.best, "floor": floor.best, "transforms": {k: r.best for k, r in runners.items()},
            "stacks": {k: r.best for k, r in stacks.items()}, "rounds": rounds, "num_envs": n}  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--num-envs", type=int, default=4096)
    ap.add_argument("--steps-per-env", type=int, default=300, help="steps per env (in blocks of 20)")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    m = measure(args.num_envs, args.steps_per_env, args.threads)
    n, b, f = args.num_envs, m["base"], m["floor"]
    print(f"base ASVEnv step: {1e6 * b:8.0f} us  ({n / b:,.0f} env-steps/s)   [best of {m['rounds']} blocks of 20 steps]")
    print(f"+ CaptureObservation (the floor of every stack): {1e6 * f:8.0f} us  (+{100 * (f / b - 1):.0f} % of base)")
    print(f"{'transform':<24} {'us/step':>8} {'% of base step':>15}")
    for name, t in m["transforms"].items():
        print(f"{name:<24} {1e6 * (t - f):8.0f} {100 * (t - f) / b:14.1f}%")
    for name, t in m["stacks"].items():
        print(f"stack {name!r}: {n / t:,.0f} env-steps/s = {b / t:.2f} x base env")


if __name__ == "__main__":
    main()
