"""Polarimetric extraction for the Sony IMX264MYR (Lucid Triton TRI050S1-QC) colour-polarization sensor.

In every 2 x 2 block the polarizers are 90 deg (top-left), 45 deg (top-right), 135 deg
(bottom-left) and 0 deg (bottom-right), and these blocks form an RGGB colour pattern, so
``raw[r::2, c::2]`` is a half-resolution RGGB mosaic per polarizer angle. Per colour channel:

    S0 = (I0 + I45 + I90 + I135) / 2,  S1 = I0 - I90,  S2 = I45 - I135
    DoLP = sqrt(S1^2 + S2^2) / S0 in [0, 1],  AoLP = atan2(S2, S1) / 2 mod pi
    I_min = (S0 - sqrt(S1^2 + S2^2)) / 2   (the glare-suppressed image the detector sees)

Two modes for I_min:
* ``"exact"`` (the authors' order): debayer each of the four angle mosaics (OpenCV bilinear), then
  the Stokes arithmetic per colour pixel.
* ``"fast"``: the Stokes arithmetic on the four raw angle mosaics (each pixel has one colour, the
  same in all four), then a single debayer of the I_min mosaic. I_min is nonlinear (a square root),
  so the two differ where the polarization varies inside the 3 x 3 debayer support: identical on
  uniform regions, a few grey levels at edges (measured in the tests and the benchmark).

Every float result is clipped to the valid range before it is cast to an integer type (the public
code casts without clipping, so negative values wrap around to bright pixels).
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = [
    "ANGLES",
    "split_angles",
    "debayer",
    "angle_images",
    "stokes",
    "dolp",
    "aolp",
    "i_min",
    "glare_suppressed",
]

#: polarizer angle -> (row, col) offset inside each 2 x 2 block
ANGLES: dict[int, tuple[int, int]] = {90: (0, 0), 45: (0, 1), 135: (1, 0), 0: (1, 1)}
_BAYER = getattr(cv2, "COLOR_BayerRGGB2BGR", cv2.COLOR_BayerBG2BGR)


def _check_raw(raw: np.ndarray) -> np.ndarray:
    raw = np.asarray(raw)
    if raw.size == 0:
        raise ValueError(f"raw mosaic is empty (shape {raw.shape})")
    if raw.ndim != 2 or raw.shape[0] % 4 or raw.shape[1] % 4:
        raise ValueError(f"raw mosaic must be 2-D with sides divisible by 4, got {raw.shape}")
    if raw.dtype not in (np.uint8, np.uint16):
        raise ValueError(f"raw mosaic must be uint8 or uint16, got {raw.dtype}")
    return raw


def split_angles(raw: np.ndarray) -> dict[int, np.ndarray]:
    """The four half-resolution RGGB mosaics ``{0, 45, 90, 135: [H/2, W/2]}`` (views, no copy)."""
    raw = _check_raw(raw)
    return {a: raw[r::2, c::2] for a, (r, c) in ANGLES.items()}


def debayer(mosaic: np.ndarray) -> np.ndarray:
    """Bilinear demosaic of an RGGB mosaic to BGR (OpenCV)."""
    return cv2.cvtColor(np.ascontiguousarray(mosaic), _BAYER)


def angle_images(raw: np.ndarray) -> dict[int, np.ndarray]:
    """The four half-resolution colour images (BGR, the raw dtype), one per polarizer angle."""
    return {a: debayer(m) for a, m in split_angles(raw).items()}


def stokes(images: dict[int, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S0, S1, S2) as float32 from the four angle images (any matching shapes)."""
    i0, i45, i90, i135 = (np.ascontiguousarray(images[a]) for a in (0, 45, 90, 135))
    f32 = cv2.CV_32F
    s0 = cv2.addWeighted(cv2.add(i0, i45, dtype=f32), 0.5, cv2.add(i90, i135, dtype=f32), 0.5, 0.0)
    return s0, cv2.subtract(i0, i90, dtype=f32), cv2.subtract(i45, i135, dtype=f32)


def dolp(s0: np.ndarray, s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
    """Degree of linear polarization in [0, 1] (0 where S0 = 0)."""
    mag = cv2.magnitude(s1, s2)
    out = np.divide(mag, s0, out=np.zeros_like(mag), where=s0 > 0)
    return np.clip(out, 0.0, 1.0)


def aolp(s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
    """Angle of linear polarization in [0, pi)."""
    return np.mod(0.5 * np.arctan2(s2, s1), np.pi).astype(np.float32)


def i_min(s0: np.ndarray, s1: np.ndarray, s2: np.ndarray, dtype=None) -> np.ndarray:
    """I_min = (S0 - sqrt(S1^2 + S2^2)) / 2: float32, or ``dtype`` (uint8/uint16) rounded and
    clipped to its range first (OpenCV's saturate_cast: never a wrap-around)."""
    if dtype is None:
        return cv2.addWeighted(s0, 0.5, cv2.magnitude(s1, s2), -0.5, 0.0)
    depth = {np.dtype(np.uint8): cv2.CV_8U, np.dtype(np.uint16): cv2.CV_16U}[np.dtype(dtype)]
    return cv2.addWeighted(s0, 0.5, cv2.magnitude(s1, s2), -0.5, 0.0, dtype=depth)


def glare_suppressed(raw: np.ndarray, mode: str = "exact") -> np.ndarray:
    """The detector's input: I_min as a half-resolution BGR image with the raw dtype.

    Args:
        raw: the sensor mosaic (2448 x 2048 on the Triton), uint8 or uint16.
        mode: ``"exact"`` (four debayers, as the authors) or ``"fast"`` (I_min on the mosaic,
            one debayer).
    """
    raw = _check_raw(raw)
    if mode == "exact":
        return i_min(*stokes(angle_images(raw)), dtype=raw.dtype)
    if mode == "fast":
        return debayer(i_min(*stokes(split_angles(raw)), dtype=raw.dtype))
    raise ValueError(f"mode must be 'exact' or 'fast', got {mode!r}")
