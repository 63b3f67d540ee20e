"""Search-and-capture speed: wall time of the paper's missions on the twin (targets: E1 with
simulated perception <= 60 s of wall time; E3 with rendered frames faster than real time; E1
with a tracker-based arbiter <= 1.2 x the paper arbiter's wall time, in the same run).

Uses the scripted ``HeadingController`` (a TorchScript module like a policy) unless ``--policy``
names a ``policy.pt``; also times one rendered perception frame stage by stage. ``--repeat N``
runs each mission N times and reports the fastest (the least disturbed by other load).

    python benchmarks/mission_speed.py [--policy runs/main/rate_limited/policy.pt] [--skip-e3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from asvrl.envs.twin import torchscript_controller
from asvrl.integration import NearestEligibleArbiter, TourArbiter, TrackingArbiter, run_mission
from asvrl.integration.experiments import e1_mission, e3_mission
from asvrl.integration.rendered import RenderedPerception
from asvrl.testing.controllers import HeadingController


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", default=None)
    ap.add_argument("--repeat", type=int, default=1, help="runs per mission; the fastest is reported")
    ap.add_argument("--skip-e3", action="store_true", help="E1 only (no rendered frames)")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error("--repeat must be >= 1")
    torch.set_num_threads(1)
    net = torch.jit.load(args.policy) if args.policy else torch.jit.script(HeadingController())
    ctrl = torchscript_controller(net)
    print("| mission | arbiter | perception | captured | mission time [s] | wall [s] | x real time | wall / paper's |")
    print("|---|---|---|---|---|---|---|---|")
    missions = [(e1_mission(0), "simulated")] + ([] if args.skip_e3 else [(e3_mission("small", 0), "rendered")])
    for mission, perc in missions:
        base = None
        for make in (NearestEligibleArbiter, TrackingArbiter, TourArbiter):
            runs = [run_mission(ctrl, mission, make(loop=True), perception=perc) for _ in range(args.repeat)]
            r = min(runs, key=lambda x: x.wall_s)
            base = base or r.wall_s
            print(f"| {mission.name} | {r.arbiter} | {r.perception} | {r.captured}/{r.targets_total} | {r.time_s:.0f} | "
                  f"{r.wall_s:.1f} | {r.time_s / r.wall_s:.1f} | {r.wall_s / base:.2f} |", flush=True)  # fmt: skip
    if args.skip_e3:
        return
    perc = RenderedPerception(seed=0)
    perc.reset(0.0)
    perc.observe(0.0, {"pose": np.zeros(3), "attitude": np.zeros(3)})
    tg = np.array([[3.0, 0.5], [6.0, -1.0], [9.0, 2.0], [12.0, 0.0]])
    eta = np.zeros(6)
    times = []
    for _ in range(10):
        t = time.perf_counter()
        raw, _ = perc.renderer.render((0.0, 0.0, 0.0), tg)
        times.append((time.perf_counter() - t) * 1e3)
        perc.capture(0.0, eta, tg)
    st = {k: np.median([d[k] for d in perc.timings]) for k in perc.timings[0]}
    print(f"\nrendered frame (median of 10): render {np.median(times):.1f} ms, "
          + ", ".join(f"{k} {v:.1f} ms" for k, v in st.items()))  # fmt: skip


if __name__ == "__main__":
    main()
