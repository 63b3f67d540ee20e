"""Simulated perception: detections of programmed world targets as the boat's camera gives them.

The paper's perception abstraction: at ``frame_rate`` the targets in view are projected with the
true camera pose (the hull's live roll, pitch and heave when the twin provides them), perturbed
in the image (the authors' noise), missed with the authors' miss model, projected back onto the
water with the nominal calibration and placed in the world with the pose measured at the image
time; each detection becomes available ``processing_delay`` later, stamped with its image time.
The projection is :func:`asvrl.perception.projection.perceive_targets`, shared with the stage-1
``PerceptionNoise`` transform.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from asvrl.perception.camera import CameraModel, pitched
from asvrl.perception.detection import Detection
from asvrl.perception.projection import NOISE_MODES, perceive_targets

__all__ = ["SimulatedPerception", "make_perception"]


class SimulatedPerception:
    """Frames, noise, misses and latency of the paper's simulated perception.

    Args:
        camera: the camera (authors' calibration by default).
        radius_px, noise: image-plane noise (``"authors"`` or ``"uniform"``).
        frame_rate: images per second (2 Hz). processing_delay: image to detection [s].
        max_range: targets farther than this are not detected [m].
        miss_model: the authors' p_drop(d) = sigmoid(0.4 d - 3)^0.99.
        pitch_bias_deg, pitch_mode: calibration pitch error of the back-projection.
        seed: random seed.
    """

    def __init__(self, camera: CameraModel | None = None, radius_px: float = 0.0, noise: str = "authors",
                 frame_rate: float = 2.0, processing_delay: float = 0.1, max_range: float = 15.0,
                 miss_model: bool = False, pitch_bias_deg: float = 0.0, pitch_mode: str = "pure",
                 seed: int = 0):  # fmt: skip
        if noise not in NOISE_MODES:
            raise ValueError(f"noise must be one of {NOISE_MODES}, got {noise!r}")
        if frame_rate <= 0 or processing_delay < 0 or max_range <= 0:
            raise ValueError("frame_rate and max_range must be > 0, processing_delay >= 0")
        self.camera = camera if camera is not None else CameraModel()
        self.bp_camera = pitched(self.camera, math.radians(pitch_bias_deg), pitch_mode) if pitch_bias_deg else self.camera
        self.radius_px, self.noise, self.miss_model = float(radius_px), noise, bool(miss_model)
        self.frame_period, self.processing_delay, self.max_range = 1.0 / frame_rate, float(processing_delay), float(max_range)
        self.gen = torch.Generator().manual_seed(int(seed))
        self._next_frame = 0.0
        self._pending: list[Detection] = []

    def reset(self, t: float = 0.0, first_frame: float | None = None) -> None:
        """Forgets pending detections; the next image is taken at ``first_frame`` (default ``t``)."""
        self._next_frame = t if first_frame is None else first_frame
        self._pending = []

    def capture(self, t: float, true_pose6, targets, measured_pose) -> list[Detection]:
        """Takes one image now: the detections it will yield (available after the delay)."""
        tg = torch.as_tensor(np.asarray(targets, dtype=np.float64)).reshape(-1, 2)
        k = tg.shape[0]
        e = np.asarray(true_pose6, dtype=np.float64)
        pose = torch.tensor([e[0], e[1], e[5]], dtype=torch.float64).expand(k, 3)
        hull = torch.tensor([e[2], e[3], e[4]], dtype=torch.float64).expand(k, 3)
        est_pose = torch.as_tensor(np.asarray(measured_pose, dtype=np.float64)).reshape(1, 3).expand(k, 3)
        world, valid, px = perceive_targets(
            self.camera, pose, tg, radius_px=self.radius_px, noise=self.noise, generator=self.gen,
            backprojection_camera=self.bp_camera, miss_model=self.miss_model, estimate_pose=est_pose, hull=hull,
        )  # fmt: skip
        rng = torch.hypot(tg[:, 0] - pose[:, 0], tg[:, 1] - pose[:, 1])
        valid = valid & (rng <= self.max_range)
        out = [
            Detection(pixel=(float(px[i, 0]), float(px[i, 1])), stamp=t, world=(float(world[i, 0]), float(world[i, 1])),
                      target=i, available=t + self.processing_delay)  # fmt: skip
            for i in range(k)
            if bool(valid[i])
        ]
        return out

    def update(self, t: float, true_pose6, targets, measured_pose) -> list[Detection]:
        """Call every control step: takes the images that are due and returns the detections that
        became available by ``t`` (in image order)."""
        while t + 1e-9 >= self._next_frame:
            self._pending.extend(self.capture(self._next_frame, true_pose6, targets, measured_pose))
            self._next_frame += self.frame_period
        ready = [d for d in self._pending if d.available <= t + 1e-9]
        self._pending = [d for d in self._pending if d.available > t + 1e-9]
        return ready


def make_perception(spec, seed: int = 0) -> SimulatedPerception:
    """The simulated perception of a condition's perception spec (anything with ``radius_px``,
    ``noise``, ``frame_rate``, ``miss_model`` and ``pitch_bias_deg``: a
    :class:`~asvrl.spec.conditions.PerceptionSpec`), seeded with ``seed``."""
    return SimulatedPerception(radius_px=spec.radius_px, noise=spec.noise, frame_rate=spec.frame_rate,
                               miss_model=spec.miss_model, pitch_bias_deg=spec.pitch_bias_deg, seed=seed)  # fmt: skip
