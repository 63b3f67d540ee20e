"""Multi-target tracking of floating targets, and the arbiter that uses its memory.

:class:`TargetTracker` keeps one world-frame constant-velocity Kalman filter (``filterpy``) per
target. Each detection's measurement noise comes from the projection geometry
(:func:`asvrl.perception.projection.water_covariance`: pixel error and hull pitch through the
back-projection, so it grows roughly with the squared range), rotated into the world with the
boat's heading. Detections of one image are associated with the tracks by gated Mahalanobis
distance, solved as an assignment problem (``scipy.optimize.linear_sum_assignment``). Tracks start
tentative and are confirmed after ``confirm_hits`` associated detections; they age only while
their prediction lies inside the camera's field of view, by the probability that the camera would
have seen them there, and are deleted when that expected-miss count passes a limit, when their
position becomes too uncertain, or on collection.

:class:`TrackingArbiter` chooses among the confirmed tracks by cost-to-go (distance plus turning),
with hysteresis, remembers targets that left the view and revisits them before resuming the tour,
and aims at the drifting target's predicted position.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import KalmanFilter
from scipy.optimize import linear_sum_assignment

from asvrl.geometry import world_to_body, wrap_angle
from asvrl.integration.arbiter import GoalChoice, _check_pose
from asvrl.integration.net import in_net
from asvrl.integration.waypoints import next_waypoint
from asvrl.perception.camera import CameraModel
from asvrl.perception.detection import Detection
from asvrl.perception.projection import miss_probability, water_covariance

__all__ = ["Track", "TargetTracker", "TrackingArbiter", "authors_detection_probability"]

#: chi-square 99 % quantile with 2 degrees of freedom: the association gate on d^2
GATE_CHI2_99 = 9.2103

_H = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]])  # state (x, vx, y, vy)


def authors_detection_probability(distance: np.ndarray) -> np.ndarray:
    """1 - the authors' miss model p_drop(d) = sigmoid(0.4 d - 3)^0.99."""
    import torch

    return 1.0 - miss_probability(torch.as_tensor(np.asarray(distance, dtype=np.float64))).numpy()


@dataclass
class Track:
    """One tracked target: its filter, status and bookkeeping."""

    id: int
    kf: KalmanFilter
    t: float  # time of the filter's state [s]
    hits: int = 1
    misses: float = 0.0  # expected misses while in view since the last hit
    confirmed: bool = False
    last_seen: float = 0.0
    target: int = -1  # ground truth of the last associated detection (evaluation only)

    def position(self, t: float | None = None) -> np.ndarray:
        """Predicted position at ``t`` (default: the filter's time), without changing the filter."""
        x = self.kf.x[:, 0]
        dt = 0.0 if t is None else max(0.0, t - self.t)
        return np.array([x[0] + x[1] * dt, x[2] + x[3] * dt])

    @property
    def velocity(self) -> np.ndarray:
        return np.array([self.kf.x[1, 0], self.kf.x[3, 0]])

    @property
    def position_std(self) -> float:
        """sqrt of the largest eigenvalue of the position covariance [m]."""
        p = self.kf.P[np.ix_([0, 2], [0, 2])]
        return float(math.sqrt(max(np.linalg.eigvalsh(p)[-1], 0.0)))


class TargetTracker:
    """World-frame constant-velocity Kalman tracks of floating targets.

    Args:
        camera: the calibrated camera (measurement noise and field of view).
        sigma_px: detector centroid error [px]; sigma_pitch_deg: unmodelled hull pitch [deg];
            floor: a noise floor for pose errors [m] (RTK position).
        accel_std: white-noise acceleration of the drift [m/s^2] (bottles change drift slowly).
        velocity_std: prior std of a new track's drift velocity [m/s].
        gate: Mahalanobis gate on d^2 (chi-square 2 dof; 9.21 = 99 %).
        confirm_hits: associated detections that confirm a tentative track.
        max_misses: a confirmed track is deleted after this many expected misses in view
            (a tentative one after ``tentative_misses``).
        max_position_std: delete a track whose position std exceeds this [m].
        max_range: the camera's detection range [m] (ageing only inside it).
        frame_rate: images per second (ageing per image the camera took while the track was in view).
        detection_probability: p_D(range) of the detector (default: 1 - the authors' miss model).
    """

    def __init__(self, camera: CameraModel | None = None, sigma_px: float = 4.0, sigma_pitch_deg: float = 1.0,
                 floor: float = 0.05, accel_std: float = 0.01, velocity_std: float = 0.1, gate: float = GATE_CHI2_99,
                 confirm_hits: int = 2, max_misses: float = 3.0, tentative_misses: float = 1.5,
                 max_position_std: float = 5.0, max_range: float = 15.0, frame_rate: float = 2.0,
                 detection_probability: Callable[[np.ndarray], np.ndarray] | None = None):  # fmt: skip
        for key, val in (("sigma_px", sigma_px), ("accel_std", accel_std), ("velocity_std", velocity_std),
                         ("gate", gate), ("max_misses", max_misses), ("tentative_misses", tentative_misses),
                         ("max_position_std", max_position_std), ("max_range", max_range), ("frame_rate", frame_rate)):  # fmt: skip
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"TargetTracker: {key} must be positive and finite, got {val}")
        for key, val in (("floor", floor), ("sigma_pitch_deg", sigma_pitch_deg)):
            if not (math.isfinite(val) and val >= 0):
                raise ValueError(f"TargetTracker: {key} must be finite and >= 0, got {val}")
        if confirm_hits < 1:
            raise ValueError(f"TargetTracker: confirm_hits must be >= 1, got {confirm_hits}")
        self.camera = camera if camera is not None else CameraModel()
        self.sigma_px, self.sigma_pitch_deg, self.floor = float(sigma_px), float(sigma_pitch_deg), float(floor)
        self.accel_std, self.velocity_std, self.gate = float(accel_std), float(velocity_std), float(gate)
        self.confirm_hits, self.max_misses, self.tentative_misses = (
            int(confirm_hits),
            float(max_misses),
            float(tentative_misses),
        )
        self.max_position_std, self.max_range, self.frame_rate = (
            float(max_position_std),
            float(max_range),
            float(frame_rate),
        )
        self.p_detect = detection_probability if detection_probability is not None else authors_detection_probability
        self.reset()

    def reset(self) -> None:
        self.tracks: list[Track] = []
        self._next_id = 0
        self._t_age: float | None = None
        self.deleted: list[tuple[float, int, str]] = []  # (t, id, reason)

    @property
    def confirmed(self) -> list[Track]:
        return [tr for tr in self.tracks if tr.confirmed]

    # ------------------------------------------------------------------ filter pieces
    def _predict(self, tr: Track, t: float) -> None:
        dt = t - tr.t
        if dt <= 0:
            return
        tr.kf.F = np.array([[1.0, dt, 0, 0], [0, 1.0, 0, 0], [0, 0, 1.0, dt], [0, 0, 0, 1.0]])
        tr.kf.Q = Q_discrete_white_noise(2, dt, self.accel_std**2, block_size=2)
        tr.kf.predict()
        tr.t = t

    def measurement_covariance(self, detections: list[Detection], pose) -> tuple[np.ndarray, np.ndarray]:
        """World-frame R [n, 2, 2] of detections seen from ``pose`` (x, y, psi), and validity."""
        px = np.array([d.pixel for d in detections], dtype=float).reshape(-1, 2)
        cov, ok = water_covariance(self.camera, px, self.sigma_px, self.sigma_pitch_deg, self.floor)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rot = np.array([[c, -s], [s, c]])
        return rot @ cov @ rot.T, ok

    def _new_track(self, z: np.ndarray, r: np.ndarray, t: float, target: int) -> Track:
        kf = KalmanFilter(dim_x=4, dim_z=2)
        kf.x = np.array([[z[0]], [0.0], [z[1]], [0.0]])
        p = np.zeros((4, 4))
        p[np.ix_([0, 2], [0, 2])] = r
        p[1, 1] = p[3, 3] = self.velocity_std**2
        kf.P, kf.H, kf.R = p, _H.copy(), r
        tr = Track(self._next_id, kf, t, last_seen=t, target=target, confirmed=self.confirm_hits <= 1)
        self._next_id += 1
        return tr

    # ------------------------------------------------------------------ public
    def update(self, detections: list[Detection], poses: Callable[[float], np.ndarray] | np.ndarray) -> list[int]:
        """Fuses detections (grouped by image ``stamp``; each needs ``world`` and ``pixel``).

        ``poses``: the boat pose (x, y, psi) the detections were placed with, or a function of
        the stamp giving it. Returns the track id each detection went to."""
        out: list[int] = []
        by_stamp: dict[float, list[Detection]] = {}
        for d in detections:
            if d.world is None or not all(map(math.isfinite, (*d.world, *d.pixel, d.stamp))):
                raise ValueError(f"TargetTracker: a detection needs finite world, pixel and stamp, got {d!r}")
            by_stamp.setdefault(float(d.stamp), []).append(d)
        for stamp in sorted(by_stamp):
            dets = by_stamp[stamp]
            pose = np.asarray(poses(stamp) if callable(poses) else poses, dtype=float)
            out += self._update_frame(stamp, dets, pose)
        return out

    def _update_frame(self, stamp: float, dets: list[Detection], pose: np.ndarray) -> list[int]:
        r_all, ok = self.measurement_covariance(dets, pose)
        z_all = np.array([d.world for d in dets], dtype=float)
        keep = np.flatnonzero(ok)
        for tr in self.tracks:
            self._predict(tr, stamp)
        cost = np.full((len(self.tracks), len(keep)), np.inf)
        for i, tr in enumerate(self.tracks):
            hp = _H @ tr.kf.P @ _H.T
            xp = _H @ tr.kf.x[:, 0]
            for j, k in enumerate(keep):
                s = hp + r_all[k]
                y = z_all[k] - xp
                d2 = float(y @ np.linalg.solve(s, y))
                if d2 <= self.gate:
                    cost[i, j] = d2
        assigned = {}
        if cost.size and np.isfinite(cost).any():
            big = 1e6
            rows, cols = linear_sum_assignment(np.where(np.isfinite(cost), cost, big))
            for i, j in zip(rows, cols):
                if np.isfinite(cost[i, j]):
                    assigned[j] = i
        ids = [-1] * len(dets)
        for j, k in enumerate(keep):
            d = dets[k]
            if j in assigned:
                tr = self.tracks[assigned[j]]
                tr.kf.update(z_all[k].reshape(2, 1), R=r_all[k])
                tr.hits += 1
                tr.misses = 0.0
                tr.last_seen = stamp
                tr.target = d.target
                tr.confirmed = tr.confirmed or tr.hits >= self.confirm_hits
            else:
                tr = self._new_track(z_all[k], r_all[k], stamp, d.target)
                self.tracks.append(tr)
            ids[k] = tr.id
        return ids

    def in_view(self, points: np.ndarray, pose) -> np.ndarray:
        """Which world points ``[n, 2]`` the camera sees from ``pose`` (and their ranges)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if not len(pts):
            return np.zeros(0, bool), np.zeros(0)
        bx, by = world_to_body(pts[:, 0] - pose[0], pts[:, 1] - pose[1], float(pose[2]))
        body = np.stack([np.asarray(bx), np.asarray(by)], 1)
        _, vis = self.camera.project_np(body)
        rng = np.hypot(body[:, 0], body[:, 1])
        return vis & (rng <= self.max_range), rng

    def age(self, t: float, pose) -> None:
        """Ages the tracks predicted inside the field of view from ``pose`` over (t_last, t], by
        the detection probability at their range and the frames the camera took meanwhile."""
        if self._t_age is None or t <= self._t_age:
            self._t_age = t if self._t_age is None else max(self._t_age, t)
            return
        frames = (t - self._t_age) * self.frame_rate
        self._t_age = t
        if not self.tracks:
            return
        pos = np.array([tr.position(t) for tr in self.tracks])
        vis, rng = self.in_view(pos, pose)
        pd = self.p_detect(rng)
        for tr, v, p in zip(self.tracks, vis, pd):
            # a detection still in the pipeline (it arrives within the latency) is not a miss
            if v and t - tr.last_seen > 1.0 / self.frame_rate:
                tr.misses += frames * float(p)
        for tr in list(self.tracks):
            limit = self.max_misses if tr.confirmed else self.tentative_misses
            if tr.misses >= limit:
                self._delete(tr, t, "unseen in view")
            elif tr.position_std > self.max_position_std:
                self._delete(tr, t, "too uncertain")

    def _delete(self, tr: Track, t: float, reason: str) -> None:
        self.tracks.remove(tr)
        self.deleted.append((t, tr.id, reason))

    def collect(self, t: float, pose, radius: float) -> list[int]:
        """Deletes (as collected) the tracks predicted within ``radius`` of the boat or inside its
        net opening (:data:`asvrl.integration.NET_OPENING`; ``pose`` is (x, y, psi))."""
        p = np.asarray(pose, dtype=float)
        if not self.tracks:
            return []
        pos = np.array([tr.position(t) for tr in self.tracks])
        hit = (np.hypot(*(pos - p[:2]).T) <= radius) | (in_net(p, pos) if p.shape[0] >= 3 else False)
        gone = [tr for tr, h in zip(self.tracks, hit) if h]
        for tr in gone:
            self._delete(tr, t, "collected")
        return [tr.id for tr in gone]


class TrackingArbiter:
    """Goal selection over confirmed tracks, with memory.

    Each cycle: fuse the new detections, age the tracks, delete those collected (within ``r_z``
    of the boat or inside its net opening: right after a capture the bottle is below the camera's
    view, where no miss could ever age its track), advance the tour within ``r_w``. If confirmed tracks lie inside the area (plus
    ``margin``), pursue the one with the least cost-to-go, distance plus ``turn_radius`` x the
    heading change it needs (a turn of angle a costs about a turning radius times a); the current
    pursuit's cost is scaled by ``hysteresis`` so that near-ties do not make the goal oscillate.
    Tracks that left the view stay candidates (memory), so they are revisited before the tour
    resumes. The goal is the track's position predicted ``lead`` seconds ahead, with ``lead`` the
    time to reach it at ``speed``, so the boat intercepts a drifting target. Otherwise: the next
    waypoint; after the last waypoint, ``"done"`` once no confirmed track is left.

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
        for key, val in (("r_z", r_z), ("r_w", r_w), ("speed", speed)):
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"TrackingArbiter: {key} must be positive and finite, got {val}")
        if not (math.isfinite(turn_radius) and turn_radius >= 0 and 0 < hysteresis <= 1 and margin >= 0):
            raise ValueError("TrackingArbiter: need turn_radius >= 0, 0 < hysteresis <= 1, margin >= 0")
        self.tracker = tracker if tracker is not None else TargetTracker()
        self.r_z, self.r_w, self.turn_radius, self.hysteresis = (
            float(r_z),
            float(r_w),
            float(turn_radius),
            float(hysteresis),
        )
        self.speed, self.margin = float(speed), float(margin)
        if cover_range is not None and not (math.isfinite(cover_range) and cover_range > 0):
            raise ValueError(f"TrackingArbiter: cover_range must be positive or None, got {cover_range}")
        self.cover_range, self.loop, self.max_lead = cover_range, loop, float(max_lead)
        self.reset(np.zeros((0, 2)))

    def params(self) -> dict[str, float]:
        t = self.tracker
        return {"r_z": self.r_z, "r_w": self.r_w, "turn_radius": self.turn_radius, "hysteresis": self.hysteresis,
                "speed": self.speed, "margin": self.margin, "cover_range": self.cover_range, "loop": self.loop, "sigma_px": t.sigma_px, "sigma_pitch_deg": t.sigma_pitch_deg,
                "accel_std": t.accel_std, "gate": t.gate, "confirm_hits": t.confirm_hits, "max_misses": t.max_misses}  # fmt: skip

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
        q = tr.position(t)
        v = tr.velocity
        pv = tr.kf.P[np.ix_([1, 3], [1, 3])]
        speed2 = float(v @ v)
        if speed2 <= 4.0 * float(np.trace(pv)) / 2.0:
            return q
        lead = min(math.hypot(*(q - pose[:2])) / self.speed, self.max_lead)
        return q + v * lead

    def _pose_at(self, stamp: float) -> np.ndarray:
        """The measured pose nearest to an image stamp (detections were placed with it)."""
        best = min(self._poses, key=lambda tp: abs(tp[0] - stamp))
        return best[1]

    def _inside(self, p: np.ndarray) -> bool:
        if self.area is None:
            return True
        x0, y0, x1, y1 = self.area
        m = self.margin
        return x0 - m <= p[0] <= x1 + m and y0 - m <= p[1] <= y1 + m

    def update(self, t: float, pose, detections: list[Detection] = ()) -> GoalChoice:
        p = _check_pose(pose)
        if p.shape[0] < 3:
            raise ValueError("TrackingArbiter: the pose needs a heading (x, y, psi)")
        self._poses.append((t, p.copy()))
        self._poses = [tp for tp in self._poses if t - tp[0] <= 5.0]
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
        best, best_cost = None, math.inf
        for tr in self.tracker.confirmed:
            q = tr.position(t)
            if not self._inside(q):
                continue
            d = math.hypot(*(q - p[:2]))
            turn = abs(wrap_angle(float(math.atan2(q[1] - p[1], q[0] - p[0]) - p[2])))
            cost = d + self.turn_radius * turn
            if tr.id == self._pursuit:
                cost *= self.hysteresis
            if cost < best_cost:
                best, best_cost = tr, cost
        if best is not None:
            self._pursuit = best.id
            goal = self.intercept(best, t, p)
            return GoalChoice(goal, "track", self.k, best.id, best.target)
        self._pursuit = -1
        if self.tour_done:
            return GoalChoice(None, "done", self.k)
        return GoalChoice(self.waypoints[self.k].copy(), "waypoint", self.k, self.k)
