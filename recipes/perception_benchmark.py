"""The paper's perception latency table for our pipeline on this CPU, beside the Jetson figures.

Synthetic raw frames (2448 x 2048 uint8 mosaics with bottles on polarized glare) go through
extraction -> preprocess -> detection (ONNX via OpenCV DNN; the fixed-weight blob detector stands
in for the PoTATO YOLOv5-m, which cannot be downloaded here) -> projection. "capture" is the copy
of the raw buffer into the pipeline (not the camera's exposure and transfer).

    python recipes/perception_benchmark.py [--frames 300] [--mode exact|fast] [--out runs/perception]
"""

from __future__ import annotations

import argparse
import csv
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import torch

from asvrl.perception import CameraModel, OnnxDetector
from asvrl.perception.blobnet import export_blob_detector
from asvrl.perception.pipeline import PerceptionPipeline, PoseHistory
from asvrl.testing.scenes import bottle_scene

PAPER_MS = {"capture": 16.0, "extraction": 180.0, "preprocess": 11.4, "detection": 42.5, "projection": 0.23, "total": 248.0}


def measure(frames: int = 300, mode: str = "exact") -> tuple[dict, float, float]:
    """Per-stage (mean, std, min, max) ms over ``frames`` synthetic raw frames (after 5 of warm-up),
    and the projection of 100 detections [ms per call]: the NumPy/OpenCV path and the batched torch one."""
    rng = np.random.default_rng(0)
    scenes = [bottle_scene(rng.uniform((50, 300), (1170, 1000), (5, 2)).tolist(), seed=i) for i in range(4)]
    with tempfile.TemporaryDirectory() as d, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        detector = OnnxDetector(export_blob_detector(Path(d) / "blob.onnx"))
    pipe = PerceptionPipeline(detector, CameraModel(), mode=mode)
    hist = PoseHistory(horizon_s=1e9)
    hist.add(0.0, (0.0, 0.0, 0.0))
    hist.add(1e6, (0.0, 0.0, 0.0))
    rows = []
    buf = np.empty_like(scenes[0])
    for k in range(frames + 5):
        t = time.perf_counter()
        np.copyto(buf, scenes[k % len(scenes)])
        cap = (time.perf_counter() - t) * 1e3
        pipe.process(buf, float(k), hist)
        if k >= 5:
            rows.append({"capture": cap, **pipe.timings, "total": pipe.timings["total"] + cap})
    stats = {}
    for s in PAPER_MS:
        v = np.array([r[s] for r in rows])
        stats[s] = (v.mean(), v.std(), v.min(), v.max())
    cam = CameraModel()
    px = np.column_stack((rng.uniform(0, 1224, 100), rng.uniform(400, 1024, 100)))
    for _ in range(50):
        cam.backproject_np(px)
    t = time.perf_counter()
    for _ in range(1000):
        cam.backproject_np(px)
    proj100 = time.perf_counter() - t  # seconds for 1000 calls = ms per call
    pt = torch.from_numpy(px)
    t = time.perf_counter()
    for _ in range(200):
        cam.backproject(pt)
    return stats, proj100, (time.perf_counter() - t) / 200 * 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--mode", choices=("exact", "fast"), default="exact")
    ap.add_argument("--out", default="runs/perception")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stats, proj100, proj100_torch = measure(args.frames, args.mode)
    with open(out / f"latency_{args.mode}.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["stage", "mean_ms", "std_ms", "min_ms", "max_ms", "paper_jetson_ms"])
        for s, (m, sd, lo, hi) in stats.items():
            w.writerow([s, f"{m:.3f}", f"{sd:.3f}", f"{lo:.3f}", f"{hi:.3f}", PAPER_MS[s]])
    print(f"{'stage':<11} {'mean':>8} {'std':>7} {'min':>7} {'max':>7}   paper (Jetson Xavier)   [ms, {args.frames} frames, {args.mode}]")
    for s, (m, sd, lo, hi) in stats.items():
        print(f"{s:<11} {m:8.2f} {sd:7.2f} {lo:7.2f} {hi:7.2f}   {PAPER_MS[s]:8.2f}")
    print(f"projection of 100 detections to the water plane: {proj100:.3f} ms NumPy/OpenCV path (target <= 0.1 ms), "
          f"{proj100_torch:.3f} ms batched torch path")

if __name__ == "__main__":
    main()
