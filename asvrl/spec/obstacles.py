"""Obstacles as data: discs (buoys, moored boats) and walls (quays, pontoons, shorelines), fixed
layouts, a layout sampler, and the named layouts of the obstacle studies.

World frame as everywhere (x, y on the water plane, metres). A :class:`Wall` is a polyline (a quay
edge, a shoreline) or, closed, a polygon (a pontoon); the environments see walls as line segments
(:meth:`ObstacleLayout.segment_array`) and discs as ``(x, y, radius)`` rows
(:meth:`ObstacleLayout.disc_array`). Everything here is plain data and NumPy: the stage-1 env
takes these arrays as tensors, the twin, the missions and the evaluation read the same layouts.

:class:`LayoutSampler` draws random layouts around a start and a goal, batched (one call for N
envs, no Python loop per env): a quay wall behind the goal at a drawn distance (a bottle
0.4-1.5 m from the wall), discs placed clear of the start and of the goal. A layout's
:meth:`~ObstacleLayout.check_start` refuses a start whose hull would touch an obstacle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from asvrl.spec.vessel import HULL_FOOTPRINT

__all__ = ["Disc", "Wall", "ObstacleLayout", "LayoutSampler", "RangeSensorSpec", "LAYOUTS", "get_layout", "HULL_RADIUS",
           "FAR", "point_clearance"]

#: the radius of the circle around the Kingfisher's 1.35 m x 0.98 m footprint (centred on the body
#: origin): a start farther than this from every obstacle cannot touch one whatever its heading
HULL_RADIUS: float = math.hypot(HULL_FOOTPRINT[0] / 2, HULL_FOOTPRINT[1] / 2)

#: where an unused slot of a padded obstacle array lies (far from any water a boat reaches); its
#: radius or length is zero, so neither a beam nor a hull ever meets it
FAR: float = 1.0e5


def _finite(where: str, *values) -> tuple[float, ...]:
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(v):
            raise ValueError(f"{where} must be a finite number, got {v!r}")
        out.append(float(v))
    return tuple(out)


@dataclass(frozen=True)
class Disc:
    """A round obstacle: a buoy, a moored boat seen as its circle, a pile. ``radius`` [m] > 0."""

    x: float
    y: float
    radius: float
    kind: str = "buoy"

    def __post_init__(self) -> None:
        _finite(f"Disc({self.kind}).x, y", self.x, self.y)
        (r,) = _finite(f"Disc({self.kind}).radius", self.radius)
        if r <= 0:
            raise ValueError(f"Disc({self.kind}).radius must be > 0, got {self.radius!r}")


@dataclass(frozen=True)
class Wall:
    """A quay edge or shoreline (a polyline of >= 2 points) or, ``closed``, a polygon (a pontoon,
    >= 3 points). Consecutive points must differ (a zero-length segment is refused)."""

    points: tuple[tuple[float, float], ...]
    closed: bool = False
    kind: str = "quay"

    def __post_init__(self) -> None:
        pts = tuple(tuple(p) for p in self.points)
        if any(len(p) != 2 for p in pts):
            raise ValueError(f"Wall({self.kind}).points must be (x, y) pairs, got {self.points!r}")
        for i, p in enumerate(pts):
            _finite(f"Wall({self.kind}).points[{i}]", *p)
        need = 3 if self.closed else 2
        if len(pts) < need:
            raise ValueError(f"Wall({self.kind}) needs >= {need} points{' (closed)' if self.closed else ''}, got {len(pts)}")
        seg = self.segments()
        if (np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1]) <= 0).any():
            raise ValueError(f"Wall({self.kind}).points repeats a point (a zero-length segment)")
        object.__setattr__(self, "points", tuple((float(x), float(y)) for x, y in pts))

    def segments(self) -> np.ndarray:
        """``[M, 4]`` rows ``(x0, y0, x1, y1)``."""
        p = np.asarray(self.points, dtype=np.float64)
        q = np.roll(p, -1, axis=0) if self.closed else p[1:]
        p = p if self.closed else p[:-1]
        return np.concatenate([p, q], axis=1)


@dataclass(frozen=True)
class ObstacleLayout:
    """A fixed set of obstacles (``name`` for tables). Empty is allowed: open water."""

    discs: tuple[Disc, ...] = ()
    walls: tuple[Wall, ...] = ()
    name: str = ""

    def __post_init__(self) -> None:
        for what, items, cls in (("discs", self.discs, Disc), ("walls", self.walls, Wall)):
            if isinstance(items, (str, bytes)) or not all(isinstance(o, cls) for o in items):
                raise ValueError(f"ObstacleLayout.{what} must be a list of {cls.__name__}, got {items!r}")
        object.__setattr__(self, "discs", tuple(self.discs))
        object.__setattr__(self, "walls", tuple(self.walls))

    def disc_array(self) -> np.ndarray:
        """``[K, 3]`` rows ``(x, y, radius)``."""
        return np.array([(d.x, d.y, d.radius) for d in self.discs], dtype=np.float64).reshape(-1, 3)

    def segment_array(self) -> np.ndarray:
        """``[M, 4]`` rows ``(x0, y0, x1, y1)`` of every wall."""
        segs = [w.segments() for w in self.walls]
        return np.concatenate(segs, axis=0) if segs else np.zeros((0, 4))

    def clearance(self, xy) -> np.ndarray:
        """Distance [m] from points ``[..., 2]`` to the nearest obstacle's edge (negative inside a
        disc; ``inf`` with no obstacle)."""
        return point_clearance(np.asarray(xy, dtype=np.float64), self.disc_array(), self.segment_array())

    def check_start(self, xy=(0.0, 0.0)) -> None:
        """Refuses a start whose hull circle (:data:`HULL_RADIUS`) touches an obstacle."""
        c = float(self.clearance(np.asarray(xy, dtype=np.float64).reshape(2)))
        if c <= HULL_RADIUS:
            raise ValueError(f"layout {self.name or '(unnamed)'}: the start {tuple(xy)} is {c:.2f} m from an obstacle, "
                             f"inside the hull's {HULL_RADIUS:.2f} m")  # fmt: skip

    def padded(self, max_discs: int, max_segments: int) -> tuple[np.ndarray, np.ndarray]:
        """The two arrays padded to fixed sizes (unused rows at :data:`FAR`, zero size) for a
        batched env; a layout with more obstacles than the slots is refused."""
        d, s = self.disc_array(), self.segment_array()
        if len(d) > max_discs or len(s) > max_segments:
            raise ValueError(f"layout {self.name or '(unnamed)'} has {len(d)} discs and {len(s)} wall segments; the env "
                             f"holds {max_discs} and {max_segments}")  # fmt: skip
        return _pad(d[None], max_discs, 3)[0], _pad(s[None], max_segments, 4)[0]


def _pad(a: np.ndarray, k: int, width: int) -> np.ndarray:
    out = np.zeros((a.shape[0], k, width))
    out[..., :2] = FAR
    if width == 4:
        out[..., 2:] = FAR
    out[:, : a.shape[1]] = a
    return out


def point_clearance(xy: np.ndarray, discs: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distance from points ``[..., 2]`` to the nearest disc edge or segment (NumPy, closed form)."""
    best = np.full(xy.shape[:-1], np.inf)
    if len(discs):
        best = np.minimum(best, (np.linalg.norm(xy[..., None, :] - discs[:, :2], axis=-1) - discs[:, 2]).min(-1))
    if len(segments):
        a, b = segments[:, :2], segments[:, 2:]
        e = b - a
        t = np.clip(((xy[..., None, :] - a) * e).sum(-1) / (e * e).sum(-1), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(xy[..., None, :] - (a + t[..., None] * e), axis=-1).min(-1))
    return best


def _range_pair(where: str, v, low: float = 0.0) -> tuple[float, float]:
    try:
        lo, hi = _finite(where, *v)
    except TypeError:
        raise ValueError(f"{where} must be a (low, high) pair, got {v!r}") from None
    if len(tuple(v)) != 2 or not low <= lo <= hi:
        raise ValueError(f"{where} must be a pair with {low} <= low <= high, got {v!r}")
    return lo, hi


@dataclass
class LayoutSampler:
    """Random obstacle layouts around a start (the origin) and a goal, batched.

    Attributes:
        wall_probability: chance of a straight quay wall behind the goal (its normal drawn
            uniformly, the start on the goal's side).
        wall_distance: (min, max) [m] from the goal to the wall (the issue's "a bottle 0.4-1.5 m
            from a quay").
        wall_length: (min, max) [m] of the wall, centred on the goal's foot point.
        discs: (min, max) number of discs (buoys, moored boats).
        disc_radius: (min, max) [m].
        spread: discs are drawn in the box around start and goal, this margin [m] beyond both.
        start_clearance: [m] beyond the hull circle between the start and any obstacle.
        goal_clearance: [m] between the goal and any disc's edge (so the bottle can be reached).
        max_discs: the disc slots of the padded arrays (>= discs[1]).
    """

    wall_probability: float = 0.5
    wall_distance: tuple[float, float] = (0.4, 1.5)
    wall_length: tuple[float, float] = (8.0, 20.0)
    discs: tuple[int, int] = (0, 8)
    disc_radius: tuple[float, float] = (0.2, 1.0)
    spread: float = 3.0
    start_clearance: float = 0.5
    goal_clearance: float = 1.0
    max_discs: int = 8

    def __post_init__(self) -> None:
        (p,) = _finite("LayoutSampler.wall_probability", self.wall_probability)
        if not 0 <= p <= 1:
            raise ValueError(f"LayoutSampler.wall_probability must be in [0, 1], got {p}")
        self.wall_distance = _range_pair("LayoutSampler.wall_distance", self.wall_distance)
        self.wall_length = _range_pair("LayoutSampler.wall_length", self.wall_length)
        self.disc_radius = _range_pair("LayoutSampler.disc_radius", self.disc_radius)
        if self.wall_length[0] <= 0 or self.disc_radius[0] <= 0:
            raise ValueError("LayoutSampler.wall_length and disc_radius must be > 0")
        n = self.discs
        if (isinstance(n, (str, bytes)) or len(n) != 2 or not all(isinstance(x, (int, np.integer)) and not isinstance(x, bool)
                                                                  for x in n) or not 0 <= n[0] <= n[1]):  # fmt: skip
            raise ValueError(f"LayoutSampler.discs must be two integers 0 <= min <= max, got {n!r}")
        self.discs = (int(n[0]), int(n[1]))
        for name in ("spread", "start_clearance", "goal_clearance"):
            (v,) = _finite(f"LayoutSampler.{name}", getattr(self, name))
            if v < 0:
                raise ValueError(f"LayoutSampler.{name} must be >= 0, got {v}")
        if not isinstance(self.max_discs, int) or self.max_discs < self.discs[1]:
            raise ValueError(f"LayoutSampler.max_discs must be an integer >= discs[1] = {self.discs[1]}, got {self.max_discs!r}")

    #: wall segments per sampled layout (one straight quay)
    max_segments: ClassVar[int] = 1

    def sample(self, rng: np.random.Generator, goals) -> tuple[np.ndarray, np.ndarray]:
        """Layouts for starts at the origin and ``goals [N, 2]``: ``discs [N, max_discs, 3]``
        and ``segments [N, 1, 4]``, padded (unused rows at :data:`FAR`, zero size)."""
        g = np.asarray(goals, dtype=np.float64).reshape(-1, 2)
        n = len(g)
        segs = _pad(np.zeros((n, 0, 4)), 1, 4)
        wall = rng.random(n) < self.wall_probability
        theta = rng.uniform(-math.pi, math.pi, n)
        normal = np.stack([np.cos(theta), np.sin(theta)], -1)
        to_start = -g  # start - goal
        flip = (normal * to_start).sum(-1) < 0
        normal[flip] *= -1.0  # the start on the +normal side; the wall on the other
        dist = rng.uniform(*self.wall_distance, n)
        foot = g - dist[:, None] * normal
        half = rng.uniform(*self.wall_length, n)[:, None] / 2
        tangent = np.stack([-normal[:, 1], normal[:, 0]], -1)
        # a wall too close to the start (a goal just in front of it) is left out rather than moved
        start_gap = (normal * (0.0 - foot)).sum(-1)
        wall &= start_gap > HULL_RADIUS + self.start_clearance
        segs[wall, 0] = np.concatenate([foot - half * tangent, foot + half * tangent], -1)[wall]

        # discs: candidates in the box around start and goal, the first valid ones kept
        lo = np.minimum(g, 0.0) - self.spread
        hi = np.maximum(g, 0.0) + self.spread
        c = 4 * max(self.max_discs, 1)
        xy = lo[:, None] + (hi - lo)[:, None] * rng.random((n, c, 2))
        r = rng.uniform(*self.disc_radius, (n, c))
        ok = np.linalg.norm(xy, axis=-1) - r > HULL_RADIUS + self.start_clearance
        ok &= np.linalg.norm(xy - g[:, None], axis=-1) - r > self.goal_clearance
        # clear of the wall too (a moored boat against the quay would be fine, a disc through it is not)
        a, b = segs[:, :1, :2], segs[:, :1, 2:]
        e = b - a
        t = np.clip(((xy - a) * e).sum(-1) / np.maximum((e * e).sum(-1), 1e-12), 0, 1)
        ok &= np.linalg.norm(xy - (a + t[..., None] * e), axis=-1) > r + 0.1
        want = rng.integers(self.discs[0], self.discs[1] + 1, n)
        rank = np.cumsum(ok, axis=1)
        keep = ok & (rank <= want[:, None])
        discs = _pad(np.zeros((n, 0, 3)), self.max_discs, 3)
        rows, cols = np.nonzero(keep)
        slot = rank[rows, cols] - 1
        discs[rows, slot, :2] = xy[rows, cols]
        discs[rows, slot, 2] = r[rows, cols]
        return discs, segs


def _basin() -> ObstacleLayout:
    # a 24 m x 16 m harbour basin open to the south-west (the start at the origin inside it), a
    # pontoon along the east quay and three boats moored on the north quay
    quay = Wall(((-4.0, 8.0), (20.0, 8.0), (20.0, -8.0), (6.0, -8.0)), kind="quay")
    pontoon = Wall(((16.0, -4.0), (18.5, -4.0), (18.5, 4.0), (16.0, 4.0)), closed=True, kind="pontoon")
    boats = tuple(Disc(x, 6.9, 1.0, kind="moored boat") for x in (4.0, 8.0, 12.0))
    return ObstacleLayout(boats, (quay, pontoon), name="harbour-basin")


def _canal() -> ObstacleLayout:
    # two quay walls 11 m apart along x, the start on the centre line (the paper's widest goals,
    # 9 m at +-30 deg, lie 1 m from a wall), boats moored on both sides further along
    walls = (Wall(((-5.0, 5.5), (40.0, 5.5))), Wall(((-5.0, -5.5), (40.0, -5.5))))
    return ObstacleLayout((Disc(13.0, 4.6, 0.8, kind="moored boat"), Disc(17.0, -4.6, 0.8, kind="moored boat")), walls,
                          name="canal")  # fmt: skip


def _buoys() -> ObstacleLayout:
    # a staggered field of 14 mooring buoys ahead of the start, rows 3 m apart, between the
    # paper's goal ranges
    pts = [(4.5 + 3.0 * i, -4.5 + 3.0 * j + (1.5 if i % 2 else 0.0)) for i in range(3) for j in range(4 if i % 2 else 5)]
    return ObstacleLayout(tuple(Disc(x, y, 0.3) for x, y in pts), name="buoy-field")


#: the named layouts (a start at the origin is clear of each)
LAYOUTS: dict[str, ObstacleLayout] = {lay.name: lay for lay in (_basin(), _canal(), _buoys())}


def get_layout(name: str | ObstacleLayout) -> ObstacleLayout:
    """A layout of :data:`LAYOUTS` by name (an :class:`ObstacleLayout` passes through)."""
    if isinstance(name, ObstacleLayout):
        return name
    if name not in LAYOUTS:
        raise KeyError(f"unknown obstacle layout {name!r}; known: {sorted(LAYOUTS)}")
    return LAYOUTS[name]


@dataclass
class RangeSensorSpec:
    """The range beams a policy observes, as data (stage 1: :class:`~asvrl.transforms.RangeBeams`
    and its disturbances; the manifest of an exported policy states the same numbers).

    Attributes:
        num_beams: beams, evenly over ``fov_deg`` centred on the bow.
        fov_deg: field of view [deg] (360: all round, as a 2D lidar on a mast).
        max_range: [m]; nothing within it reads ``max_range``.
        noise_std: Gaussian range noise [m] (the reading kept within [0, max_range], as a sensor's).
        dropout: chance per beam and step of no return (it reads ``max_range``).
        latency_s: age [s] of the ranges the policy sees (whole policy periods).
        rays_per_beam: rays cast per beam, spread over its sector, the beam reading their minimum
            (gym-auv's sector pooling; 1: one ray along each beam, what ``train-obstacles`` uses:
            a 0.4 m buoy falls between two of 32 rays beyond ~2 m).
    """

    num_beams: int = 32
    fov_deg: float = 360.0
    max_range: float = 10.0
    noise_std: float = 0.0
    dropout: float = 0.0
    latency_s: float = 0.0
    rays_per_beam: int = 1

    def __post_init__(self) -> None:
        if isinstance(self.rays_per_beam, bool) or not isinstance(self.rays_per_beam, int) or self.rays_per_beam < 1:
            raise ValueError(f"RangeSensorSpec.rays_per_beam must be an integer >= 1, got {self.rays_per_beam!r}")
        if isinstance(self.num_beams, bool) or not isinstance(self.num_beams, int) or self.num_beams < 1:
            raise ValueError(f"RangeSensorSpec.num_beams must be an integer >= 1, got {self.num_beams!r}")
        fov, rng, std, p, lat = _finite("RangeSensorSpec fields", self.fov_deg, self.max_range, self.noise_std,
                                        self.dropout, self.latency_s)  # fmt: skip
        if not 0 < fov <= 360:
            raise ValueError(f"RangeSensorSpec.fov_deg must be in (0, 360], got {fov}")
        if rng <= 0 or std < 0 or lat < 0 or not 0 <= p < 1:
            raise ValueError(f"RangeSensorSpec: need max_range > 0, noise_std >= 0, latency_s >= 0 and 0 <= dropout < 1 "
                             f"(got {rng}, {std}, {lat}, {p})")  # fmt: skip
