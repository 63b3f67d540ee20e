"""Simulated detections of world-frame targets: the code shared by ``PerceptionNoise`` (stage 1)
and the stage-2 simulated perception, so both model the camera in exactly one place.

A target is projected into the image with the true camera pose, perturbed in the image plane,
then projected back onto the water with the (possibly biased) nominal calibration and placed in
the world with the boat's pose of that frame.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from asvrl.geometry import body_to_world, level_to_hull, world_to_body
from asvrl.perception.camera import CameraModel, pitched

__all__ = ["pixel_noise", "miss_probability", "perceive_targets", "NOISE_MODES", "water_covariance"]

NOISE_MODES = ("authors", "uniform")


def pixel_noise(shape: tuple[int, ...], radius: float, mode: str, generator: torch.Generator, device) -> torch.Tensor:
    """Image-plane offsets ``[*shape, 2]`` [px] of at most ``radius``.

    ``"authors"``: radius U(0, R), angle U(0, 2 pi), each offset truncated to whole pixels (toward
    zero, as their ``int()``); the radius is uniform, so the points crowd the centre.
    ``"uniform"``: uniform over the disc (radius R sqrt(U)), sub-pixel.
    """
    if mode not in NOISE_MODES:
        raise ValueError(f"noise mode must be one of {NOISE_MODES}, got {mode!r}")
    if radius < 0:
        raise ValueError(f"radius must be >= 0, got {radius}")
    u = torch.rand((*shape, 2), generator=generator, device=device, dtype=torch.float64)
    r = radius * (u[..., 0] if mode == "authors" else u[..., 0].sqrt())
    th = 2 * math.pi * u[..., 1]
    off = torch.stack((r * torch.cos(th), r * torch.sin(th)), -1)
    return off.trunc() if mode == "authors" else off


def miss_probability(distance: torch.Tensor) -> torch.Tensor:
    """The authors' miss model p_drop(d) = sigmoid(0.4 d - 3)^0.99."""
    return torch.sigmoid(0.4 * distance - 3.0) ** 0.99


def perceive_targets(
    camera: CameraModel,
    pose: torch.Tensor,
    targets: torch.Tensor,
    *,
    radius_px: float = 0.0,
    noise: str = "authors",
    generator: torch.Generator | None = None,
    backprojection_camera: CameraModel | None = None,
    miss_model: bool = False,
    estimate_pose: torch.Tensor | None = None,
    hull: torch.Tensor | None = None,
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """One camera frame of planar targets seen from planar poses.

    Args:
        camera: the true camera (projection).
        pose: ``[..., 3]`` true world (x, y, psi) of the boat at the image time.
        targets: ``[..., 2]`` world target positions (same leading shape as ``pose``).
        radius_px, noise: image-plane noise (see :func:`pixel_noise`).
        generator: random source (required for noise or misses).
        backprojection_camera: the nominal calibration used to go back to the water (default
            ``camera``; a pitched copy models a calibration or attitude error).
        miss_model: drop detections with :func:`miss_probability` of the true distance.
        estimate_pose: the pose used to place the detection in the world (default ``pose``).
        hull: ``[..., 3]`` true heave z [m], roll phi and pitch theta [rad] of the hull at the image
            time (the stage-2 twin's attitude; ZYX Euler, z up). The camera is fixed to the hull, so
            the true projection sees the target through the tilted rig, while the back-projection
            still assumes the calibration's level pose.

    Returns:
        ``(estimate [..., 2] world, valid [...], pixel [..., 2])``; ``valid`` is False where the
        target is behind the camera, outside the image, above the horizon after noise, or missed.
    """
    pose64, tg = pose.to(torch.float64), targets.to(torch.float64)
    dx, dy = tg[..., 0] - pose64[..., 0], tg[..., 1] - pose64[..., 1]
    # target in the yaw-aligned level frame at the boat
    xl, yl = world_to_body(dx, dy, pose64[..., 2])
    level = torch.stack((xl, yl, torch.zeros_like(dx)), -1)
    if hull is not None:
        h = hull.to(torch.float64)
        # hull axes = (Ry(theta) Rx(phi))^T (level - heave e_z)
        level = torch.stack(level_to_hull(xl, yl, -h[..., 0], h[..., 1], h[..., 2]), -1)
    px, visible = camera.project(level)
    if radius_px > 0:
        if generator is None:
            raise ValueError("perceive_targets: a generator is needed for pixel noise")
        px = px + pixel_noise(px.shape[:-1], radius_px, noise, generator, px.device)
        px = torch.stack((px[..., 0].clamp(0, camera.width - 1), px[..., 1].clamp(0, camera.height - 1)), -1)
    bp = backprojection_camera if backprojection_camera is not None else camera
    xy, on_water = bp.backproject(px)
    valid = visible & on_water
    if miss_model:
        if generator is None:
            raise ValueError("perceive_targets: a generator is needed for the miss model")
        p = miss_probability(torch.hypot(dx, dy))
        valid = valid & (torch.rand(p.shape, generator=generator, device=p.device, dtype=p.dtype) >= p)
    ep = pose64 if estimate_pose is None else estimate_pose.to(torch.float64)
    wx, wy = body_to_world(xy[..., 0], xy[..., 1], ep[..., 2])
    world = torch.stack((ep[..., 0] + wx, ep[..., 1] + wy), -1)
    return world.to(targets.dtype), valid, px


def water_covariance(camera: CameraModel, pixels, sigma_px: float = 3.0, sigma_pitch_deg: float = 0.0,
                     floor: float = 0.0, step_px: float = 0.5) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Covariance [n, 2, 2] of the body-frame water points back-projected from ``pixels`` [n, 2].

    First-order propagation through the back-projection: an isotropic pixel error ``sigma_px``
    (J_px J_px^T sigma_px^2, J_px by central differences of ``step_px``) plus an unmodelled hull
    pitch ``sigma_pitch_deg`` (J_theta J_theta^T sigma_theta^2, a pure pitch of the rig), plus
    ``floor^2 I``. Along the optical axis the error grows roughly with the squared distance (the
    reference notes: +-10 px is 0.10 m at 2 m, 0.88 m at 6 m). Returns ``(cov, valid)``; rows whose
    pixel or a neighbour does not meet the water are NaN and not valid.
    """
    px = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
    if not (math.isfinite(sigma_px) and sigma_px >= 0 and math.isfinite(sigma_pitch_deg) and sigma_pitch_deg >= 0):
        raise ValueError(f"sigma_px and sigma_pitch_deg must be finite and >= 0, got {sigma_px}, {sigma_pitch_deg}")
    n = len(px)
    offs = np.array([[step_px, 0.0], [-step_px, 0.0], [0.0, step_px], [0.0, -step_px]])
    pts = (px[:, None, :] + offs[None]).reshape(-1, 2)
    xy, ok = camera.backproject_np(pts)
    xy, ok = xy.reshape(n, 4, 2), ok.reshape(n, 4).all(1)
    j = np.stack(((xy[:, 0] - xy[:, 1]) / (2 * step_px), (xy[:, 2] - xy[:, 3]) / (2 * step_px)), -1)  # [n, 2, 2]
    cov = sigma_px**2 * j @ np.swapaxes(j, 1, 2)
    if sigma_pitch_deg > 0:
        h = math.radians(0.1)
        key = ("water_covariance_pitched", h)
        if key not in camera._cache:
            camera._cache[key] = (pitched(camera, h), pitched(camera, -h))
        cam_up, cam_dn = camera._cache[key]
        up, ok_u = cam_up.backproject_np(px)
        dn, ok_d = cam_dn.backproject_np(px)
        jt = (up - dn) / (2 * h)
        cov = cov + math.radians(sigma_pitch_deg) ** 2 * jt[:, :, None] * jt[:, None, :]
        ok = ok & ok_u & ok_d
    cov = cov + floor**2 * np.eye(2)
    cov[~ok] = np.nan
    return cov, ok
