"""Episodes you can watch: a top-down picture of the boat, its goal, its trail and its net.

:class:`TopDownView` draws one RGB frame (``uint8 [H, W, 3]``, OpenCV) in the world frame of this
library (x east to the right, y north up): a 1 m grid, the success circle around the goal, the
trail of the boat's true positions, the hull's 1.35 m x 0.98 m footprint at its pose with the net
opening between the hulls, and a line of text (time, distance, commands). The gymnasium env's
``render_mode="rgb_array"`` returns these frames; :func:`write_mp4` writes a list of them as a video.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from asvrl.spec.vessel import HULL_FOOTPRINT, NET_OPENING

__all__ = ["TopDownView", "write_mp4"]

_WATER, _GRID, _TRAIL, _HULL, _NET, _GOAL, _TEXT = ((22, 60, 92), (40, 82, 115), (90, 200, 255), (235, 235, 235),
                                                    (255, 170, 40), (240, 70, 70), (255, 255, 255))  # fmt: skip


class TopDownView:
    """A window of ``2 * half_width_m`` metres on a side, centred on ``center`` (x, y) [m], drawn
    ``size_px`` pixels square; ``success_radius`` [m] is drawn around the goal."""

    def __init__(self, center=(0.0, 0.0), half_width_m: float = 6.0, size_px: int = 480, success_radius: float = 0.15):
        if not (math.isfinite(half_width_m) and half_width_m > 0) or not (isinstance(size_px, int) and 64 <= size_px <= 4096):
            raise ValueError(f"TopDownView: half_width_m must be > 0 and size_px in [64, 4096], got {half_width_m}, {size_px}")
        self.center = np.asarray(center, dtype=float).reshape(2)
        self.half, self.size, self.success_radius = float(half_width_m), int(size_px), float(success_radius)
        self.scale = self.size / (2.0 * self.half)  # px per m

    def to_px(self, xy) -> np.ndarray:
        """World points ``[..., 2]`` [m] -> pixel (column, row), y up."""
        p = np.asarray(xy, dtype=float)
        col = (p[..., 0] - self.center[0] + self.half) * self.scale
        row = (self.half - (p[..., 1] - self.center[1])) * self.scale
        return np.stack([col, row], -1)

    def frame(self, pose, goal, trail=(), command=None, t: float | None = None) -> np.ndarray:
        """One RGB frame: the boat at ``pose`` (x, y, psi), the ``goal`` (x, y), the ``trail`` of
        past positions ``[n, 2]``; ``command`` (left, right) and ``t`` [s] in the caption."""
        import cv2

        img = np.empty((self.size, self.size, 3), np.uint8)
        img[:] = _WATER
        lo = np.floor(self.center - self.half)
        for k in range(int(2 * self.half) + 2):  # the 1 m grid
            c = int(round(self.to_px([lo[0] + k, 0.0])[0]))
            r = int(round(self.to_px([0.0, lo[1] + k])[1]))
            cv2.line(img, (c, 0), (c, self.size - 1), _GRID, 1)
            cv2.line(img, (0, r), (self.size - 1, r), _GRID, 1)
        g = self.to_px(goal)
        cv2.circle(img, _pt(g), max(2, int(round(self.success_radius * self.scale))), _GOAL, 2, cv2.LINE_AA)
        cv2.drawMarker(img, _pt(g), _GOAL, cv2.MARKER_CROSS, 10, 1, cv2.LINE_AA)
        tr = np.asarray(trail, dtype=float).reshape(-1, 2)
        if len(tr) > 1:
            cv2.polylines(img, [np.round(self.to_px(tr)).astype(np.int32)], False, _TRAIL, 1, cv2.LINE_AA)
        x, y, psi = (float(v) for v in pose)
        L, B = HULL_FOOTPRINT
        hull = _body_box(x, y, psi, -L / 2, L / 2, B / 2)
        cv2.fillPoly(img, [np.round(self.to_px(hull)).astype(np.int32)], _HULL, cv2.LINE_AA)
        net = _body_box(x, y, psi, NET_OPENING["x_min"], NET_OPENING["x_max"], NET_OPENING["half_width"])
        cv2.fillPoly(img, [np.round(self.to_px(net)).astype(np.int32)], _NET, cv2.LINE_AA)
        bow = self.to_px([x + 0.9 * L * math.cos(psi), y + 0.9 * L * math.sin(psi)])
        cv2.arrowedLine(img, _pt(self.to_px([x, y])), _pt(bow), _NET, 1, cv2.LINE_AA, tipLength=0.3)
        d = math.hypot(goal[0] - x, goal[1] - y)
        text = (f"t {t:5.1f} s  " if t is not None else "") + f"d {d:4.2f} m"
        if command is not None:
            text += f"  L {float(command[0]):+.2f} R {float(command[1]):+.2f}"
        cv2.putText(img, text, (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, _TEXT, 1, cv2.LINE_AA)
        return img


def _pt(p) -> tuple[int, int]:
    return int(round(float(p[0]))), int(round(float(p[1])))


def _body_box(x: float, y: float, psi: float, x0: float, x1: float, half: float) -> np.ndarray:
    """The world corners of the body-frame box [x0, x1] x [-half, half] of a boat at (x, y, psi)."""
    c, s = math.cos(psi), math.sin(psi)
    corners = np.array([[x0, -half], [x1, -half], [x1, half], [x0, half]])
    return np.column_stack([x + c * corners[:, 0] - s * corners[:, 1], y + s * corners[:, 0] + c * corners[:, 1]])


def write_mp4(frames, path: str | Path, fps: float = 10.0) -> Path:
    """Writes RGB frames (``uint8 [H, W, 3]``, all one size) as an MP4 (OpenCV's ``mp4v``); the
    file is written beside and moved into place when complete."""
    import cv2

    frames = list(frames)
    if not frames:
        raise ValueError("write_mp4: no frames")
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"write_mp4: fps must be > 0, got {fps}")
    h, w = frames[0].shape[:2]
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.partial{path.suffix}")
    out = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), float(fps), (w, h))
    if not out.isOpened():
        raise RuntimeError("write_mp4: OpenCV cannot open an mp4v writer here")
    try:
        for f in frames:
            if f.shape != (h, w, 3) or f.dtype != np.uint8:
                raise ValueError(f"write_mp4: every frame must be uint8 [{h}, {w}, 3], got {f.dtype} {f.shape}")
            out.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
    finally:
        out.release()
    tmp.replace(path)
    return path
