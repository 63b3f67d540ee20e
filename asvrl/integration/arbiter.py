"""Goal arbitration between the coverage tour and the detections: the paper's memoryless mu.

At time t, with k the index of the next waypoint and Z_t the *active* detections (world points
younger than ``tau_max``): a detection is removed on collection when ||p - z|| <= r_z; the
waypoint is marked visited (k advances) when ||p - w_k|| <= r_w; the eligible detections are
E_t = {z in Z_t : ||z - w_k|| <= r_d}; the goal is argmin_{z in E_t} ||p - z|| if E_t is not
empty, else w_k (paper, section "Integration").

The paper gives no values. The defaults follow the authors' field code where it has one:
``r_w = 1.5`` m (their waypoint publisher's distance threshold), ``tau_max = 5`` s (their waypoint
publisher hands the goal back to the tour 5 s after the last detection goal), ``r_d = 5`` m (their
goal publisher's maximum goal distance, 5 m, which is also the lane spacing, so every point of the
area is within r_d of a waypoint); ``r_z = 0.3`` m is the half-width of the net opening between
the hulls (:data:`asvrl.integration.mission.NET_OPENING`): a detection that close to the boat's
centre lies inside the net's width.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from asvrl.integration.waypoints import next_waypoint
from asvrl.perception.detection import Detection

__all__ = ["GoalChoice", "NearestEligibleArbiter"]


@dataclass(frozen=True)
class GoalChoice:
    """One arbitration cycle's output.

    Attributes:
        goal: the point goal (x, y) in the world, or ``None`` when the tour is over and nothing is
            left to pursue (the mission ends).
        source: ``"detection"``, ``"track"``, ``"waypoint"`` or ``"done"``.
        waypoint_index: k, the next waypoint (== number of waypoints once the tour is over).
        ident: the waypoint index, the track id, or -1 for a memoryless detection.
        target: the programmed target behind the chosen detection (simulation ground truth, for
            the evaluation's bookkeeping only; -1 when unknown or a waypoint).
    """

    goal: np.ndarray | None
    source: str
    waypoint_index: int
    ident: int = -1
    target: int = -1


def _check_pose(pose) -> np.ndarray:
    p = np.asarray(pose, dtype=float).reshape(-1)
    if p.shape[0] < 2 or not np.all(np.isfinite(p[:2])):
        raise ValueError(f"arbiter: the boat position must be finite (x, y[, psi]), got {pose!r}")
    return p


class NearestEligibleArbiter:
    """The paper's goal selection mu, exactly; memoryless apart from the active detections.

    Args:
        tau_max: detection lifetime [s]. r_z: collection radius [m]. r_w: waypoint radius [m].
        r_d: eligibility radius around the current waypoint [m].
        loop: start the tour again after its last waypoint (the authors' waypoint publisher wraps
            around). Otherwise the tour ends there: detections eligible around the last waypoint
            are still pursued, then the arbiter answers ``"done"`` and the mission ends.

    Call :meth:`reset` with the waypoints, then :meth:`update` once per control cycle with the
    measured pose and the detections that arrived since the last call (their ``world`` and
    ``stamp`` are used).
    """

    name = "paper"

    def __init__(self, tau_max: float = 5.0, r_z: float = 0.3, r_w: float = 1.5, r_d: float = 5.0, loop: bool = False):
        for key, val in (("tau_max", tau_max), ("r_z", r_z), ("r_w", r_w), ("r_d", r_d)):
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"NearestEligibleArbiter: {key} must be positive and finite, got {val}")
        self.tau_max, self.r_z, self.r_w, self.r_d, self.loop = float(tau_max), float(r_z), float(r_w), float(r_d), loop
        self.waypoints = np.zeros((0, 2))
        self.reset(np.zeros((0, 2)))

    def params(self) -> dict[str, float]:
        return {"tau_max": self.tau_max, "r_z": self.r_z, "r_w": self.r_w, "r_d": self.r_d, "loop": self.loop}

    def reset(self, waypoints, area=None, laps: int = 1) -> None:
        """Starts a tour of ``laps`` rounds of ``waypoints`` (``area`` is accepted for a common
        interface; mu does not use it)."""
        w = np.asarray(waypoints, dtype=float).reshape(-1, 2)
        if not np.all(np.isfinite(w)):
            raise ValueError("arbiter: waypoints must be finite")
        if int(laps) < 1:
            raise ValueError(f"arbiter: laps must be >= 1, got {laps}")
        self.waypoints = w
        self.k = 0
        self.lap, self.n_laps = 0, int(laps)
        self._z = np.zeros((0, 2))  # active detections, world (x, y)
        self._stamp = np.zeros(0)
        self._target = np.zeros(0, dtype=int)
        self.collected = 0  # detections removed on collection

    @property
    def active(self) -> np.ndarray:
        """The active detections Z_t, world (x, y) [n, 2]."""
        return self._z.copy()

    @property
    def tour_done(self) -> bool:
        return self.k >= len(self.waypoints)

    def add(self, detections: list[Detection]) -> None:
        """Adds detections (each needs ``world``; non-finite ones raise)."""
        if not detections:
            return
        xy = []
        for d in detections:
            if d.world is None or not (math.isfinite(d.world[0]) and math.isfinite(d.world[1])):
                raise ValueError(f"arbiter: a detection needs a finite world position, got {d.world!r}")
            if not math.isfinite(d.stamp):
                raise ValueError(f"arbiter: a detection needs a finite stamp, got {d.stamp!r}")
            xy.append(d.world)
        self._z = np.concatenate([self._z, np.asarray(xy, dtype=float)])
        self._stamp = np.concatenate([self._stamp, [float(d.stamp) for d in detections]])
        self._target = np.concatenate([self._target, [int(d.target) for d in detections]])

    def _keep(self, mask: np.ndarray) -> None:
        self._z, self._stamp, self._target = self._z[mask], self._stamp[mask], self._target[mask]

    def update(self, t: float, pose, detections: list[Detection] = ()) -> GoalChoice:
        p = _check_pose(pose)[:2]
        self.add(list(detections))
        self._keep(t - self._stamp <= self.tau_max + 1e-9)  # Z_t: younger than tau_max
        near = np.hypot(*(self._z - p).T) <= self.r_z if len(self._z) else np.zeros(0, bool)
        self.collected += int(near.sum())
        self._keep(~near)  # removed on collection
        if not self.tour_done and math.hypot(*(self.waypoints[self.k] - p)) <= self.r_w:
            self.k, self.lap = next_waypoint(self.k, self.lap, len(self.waypoints), self.n_laps, self.loop)  # w_k visited
        if not len(self.waypoints):
            return GoalChoice(None, "done", self.k)
        # after the last waypoint the eligibility region stays around it until nothing is left there
        w = self.waypoints[min(self.k, len(self.waypoints) - 1)]
        if len(self._z):
            eligible = np.flatnonzero(np.hypot(*(self._z - w).T) <= self.r_d)
            if len(eligible):
                i = eligible[np.argmin(np.hypot(*(self._z[eligible] - p).T))]
                return GoalChoice(self._z[i].copy(), "detection", self.k, -1, int(self._target[i]))
        if self.tour_done:
            return GoalChoice(None, "done", self.k)
        return GoalChoice(w.copy(), "waypoint", self.k, self.k)
