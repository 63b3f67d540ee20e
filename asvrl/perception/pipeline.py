"""The on-boat perception pipeline with latency compensation, each stage timed.

raw mosaic -> glare-suppressed image -> detector preprocessing -> inference + NMS -> water-plane
projection -> world frame with the pose at the image timestamp (from a pose history) -> body frame
at control time with the latest pose. With ``pitch_compensation`` the back-projection uses the
measured roll and pitch at the image time instead of the fixed calibration (the paper's future work).
"""

from __future__ import annotations

import bisect
import math
import time
from collections import deque
from dataclasses import replace

import numpy as np

from asvrl.geometry import world_to_body, wrap_angle
from asvrl.perception.camera import CameraModel, with_attitude
from asvrl.perception.detection import Detection
from asvrl.perception.polarimetric import glare_suppressed

__all__ = ["PoseHistory", "PerceptionPipeline", "to_body", "STAGES"]

STAGES = ("extraction", "preprocess", "detection", "projection")


class PoseHistory:
    """Timestamped poses (x, y, psi) and attitudes (roll, pitch), interpolated at any past time.

    Args:
        horizon_s: how long samples are kept [s].
    """

    def __init__(self, horizon_s: float = 5.0):
        self.horizon = float(horizon_s)
        self._t: deque = deque()
        self._v: deque = deque()

    def add(self, t: float, pose, attitude=(0.0, 0.0)) -> None:
        if self._t and t < self._t[-1]:
            raise ValueError(f"pose at t = {t} is older than the last one ({self._t[-1]})")
        self._t.append(float(t))
        self._v.append(np.array([*pose, *attitude], dtype=float))
        while self._t and self._t[-1] - self._t[0] > self.horizon:
            self._t.popleft()
            self._v.popleft()

    def latest(self) -> tuple[float, np.ndarray]:
        if not self._t:
            raise LookupError("the pose history is empty")
        return self._t[-1], self._v[-1].copy()

    def at(self, t: float) -> np.ndarray:
        """(x, y, psi, roll, pitch) at ``t`` by linear interpolation (angles along the short way).

        Raises ``LookupError`` outside the stored span (no silent extrapolation)."""
        ts = list(self._t)
        if not ts or t < ts[0] - 1e-9 or t > ts[-1] + 1e-9:
            span = (ts[0], ts[-1]) if ts else None
            raise LookupError(f"no pose at t = {t}; history spans {span}")
        i = bisect.bisect_left(ts, t)
        if i == len(ts):  # within the 1e-9 tolerance after the last sample
            return self._v[-1].copy()
        if abs(ts[i] - t) < 1e-12 or i == 0:
            return self._v[min(i, len(ts) - 1)].copy()
        t0, t1, a, b = ts[i - 1], ts[i], self._v[i - 1], self._v[i]
        w = (t - t0) / (t1 - t0)
        d = b - a
        d[2:] = np.arctan2(np.sin(d[2:]), np.cos(d[2:]))
        out = a + w * d
        out[2] = wrap_angle(float(out[2]))
        return out


def to_body(world_xy, pose) -> np.ndarray:
    """World (x, y) -> body-frame (x, y) of a boat at ``pose`` (x, y, psi)."""
    return np.array(world_to_body(world_xy[0] - pose[0], world_xy[1] - pose[1], float(pose[2])))


class PerceptionPipeline:
    """Runs the whole chain on one raw frame; ``timings`` holds the last frame's stage times [ms].

    Args:
        detector: an :class:`~asvrl.perception.OnnxDetector` (or any object with ``preprocess``,
            ``infer``, ``postprocess``).
        camera: the calibrated camera at the extracted resolution.
        mode: polarimetric extraction mode (``"exact"`` or ``"fast"``).
        pitch_compensation: back-project with the measured attitude at the image time.
    """

    def __init__(self, detector, camera: CameraModel | None = None, mode: str = "exact", pitch_compensation: bool = False):
        self.detector, self.camera, self.mode = detector, camera or CameraModel(), mode
        self.pitch_compensation = pitch_compensation
        self.timings: dict[str, float] = {}

    def project(self, dets: list[Detection], stamp: float, poses: PoseHistory) -> list[Detection]:
        """Water-plane projection and world placement with the pose at ``stamp``."""
        if not dets:
            return []
        x, y, psi, roll, pitch = poses.at(stamp)
        cam = with_attitude(self.camera, roll, pitch) if self.pitch_compensation else self.camera
        xy, valid = cam.backproject_np(np.array([d.pixel for d in dets], dtype=np.float64))
        c, s = math.cos(psi), math.sin(psi)
        wx = x + c * xy[:, 0] - s * xy[:, 1]
        wy = y + s * xy[:, 0] + c * xy[:, 1]
        return [replace(d, world=(float(wx[i]), float(wy[i]))) for i, d in enumerate(dets) if bool(valid[i])]

    def process(self, raw: np.ndarray, stamp: float, poses: PoseHistory) -> list[Detection]:
        t = time.perf_counter()
        img = glare_suppressed(raw, self.mode)
        t1 = time.perf_counter()
        blob, geo = self.detector.preprocess(img)
        t2 = time.perf_counter()
        dets = self.detector.postprocess(self.detector.infer(blob), geo, stamp)
        t3 = time.perf_counter()
        out = self.project(dets, stamp, poses)
        t4 = time.perf_counter()
        self.timings = {"extraction": (t1 - t) * 1e3, "preprocess": (t2 - t1) * 1e3, "detection": (t3 - t2) * 1e3,
                        "projection": (t4 - t3) * 1e3, "total": (t4 - t) * 1e3}  # fmt: skip
        return out
