"""Camera calibration: intrinsics from checkerboard views, extrinsics from fiducial points.

Results are :class:`~asvrl.perception.CameraModel` s and go to and from the YAML files it loads
(ROS ``camera_info`` for the intrinsics, ``rvec``/``tvec`` for the extrinsics). Also renders
synthetic checkerboard views through a known camera, for testing and for trying settings.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from asvrl.perception.camera import CameraModel

__all__ = ["IntrinsicsResult", "board_points", "find_corners", "calibrate_intrinsics", "calibrate_extrinsics"]  # fmt: skip


@dataclass
class IntrinsicsResult:
    camera: CameraModel
    rms_px: float
    views_used: int


def board_points(pattern: tuple[int, int], square: float) -> np.ndarray:
    """Inner-corner coordinates ``[cols * rows, 3]`` of a board in its own plane (z = 0) [m]."""
    cols, rows = pattern
    g = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * square
    return np.column_stack((g, np.zeros(len(g)))).astype(np.float32)


def find_corners(image: np.ndarray, pattern: tuple[int, int]) -> np.ndarray | None:
    """Sub-pixel inner corners ``[N, 1, 2]`` of a checkerboard, or ``None`` when not found."""
    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    ok, corners = cv2.findChessboardCorners(grey, pattern, flags=cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE)
    if not ok:
        return None
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 100, 1e-4)
    return cv2.cornerSubPix(grey, corners, (7, 7), (-1, -1), crit)


def calibrate_intrinsics(images: Sequence[np.ndarray], pattern: tuple[int, int], square: float,
                         extrinsics_from: CameraModel | None = None) -> IntrinsicsResult:  # fmt: skip
    """``cv2.calibrateCamera`` on the views where the board is found (plumb bob, k3 fixed at 0 as
    the authors' file). Raises ``ValueError`` with fewer than 3 usable views."""
    obj, img = [], []
    size = None
    for im in images:
        c = find_corners(im, pattern)
        size = im.shape[1], im.shape[0]
        if c is not None:
            obj.append(board_points(pattern, square))
            img.append(c)
    if len(obj) < 3:
        raise ValueError(f"the checkerboard {pattern} was found in {len(obj)} views; at least 3 are needed")
    rms, k, d, _, _ = cv2.calibrateCamera(obj, img, size, None, None, flags=cv2.CALIB_FIX_K3)
    ref = extrinsics_from or CameraModel()
    cam = CameraModel(k[0, 0], k[1, 1], k[0, 2], k[1, 2], tuple(d.reshape(-1)[:5]), ref.rvec, ref.tvec, size[0], size[1])
    return IntrinsicsResult(cam, float(rms), len(obj))


def calibrate_extrinsics(camera: CameraModel, robot_points: np.ndarray, pixels: np.ndarray) -> CameraModel:
    """Robot -> camera pose from fiducials at known robot-frame positions (``cv2.solvePnP``,
    iterative, refined with Levenberg-Marquardt); returns the camera with those extrinsics."""
    pts = np.asarray(robot_points, dtype=np.float64).reshape(-1, 3)
    px = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    if len(pts) < 4 or len(pts) != len(px):
        raise ValueError(f"need >= 4 matched points, got {len(pts)} points and {len(px)} pixels")
    dist = np.asarray(camera.dist)
    ok, rvec, tvec = cv2.solvePnP(pts, px, camera.K, dist, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        raise RuntimeError("solvePnP failed")
    rvec, tvec = cv2.solvePnPRefineLM(pts, px, camera.K, dist, rvec, tvec)
    return camera.with_extrinsics(tuple(rvec.reshape(3)), tuple(tvec.reshape(3)))
