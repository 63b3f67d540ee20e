"""A synthetic checkerboard view through a known camera (calibration tests and trials)."""

from __future__ import annotations

import cv2
import numpy as np

from asvrl.perception.camera import CameraModel

__all__ = ["render_checkerboard"]


def render_checkerboard(camera: CameraModel, rvec, tvec, pattern: tuple[int, int], square: float,
                        supersample: int = 2) -> np.ndarray:  # fmt: skip
    """A grey image of a checkerboard at board -> camera pose (rvec, tvec), seen through ``camera``
    (distortion included): each pixel's ray, undistorted exactly, meets the board plane.

    The board has ``pattern + 1`` squares per side; outside it is mid-grey.
    """
    import torch

    w, h, s = camera.width, camera.height, supersample
    u, v = np.meshgrid((np.arange(w * s) + 0.5) / s - 0.5, (np.arange(h * s) + 0.5) / s - 0.5)
    xd = torch.from_numpy(np.stack(((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy), -1))
    xu = camera.undistort(xd).numpy()
    rays = np.concatenate((xu, np.ones_like(xu[..., :1])), -1)
    r = cv2.Rodrigues(np.asarray(rvec, dtype=np.float64))[0]
    t = np.asarray(tvec, dtype=np.float64).reshape(3)
    n = r[:, 2]  # board normal in camera frame
    lam = (n @ t) / (rays @ n)
    p_cam = rays * lam[..., None]
    p_board = (p_cam - t) @ r  # R^T (p - t)
    cols, rows = pattern
    i = np.floor(p_board[..., 0] / square + 1)
    j = np.floor(p_board[..., 1] / square + 1)
    inside = (lam > 0) & (i >= 0) & (i <= cols) & (j >= 0) & (j <= rows)
    img = np.where(inside, np.where((i + j) % 2 == 0, 230.0, 25.0), 128.0)
    img = img.reshape(h, s, w, s).mean((1, 3))
    return np.clip(img, 0, 255).astype(np.uint8)
