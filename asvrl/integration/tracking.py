"""Multi-target tracking of floating targets.

:class:`TargetTracker` keeps one world-frame constant-velocity Kalman filter per target, all of
them as stacked NumPy arrays (state ``[n, 4]`` in the order x, vx, y, vy, covariance ``[n, 4, 4]``)
so that prediction, gating and update run for every track and detection at once; the equations
are filterpy's ``KalmanFilter`` (Joseph-form update; ``Q_discrete_white_noise`` process noise),
and a test holds the two to 1e-12. Each detection's measurement noise comes from the projection
geometry (:func:`asvrl.perception.projection.water_covariance`: pixel error and hull pitch
through the back-projection, so it grows roughly with the squared range), rotated into the world
with the boat's heading. Detections of one image are associated with the tracks by gated
Mahalanobis distance, solved as an assignment problem (``scipy.optimize.linear_sum_assignment``).
Tracks start tentative and are confirmed after ``confirm_hits`` associated detections; they age
only while their prediction lies inside the camera's field of view, by the probability that the
camera would have seen them there, and are deleted when that expected-miss count passes a limit,
when their position becomes too uncertain, or on collection (after ``collect_window`` seconds in
which a new detection of the same target revives the track: a near miss, not a capture).

The arbiters that use it: :class:`asvrl.integration.TrackingArbiter` (greedy, with memory) and
:class:`asvrl.integration.TourArbiter` (a re-planned tour).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from asvrl.geometry import world_to_body
from asvrl.integration.net import in_net
from asvrl.perception.camera import CameraModel
from asvrl.perception.detection import Detection
from asvrl.perception.projection import miss_probability, water_covariance

__all__ = ["Track", "TargetTracker", "authors_detection_probability", "GATE_CHI2_99"]

#: chi-square 99 % quantile with 2 degrees of freedom: the association gate on d^2
GATE_CHI2_99 = 9.2103

_POS = [0, 2]  # the measured components of the state (x, vx, y, vy)


def authors_detection_probability(distance: np.ndarray) -> np.ndarray:
    """1 - the authors' miss model p_drop(d) = sigmoid(0.4 d - 3)^0.99."""
    import torch

    return 1.0 - miss_probability(torch.as_tensor(np.asarray(distance, dtype=np.float64))).numpy()


def _max_eig_sqrt(p: np.ndarray) -> np.ndarray:
    """sqrt of the largest eigenvalue of symmetric 2 x 2 matrices ``[..., 2, 2]`` (closed form)."""
    a, b, c = p[..., 0, 0], 0.5 * (p[..., 0, 1] + p[..., 1, 0]), p[..., 1, 1]
    lam = 0.5 * (a + c) + np.sqrt((0.5 * (a - c)) ** 2 + b * b)
    return np.sqrt(np.maximum(lam, 0.0))


@dataclass(frozen=True)
class Track:
    """A snapshot of one tracked target: its filter state and bookkeeping.

    ``x``: state (x, vx, y, vy) at time ``t`` [m, m/s]; ``P``: its covariance; ``misses``:
    expected misses while in view since the last hit; ``target``: ground truth of the last
    associated detection (evaluation only); ``collected_at``: when the tracker took it for
    collected (NaN: not; such a track is not offered to the arbiters)."""

    id: int
    x: np.ndarray
    P: np.ndarray
    t: float
    hits: int = 1
    misses: float = 0.0
    confirmed: bool = False
    last_seen: float = 0.0
    target: int = -1
    collected_at: float = math.nan

    def position(self, t: float | None = None) -> np.ndarray:
        """Predicted position at ``t`` (default: the filter's time)."""
        dt = 0.0 if t is None else max(0.0, t - self.t)
        return np.array([self.x[0] + self.x[1] * dt, self.x[2] + self.x[3] * dt])

    @property
    def velocity(self) -> np.ndarray:
        return np.array([self.x[1], self.x[3]])

    @property
    def position_std(self) -> float:
        """sqrt of the largest eigenvalue of the position covariance [m]."""
        return float(_max_eig_sqrt(self.P[np.ix_(_POS, _POS)]))


_FIELDS = {"x": (4,), "P": (4, 4), "t": (), "id": (), "hits": (), "misses": (), "confirmed": (), "last_seen": (),
           "target": (), "collected_at": ()}  # fmt: skip
_DTYPES = {"id": np.int64, "hits": np.int64, "target": np.int64, "confirmed": bool}


class TargetTracker:
    """World-frame constant-velocity Kalman tracks of floating targets (all tracks as arrays).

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
        collect_window: a track taken for collected stays this long [s], hidden from the arbiters;
            a detection associated with it meanwhile revives it (counted in ``revived``: the boat
            passed the bottle without catching it, and it is pursued again at once instead of
            after a new confirmation). 0: deleted at once (the earlier behaviour).

    ``tracks`` gives :class:`Track` snapshots; the arrays behind them are private.
    """

    def __init__(self, camera: CameraModel | None = None, sigma_px: float = 4.0, sigma_pitch_deg: float = 1.0,
                 floor: float = 0.05, accel_std: float = 0.01, velocity_std: float = 0.1, gate: float = GATE_CHI2_99,
                 confirm_hits: int = 2, max_misses: float = 3.0, tentative_misses: float = 1.5,
                 max_position_std: float = 5.0, max_range: float = 15.0, frame_rate: float = 2.0,
                 detection_probability: Callable[[np.ndarray], np.ndarray] | None = None,
                 collect_window: float = 3.0):  # fmt: skip
        for key, val in (("sigma_px", sigma_px), ("accel_std", accel_std), ("velocity_std", velocity_std),
                         ("gate", gate), ("max_misses", max_misses), ("tentative_misses", tentative_misses),
                         ("max_position_std", max_position_std), ("max_range", max_range), ("frame_rate", frame_rate)):  # fmt: skip
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"TargetTracker: {key} must be positive and finite, got {val}")
        for key, val in (("floor", floor), ("sigma_pitch_deg", sigma_pitch_deg), ("collect_window", collect_window)):
            if not (math.isfinite(val) and val >= 0):
                raise ValueError(f"TargetTracker: {key} must be finite and >= 0, got {val}")
        if confirm_hits < 1:
            raise ValueError(f"TargetTracker: confirm_hits must be >= 1, got {confirm_hits}")
        self.camera = camera if camera is not None else CameraModel()
        self.sigma_px, self.sigma_pitch_deg, self.floor = float(sigma_px), float(sigma_pitch_deg), float(floor)
        self.accel_std, self.velocity_std, self.gate = float(accel_std), float(velocity_std), float(gate)
        self.confirm_hits, self.max_misses = int(confirm_hits), float(max_misses)
        self.tentative_misses, self.max_position_std = float(tentative_misses), float(max_position_std)
        self.max_range, self.frame_rate, self.collect_window = float(max_range), float(frame_rate), float(collect_window)
        self.p_detect = detection_probability if detection_probability is not None else authors_detection_probability
        self.reset()

    def reset(self) -> None:
        self._a = {k: np.zeros((0, *s), dtype=_DTYPES.get(k, float)) for k, s in _FIELDS.items()}
        self._next_id = 0
        self._t_age: float | None = None
        self.deleted: list[tuple[float, int, str, int]] = []  # (t, id, reason, ground-truth target)
        self.revived = 0

    def __len__(self) -> int:
        return len(self._a["id"])

    @property
    def tracks(self) -> list[Track]:
        """Every track (tentative, confirmed, taken for collected) as a snapshot."""
        a = self._a
        return [Track(int(a["id"][i]), a["x"][i].copy(), a["P"][i].copy(), float(a["t"][i]), int(a["hits"][i]),
                      float(a["misses"][i]), bool(a["confirmed"][i]), float(a["last_seen"][i]), int(a["target"][i]),
                      float(a["collected_at"][i])) for i in range(len(self))]  # fmt: skip

    @property
    def confirmed(self) -> list[Track]:
        """The confirmed tracks not taken for collected (what the arbiters may pursue)."""
        return [tr for tr in self.tracks if tr.confirmed and math.isnan(tr.collected_at)]

    def candidates(self, t: float) -> dict[str, np.ndarray]:
        """The confirmed tracks not taken for collected, as arrays: ``id``, ``target``,
        ``position`` [n, 2] predicted at ``t``, ``velocity`` [n, 2], ``velocity_cov`` [n, 2, 2]."""
        a = self._a
        m = a["confirmed"] & np.isnan(a["collected_at"])
        return {"id": a["id"][m], "target": a["target"][m], "position": self.positions(t)[m],
                "velocity": a["x"][m][:, [1, 3]], "velocity_cov": a["P"][m][:, [1, 3]][:, :, [1, 3]]}  # fmt: skip

    def positions(self, t: float) -> np.ndarray:
        """Every track's position predicted at ``t`` [n, 2], without changing the filters."""
        a = self._a
        dt = np.maximum(0.0, t - a["t"])[:, None]
        return a["x"][:, _POS] + a["x"][:, [1, 3]] * dt

    # ------------------------------------------------------------------ filter pieces
    def _predict(self, t: float) -> None:
        """Every filter forward to ``t`` (those already there unchanged): x = F x, P = F P F' + Q."""
        a = self._a
        dt = t - a["t"]
        rows = np.flatnonzero(dt > 0)
        if not len(rows):
            return
        d = dt[rows]
        f = np.broadcast_to(np.eye(4), (len(rows), 4, 4)).copy()
        f[:, 0, 1] = f[:, 2, 3] = d
        q = np.zeros((len(rows), 4, 4))
        var = self.accel_std**2
        for i in (0, 2):  # filterpy's Q_discrete_white_noise(2, dt, var, block_size=2), per axis
            q[:, i, i], q[:, i, i + 1] = 0.25 * d**4 * var, 0.5 * d**3 * var
            q[:, i + 1, i], q[:, i + 1, i + 1] = 0.5 * d**3 * var, d**2 * var
        a["x"][rows] = np.einsum("nij,nj->ni", f, a["x"][rows])
        a["P"][rows] = f @ a["P"][rows] @ np.swapaxes(f, 1, 2) + q
        a["t"][rows] = t

    def _kalman_update(self, rows: np.ndarray, z: np.ndarray, r: np.ndarray) -> None:
        """filterpy's update (Joseph form) of the filters ``rows`` with measurements ``z`` [k, 2], R [k, 2, 2]."""
        a = self._a
        x, p = a["x"][rows], a["P"][rows]
        pht = p[:, :, _POS]  # P H^T  [k, 4, 2]
        s = pht[:, _POS, :] + r
        k = pht @ np.linalg.inv(s)  # [k, 4, 2]
        y = z - x[:, _POS]
        a["x"][rows] = x + np.einsum("nij,nj->ni", k, y)
        kh = np.zeros((len(rows), 4, 4))
        kh[:, :, _POS] = k
        i_kh = np.eye(4) - kh
        a["P"][rows] = i_kh @ p @ np.swapaxes(i_kh, 1, 2) + k @ r @ np.swapaxes(k, 1, 2)

    def measurement_covariance(self, detections: list[Detection], pose) -> tuple[np.ndarray, np.ndarray]:
        """World-frame R [n, 2, 2] of detections seen from ``pose`` (x, y, psi), and validity."""
        px = np.array([d.pixel for d in detections], dtype=float).reshape(-1, 2)
        cov, ok = water_covariance(self.camera, px, self.sigma_px, self.sigma_pitch_deg, self.floor)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        rot = np.array([[c, -s], [s, c]])
        return rot @ cov @ rot.T, ok

    def _append(self, z: np.ndarray, r: np.ndarray, t: float, target: np.ndarray) -> np.ndarray:
        """New tentative tracks at measurements ``z`` [k, 2] with covariance ``r``; their ids."""
        k = len(z)
        x = np.zeros((k, 4))
        x[:, _POS] = z
        p = np.zeros((k, 4, 4))
        p[:, 0, 0], p[:, 0, 2], p[:, 2, 0], p[:, 2, 2] = r[:, 0, 0], r[:, 0, 1], r[:, 1, 0], r[:, 1, 1]
        p[:, 1, 1] = p[:, 3, 3] = self.velocity_std**2
        ids = np.arange(self._next_id, self._next_id + k)
        self._next_id += k
        new = {"x": x, "P": p, "t": np.full(k, t), "id": ids, "hits": np.ones(k, np.int64), "misses": np.zeros(k),
               "confirmed": np.full(k, self.confirm_hits <= 1), "last_seen": np.full(k, t),
               "target": np.asarray(target, np.int64), "collected_at": np.full(k, np.nan)}  # fmt: skip
        for key, val in new.items():
            self._a[key] = np.concatenate([self._a[key], val])
        return ids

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

    def _gate(self, z: np.ndarray, r: np.ndarray) -> np.ndarray:
        """Squared Mahalanobis distances [tracks, detections], inf outside the gate."""
        a = self._a
        hph = a["P"][:, _POS][:, :, _POS]
        s = hph[:, None] + r[None]  # [n, m, 2, 2]
        y = z[None] - a["x"][:, None, _POS]  # [n, m, 2]
        det = s[..., 0, 0] * s[..., 1, 1] - s[..., 0, 1] * s[..., 1, 0]
        d2 = (s[..., 1, 1] * y[..., 0] ** 2 - (s[..., 0, 1] + s[..., 1, 0]) * y[..., 0] * y[..., 1]
              + s[..., 0, 0] * y[..., 1] ** 2) / det  # fmt: skip
        return np.where(d2 <= self.gate, d2, np.inf)

    def _update_frame(self, stamp: float, dets: list[Detection], pose: np.ndarray) -> list[int]:
        r_all, ok = self.measurement_covariance(dets, pose)
        keep = np.flatnonzero(ok)
        z, r = np.array([d.world for d in dets], dtype=float)[keep], r_all[keep]
        truth = np.array([d.target for d in dets], dtype=np.int64)[keep]
        self._predict(stamp)
        cost = self._gate(z, r) if len(self) and len(keep) else np.zeros((len(self), len(keep)))
        rows = cols = np.zeros(0, np.int64)
        if cost.size and np.isfinite(cost).any():
            rows, cols = linear_sum_assignment(np.where(np.isfinite(cost), cost, 1e6))
            good = np.isfinite(cost[rows, cols])
            rows, cols = rows[good], cols[good]
        a = self._a
        ids = np.full(len(dets), -1, np.int64)
        if len(rows):
            self._kalman_update(rows, z[cols], r[cols])
            a["hits"][rows] += 1
            a["misses"][rows] = 0.0
            a["last_seen"][rows] = stamp
            a["target"][rows] = truth[cols]
            a["confirmed"][rows] |= a["hits"][rows] >= self.confirm_hits
            back = ~np.isnan(a["collected_at"][rows])  # seen again after being taken for collected
            self.revived += int(back.sum())
            a["collected_at"][rows[back]] = np.nan
            ids[keep[cols]] = a["id"][rows]
        fresh = np.setdiff1d(np.arange(len(keep)), cols)
        if len(fresh):
            ids[keep[fresh]] = self._append(z[fresh], r[fresh], stamp, truth[fresh])
        return [int(i) for i in ids]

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
        the detection probability at their range and the frames the camera took meanwhile; ends
        the collection window of the tracks taken for collected."""
        if self._t_age is None or t <= self._t_age:
            self._t_age = t if self._t_age is None else max(self._t_age, t)
            return
        frames = (t - self._t_age) * self.frame_rate
        self._t_age = t
        if not len(self):
            return
        a = self._a
        vis, rng = self.in_view(self.positions(t), pose)
        # a detection still in the pipeline (it arrives within the latency) is not a miss
        vis &= t - a["last_seen"] > 1.0 / self.frame_rate
        if vis.any():
            a["misses"][vis] += frames * np.asarray(self.p_detect(rng[vis]), dtype=float)
        limit = np.where(a["confirmed"], self.max_misses, self.tentative_misses)
        self._delete(a["misses"] >= limit, t, "unseen in view")
        self._delete(_max_eig_sqrt(self._a["P"][:, _POS][:, :, _POS]) > self.max_position_std, t, "too uncertain")
        self._delete(t - self._a["collected_at"] >= self.collect_window, t, "collected")  # NaN compares False

    def _delete(self, mask: np.ndarray, t: float, reason: str) -> None:
        if not mask.any():
            return
        a = self._a
        self.deleted += [(t, int(i), reason, int(g)) for i, g in zip(a["id"][mask], a["target"][mask])]
        self._a = {k: v[~mask] for k, v in a.items()}

    def collect(self, t: float, pose, radius: float) -> list[int]:
        """Takes for collected the tracks predicted within ``radius`` of the boat or inside its
        net opening (:data:`asvrl.integration.NET_OPENING`; ``pose`` is (x, y, psi)): deleted at
        once, or after ``collect_window``. Returns their ids."""
        p = np.asarray(pose, dtype=float)
        if not len(self):
            return []
        pos = self.positions(t)
        hit = (np.hypot(*(pos - p[:2]).T) <= radius) | (in_net(p, pos) if p.shape[0] >= 3 else False)
        hit &= np.isnan(self._a["collected_at"])
        ids = [int(i) for i in self._a["id"][hit]]
        if self.collect_window > 0:
            self._a["collected_at"][hit] = t
        else:
            self._delete(hit, t, "collected")
        return ids

