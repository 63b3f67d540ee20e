"""Rendered perception: the whole camera path of :mod:`asvrl.perception` in the mission loop.

At the frame rate, :class:`~asvrl.perception.render.WaterRenderer` draws the raw polarization
mosaic that the camera would record from the twin's true pose and hull attitude; the
:class:`~asvrl.perception.pipeline.PerceptionPipeline` extracts the glare-suppressed image, runs
the ONNX detector, back-projects the detections with the calibration and places them in the world
with the *measured* pose at the image time (latency compensation through a pose history). Each
frame's detections become available ``latency`` seconds after the image (the paper's measured
248 ms on the Jetson). With no ``detector`` given, the fixed-weight bright-blob network of
:mod:`asvrl.perception.blobnet` is exported to a temporary ONNX file and stands in for the user's
YOLO weights.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from asvrl.perception import CameraModel, OnnxDetector
from asvrl.perception.detection import Detection
from asvrl.perception.pipeline import PerceptionPipeline, PoseHistory
from asvrl.perception.render import WaterRenderer

__all__ = ["RenderedPerception", "default_detector"]

#: the paper's end-to-end perception latency on the Jetson Xavier [s] (16 + 180 + 11.4 + 42.5 + 0.23 ms)
PAPER_LATENCY_S = 0.248


def default_detector(directory: str | Path | None = None) -> OnnxDetector:
    """The bright-blob stand-in detector, exported to ONNX (in a temporary folder by default)."""
    from asvrl.perception.blobnet import export_blob_detector

    d = Path(directory) if directory is not None else Path(tempfile.mkdtemp(prefix="asvrl-blobnet-"))
    return OnnxDetector(export_blob_detector(d / "blobnet.onnx"))


class RenderedPerception:
    """Frames rendered from the twin, through extraction, detection and projection.

    Args:
        camera: the calibrated camera (rendering and back-projection).
        detector: an :class:`OnnxDetector` (default: :func:`default_detector`).
        renderer: a :class:`WaterRenderer` (default: one on ``camera``).
        frame_rate: images per second (2 Hz, as on the boat). latency: image to detections [s].
        pitch_compensation: back-project with the measured attitude at the image time (the paper's
            future work; the paper's E3 ran without it).
        extraction: ``"fast"`` or ``"exact"`` polarimetric extraction.
        max_range: detections farther than this are dropped [m] (the range beyond which the
            projection is too coarse to steer by, 15 m as :class:`SimulatedPerception`).
        match_px: a detection within this many pixels of a rendered bottle is attributed to it
            (ground truth for the statistics only).
        seed: the renderer's texture, noise and bottle orientations.
    """

    label = "RP-rendered"

    def __init__(self, camera: CameraModel | None = None, detector: OnnxDetector | None = None,
                 renderer: WaterRenderer | None = None, frame_rate: float = 2.0, latency: float = PAPER_LATENCY_S,
                 pitch_compensation: bool = False, extraction: str = "fast", max_range: float = 15.0,
                 match_px: float = 12.0, seed: int = 0):  # fmt: skip
        if not (math.isfinite(frame_rate) and frame_rate > 0 and math.isfinite(latency) and latency >= 0):
            raise ValueError(f"RenderedPerception: need frame_rate > 0 and latency >= 0, got {frame_rate}, {latency}")
        self.camera = camera if camera is not None else CameraModel()
        self.detector = detector if detector is not None else default_detector()
        self.renderer = renderer if renderer is not None else WaterRenderer(self.camera, seed=seed)
        self.pipeline = PerceptionPipeline(self.detector, self.camera, mode=extraction,
                                           pitch_compensation=pitch_compensation)  # fmt: skip
        self.frame_period, self.latency, self.max_range = 1.0 / frame_rate, float(latency), float(max_range)
        self.match_px = float(match_px)
        self._headings: dict[int, float] = {}
        self._rng = np.random.default_rng(seed)
        self.timings: list[dict] = []
        self.reset()

    def reset(self, t: float = 0.0) -> None:
        self.poses = PoseHistory(horizon_s=5.0)
        self._next_frame = t
        self._pending: list[Detection] = []
        self._frames: list[tuple] = []

    def observe(self, t: float, measured: dict) -> None:
        """Adds the localization sample of this control step to the pose history."""
        att = measured["attitude"]
        self.poses.add(t, measured["pose"], (float(att[0]), float(att[1])))

    def frame_log(self) -> list[tuple]:
        """(t, target, range, detected) per target inside the image since the last call."""
        out, self._frames = self._frames, []
        return out

    def capture(self, t: float, true_eta, targets) -> list[Detection]:
        e = np.asarray(true_eta, dtype=float)
        pose, hull = (e[0], e[1], e[5]), (e[2], e[3], e[4])
        tg = np.asarray(targets, dtype=float).reshape(-1, 2)
        present = np.isfinite(tg).all(1)
        idx = np.flatnonzero(present)
        heads = np.array([self._headings.setdefault(int(i), float(self._rng.uniform(0, math.pi))) for i in idx])
        raw, info = self.renderer.render(pose, tg[idx], hull, headings=heads)
        dets = self.pipeline.process(raw, t, self.poses)
        self.timings.append(dict(self.pipeline.timings))
        px, vis, rng = info["pixels"], info["visible"] & (info["range"] <= self.max_range), info["range"]
        out, seen = [], set()
        for d in dets:
            dist = np.hypot(*(px - np.asarray(d.pixel)).T) if len(px) else np.zeros(0)
            j = int(np.argmin(dist)) if len(dist) and np.nanmin(dist) <= self.match_px else -1
            rng_d = math.hypot(d.world[0] - self.poses.at(t)[0], d.world[1] - self.poses.at(t)[1])
            if rng_d > self.max_range:
                continue
            target = int(idx[j]) if j >= 0 else -1
            if j >= 0:
                seen.add(j)
            out.append(replace(d, target=target, available=t + self.latency))
        for j in np.flatnonzero(vis):
            self._frames.append((t, int(idx[j]), float(rng[j]), float(j in seen)))
        return out

    def update(self, t: float, true_eta, targets, measured_pose) -> list[Detection]:
        """Call every control step (after :meth:`observe`): takes the images that are due and
        returns the detections that became available by ``t``."""
        while t + 1e-9 >= self._next_frame:
            self._pending.extend(self.capture(self._next_frame, true_eta, targets))
            self._next_frame += self.frame_period
        ready = [d for d in self._pending if d.available <= t + 1e-9]
        self._pending = [d for d in self._pending if d.available > t + 1e-9]
        return ready
