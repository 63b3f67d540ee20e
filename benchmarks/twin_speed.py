"""Stage-2 twin speed for one boat: simulated seconds per wall second (target >= 50 x real time).

Runs the full model (6-DOF, added mass, fluid Coriolis, live buoyancy, MCU at 20 Hz, weather,
sensors) under a TorchScript-free scripted controller, and the planar reference configuration.

    python benchmarks/twin_speed.py [--seconds 300]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from asvrl.envs.twin import KingfisherTwin, TwinConfig


def speed(cfg: TwinConfig, seconds: float) -> float:
    twin = KingfisherTwin(cfg)
    twin.reset()
    steps = int(seconds / cfg.control_dt)
    t = time.perf_counter()
    for k in range(steps):
        c = 0.6 + 0.3 * np.sin(0.05 * k)
        twin.step((c, 1.2 - c))
    return seconds / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=300.0)
    args = ap.parse_args()
    full = speed(TwinConfig(), args.seconds)
    planar = speed(TwinConfig.planar_reference(), args.seconds / 5)
    print(f"full twin (6-DOF, RK4 100 Hz, MCU, weather, sensors): {full:6.1f} x real time (target >= 50)")
    print(f"  a 25-minute mission takes {1500 / full:.1f} s")
    print(f"planar reference configuration (matrix path):         {planar:6.1f} x real time")


if __name__ == "__main__":
    main()
