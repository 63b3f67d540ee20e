"""Pinhole camera with plumb-bob distortion looking at the water plane.

Conventions are OpenCV's: ``K`` the intrinsic matrix, ``dist = (k1, k2, p1, p2, k3)``, and
``R = Rodrigues(rvec)``, ``t = tvec`` mapping robot-frame points to the camera frame,
``X_c = R X_r + t``. The robot frame is x forward, y left, z up; the water is the plane z = 0, so
a water point (X, Y) maps to the image through the homography H = K [r1 r2 t] (then distortion).

Projection and back-projection are batched torch functions (any leading shape, float64 inside);
the ``*_np`` variants take and return NumPy arrays. Back-projection undistorts with Newton's method
on the distortion model, converged to far below 1e-9 px over the whole image (``cv2.undistortPoints``
with its default 5 fixed-point iterations leaves up to 0.06 px).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import torch
import yaml

from asvrl.geometry import attitude_rotation, rot_y

__all__ = ["CameraModel", "AUTHORS_CALIBRATION", "pitched", "rot_y", "with_attitude"]

#: The authors' calibration at the 1224 x 1024 extracted resolution (shared/reference/perception.md).
AUTHORS_CALIBRATION = dict(
    fx=870.83, fy=870.34, cx=614.66, cy=515.95,
    dist=(-0.24627, 0.077879, 0.00022, 0.0006, 0.0),
    rvec=(1.56198, -1.56963, 0.92502), tvec=(0.005175, 0.534747, 0.105753),
    width=1224, height=1024,
)  # fmt: skip


@dataclass
class CameraModel:
    """Intrinsics, distortion and robot-to-camera extrinsics of the perception camera.

    Attributes:
        fx, fy, cx, cy: intrinsics [px].
        dist: plumb-bob coefficients (k1, k2, p1, p2, k3).
        rvec, tvec: robot -> camera rotation vector [rad] and translation [m].
        width, height: image size [px].
        newton_iterations: Newton steps of the undistortion (6 reach < 1e-12 px here).

    Examples:
        >>> cam = CameraModel()
        >>> px, visible = cam.project(torch.tensor([[6.0, 0.0, 0.0]]))
        >>> xy, valid = cam.backproject(px)   # back to (6, 0) on the water
    """

    fx: float = AUTHORS_CALIBRATION["fx"]
    fy: float = AUTHORS_CALIBRATION["fy"]
    cx: float = AUTHORS_CALIBRATION["cx"]
    cy: float = AUTHORS_CALIBRATION["cy"]
    dist: tuple[float, ...] = AUTHORS_CALIBRATION["dist"]
    rvec: tuple[float, float, float] = AUTHORS_CALIBRATION["rvec"]
    tvec: tuple[float, float, float] = AUTHORS_CALIBRATION["tvec"]
    width: int = AUTHORS_CALIBRATION["width"]
    height: int = AUTHORS_CALIBRATION["height"]
    newton_iterations: int = 6
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.dist = tuple(float(x) for x in self.dist) + (0.0,) * max(0, 5 - len(self.dist))
        if len(self.dist) != 5:
            raise ValueError(f"dist must have at most 5 plumb-bob coefficients, got {len(self.dist)}")
        if len(self.rvec) != 3 or len(self.tvec) != 3:
            raise ValueError("rvec and tvec must have 3 entries")
        for name in ("fx", "fy", "cx", "cy", "dist", "rvec", "tvec"):
            vals = getattr(self, name)
            if not np.all(np.isfinite(np.asarray(vals, dtype=np.float64))):
                raise ValueError(f"camera {name} must be finite, got {vals}")
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not float(v).is_integer():
                raise ValueError(f"camera {name} must be a whole number of pixels, got {v!r}")
            setattr(self, name, int(v))
        if self.fx <= 0 or self.fy <= 0 or self.width <= 0 or self.height <= 0:
            raise ValueError("focal lengths and image size must be positive")
        self.rvec = tuple(float(x) for x in self.rvec)
        self.tvec = tuple(float(x) for x in self.tvec)

    # ----------------------------------------------------------------- matrices
    @property
    def K(self) -> np.ndarray:  # noqa: N802 (the textbook symbol)
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def R(self) -> np.ndarray:  # noqa: N802
        """Robot -> camera rotation matrix."""
        return cv2.Rodrigues(np.asarray(self.rvec, dtype=np.float64))[0]

    @property
    def t(self) -> np.ndarray:
        return np.asarray(self.tvec, dtype=np.float64)

    @property
    def center(self) -> np.ndarray:
        """Camera centre C = -R^T t in the robot frame [m]."""
        return -self.R.T @ self.t

    @property
    def homography(self) -> np.ndarray:
        """Water-plane homography H = K [r1 r2 t]: pixel_undistorted ~ H (X, Y, 1)."""
        r = self.R
        return self.K @ np.column_stack((r[:, 0], r[:, 1], self.t))

    def with_extrinsics(self, rvec, tvec=None) -> CameraModel:
        """A copy with other extrinsics (for example a biased or attitude-corrected pose)."""
        return CameraModel(
            self.fx, self.fy, self.cx, self.cy, self.dist, tuple(rvec),
            self.tvec if tvec is None else tuple(tvec), self.width, self.height, self.newton_iterations,
        )  # fmt: skip

    def _tensors(self, device) -> dict[str, torch.Tensor]:
        key = str(device)
        if key not in self._cache:
            f64 = dict(dtype=torch.float64, device=device)
            self._cache[key] = {
                "R": torch.tensor(self.R, **f64),
                "t": torch.tensor(self.t, **f64),
                "C": torch.tensor(self.center, **f64),
            }
        return self._cache[key]

    # ----------------------------------------------------------------- distortion
    def distort(self, xn: torch.Tensor) -> torch.Tensor:
        """Normalised undistorted (x, y) -> normalised distorted, ``[..., 2]`` (plumb bob)."""
        k1, k2, p1, p2, k3 = self.dist
        x, y = xn[..., 0], xn[..., 1]
        r2 = x * x + y * y
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return torch.stack((xd, yd), -1)

    def undistort(self, xd: torch.Tensor) -> torch.Tensor:
        """Inverse of :meth:`distort` by Newton's method (fixed iteration count, no host sync)."""
        k1, k2, p1, p2, k3 = self.dist
        x, y = xd[..., 0].clone(), xd[..., 1].clone()
        tx, ty = xd[..., 0], xd[..., 1]
        for _ in range(self.newton_iterations):
            r2 = x * x + y * y
            radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
            drad = k1 + r2 * (2 * k2 + 3 * k3 * r2)  # d radial / d r2
            fx = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x) - tx
            fy = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y - ty
            jxx = radial + 2 * x * x * drad + 2 * p1 * y + 6 * p2 * x
            jxy = 2 * x * y * drad + 2 * p1 * x + 2 * p2 * y
            jyx = 2 * x * y * drad + 2 * p1 * x + 2 * p2 * y
            jyy = radial + 2 * y * y * drad + 6 * p1 * y + 2 * p2 * x
            det = jxx * jyy - jxy * jyx
            x = x - (jyy * fx - jxy * fy) / det
            y = y - (-jyx * fx + jxx * fy) / det
        return torch.stack((x, y), -1)

    # ----------------------------------------------------------------- projection
    def project(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Robot-frame points ``[..., 3]`` (or water points ``[..., 2]``) -> pixels ``[..., 2]``.

        Returns ``(pixels, visible)``: ``visible`` is False for points behind the camera or outside
        the image ``[0, width) x [0, height)``; their pixels are still computed where finite.
        """
        pts = points.to(torch.float64)
        if pts.shape[-1] == 2:
            pts = torch.cat((pts, torch.zeros_like(pts[..., :1])), -1)
        if pts.shape[-1] != 3:
            raise ValueError(f"points must be [..., 2] or [..., 3], got {tuple(points.shape)}")
        m = self._tensors(pts.device)
        pc = pts @ m["R"].T + m["t"]
        z = pc[..., 2]
        in_front = z > 1e-9
        zs = torch.where(in_front, z, torch.ones_like(z))
        xd = self.distort(pc[..., :2] / zs.unsqueeze(-1))
        u = self.fx * xd[..., 0] + self.cx
        v = self.fy * xd[..., 1] + self.cy
        px = torch.stack((u, v), -1)
        inside = (u >= 0) & (u < self.width) & (v >= 0) & (v < self.height)
        return px, in_front & inside

    def backproject(self, pixels: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Pixels ``[..., 2]`` -> robot-frame water-plane points ``[..., 2]`` (z = 0).

        Returns ``(xy, valid)``; ``valid`` is False, and ``xy`` NaN, where the pixel lies outside
        the image ``[0, width) x [0, height)`` or its ray does not meet the water in front of the
        camera (above the horizon).
        """
        px = pixels.to(torch.float64)
        m = self._tensors(px.device)
        xd = torch.stack(((px[..., 0] - self.cx) / self.fx, (px[..., 1] - self.cy) / self.fy), -1)
        xu = self.undistort(xd)
        ray_c = torch.cat((xu, torch.ones_like(xu[..., :1])), -1)
        ray_r = ray_c @ m["R"]  # R^T ray_c, row-vector form
        dz = ray_r[..., 2]
        valid = (dz < -1e-12) & self._inside(px[..., 0], px[..., 1])
        lam = -m["C"][2] / torch.where(valid, dz, -torch.ones_like(dz))
        xy = m["C"][:2] + lam.unsqueeze(-1) * ray_r[..., :2]
        return torch.where(valid.unsqueeze(-1), xy, torch.full_like(xy, float("nan"))), valid

    def _inside(self, u, v):
        return (u >= 0) & (u < self.width) & (v >= 0) & (v < self.height)

    # NumPy views
    def project_np(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`project` in NumPy (the same operations; no torch dispatch for a few points)."""
        pts = np.asarray(points, dtype=np.float64)
        if pts.shape[-1] == 2:
            pts = np.concatenate((pts, np.zeros_like(pts[..., :1])), -1)
        if pts.shape[-1] != 3:
            raise ValueError(f"points must be [..., 2] or [..., 3], got {pts.shape}")
        pc = pts @ np.asarray(self.R, dtype=np.float64).T + np.asarray(self.t, dtype=np.float64)
        z = pc[..., 2]
        in_front = z > 1e-9
        zs = np.where(in_front, z, 1.0)
        k1, k2, p1, p2, k3 = self.dist
        x, y = pc[..., 0] / zs, pc[..., 1] / zs
        r2 = x * x + y * y
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        u = self.fx * (x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)) + self.cx
        v = self.fy * (y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y) + self.cy
        inside = (u >= 0) & (u < self.width) & (v >= 0) & (v < self.height)
        return np.stack((u, v), -1), in_front & inside

    def backproject_np(self, pixels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """NumPy back-projection (the fast path for a few detections on the CPU): OpenCV's
        ``undistortPoints`` iterated to convergence (40 iterations, eps 1e-12: < 1e-10 px here, its
        default 5 iterations leave up to 0.06 px), then the same ray-plane intersection."""
        px = np.asarray(pixels, dtype=np.float64)
        shape = px.shape[:-1]
        crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-12)
        xu = cv2.undistortPoints(px.reshape(-1, 1, 2), self.K, np.asarray(self.dist), criteria=crit).reshape(-1, 2)
        ray = np.column_stack((xu, np.ones(len(xu)))) @ self.R  # R^T ray, row form
        c = self.center
        flat = px.reshape(-1, 2)
        valid = (ray[:, 2] < -1e-12) & self._inside(flat[:, 0], flat[:, 1])
        lam = -c[2] / np.where(valid, ray[:, 2], -1.0)
        xy = np.where(valid[:, None], c[:2] + lam[:, None] * ray[:, :2], np.nan)
        return xy.reshape(*shape, 2), valid.reshape(shape)

    # ----------------------------------------------------------------- YAML
    @classmethod
    def from_yaml(cls, camera_info: str | Path, extrinsics: str | Path | None = None) -> CameraModel:
        """Loads ROS ``camera_info`` YAML intrinsics (plus an extrinsics YAML with rvec/tvec).

        The intrinsics file holds ``image_width``, ``image_height``, ``camera_matrix: {data: [9]}``
        and ``distortion_coefficients: {data: [...]}`` (plumb bob); the extrinsics file holds
        ``rvec: [3]`` and ``tvec: [3]``. Without it the authors' extrinsics are used.
        """
        info = yaml.safe_load(Path(camera_info).read_text())
        try:
            k = np.asarray(info["camera_matrix"]["data"], dtype=np.float64).reshape(3, 3)
            d = [float(x) for x in info["distortion_coefficients"]["data"]]
            w, h = info["image_width"], info["image_height"]
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"{camera_info}: not a ROS camera_info YAML ({e})") from e
        if not (np.all(np.isfinite(k)) and np.all(np.isfinite(d))):
            raise ValueError(f"{camera_info}: camera_matrix and distortion_coefficients must be finite")
        if not (k[2, 2] == 1.0 and k[2, 0] == 0.0 and k[2, 1] == 0.0 and k[1, 0] == 0.0 and k[0, 1] == 0.0):
            raise ValueError(f"{camera_info}: camera_matrix must be normalised [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], "
                             f"got {k.tolist()}")  # fmt: skip
        for name, v in (("image_width", w), ("image_height", h)):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not float(v).is_integer() or v <= 0:
                raise ValueError(f"{camera_info}: {name} must be a positive whole number of pixels, got {v!r}")
        model = info.get("distortion_model", "plumb_bob")
        if model not in ("plumb_bob", "rational_polynomial") or len(d) > 5:
            raise ValueError(f"{camera_info}: only plumb_bob with <= 5 coefficients is supported, got {model}")
        rvec, tvec = AUTHORS_CALIBRATION["rvec"], AUTHORS_CALIBRATION["tvec"]
        if extrinsics is not None:
            ext = yaml.safe_load(Path(extrinsics).read_text())
            try:
                rvec = tuple(float(x) for x in np.asarray(ext["rvec"]).reshape(3))
                tvec = tuple(float(x) for x in np.asarray(ext["tvec"]).reshape(3))
            except (KeyError, TypeError, ValueError) as e:
                raise ValueError(f"{extrinsics}: expected rvec: [3] and tvec: [3] ({e})") from e
        try:
            return cls(k[0, 0], k[1, 1], k[0, 2], k[1, 2], tuple(d), rvec, tvec, int(w), int(h))
        except ValueError as e:
            raise ValueError(f"{camera_info}: {e}") from e

    def to_yaml(self, camera_info: str | Path, extrinsics: str | Path | None = None) -> None:
        """Writes the ROS ``camera_info`` YAML (and the extrinsics YAML when a path is given)."""
        info = {
            "image_width": self.width,
            "image_height": self.height,
            "camera_name": "asvrl_camera",
            "camera_matrix": {"rows": 3, "cols": 3, "data": self.K.reshape(-1).tolist()},
            "distortion_model": "plumb_bob",
            "distortion_coefficients": {"rows": 1, "cols": 5, "data": list(self.dist)},
        }
        Path(camera_info).write_text(yaml.safe_dump(info, sort_keys=False))
        if extrinsics is not None:
            Path(extrinsics).write_text(
                yaml.safe_dump({"rvec": list(self.rvec), "tvec": list(self.tvec)}, sort_keys=False)
            )


def pitched(camera: CameraModel, angle: float, mode: str = "pure") -> CameraModel:
    """The camera as seen by a back-projection that is off in pitch by ``angle`` [rad].

    ``mode="pure"``: the whole rig rotated about the robot's y axis through the body origin,
    R' = R R_y(angle)^T (what a real bow-down pitch of the hull does). ``mode="authors"``: the
    authors' injection, ``rvec[1] += angle`` (a perturbation of the rotation vector, not a pure
    pitch; kept for reproducing their study).
    """
    if mode == "authors":
        rv = np.asarray(camera.rvec, dtype=np.float64) + np.array([0.0, angle, 0.0])
        return camera.with_extrinsics(tuple(rv))
    if mode == "pure":
        rv = cv2.Rodrigues(camera.R @ rot_y(angle).T)[0].reshape(3)
        return camera.with_extrinsics(tuple(rv))
    raise ValueError(f"pitch mode must be 'pure' or 'authors', got {mode!r}")


def with_attitude(camera: CameraModel, roll: float, pitch: float, heave: float = 0.0) -> CameraModel:
    """The camera as mounted on a hull at roll ``phi``, pitch ``theta`` and heave ``z`` (ZYX, z up),
    expressed in the yaw-aligned level frame whose z = 0 is the water (pitch compensation).

    The calibration maps hull-frame points to the camera; a hull tilted by R_a = Ry(theta) Rx(phi)
    and raised by z sees a level-frame point X as R R_a^T (X - z e_z) + t, so the extrinsics
    relative to the water become R' = R R_a^T and t' = t - R' (0, 0, z). Back-projecting with them
    removes the attitude error of the fixed calibration.
    """
    r_att = attitude_rotation(roll, pitch)
    r_new = camera.R @ r_att.T
    t_new = camera.t - r_new @ np.array([0.0, 0.0, heave])
    return camera.with_extrinsics(tuple(cv2.Rodrigues(r_new)[0].reshape(3)), tuple(t_new))
