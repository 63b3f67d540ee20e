"""Latency of the deployment bundle beside the library path, one thread.

* the runtime's tick (arbiter.pt + controller.pt and the runtime's bookkeeping) against the
  library's ``NearestEligibleArbiter.update`` + ``observation_from`` + ``policy.pt``;
* ``perception.pt``'s glare suppression of a full 2448 x 2048 raw frame against
  ``asvrl.perception.glare_suppressed`` (fast and exact modes, OpenCV), and the projection of 10
  detections against ``CameraModel.backproject_np``.

    python benchmarks/bundle_latency.py [--policy runs/main/rate_limited/policy.pt]
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np
import torch

from asvrl.deploy import OnboardController, export_bundle, load_bundle
from asvrl.envs.twin import observation_from
from asvrl.integration import NearestEligibleArbiter, lawnmower
from asvrl.perception import CameraModel, Detection, glare_suppressed
from asvrl.testing.controllers import HeadingController
from asvrl.testing.scenes import bottle_scene


def best(fn, n: int, reps: int = 5) -> float:
    """Best of ``reps`` mean times of ``n`` calls [ms]."""
    out = []
    for _ in range(reps):
        t = time.perf_counter()
        for _ in range(n):
            fn()
        out.append((time.perf_counter() - t) / n * 1e3)
    return min(out)


def ticks(policy) -> dict[str, float]:
    """The onboard runtime's tick and the library's, best of 5 means of 500 ticks, and the bundle's
    perception module against the library's OpenCV path [ms], one thread."""
    torch.set_num_threads(1)
    t, mods, rng = _ticks(policy)
    return {**t, **_perception(mods, rng)}


def _perception(mods, rng) -> dict[str, float]:
    raw = bottle_scene([(300, 400), (800, 600)], seed=0)
    raw_t = torch.from_numpy(raw)
    p = mods["perception"]
    px = torch.from_numpy(rng.uniform([0, 300], [1224, 1024], (10, 2)))
    cam = CameraModel()
    return {"bundle_glare_ms": best(lambda: p.glare_suppressed(raw_t), 5, 3),
            "library_glare_fast_ms": best(lambda: glare_suppressed(raw, "fast"), 5, 3),
            "library_glare_exact_ms": best(lambda: glare_suppressed(raw, "exact"), 5, 3),
            "bundle_projection10_ms": best(lambda: p(px, 0.01, -0.02), 200),
            "library_projection10_ms": best(lambda: cam.backproject_np(px.numpy()), 200)}  # fmt: skip


def _ticks(policy):
    d = export_bundle(policy, tempfile.mkdtemp(prefix="asvrl-bundle-"))
    mods, _ = load_bundle(d)
    wps = lawnmower(15.0, 30.0)
    clock_t = [0.0]
    rt = OnboardController((mods, {}), wps, clock=lambda: clock_t[0])
    lib = NearestEligibleArbiter()
    lib.reset(wps)
    rng = np.random.default_rng(0)
    pose = np.array([2.0, 0.5, 0.1])
    dets_px = rng.uniform([300, 200], [900, 900], (3, 2))
    dets_w = [Detection(pixel=tuple(p), stamp=0.0, world=(4.0 + i, 0.5)) for i, p in enumerate(dets_px)]
    k = [0]

    def tick_bundle():
        k[0] += 1
        t = 0.1 * k[0]
        clock_t[0] = t
        rt.on_pose(t, pose, (0.4, 0.0, 0.0), (0.0, 0.0))
        if k[0] % 5 == 0:
            rt.on_detections(t, dets_px)
        rt.tick()

    def tick_library():
        k[0] += 1
        t = 0.1 * k[0]
        g = lib.update(t, pose, [Detection(pixel=d.pixel, stamp=t, world=d.world) for d in dets_w] if k[0] % 5 == 0 else [])
        goal = g.goal if g.goal is not None else wps[-1]
        with torch.no_grad():
            policy(torch.from_numpy(observation_from(pose, (0.4, 0.0, 0.0), goal, np.zeros(2))).view(1, 8))

    return {"runtime_tick_ms": best(tick_bundle, 500), "library_tick_ms": best(tick_library, 500)}, mods, rng


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", default=None)
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = torch.jit.load(args.policy) if args.policy else torch.jit.script(HeadingController())
    t, mods, rng = _ticks(policy)
    print("| path | ms |")
    print("|---|---|")
    print(f"| runtime tick (bundle: arbiter.pt + controller.pt, 3 detections every 5th tick) | {t['runtime_tick_ms']:.3f} |")
    print(f"| library tick (NearestEligibleArbiter + observation_from + policy) | {t['library_tick_ms']:.3f} |")
    m = _perception(mods, rng)
    print(f"| perception.pt glare_suppressed, 2448 x 2048 frame | {m['bundle_glare_ms']:.1f} |")
    print(f"| library glare_suppressed fast (OpenCV) | {m['library_glare_fast_ms']:.1f} |")
    print(f"| library glare_suppressed exact (OpenCV) | {m['library_glare_exact_ms']:.1f} |")
    print(f"| perception.pt projection of 10 detections (with roll/pitch) | {m['bundle_projection10_ms']:.3f} |")
    print(f"| library CameraModel.backproject_np, 10 detections | {m['library_projection10_ms']:.3f} |")

if __name__ == "__main__":
    main()
