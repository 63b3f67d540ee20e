"""Synthetic polarized frames of floating bottles seen from the boat's camera.

:class:`WaterRenderer` draws what the Triton's polarization mosaic records from a given hull pose:
sky above the horizon (weakly polarized), water below it reflecting the sky (strongly polarized
glare, brighter toward the horizon, with a ripple texture), and unpolarized bright bottles sized by
their range and orientation, all through the calibrated camera tilted with the hull's live roll,
pitch and heave. The scene is grey, so every Bayer site of a polarizer angle records that angle's
intensity by Malus' law, I_a = S0 / 2 (1 + DoLP cos 2(a - AoLP)); sensor noise is added and the
mosaic quantised to uint8. It is the input of :func:`asvrl.perception.glare_suppressed` and the
detector: the stand-in for the camera in closed-loop simulation (the paper's E3).
"""

from __future__ import annotations

import math

import numpy as np

from asvrl.geometry import level_to_hull, world_to_body
from asvrl.perception.camera import CameraModel
from asvrl.perception.polarimetric import ANGLES

__all__ = ["WaterRenderer"]


class WaterRenderer:
    """Renders raw polarization mosaics [2H, 2W] uint8 of targets on the water.

    Args:
        camera: the calibrated camera at the extracted resolution (H x W).
        bottle_length, bottle_diameter: target size [m] (a 0.5 l PET bottle: 0.22 x 0.07 m);
            ``freeboard``: how far it sticks out of the water [m].
        sky_s0, sky_dolp: sky brightness [grey levels] and degree of polarization (a clear sky
            about 90 deg from the sun is strongly polarized, up to ~0.7).
        water_s0_far, water_s0_near: reflected-sky brightness at the horizon and at the image
            bottom; water_dolp: the glare's degree of polarization (near Brewster's angle, high).
        bottle_s0, bottle_dolp: the bottles' brightness and (low) polarization.
        ripple: relative amplitude of the water texture; noise_std: sensor noise [grey levels].
        seed: texture, noise and bottle orientations.
    """

    def __init__(self, camera: CameraModel | None = None, bottle_length: float = 0.22, bottle_diameter: float = 0.07,
                 freeboard: float = 0.04, sky_s0: float = 170.0, sky_dolp: float = 0.7, water_s0_far: float = 170.0,
                 water_s0_near: float = 110.0, water_dolp: float = 0.85, bottle_s0: float = 225.0,
                 bottle_dolp: float = 0.05, ripple: float = 0.06, noise_std: float = 2.0, seed: int = 0):  # fmt: skip
        self.camera = camera if camera is not None else CameraModel()
        vals = dict(bottle_length=bottle_length, bottle_diameter=bottle_diameter, freeboard=freeboard, sky_s0=sky_s0,
                    water_s0_far=water_s0_far, water_s0_near=water_s0_near, bottle_s0=bottle_s0, noise_std=noise_std)  # fmt: skip
        for key, val in vals.items():
            if not (math.isfinite(val) and val >= 0):
                raise ValueError(f"WaterRenderer: {key} must be finite and >= 0, got {val}")
        for key, val in (("sky_dolp", sky_dolp), ("water_dolp", water_dolp), ("bottle_dolp", bottle_dolp), ("ripple", ripple)):
            if not 0 <= val <= 1:
                raise ValueError(f"WaterRenderer: {key} must be in [0, 1], got {val}")
        self.__dict__.update(vals)
        self.sky_dolp, self.water_dolp, self.bottle_dolp, self.ripple = sky_dolp, water_dolp, bottle_dolp, ripple
        self.rng = np.random.default_rng(seed)
        h, w = self.camera.height, self.camera.width
        self._v = np.arange(h, dtype=np.float32)[:, None]
        self._u = np.arange(w, dtype=np.float32)[None, :]
        # a smooth ripple texture (bilinear upsampling of coarse noise), tiled and shifted per frame
        coarse = self.rng.normal(0.0, 1.0, (h // 16 + 2, w // 16 + 2)).astype(np.float32)
        import cv2

        self._ripple = cv2.resize(coarse, (2 * w, 2 * h), interpolation=cv2.INTER_CUBIC)
        self._noise = self.rng.normal(0.0, 1.0, (2 * h + 64, 2 * w + 64)).astype(np.float32)
        self._aolp = 0.0  # reflected skylight: polarized along the horizon (image u)

    def horizon(self, hull=(0.0, 0.0, 0.0)) -> tuple[float, float]:
        """The horizon's image row at u = 0 and its slope dv/du for hull (heave, roll, pitch)."""
        far = 1.0e4
        pts = np.array([[far, far * 0.7, 0.0], [far, -far * 0.7, 0.0]])
        hz, roll, pitch = hull
        x, y, z = level_to_hull(pts[:, 0], pts[:, 1], pts[:, 2] - hz, roll, pitch)
        c = self.camera
        pc = np.stack([x, y, z], 1) @ c.R.T + c.t
        u = c.fx * pc[:, 0] / pc[:, 2] + c.cx
        v = c.fy * pc[:, 1] / pc[:, 2] + c.cy
        slope = (v[1] - v[0]) / (u[1] - u[0])
        return float(v[0] - slope * u[0]), float(slope)

    def project(self, pose, targets, hull=(0.0, 0.0, 0.0), z: float = 0.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixels [n, 2], visibility [n] and ranges [n] of world ``targets`` from ``pose`` (x, y,
        psi) with the hull at (heave, roll, pitch); ``z`` lifts the points above the water."""
        tg = np.asarray(targets, dtype=float).reshape(-1, 2)
        xl, yl = world_to_body(tg[:, 0] - pose[0], tg[:, 1] - pose[1], float(pose[2]))
        hz, roll, pitch = hull
        x, y, zz = level_to_hull(np.asarray(xl), np.asarray(yl), np.full(len(tg), z - hz), roll, pitch)
        px, vis = self.camera.project_np(np.stack([x, y, zz], 1))
        return px, vis, np.hypot(xl, yl)

    def render(self, pose, targets, hull=(0.0, 0.0, 0.0), headings=None) -> tuple[np.ndarray, dict]:
        """One raw frame from the boat at world ``pose`` (x, y, psi), hull (heave, roll, pitch).

        ``headings``: each bottle's axis in the world [rad] (default: random per call).
        Returns ``(raw [2H, 2W] uint8, info)`` with ``info["pixels"]`` [n, 2] (bottle centres),
        ``info["visible"]`` [n] (inside the image, in front, below the horizon) and ``info["range"]``.
        """
        c = self.camera
        h, w = c.height, c.width
        v0, slope = self.horizon(hull)
        dv = self._v - (v0 + slope * self._u)  # rows below the horizon, per column
        sky = dv < 0
        t = np.clip(dv / max(h - v0, 1.0), 0.0, 1.0)
        oy, ox = (int(x) for x in self.rng.integers(0, [h, w]))
        rip = self._ripple[oy : oy + h, ox : ox + w]
        s0 = np.where(sky, np.float32(self.sky_s0),
                      (self.water_s0_far + (self.water_s0_near - self.water_s0_far) * t) * (1 + self.ripple * rip))  # fmt: skip
        dolp = np.where(sky, np.float32(self.sky_dolp), np.clip(self.water_dolp * (1 - self.ripple * np.abs(rip)), 0, 1))
        s0, dolp = s0.astype(np.float32), dolp.astype(np.float32)
        tg = np.asarray(targets, dtype=float).reshape(-1, 2)
        px, vis, rng = self.project(pose, tg, hull)
        vis = vis & np.isfinite(px).all(1) & (px[:, 1] > v0 + slope * px[:, 0])
        if headings is None:
            headings = self.rng.uniform(0, math.pi, len(tg))
        for i in np.flatnonzero(vis):
            self._draw_bottle(s0, dolp, px[i], rng[i], float(headings[i]) - float(pose[2]))
        raw = np.empty((2 * h, 2 * w), dtype=np.uint8)
        ny, nx = (int(x) for x in self.rng.integers(0, 64, 2))
        for a, (r, cc) in ANGLES.items():
            ia = 0.5 * s0 * (1 + dolp * np.float32(math.cos(2 * (math.radians(a) - self._aolp))))
            ia += self.noise_std * self._noise[ny + r : ny + r + 2 * h : 2, nx + cc : nx + cc + 2 * w : 2]
            raw[r::2, cc::2] = np.clip(np.rint(ia), 0, 255).astype(np.uint8)
        return raw, {"pixels": px, "visible": vis, "range": rng}

    def _draw_bottle(self, s0, dolp, centre, rng: float, rel_heading: float) -> None:
        """A bottle as an anisotropic Gaussian whose integral is its projected area in pixels
        (so a bottle smaller than a pixel fades instead of vanishing)."""
        c = self.camera
        f = 0.5 * (c.fx + c.fy)
        depression = math.atan2(c.center[2], max(rng, 1e-3))
        across = abs(math.sin(rel_heading)) * self.bottle_length + abs(math.cos(rel_heading)) * self.bottle_diameter
        along = abs(math.cos(rel_heading)) * self.bottle_length + abs(math.sin(rel_heading)) * self.bottle_diameter
        wu = f * across / rng
        hv = f * (self.freeboard + along * math.sin(depression)) / rng
        su, sv = max(wu / 2.5, 0.5), max(hv / 2.5, 0.5)
        cover = min(1.0, wu * hv / (2 * math.pi * su * sv))  # peak so that the integral ~ the area
        r = int(math.ceil(4 * max(su, sv))) + 1
        u0, v0 = int(round(centre[0])), int(round(centre[1]))
        ua, ub = max(u0 - r, 0), min(u0 + r + 1, c.width)
        va, vb = max(v0 - r, 0), min(v0 + r + 1, c.height)
        if ua >= ub or va >= vb:
            return
        uu = np.arange(ua, ub, dtype=np.float32)[None, :] - np.float32(centre[0])
        vv = np.arange(va, vb, dtype=np.float32)[:, None] - np.float32(centre[1])
        b = cover * np.exp(-0.5 * ((uu / su) ** 2 + (vv / sv) ** 2))
        patch = s0[va:vb, ua:ub]
        s0[va:vb, ua:ub] = patch * (1 - b) + self.bottle_s0 * b
        dolp[va:vb, ua:ub] = dolp[va:vb, ua:ub] * (1 - b) + self.bottle_dolp * b
