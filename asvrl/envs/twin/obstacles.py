"""The twin's own obstacles: its collision check on the 6-DOF hull pose and its 2D lidar.

Written apart from stage 1 (:mod:`asvrl.geometry.rays`), as the rest of the twin is: a bug in one
must not hide in both. The layout is the same data (:mod:`asvrl.spec.obstacles`), placed in the
world relative to the pose the goal is issued from (the layouts are written in that start frame:
x along the start heading).

* :meth:`TwinObstacles.clearance` takes the waterline rectangle of the hull (1.35 m x 0.98 m)
  through the full attitude (roll and pitch shorten and shift its shadow on the water) and
  measures it against discs and segments as polygons (point-in-polygon, edge distances, edge
  crossings).
* :class:`Lidar2D` is a scanning lidar on a mast: beams at its own angular step and rate, cast
  in the hull's tilted scan plane and projected on the water plane, Gaussian range noise,
  dropouts (NaN, REP 117's invalid), +inf with nothing within range, -inf below its minimum
  range, and a latency: a scan is available ``latency_s`` after it was taken. Its output is a
  :class:`~asvrl.geometry.scans.RangeScan`, what the boat's runtime reads from a LaserScan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from asvrl.envs.twin.model import rotation
from asvrl.geometry.scans import RangeScan
from asvrl.spec.obstacles import FAR, ObstacleLayout
from asvrl.spec.vessel import HULL_FOOTPRINT

__all__ = ["TwinObstacles", "Lidar2D", "LidarConfig"]


def _seg_point(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points ``p [n, 2]`` to the segment a-b."""
    e = b - a
    t = np.clip(((p - a) @ e) / max(float(e @ e), 1e-18), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * e), axis=1)


def _cross(o, a, b) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def _segments_cross(p1, p2, q1, q2) -> bool:
    d1, d2, d3, d4 = _cross(q1, q2, p1), _cross(q1, q2, p2), _cross(p1, p2, q1), _cross(p1, p2, q2)
    return (d1 * d2 <= 0) and (d3 * d4 <= 0)


def _inside(poly: np.ndarray, p: np.ndarray) -> bool:
    """Whether p lies in the convex polygon (corners in order)."""
    s = [_cross(poly[i], poly[(i + 1) % len(poly)], p) for i in range(len(poly))]
    return all(v >= 0 for v in s) or all(v <= 0 for v in s)


class TwinObstacles:
    """A layout in the twin's world: discs ``[K, 3]`` and segments ``[M, 4]`` (padding dropped)."""

    def __init__(self, discs, segments):
        d = np.asarray(discs, dtype=np.float64).reshape(-1, 3)
        s = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
        self.discs = d[(d[:, 2] > 0) & (np.abs(d[:, :2]) < FAR / 2).all(1)]
        self.segments = s[(np.abs(s) < FAR / 2).all(1) & (np.hypot(s[:, 2] - s[:, 0], s[:, 3] - s[:, 1]) > 0)]
        if not (np.isfinite(self.discs).all() and np.isfinite(self.segments).all()):
            raise ValueError("TwinObstacles: non-finite obstacle coordinates")

    @classmethod
    def from_layout(cls, layout: ObstacleLayout, origin) -> TwinObstacles:
        """``layout`` (start frame) placed with its origin at the world pose ``origin`` (x, y, psi)."""
        x0, y0, psi = (float(v) for v in origin)
        c, s = math.cos(psi), math.sin(psi)
        place = lambda p: np.stack([x0 + c * p[:, 0] - s * p[:, 1], y0 + s * p[:, 0] + c * p[:, 1]], 1)  # noqa: E731
        d, seg = layout.disc_array(), layout.segment_array()
        discs = np.concatenate([place(d[:, :2]), d[:, 2:]], 1) if len(d) else d
        segs = np.concatenate([place(seg[:, :2]), place(seg[:, 2:])], 1) if len(seg) else seg
        return cls(discs, segs)

    def footprint(self, eta: np.ndarray) -> np.ndarray:
        """The hull's waterline rectangle ``[4, 2]`` on the water plane at the 6-DOF pose ``eta``."""
        hl, hb = HULL_FOOTPRINT[0] / 2, HULL_FOOTPRINT[1] / 2
        corners = np.array([[hl, hb, 0.0], [-hl, hb, 0.0], [-hl, -hb, 0.0], [hl, -hb, 0.0]])
        w = corners @ rotation(eta[3], eta[4], eta[5]).T
        return w[:, :2] + np.asarray(eta[:2], dtype=np.float64)

    def clearance(self, eta: np.ndarray) -> float:
        """The hull's distance [m] to the nearest obstacle (0 touching; a disc centre inside the
        hull reads minus its radius); inf with none."""
        poly = self.footprint(np.asarray(eta, dtype=np.float64))
        edges = [(poly[i], poly[(i + 1) % 4]) for i in range(4)]
        best = math.inf
        for x, y, r in self.discs:
            c = np.array([x, y])
            if _inside(poly, c):
                best = min(best, -r)
                continue
            best = min(best, min(float(_seg_point(c[None], a, b)[0]) for a, b in edges) - r)
        for x0, y0, x1, y1 in self.segments:
            a, b = np.array([x0, y0]), np.array([x1, y1])
            if _inside(poly, a) or _inside(poly, b) or any(_segments_cross(a, b, p, q) for p, q in edges):
                return min(best, 0.0)
            d = min(float(_seg_point(poly, a, b).min()), *(float(_seg_point(np.stack([a, b]), p, q).min()) for p, q in edges))
            best = min(best, d)
        return best

    def ray(self, origin: np.ndarray, direction: np.ndarray) -> float:
        """Distance along the unit ``direction`` (2D) from ``origin`` to the first obstacle (inf: none)."""
        best = math.inf
        ox, oy = float(origin[0]), float(origin[1])
        dx, dy = float(direction[0]), float(direction[1])
        for x, y, r in self.discs:  # |o + t d - c|^2 = r^2, the smaller root >= 0
            fx, fy = ox - x, oy - y
            b = fx * dx + fy * dy
            c = fx * fx + fy * fy - r * r
            disc = b * b - c
            if disc < 0:
                continue
            root = math.sqrt(disc)
            t = -b - root if -b - root >= 0 else (-b + root if c < 0 else -1.0)
            if c < 0:
                t = 0.0  # inside the disc
            if t >= 0:
                best = min(best, t)
        for x0, y0, x1, y1 in self.segments:  # [d, -(b - a)] [t, u]^T = a - o
            ex, ey = x1 - x0, y1 - y0
            det = dx * (-ey) + ex * dy
            if abs(det) < 1e-12:
                continue
            rx, ry = x0 - ox, y0 - oy
            t = (rx * (-ey) + ex * ry) / det
            u = (dx * ry - dy * rx) / det
            if t >= 0 and 0 <= u <= 1:
                best = min(best, t)
        return best


@dataclass
class LidarConfig:
    """The twin's 2D lidar: ``beams`` over ``fov_deg`` (from astern, counter-clockwise, all round by
    default: 1 deg steps), ``rate_hz``, ``min_range`` / ``max_range`` [m], Gaussian ``noise_std``
    [m], ``dropout`` (chance a beam returns nothing valid: NaN), ``latency_s`` (a scan is seen this
    long after it was taken), ``height`` [m] of the scan plane above the waterline."""

    beams: int = 360
    fov_deg: float = 360.0
    rate_hz: float = 10.0
    min_range: float = 0.15
    max_range: float = 12.0
    noise_std: float = 0.02
    dropout: float = 0.01
    latency_s: float = 0.05
    height: float = 0.5

    def __post_init__(self) -> None:
        vals = (self.fov_deg, self.rate_hz, self.min_range, self.max_range, self.noise_std, self.dropout, self.latency_s, self.height)
        if not (isinstance(self.beams, int) and self.beams >= 1 and all(math.isfinite(v) for v in vals)):
            raise ValueError(f"LidarConfig: beams must be an integer >= 1 and every value finite, got {self}")
        if not (0 < self.fov_deg <= 360 and self.rate_hz > 0 and 0 <= self.min_range < self.max_range
                and self.noise_std >= 0 and 0 <= self.dropout < 1 and self.latency_s >= 0):  # fmt: skip
            raise ValueError(f"LidarConfig: out of range values in {self}")


class Lidar2D:
    """Scans at ``rate_hz`` on the twin's clock (:meth:`sample` every physics step), serves the
    newest scan taken at least ``latency_s`` ago (:meth:`latest`)."""

    def __init__(self, cfg: LidarConfig, obstacles: TwinObstacles, seed: int = 0):
        self.cfg, self.obstacles = cfg, obstacles
        self.rng = np.random.default_rng(seed)
        step = math.radians(cfg.fov_deg) / (cfg.beams if cfg.fov_deg >= 360 else max(cfg.beams - 1, 1))
        start = -math.pi if cfg.fov_deg >= 360 else -math.radians(cfg.fov_deg) / 2
        self.angles = start + step * np.arange(cfg.beams)
        self._scans: list[tuple[float, RangeScan]] = []
        self._next = 0.0

    def sample(self, t: float, eta: np.ndarray) -> None:
        if t + 1e-9 < self._next:
            return
        self._next = t + 1.0 / self.cfg.rate_hz
        self._scans = [s for s in self._scans if s[0] > t - 1.0] + [(t, self.scan(t, eta))]

    def scan(self, t: float, eta: np.ndarray) -> RangeScan:
        """One scan at the pose ``eta`` (6-DOF): each beam in the tilted scan plane, projected on the water."""
        c = self.cfg
        R = rotation(eta[3], eta[4], eta[5])
        origin = np.asarray(eta[:3], dtype=np.float64) + R @ np.array([0.0, 0.0, c.height])  # up the mast (z up)
        r = np.empty(c.beams)
        for i, a in enumerate(self.angles):
            d3 = R @ np.array([math.cos(a), math.sin(a), 0.0])  # the beam in the hull's (tilted) scan plane
            flat = d3[:2]
            n = float(np.hypot(*flat))
            hit = self.obstacles.ray(origin[:2], flat / n) / n if n > 1e-9 else math.inf  # slant range along the beam
            r[i] = hit
        r = r + (self.rng.normal(0.0, c.noise_std, c.beams) if c.noise_std > 0 else 0.0)
        with np.errstate(invalid="ignore"):
            r = np.where(r > c.max_range, np.inf, np.where(r < c.min_range, -np.inf, r))
        if c.dropout > 0:
            r = np.where(self.rng.random(c.beams) < c.dropout, np.nan, r)
        return RangeScan(self.angles, r, c.min_range, c.max_range, stamp=t)

    def latest(self, t: float) -> RangeScan | None:
        """The newest scan taken at least ``latency_s`` before ``t`` (None before the first)."""
        ready = [s for st, s in self._scans if st <= t - self.cfg.latency_s + 1e-9]
        return ready[-1] if ready else None
