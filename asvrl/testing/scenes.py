"""Synthetic raw frames for tests and benchmarks (no data sets can be downloaded here).

``render_raw`` turns per-pixel colour polarization states into the sensor's mosaic (Malus' law per
polarizer, the RGGB pattern per angle); ``bottle_scene`` draws unpolarized bright blobs (bottles)
on strongly polarized sky glare, the situation the glare-suppressed image is made for.
"""

from __future__ import annotations

import numpy as np

from asvrl.perception.polarimetric import ANGLES

__all__ = ["render_raw", "bottle_scene"]


def render_raw(s0: np.ndarray, dolp: np.ndarray, aolp: np.ndarray, dtype=np.uint8) -> np.ndarray:
    """Raw mosaic ``[2H, 2W]`` from half-resolution BGR states ``[H, W, 3]`` (S0, DoLP, AoLP [rad])."""
    h, w, _ = s0.shape
    raw = np.zeros((2 * h, 2 * w), dtype=np.float64)
    for a, (r, c) in ANGLES.items():
        i = 0.5 * s0 * (1 + dolp * np.cos(2 * (np.radians(a) - aolp)))
        m = np.empty((h, w))
        m[0::2, 0::2] = i[0::2, 0::2, 2]
        m[0::2, 1::2] = i[0::2, 1::2, 1]
        m[1::2, 0::2] = i[1::2, 0::2, 1]
        m[1::2, 1::2] = i[1::2, 1::2, 0]
        raw[r::2, c::2] = m
    info = np.iinfo(dtype)
    return np.clip(np.round(raw), 0, info.max).astype(dtype)


def bottle_scene(centres, width: int = 1224, height: int = 1024, sigma: float = 4.0, glare: float = 140.0,
                 glare_dolp: float = 0.9, bottle: float = 230.0, seed: int = 0) -> np.ndarray:  # fmt: skip
    """A uint8 raw mosaic (2 height x 2 width) with Gaussian bottles at half-resolution pixel ``centres``."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:height, 0:width]
    blob = np.zeros((height, width))
    for cx, cy in centres:
        blob += np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * sigma**2))
    blob = np.clip(blob, 0, 1)
    s0 = glare * (1 - blob) + bottle * blob + rng.normal(0, 2.0, (height, width))
    s0 = np.repeat(np.clip(s0, 0, 255)[..., None], 3, -1)
    dolp = np.repeat((glare_dolp * (1 - blob))[..., None], 3, -1)
    aolp = np.full_like(s0, 0.3)
    return render_raw(s0, dolp, aolp)
