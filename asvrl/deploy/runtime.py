"""The onboard runtime: timestamped poses and detections in, thruster commands out, safely.

:class:`OnboardController` runs the bundle (:func:`asvrl.deploy.export_bundle`): it keeps a pose
history so that each detection is placed in the world with the pose *at its image time* (latency
compensation: roll and pitch at that time go into the back-projection too), runs the arbiter and
the controller at each :meth:`~OnboardController.tick`, and applies the onboard safety rules:

* a pose older than ``pose_timeout`` (1 s), or newer than the clock by as much (a frozen or skewed
  clock), gives zero thrust;
* non-finite or malformed input is rejected with a logged reason (``rejections``), as are
  out-of-order poses and detections for which no pose at the image time is known (a detection
  newer than the last pose waits, up to ``pose_timeout``, for the pose that follows it);
* commands are always finite and within [-1, 1];
* a bundle whose policy reads range beams (its manifest's ``ranges``) takes scans through
  :meth:`~OnboardController.on_scan` (MAVLink ``OBSTACLE_DISTANCE``, ROS ``LaserScan``: see
  :mod:`asvrl.geometry.scans`); a missing scan, or one older than ``pose_timeout``, gives zero
  thrust like a stale pose, and the scans' non-finite readings are counted (``range_counts``);
* a goal not reached within ``goal_timeout`` is dropped: a detection goal is forgotten and its
  spot ignored for that long, a waypoint is skipped;
* the tour position is saved to ``state_path`` (atomically) so that a restarted runtime resumes
  the mission where it was.

It knows no transport and no clock of its own: the clock is injected (``clock()`` -> seconds on
the same time base as the message stamps). :class:`Heartbeat` re-sends the latest command on a
thread so that the stream is never silent for longer than its period, whatever the tick does (the
Kingfisher's MCU stops the thrusters after 0.1 s without a command; at 40 Hz a late thread still
leaves margin); a command older than ``stale_s`` is replaced by zero.
"""

from __future__ import annotations

import json
import logging
import math
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from asvrl.deploy.bundle import SOURCE_DETECTION, SOURCE_DONE, load_bundle
from asvrl.deploy.contract import TimingContract, TimingMonitor
from asvrl.perception.pipeline import PoseHistory

__all__ = ["OnboardController", "Heartbeat"]

LOG = logging.getLogger("asvrl.runtime")
LOG.addHandler(logging.NullHandler())  # a library: the application decides where warnings go


class OnboardController:
    """The boat's control loop around a bundle.

    Args:
        bundle: a bundle directory, or ``(modules, manifest)`` from :func:`load_bundle`.
        waypoints: the coverage tour ``[K, 2]`` (world). laps: rounds of it.
        clock: ``() -> float`` seconds, on the stamps' time base (default ``time.monotonic``).
        pose_timeout: the latest pose must be at most this old (and not this far ahead) [s].
        goal_timeout: a goal pursued this long without being reached is dropped [s].
        max_detections: detections per arbitration cycle (the arbiter's padded input size).
        history_s: pose history kept for latency compensation [s].
        state_path: where the tour position is saved and resumed from (``None``: not saved).
        control_period: how often the host calls :meth:`tick` [s]; pose_rate_hz: how often the
            localization publishes (``None``: not stated). Held to the bundle's timing contract
            (:class:`~asvrl.deploy.contract.TimingContract`, the manifest's ``timing``): a host that
            cannot meet it is refused at start (``ValueError`` naming each reason); at run time
            ``timing`` (a :class:`~asvrl.deploy.contract.TimingMonitor`) counts what breaks it.
    """

    def __init__(self, bundle, waypoints, laps: int = 1, clock: Callable[[], float] = time.monotonic,
                 pose_timeout: float = 1.0, goal_timeout: float = 60.0, max_detections: int = 16,
                 history_s: float = 5.0, state_path: str | Path | None = None, control_period: float = 0.1,
                 pose_rate_hz: float | None = None):  # fmt: skip
        for key, val in (("pose_timeout", pose_timeout), ("goal_timeout", goal_timeout), ("history_s", history_s)):
            if isinstance(val, bool) or not isinstance(val, (int, float)) or not (math.isfinite(val) and val > 0):
                raise ValueError(f"OnboardController: {key} must be positive and finite, got {val!r}")
        if isinstance(max_detections, bool) or not isinstance(max_detections, int) or max_detections < 1:
            raise ValueError(f"OnboardController: max_detections must be an integer >= 1, got {max_detections!r}")
        if isinstance(laps, bool) or not isinstance(laps, int) or laps < 1:
            raise ValueError(f"OnboardController: laps must be an integer >= 1, got {laps!r}")
        for key, val in (("control_period", control_period), ("pose_rate_hz", pose_rate_hz)):
            if val is not None and (isinstance(val, bool) or not isinstance(val, (int, float)) or not (math.isfinite(val) and val > 0)):
                raise ValueError(f"OnboardController: {key} must be positive and finite, got {val!r}")
        mods, manifest = load_bundle(bundle) if isinstance(bundle, (str, Path)) else bundle
        contract = TimingContract.from_dict(manifest["timing"]) if "timing" in manifest else TimingContract()
        unmet = contract.check_host(float(control_period), float(pose_timeout), pose_rate_hz)
        if unmet:
            raise ValueError("OnboardController: this host cannot meet the bundle's timing contract: " + "; ".join(unmet))
        self.timing = TimingMonitor(contract)
        self.controller, self.perception, self.arbiter = mods["controller"], mods["perception"], mods["arbiter"]
        self.manifest = manifest
        w = np.asarray(waypoints, dtype=np.float64).reshape(-1, 2)
        if not np.all(np.isfinite(w)):
            raise ValueError("OnboardController: waypoints must be finite")
        self.waypoints, self.laps = torch.tensor(w), int(laps)
        self.clock, self.pose_timeout, self.goal_timeout = clock, float(pose_timeout), float(goal_timeout)
        self.max_detections, self.history_s = int(max_detections), float(history_s)
        self.state_path = Path(state_path) if state_path is not None else None
        self.poses = PoseHistory(horizon_s=history_s)  # (x, y, psi, roll, pitch) for latency compensation
        self._velocity = np.zeros(3)  # the latest body velocity (u, v, r)
        self._ahead: float | None = None  # the stamp of a pose refused as ahead of the clock, since the last accepted
        mem = self.arbiter.initial_state()
        self._mem, self._tour = tuple(mem[:3]), mem[3]
        self._pending: list[tuple[float, np.ndarray]] = []  # world detections (stamp, xy)
        self._waiting: list[tuple[float, np.ndarray]] = []  # pixel detections newer than the last pose
        self._banned: list[tuple[np.ndarray, float]] = []  # (xy, until): goals dropped on timeout
        self.prev = np.zeros(2)
        self.command = np.zeros(2)
        self.goal, self.source = None, None
        self._goal_since: float | None = None
        self._goal_key = None
        self.rejections: list[tuple[float, str]] = []
        self.ranges_spec = manifest.get("ranges")  # None: the paper's 8 inputs
        self._scan: tuple[float, np.ndarray] | None = None  # (stamp, beams [m])
        self.range_counts = {"nan": 0, "+inf": 0, "-inf": 0, "blind": 0}
        self.mission_done = False
        self.ticks = 0
        self.warmup()
        if self.state_path is not None and self.state_path.is_file():
            self._resume(self.state_path)

    def _resume(self, path: Path) -> None:
        """The tour position from a state file; a corrupt or impossible one is set aside (renamed
        ``<name>.corrupt``) with a warning, and the mission starts from the first waypoint."""
        try:
            s = json.loads(path.read_text())
            k, lap = s["k"], s["lap"]
            ok = all(isinstance(v, int) and not isinstance(v, bool) for v in (k, lap))
            if not (ok and 0 <= k <= len(self.waypoints) and 0 <= lap < self.laps):
                raise ValueError(f"k = {k!r}, lap = {lap!r} is not a position of this tour")
        except (ValueError, KeyError, TypeError) as e:
            aside = path.with_name(path.name + ".corrupt")
            path.replace(aside)
            LOG.warning("state file %s unusable (%s): set aside as %s; starting from the first waypoint", path, e, aside)
            self.rejections.append((self._now(), f"state file unusable: {e}"))
            return
        self._tour = torch.tensor([k, lap], dtype=torch.long)
        LOG.info("resumed the tour at waypoint %d, lap %d", k, lap)

    def warmup(self, calls: int = 3) -> None:
        """Runs each module on dummy inputs so that TorchScript's profiling and optimisation
        passes (the first calls, up to ~100 ms) happen before the mission, not inside a tick."""
        z3, z2 = torch.zeros(1, 3), torch.zeros(1, 2)
        mem = self.arbiter.initial_state()
        n = self.max_detections
        beams = () if self.ranges_spec is None else (torch.full((1, self.ranges_spec["num_beams"]),
                                                                float(self.ranges_spec["max_range"])),)  # fmt: skip
        for _ in range(calls):
            with torch.no_grad():
                self.controller(z3, z3, z2 + 1.0, z2, *beams)
                self.perception(torch.tensor([[600.0, 500.0]], dtype=torch.float64), 0.0, 0.0)
                self.arbiter(0.0, torch.zeros(3, dtype=torch.float64), torch.zeros(n, 2, dtype=torch.float64),
                             torch.zeros(n, dtype=torch.float64), torch.zeros(n, dtype=torch.bool), *mem[:3], mem[3],
                             self.waypoints, self.laps)  # fmt: skip

    # ------------------------------------------------------------------ inputs
    def _reject(self, why: str) -> bool:
        now = self._now()
        self.rejections.append((now, why))
        LOG.warning("rejected: %s", why)
        return False

    def _now(self) -> float:
        try:
            return float(self.clock())
        except Exception:  # a broken clock is a fault like any other
            return math.nan

    def on_pose(self, stamp: float, pose, velocity, attitude=(0.0, 0.0)) -> bool:
        """A localization sample: pose (x, y, psi), body velocity (u, v, r), (roll, pitch)."""
        try:
            v = np.concatenate([np.asarray(pose, float).reshape(3), np.asarray(velocity, float).reshape(3),
                                np.asarray(attitude, float).reshape(2)])  # fmt: skip
            stamp = float(stamp)
        except (TypeError, ValueError) as e:
            return self._reject(f"malformed pose: {e}")
        if not (math.isfinite(stamp) and np.all(np.isfinite(v))):
            return self._reject(f"non-finite pose at stamp {stamp}")
        now = self._now()
        if math.isfinite(now) and stamp > now + self.pose_timeout:  # never the reference for ordering
            self._ahead = stamp if self._ahead is None else max(self._ahead, stamp)  # the clock is suspect: tick stops
            return self._reject(f"pose stamp {stamp:.3f} ahead of the clock ({now:.3f})")
        last = self.last_pose_stamp
        if last is not None and stamp <= last:
            return self._reject(f"pose stamp {stamp:.3f} not after the last ({last:.3f})")
        self.poses.add(stamp, v[0:3], v[6:8])
        self._velocity, self._ahead = v[3:6], None
        waiting, self._waiting = self._waiting, []
        for st, px in waiting:  # detections newer than the last pose: placed now that one follows
            if st <= stamp:
                self._place(st, px)
            else:
                self._waiting.append((st, px))
        return True

    def on_scan(self, stamp: float, scan) -> bool:
        """A range scan (:class:`~asvrl.geometry.scans.RangeScan`) taken at ``stamp`` [s, the
        clock's time base]: resampled to the policy's beams (conservatively, REP 117) and kept as
        the latest. Refused (False, logged): no beams in the bundle, a non-finite stamp, one not
        after the last scan's."""
        from asvrl.geometry.scans import RangeScan, beams_from_scan

        if self.ranges_spec is None:
            return self._reject("a range scan, but the bundle's policy reads no beams")
        if not isinstance(scan, RangeScan) or not (isinstance(stamp, (int, float)) and math.isfinite(stamp)):
            return self._reject("a range scan needs a finite stamp and a RangeScan")
        if self._scan is not None and stamp <= self._scan[0]:
            return self._reject(f"range scan at {stamp:.3f} not after the last one ({self._scan[0]:.3f})")
        beams, counts = beams_from_scan(scan, self.ranges_spec["angles_rad"], float(self.ranges_spec["max_range"]))
        for k in self.range_counts:
            self.range_counts[k] += counts.get(k, 0)
        self._scan = (float(stamp), beams)
        return True

    @property
    def last_pose_stamp(self) -> float | None:
        """The stamp of the latest accepted pose (``None`` before the first)."""
        try:
            return self.poses.latest()[0]
        except LookupError:
            return None

    def on_detections(self, stamp: float, pixels) -> bool:
        """Pixel detections [N, 2] of the image taken at ``stamp`` (may arrive late or out of order)."""
        try:
            px = np.asarray(pixels, dtype=np.float64).reshape(-1, 2)
            stamp = float(stamp)
        except (TypeError, ValueError) as e:
            return self._reject(f"malformed detections: {e}")
        if not (math.isfinite(stamp) and np.all(np.isfinite(px))):
            return self._reject(f"non-finite detections at stamp {stamp}")
        if not len(px):
            return True
        now = self._now()
        if math.isfinite(now):
            self.timing.detection(now - stamp)
        last = self.last_pose_stamp
        if last is not None and last < stamp <= last + self.pose_timeout:
            self._waiting.append((stamp, px))  # the pose of the image time has not arrived yet
            return True
        return self._place(stamp, px)

    def _place(self, stamp: float, px: np.ndarray) -> bool:
        try:
            p = self.poses.at(stamp)  # (x, y, psi, roll, pitch) at the image time
        except LookupError as e:
            return self._reject(f"no pose at the image time {stamp:.3f} ({e})")
        xy, ok = self.perception(torch.from_numpy(px), float(p[3]), float(p[4]))
        xy, ok = xy.numpy(), ok.numpy()
        c, s = math.cos(p[2]), math.sin(p[2])
        for (bx, by), valid in zip(xy, ok):
            if valid:
                self._pending.append((stamp, np.array([p[0] + c * bx - s * by, p[1] + s * bx + c * by])))
        return True

    # ------------------------------------------------------------------ the loop
    def _zero(self, why: str | None = None) -> np.ndarray:
        if why is not None and (not self.rejections or self.rejections[-1][1] != why):
            self.rejections.append((self._now(), why))
            LOG.warning("zero thrust: %s", why)
        self.command = np.zeros(2)
        self.prev = np.zeros(2)
        return self.command.copy()

    def _save_state(self) -> None:
        if self.state_path is None:
            return
        tmp = self.state_path.with_suffix(".tmp")
        tmp.write_text(json.dumps({"k": int(self._tour[0]), "lap": int(self._tour[1])}))
        tmp.replace(self.state_path)

    def _arbitrate(self, now: float, pose: np.ndarray) -> tuple[torch.Tensor, int]:
        self._banned = [(b, until) for b, until in self._banned if until > now]
        dets = [(st, xy) for st, xy in self._pending if not any(np.hypot(*(xy - b)) < 1.0 for b, _ in self._banned)]
        self._pending = []
        if len(dets) > self.max_detections:
            LOG.warning("%d detections in one cycle: the newest %d kept", len(dets), self.max_detections)
            dets = sorted(dets, key=lambda d: d[0])[-self.max_detections :]
        n = self.max_detections
        det_xy, det_st, det_ok = torch.zeros(n, 2, dtype=torch.float64), torch.zeros(n, dtype=torch.float64), torch.zeros(n, dtype=torch.bool)
        for i, (st, xy) in enumerate(dets):
            det_xy[i], det_st[i], det_ok[i] = torch.from_numpy(xy), st, True
        before = self._tour.clone()
        goal, source, m_xy, m_st, m_ok, self._tour = self.arbiter(now, torch.from_numpy(pose[:3].copy()), det_xy, det_st,
                                                                  det_ok, *self._mem, self._tour, self.waypoints,
                                                                  self.laps)  # fmt: skip
        self._mem = (m_xy, m_st, m_ok)
        if not torch.equal(before, self._tour):
            self._save_state()
        return goal, int(source)

    def _check_goal_timeout(self, now: float, goal: torch.Tensor, source: int) -> bool:
        """True when the goal timed out (and was dropped)."""
        key = (source, int(self._tour[0]) if source != SOURCE_DETECTION else None)
        same = (self._goal_key == key and self.goal is not None and goal is not None
                and (source != SOURCE_DETECTION or float(torch.hypot(*(goal - torch.from_numpy(self.goal)))) < 1.0))  # fmt: skip
        if not same:
            self._goal_key, self._goal_since = key, now
            return False
        if now - self._goal_since <= self.goal_timeout:
            return False
        if source == SOURCE_DETECTION:
            g = goal.numpy()
            self._banned.append((g.copy(), now + self.goal_timeout))
            m_xy, m_st, m_ok = self._mem
            near = torch.hypot(m_xy[:, 0] - g[0], m_xy[:, 1] - g[1]) < 1.0
            self._mem = (m_xy, m_st, m_ok & ~near)
            LOG.warning("detection goal (%.1f, %.1f) not reached in %.0f s: dropped", g[0], g[1], self.goal_timeout)
        else:
            self._tour = self._tour.clone()
            self._tour[0] += 1
            self._save_state()
            LOG.warning("waypoint not reached in %.0f s: skipped", self.goal_timeout)
        self._goal_key = None
        return True

    def tick(self) -> np.ndarray:
        """One control cycle (call it at 10 Hz): the command to send, always finite in [-1, 1]."""
        self.ticks += 1
        now = self._now()
        if not math.isfinite(now):
            return self._zero("the clock gives no finite time")
        self.timing.tick(now)
        for st, _ in [w for w in self._waiting if now - w[0] > self.pose_timeout]:
            self._reject(f"no pose after the image time {st:.3f} within {self.pose_timeout} s")
        self._waiting = [w for w in self._waiting if now - w[0] <= self.pose_timeout]
        last = self.last_pose_stamp
        if last is None:
            return self._zero("no pose yet")
        age = now - last
        self.timing.pose_age(age)
        if age > self.pose_timeout:
            return self._zero(f"pose {age:.2f} s old")
        if age < -self.pose_timeout:
            return self._zero(f"pose {-age:.2f} s ahead of the clock (frozen or skewed clock)")
        if self._ahead is not None and self._ahead - now > self.pose_timeout:
            # a frozen clock: the poses beyond it are refused, so the last accepted one, within the
            # timeout of the clock, grows old unseen; the pose that ran ahead says so
            return self._zero(f"pose {self._ahead - now:.2f} s ahead of the clock (frozen or skewed clock)")
        pose = np.concatenate([self.poses.latest()[1][:3], self._velocity])  # (x, y, psi, u, v, r)
        goal, source = self._arbitrate(now, pose)
        if source != SOURCE_DONE and self._check_goal_timeout(now, goal, source):
            goal, source = self._arbitrate(now, pose)
        self.source = source
        if source == SOURCE_DONE:
            self.mission_done, self.goal = True, None
            return self._zero()
        self.goal = goal.numpy().copy()
        args = (torch.from_numpy(pose[None, 0:3].copy()), torch.from_numpy(pose[None, 3:6].copy()), goal.view(1, 2),
                torch.from_numpy(self.prev.reshape(1, 2).copy()))  # fmt: skip
        if self.ranges_spec is not None:  # a policy with beams: a fresh scan, or no thrust
            if self._scan is None:
                return self._zero("no range scan yet")
            scan_age = now - self._scan[0]
            if abs(scan_age) > self.pose_timeout:
                return self._zero(f"range scan {scan_age:.2f} s old" if scan_age > 0 else
                                  f"range scan {-scan_age:.2f} s ahead of the clock")  # fmt: skip
            args = (*args, torch.from_numpy(self._scan[1][None].astype(np.float32)))
        with torch.no_grad():
            if hasattr(self.controller, "checked"):  # bundles since the policy output is checked inside
                cmd, failed = self.controller.checked(*args)
                if bool(failed.any()):
                    return self._zero("the policy gave a non-finite command")
            else:
                cmd = self.controller(*args)
        cmd = cmd.view(2).double().numpy()
        if not np.all(np.isfinite(cmd)):
            return self._zero("the controller gave a non-finite command")
        self.command = np.clip(cmd, -1.0, 1.0)
        self.timing.command(self.command - self.prev)
        self.prev = self.command.copy()
        return self.command.copy()


class Heartbeat:
    """Sends the latest command every ``period`` seconds on a thread (proof of life).

    ``send(command, seq)`` is the transport. :meth:`set` updates the command; if it has not been
    updated for ``stale_s`` on ``clock`` (the control loop stalled), zero is sent instead. A
    non-finite command is replaced by zero (logged); a failing ``send`` is logged and counted in
    ``send_errors``, and the next beat tries again.
    """

    def __init__(self, send: Callable[[np.ndarray, int], None], period: float = 0.025, stale_s: float = 0.25,
                 clock: Callable[[], float] = time.monotonic):  # fmt: skip
        for key, val in (("period", period), ("stale_s", stale_s)):
            if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
                raise ValueError(f"Heartbeat: {key} must be positive and finite, got {val!r}")
        self.send, self.period, self.stale_s, self.clock = send, float(period), float(stale_s), clock
        self._cmd, self._t = np.zeros(2), -math.inf
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.seq = 0
        self.send_errors = 0
        self._thread = threading.Thread(target=self._run, daemon=True)

    def set(self, command) -> None:
        cmd = np.asarray(command, float).reshape(2)
        if not np.all(np.isfinite(cmd)):
            LOG.warning("heartbeat: non-finite command %s replaced by zero", cmd)
            cmd = np.zeros(2)
        with self._lock:
            self._cmd = np.clip(cmd, -1.0, 1.0)
            self._t = self.clock()

    def current(self) -> np.ndarray:
        """What the next beat sends: the latest command, or zero once it is older than ``stale_s``."""
        with self._lock:
            return self._cmd.copy() if self.clock() - self._t <= self.stale_s else np.zeros(2)

    def _run(self) -> None:
        nxt = time.monotonic()
        while not self._stop.is_set():
            cmd = self.current()
            self.seq += 1
            try:
                self.send(cmd, self.seq)
            except Exception as e:  # a transport error must not end the proof of life
                self.send_errors += 1
                LOG.warning("heartbeat: send failed (%s: %s)", type(e).__name__, e)
            nxt += self.period
            self._stop.wait(max(0.0, nxt - time.monotonic()))

    def start(self) -> Heartbeat:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)
