"""The tracking arbiter: greedy goal selection over the tracker's confirmed tracks, with memory.

It chooses among the confirmed tracks of a :class:`~asvrl.integration.TargetTracker` by
cost-to-go (distance plus turning), with hysteresis, remembers targets that left the view and
revisits them before resuming the tour, and aims at the drifting target's predicted position.
"""

from __future__ import annotations

import math

import numpy as np

from asvrl.geometry import wrap_angle
from asvrl.integration.arbiter import GoalChoice, _check_pose
from asvrl.integration.tracking import TargetTracker, Track
from asvrl.integration.waypoints import next_waypoint
from asvrl.perception.detection import Detection

__all__ = ["TrackingArbiter"]


class TrackingArbiter:
    """Goal selection over confirmed tracks, with memory.

    Each cycle: fuse the new detections, age the tracks, delete those collected (within ``r_z``
    of the boat or inside its net opening: right after a capture the bottle is below the camera's
    view, where no miss could ever age its track), advance the tour within ``r_w``. If confirmed
    tracks lie inside the area (plus ``margin``), pursue the one with the least cost-to-go,
    distance plus ``turn_radius`` x the heading change it needs (a turn of angle a costs about a
    turning radius times a); the current pursuit's cost is scaled by ``hysteresis`` so that
    near-ties do not make the goal oscillate. Tracks that left the view stay candidates (memory),
    so they are revisited before the tour resumes. The goal is the track's position predicted
    ``lead`` seconds ahead, with ``lead`` the time to reach it at ``speed``, so the boat intercepts
    a drifting target. Otherwise: the next waypoint; after the last waypoint, ``"done"`` once no
    confirmed track is left.

    Args:
        tracker: a :class:`TargetTracker` (default one with the default camera).
        r_z, r_w: collection and waypoint radii [m] (as the paper's mu).
        turn_radius: weight of the heading change [m/rad]. hysteresis: factor on the current
            pursuit's cost (< 1 keeps it). speed: the boat's transit speed for the intercept [m/s].
        margin: tracks within this distance outside the area are still pursued [m].
        cover_range: a waypoint also counts as visited once it has been inside the camera's
            view within this range [m] (the tour exists to sweep the camera over the area; a
            waypoint already looked at from close by need not be driven to). ``None``: only r_w.
        loop: start the tour again after its last waypoint (as the paper arbiter's ``loop``).
        max_lead: the longest look-ahead of the intercept point [s].
    """

    name = "tracking"

    def __init__(self, tracker: TargetTracker | None = None, r_z: float = 0.3, r_w: float = 1.5,
                 turn_radius: float = 1.5, hysteresis: float = 0.7, speed: float = 0.5, margin: float = 3.0,
                 cover_range: float | None = 3.0, loop: bool = False,
                 max_lead: float = 10.0):  # fmt: skip
        for key, val in (("r_z", r_z), ("r_w", r_w), ("speed", speed), ("max_lead", max_lead)):
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"{type(self).__name__}: {key} must be positive and finite, got {val}")
        if not (math.isfinite(turn_radius) and turn_radius >= 0 and 0 < hysteresis <= 1 and margin >= 0):
            raise ValueError(f"{type(self).__name__}: need turn_radius >= 0, 0 < hysteresis <= 1, margin >= 0")
        self.tracker = tracker if tracker is not None else TargetTracker()
        self.r_z, self.r_w, self.turn_radius, self.hysteresis = float(r_z), float(r_w), float(turn_radius), float(hysteresis)
        self.speed, self.margin = float(speed), float(margin)
        if cover_range is not None and not (math.isfinite(cover_range) and cover_range > 0):
            raise ValueError(f"{type(self).__name__}: cover_range must be positive or None, got {cover_range}")
        self.cover_range, self.loop, self.max_lead = cover_range, loop, float(max_lead)
        self.reset(np.zeros((0, 2)))

    def params(self) -> dict[str, float]:
        t = self.tracker
        return {"r_z": self.r_z, "r_w": self.r_w, "turn_radius": self.turn_radius, "hysteresis": self.hysteresis,
                "speed": self.speed, "margin": self.margin, "cover_range": self.cover_range, "loop": self.loop,
                "sigma_px": t.sigma_px, "sigma_pitch_deg": t.sigma_pitch_deg, "accel_std": t.accel_std, "gate": t.gate,
                "confirm_hits": t.confirm_hits, "max_misses": t.max_misses, "collect_window": t.collect_window}  # fmt: skip

    def reset(self, waypoints, area=None, laps: int = 1) -> None:
        """Starts a tour of ``laps`` rounds of ``waypoints``; ``area`` (x_min, y_min, x_max,
        y_max) bounds the pursuits (plus ``margin``; ``None``: anywhere)."""
        w = np.asarray(waypoints, dtype=float).reshape(-1, 2)
        if not np.all(np.isfinite(w)):
            raise ValueError("arbiter: waypoints must be finite")
        if int(laps) < 1:
            raise ValueError(f"arbiter: laps must be >= 1, got {laps}")
        self.waypoints, self.k, self.area = w, 0, area
        self.lap, self.n_laps = 0, int(laps)
        self.covered = np.zeros(len(w), bool)
        self.tracker.reset()
        self._pursuit = -1
        self._poses: list[tuple[float, np.ndarray]] = []

    @property
    def tour_done(self) -> bool:
        return self.k >= len(self.waypoints)

    def intercept(self, tr: Track, t: float, pose) -> np.ndarray:
        """Where to aim for track ``tr``: its position predicted by the time the boat gets there
        at ``speed`` (at most ``max_lead`` s ahead), using the drift velocity only where the
        filter has resolved it (|v| above twice its std); else the current estimate."""
        pv = tr.P[np.ix_([1, 3], [1, 3])]
        return self._intercepts(tr.position(t)[None], tr.velocity[None], pv[None], np.asarray(pose, float))[0]

    def _intercepts(self, q: np.ndarray, v: np.ndarray, pv: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """:meth:`intercept` for positions ``q`` [n, 2], velocities ``v`` and their covariances."""
        resolved = (v * v).sum(1) > 4.0 * np.trace(pv, axis1=1, axis2=2) / 2.0
        lead = np.minimum(np.hypot(*(q - pose[:2]).T) / self.speed, self.max_lead)
        return np.where(resolved[:, None], q + v * lead[:, None], q)

    def _pose_at(self, stamp: float) -> np.ndarray:
        """The measured pose nearest to an image stamp (detections were placed with it)."""
        best = min(self._poses, key=lambda tp: abs(tp[0] - stamp))
        return best[1]

    def _inside(self, q: np.ndarray) -> np.ndarray:
        """Which points ``[n, 2]`` lie inside the area plus ``margin``."""
        if self.area is None:
            return np.ones(len(q), bool)
        x0, y0, x1, y1 = self.area
        m = self.margin
        return (x0 - m <= q[:, 0]) & (q[:, 0] <= x1 + m) & (y0 - m <= q[:, 1]) & (q[:, 1] <= y1 + m)

    def _observe(self, t: float, pose, detections) -> np.ndarray:
        """The cycle's bookkeeping: tracker update, ageing, collection and coverage; the pose."""
        p = _check_pose(pose)
        if p.shape[0] < 3:
            raise ValueError(f"{type(self).__name__}: the pose needs a heading (x, y, psi)")
        self._poses.append((t, p.copy()))
        while t - self._poses[0][0] > 5.0:
            self._poses.pop(0)
        if detections:
            self.tracker.update(list(detections), self._pose_at)
        self.tracker.age(t, p)
        self.tracker.collect(t, p, self.r_z)
        if not self.tour_done and math.hypot(*(self.waypoints[self.k] - p[:2])) <= self.r_w:
            self.covered[self.k] = True
        if self.cover_range is not None and not self.tour_done:
            rest = np.arange(self.k, len(self.waypoints))
            vis, rng = self.tracker.in_view(self.waypoints[rest], p)
            self.covered[rest[vis & (rng <= self.cover_range)]] = True
        while not self.tour_done and self.covered[self.k]:
            lap = self.lap
            self.k, self.lap = next_waypoint(self.k, self.lap, len(self.waypoints), self.n_laps, self.loop)
            if self.lap != lap:  # a new lap: every waypoint to cover again
                self.covered[:] = False
        return p

    def _candidates(self, t: float) -> dict[str, np.ndarray]:
        """The confirmed tracks inside the area (plus margin)."""
        c = self.tracker.candidates(t)
        inside = self._inside(c["position"])
        return {k: v[inside] for k, v in c.items()}

    def _waypoint_or_done(self) -> GoalChoice:
        self._pursuit = -1
        if self.tour_done:
            return GoalChoice(None, "done", self.k)
        return GoalChoice(self.waypoints[self.k].copy(), "waypoint", self.k, self.k)

    def _pursue(self, c: dict[str, np.ndarray], i: int, t: float, p: np.ndarray) -> GoalChoice:
        self._pursuit = int(c["id"][i])
        goal = self._intercepts(c["position"][i : i + 1], c["velocity"][i : i + 1], c["velocity_cov"][i : i + 1], p)[0]
        return GoalChoice(goal, "track", self.k, self._pursuit, int(c["target"][i]))

    def update(self, t: float, pose, detections: list[Detection] = ()) -> GoalChoice:
        p = self._observe(t, pose, detections)
        c = self._candidates(t)
        if not len(c["id"]):
            return self._waypoint_or_done()
        q = c["position"]
        d = np.hypot(*(q - p[:2]).T)
        turn = np.abs(wrap_angle(np.arctan2(q[:, 1] - p[1], q[:, 0] - p[0]) - p[2]))
        cost = (d + self.turn_radius * turn) * np.where(c["id"] == self._pursuit, self.hysteresis, 1.0)
        return self._pursue(c, int(np.argmin(cost)), t, p)
