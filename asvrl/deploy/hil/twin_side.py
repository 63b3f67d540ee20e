"""The HIL twin process: physics, MCU, sensors, simulated camera and targets on the one stage-2 loop,
with the UDP link to the runtime as its controller."""

from __future__ import annotations

import json
import math
import socket
import struct
import sys
import time
from pathlib import Path

import numpy as np

from asvrl.deploy import messages as msg
from asvrl.deploy.hil.timing import HILFaults, sleep_until

__all__ = ["twin_server"]

_SO_TIMESTAMPNS = getattr(socket, "SO_TIMESTAMPNS", 35)


class _TwinLink:
    """The twin side of the wire: commands in (validated, gaps timed), poses and detections out
    (with the injected faults), to the address the commands come from."""

    #: COMMAND datagrams drive the MCU (False: they only tell where the runtime is)
    acts_on_commands = True

    def __init__(self, faults: HILFaults, seed: int, speedup: float, key: bytes):
        self.signer, self.verifier = msg.Signer(key, link_id=1), msg.Verifier(key)
        self.f, self.rng, self.speedup = faults, np.random.default_rng(seed), speedup
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        # kernel receive timestamps (Linux SO_TIMESTAMPNS = SCM_TIMESTAMPNS = 35): the command gaps
        # are measured on arrival, not when the socket is drained once per control period
        self._ts = sys.platform.startswith("linux")
        if self._ts:
            self.sock.setsockopt(socket.SOL_SOCKET, _SO_TIMESTAMPNS, 1)
        self.port = self.sock.getsockname()[1]
        self.peer = None
        self.seq = 0
        self.latest, self.fresh = np.zeros(2), False
        self.n_cmd = self.out_of_range = 0
        self.last_wall, self.gaps = None, []
        self.pending: list[tuple[float, float, np.ndarray]] = []  # (due, image time, pixel)
        self.swap: tuple[float, np.ndarray] | None = None
        self.done = False

    def receive(self) -> None:
        while True:
            try:
                data, anc, _, addr = self.sock.recvmsg(4096, 64)
            except BlockingIOError:
                return
            arrival = time.time()
            for level, kind_, cdata in anc:
                if self._ts and level == socket.SOL_SOCKET and kind_ == _SO_TIMESTAMPNS and len(cdata) >= 16:
                    sec, nsec = struct.unpack("qq", cdata[:16])
                    arrival = sec + 1e-9 * nsec
            try:
                kind, _, _, payload = self.verifier.open(data)
            except msg.AuthError:  # counted by reason in the verifier: never acted on
                continue
            if kind == msg.STOP:  # the runtime's mission is over
                self.done = True
                continue
            if kind != msg.COMMAND:
                continue
            self.peer = addr
            if not self.acts_on_commands:  # only where the runtime is (the MAVLink twin's camera hello)
                continue
            now = arrival
            if self.last_wall is not None:
                self.gaps.append((now - self.last_wall) * self.speedup)
            self.last_wall = now
            self.n_cmd += 1
            if not np.all(np.isfinite(payload)) or np.any(np.abs(payload) > 1.0):
                self.out_of_range += 1
                continue
            self.latest, self.fresh = payload, True

    def command(self):
        """The command of this period for the MCU (``None``: none arrived, its timeout runs)."""
        out = self.latest if self.fresh else None
        self.fresh = False
        return out

    def send_pose(self, ts: float, mm: dict, dt: float) -> None:
        f = self.f
        if self.peer is None:
            return
        if self.rng.random() < f.pose_drop or (f.pose_burst is not None and f.pose_burst[0] <= ts < sum(f.pose_burst)):
            return
        p = mm["pose"].copy()
        if any(abs(ts - tn) < dt / 2 for tn in f.nan_poses):
            p[0] = math.nan
        self.seq += 1
        self.sock.sendto(self.signer.sign(msg.pack_pose(self.seq, mm["t"], p, mm["velocity"], mm["attitude"][:2])), self.peer)

    def queue_detections(self, dets) -> None:
        """Holds each detection until it is due (``available`` plus the injected delay)."""
        for d in dets:
            self.pending.append((d.available + self.f.detection_delay, d.stamp, d.pixel))

    def _send_detection(self, stamp: float, pixel) -> None:
        # numbered and signed when sent, as a camera computer does: a late one is late perception,
        # not a replayed datagram (a signature older than the poses sent since would be dropped)
        self.seq += 1
        self.sock.sendto(self.signer.sign(msg.pack_detections(self.seq, stamp, [pixel])), self.peer)

    def flush_detections(self, ts: float) -> None:
        """Sends the due detections; with ``detection_reorder``, each pair newest image first."""
        due = [p for p in self.pending if p[0] <= ts + 1e-9]
        self.pending = [p for p in self.pending if p[0] > ts + 1e-9]
        if self.peer is None:
            return
        for _, stamp, pixel in due:
            if self.f.detection_reorder:
                if self.swap is None:
                    self.swap = (stamp, pixel)
                    continue
                self._send_detection(stamp, pixel)
                self._send_detection(*self.swap)
                self.swap = None
            else:
                self._send_detection(stamp, pixel)

    def close(self) -> dict:
        try:
            if self.peer is not None:
                self.sock.sendto(self.signer.sign(msg.pack_stop()), self.peer)
        finally:
            self.sock.close()
        g = np.asarray(self.gaps) if self.gaps else np.zeros(1)
        return {"commands": self.n_cmd, "out_of_range": self.out_of_range, "dropped": dict(self.verifier.dropped),
                "max_command_gap_s": float(g.max()), "command_gap_p99_s": float(np.quantile(g, 0.99)),
                "gaps_over_mcu_timeout": int(np.sum(g > 0.1))}  # fmt: skip


class _MavlinkTwinLink(_TwinLink):
    """The twin as an ArduPilot Rover autopilot (:class:`~asvrl.deploy.mavlink.AutopilotSide`):
    poses out as MAVLink, RC overrides in (held as the autopilot holds them, zero after its
    override timeout); the library's link carries only the camera's detections and the STOP, to
    the address of the runtime's camera hello (a signed COMMAND datagram whose payload is ignored)."""

    def __init__(self, faults: HILFaults, seed: int, speedup: float, key: bytes):
        from asvrl.deploy.mavlink import AutopilotSide

        super().__init__(faults, seed, speedup, key)
        self.ap = AutopilotSide(key=key, override_timeout=0.5)
        self.mav_port, self.t_now, self._k = self.ap.port, 0.0, 0
        self._seen = 0
        self.forwarded = 0
        if faults.hostile:  # what ArduPilot routes to the companion from its other links
            m = self.ap.codec.m
            self._gcs = m.MAVLink(None, srcSystem=255, srcComponent=190)  # a ground station, unsigned
            self._other = m.MAVLink(None, srcSystem=2, srcComponent=1)  # a second boat on the same key
            self._other.signing.secret_key, self._other.signing.link_id, self._other.signing.sign_outgoing = key, 1, True

    acts_on_commands = False

    def receive(self) -> None:
        super().receive()  # STOP, and the camera hello: its address, never a command
        cmd = self.ap.receive(self.t_now)
        if self.ap.overrides > self._seen:  # gaps between the periods that brought overrides
            now = time.time()
            if self.last_wall is not None:
                self.gaps.append((now - self.last_wall) * self.speedup)
            self.last_wall, self._seen = now, self.ap.overrides
            self.n_cmd = self.ap.overrides
        if cmd is not None:
            self.latest, self.fresh = np.asarray(cmd, dtype=float), True

    def send_pose(self, ts: float, mm: dict, dt: float) -> None:
        f = self.f
        self._k += 1
        if self.rng.random() < f.pose_drop or (f.pose_burst is not None and f.pose_burst[0] <= ts < sum(f.pose_burst)):
            return
        p = mm["pose"].copy()
        if any(abs(ts - tn) < dt / 2 for tn in f.nan_poses):
            p[0] = math.nan
        self.ap.send_state(mm["t"], p, mm["velocity"], mm["attitude"][:2], heartbeat=self._k % 10 == 1)
        if f.hostile and f.hostile_window[0] <= ts < f.hostile_window[1]:
            self._forward(mm["t"])

    def _forward(self, boot_s: float) -> None:
        """Traffic the autopilot forwards from its other links (:attr:`HILFaults.hostile`), every
        period: a ground station's HEARTBEAT, a second boat's ATTITUDE and LOCAL_POSITION_NED at
        (-300, 500) with a boot time 10^6 s ahead, and a 3-byte fragment of a cut radio frame."""
        m, peer, sock = self.ap.codec.m, self.ap.codec.peer, self.ap.sock
        if peer is None:
            return
        self._other.signing.timestamp = max(self._other.signing.timestamp + 1, int((time.time() - 1420070400) * 1e5))
        ms = int(boot_s * 1e3) + 10**9
        for data in (m.MAVLink_heartbeat_message(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3).pack(self._gcs),
                     m.MAVLink_attitude_message(ms, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0).pack(self._other),
                     m.MAVLink_local_position_ned_message(ms, 500.0, -300.0, 0.0, 1.0, 1.0, 0.0).pack(self._other),
                     b"\xfd\xff\x01"):  # fmt: skip
            sock.sendto(bytes(data), peer)
            self.forwarded += 1

    def close(self) -> dict:
        out = super().close()
        self.ap.close()
        return {**out, "mavlink": {"overrides": self.ap.overrides, "failsafes": self.ap.failsafes,
                                   "dropped": dict(self.ap.codec.dropped), "forwarded": self.forwarded}}  # fmt: skip


class _GoalTrials:
    """The 15 paper goals one after the other from a standing start at 0.5 m/s, each a bottle to
    pass over: success when the first crossing of the line through the goal orthogonal to the
    approach lies within 0.15 m of it; 6 s held at the start between trials."""

    START_POSE, START_VELOCITY, HOLD_S, LIMIT_S = (0.0, 0.0, 0.0), (0.5, 0.0, 0.0), 6.0, 60.0

    def __init__(self, twin, seed: int):
        from asvrl.spec.task import PAPER_GOAL_BEARINGS_DEG, PAPER_GOAL_RANGES

        self.targets = np.array([[r * math.cos(math.radians(b)), r * math.sin(math.radians(b))]
                                 for r in PAPER_GOAL_RANGES for b in PAPER_GOAL_BEARINGS_DEG])  # fmt: skip
        self.fd = np.full(len(self.targets), np.nan)
        self.twin, self.seed = twin, seed
        self.trial, self.trial_t, self.hold, self.prev_xy = 0, 0.0, 0.0, None
        twin.reset(pose=self.START_POSE, velocity=self.START_VELOCITY, seed=seed)

    def step(self, dt: float) -> str | None:
        """Before this period's measurement: the between-trials hold, or the crossing test."""
        tw, ts, n = self.twin, self.twin.state.t, len(self.targets)
        if self.hold > 0:  # held at the start, nothing in view (the runtime's memory expires)
            self.hold -= dt
            moving = self.hold <= 1e-9  # the trial starts at 0.5 m/s
            tw.reset(pose=self.START_POSE, velocity=self.START_VELOCITY if moving else (0.0, 0.0, 0.0),
                     seed=self.seed + self.trial, t=ts)  # fmt: skip
            self.prev_xy, self.trial_t = None, 0.0
            self.floating = np.full((n, 2), np.nan)
            return None
        self.floating = np.full((n, 2), np.nan)
        goal = self.targets[self.trial]
        self.floating[self.trial] = goal
        gvec = goal - np.asarray(self.START_POSE[:2])
        xy = tw.state.eta[:2].copy()
        s_now = float(np.dot(xy - goal, gvec))
        if self.prev_xy is not None and s_now >= 0 > float(np.dot(self.prev_xy - goal, gvec)) or self.trial_t > self.LIMIT_S:
            if self.trial_t <= self.LIMIT_S:  # interpolate the crossing point
                s_prev = float(np.dot(self.prev_xy - goal, gvec))
                w = -s_prev / (s_now - s_prev)
                self.fd[self.trial] = float(np.hypot(*(self.prev_xy + w * (xy - self.prev_xy) - goal)))
            self.trial += 1
            self.hold = self.HOLD_S
            if self.trial == n:
                return "all_goals"
        self.prev_xy = xy
        self.trial_t += dt
        return None

    def result(self) -> dict:
        return {"final_distance": self.fd.tolist(), "captured": int(np.sum(self.fd <= 0.15)), "targets": len(self.targets)}


def twin_server(ready_q, start_q, speedup: float, faults: dict, seed: int, result_path: str, mission: str = "E2-small",
                laps: int = 2, time_limit_s: float = 400.0, key_path: str = "", transport: str = "udp") -> None:  # fmt: skip
    """The twin process: physics, MCU, sensors, simulated camera, targets; UDP in and out.

    The mission's twin, perception, net capture and drift are :func:`~asvrl.integration.run_mission`'s
    own (:func:`~asvrl.integration.mission.mission_twin`, :class:`~asvrl.integration.mission.Targets`),
    on the one stage-2 loop :func:`~asvrl.envs.twin.run_episode`, with the UDP link as the controller.

    ``mission``: ``"E2-small"`` / ``"E2-large"`` (the programmed bottles, captured in the net
    opening), or ``"goals"`` (:class:`_GoalTrials`). Puts ``("twin", port)`` on ``ready_q`` once
    bound, then waits for the mission epoch ``t0`` on ``start_q``. Every datagram is signed and
    checked with the mission key in ``key_path`` (:func:`~asvrl.deploy.messages.load_key`); the
    poses go to the address of the latest authentic command."""
    from asvrl.envs.twin import KingfisherTwin, TwinConfig, WeatherConfig, run_episode
    from asvrl.integration.experiments import e2_mission
    from asvrl.integration.mission import Targets, mission_twin
    from asvrl.perception.simulated import SimulatedPerception, make_perception

    make = _MavlinkTwinLink if transport == "mavlink" else _TwinLink
    link = make(HILFaults(**faults), seed, speedup, msg.load_key(key_path))
    goals = mission == "goals"
    if goals:
        twin = KingfisherTwin(TwinConfig(weather=WeatherConfig(enabled=False), seed=seed))
        trials, perc = _GoalTrials(twin, seed), SimulatedPerception(seed=seed)
    else:
        m = e2_mission(mission.split("-")[1], laps=laps)
        twin, spec = mission_twin(m, seed)
        tg, perc, events = Targets(m), make_perception(spec, seed), []
        tg.deploy(0.0, events)
    perc.reset(0.0)
    ready_q.put(("twin", link.port, getattr(link, "mav_port", None)))
    t0 = start_q.get()
    dt = twin.cfg.control_dt
    log = {"t": [], "x": [], "y": [], "speed": [], "thrust": [], "cmd": []}
    dist, last_xy = [0.0], twin.state.eta[:2].copy()

    def before(k: int, t: float) -> str | None:  # in step with the mission clock; datagrams in; captures
        sleep_until(t0, speedup, k * dt)
        link.t_now = t
        link.receive()
        e = twin.state.eta
        dist[0] += float(np.hypot(*(e[:2] - last_xy)))
        last_xy[:] = e[:2]
        if goals:
            return trials.step(dt)
        tg.capture_and_recover(t, np.array([e[0], e[1], e[5]]), m, events)
        return "all_captured" if tg.done else None

    def send(k: int, rec) -> str | None:  # the log; poses and detections out; the runtime's STOP
        s, e = rec.samples, twin.state.eta
        for key, val in (("t", s["t"][-1]), ("x", e[0]), ("y", e[1]), ("speed", float(np.hypot(*twin.state.nu[:2]))),
                         ("thrust", float(np.abs(twin.mcu_output).max())), ("cmd", link.latest.tolist())):  # fmt: skip
            log[key].append(val)
        mm = {"t": s["measured_t"][-1], "pose": s["measured_pose"][-1], "velocity": s["measured_velocity"][-1],
              "attitude": s["attitude"][-1]}  # fmt: skip
        link.send_pose(s["t"][-1], mm, dt)
        if link.peer is not None:
            link.queue_detections(perc.update(s["t"][-1], e, trials.floating if goals else tg.visible(), mm["pose"]))
        link.flush_detections(s["t"][-1])
        # the goal protocol's tour is one waypoint: the runtime's end of it means nothing there
        return "runtime_done" if link.done and not goals else None

    def drift(k: int, cmd) -> None:
        if not goals:
            tg.drift_with(twin, m, dt)

    # the link is the controller: the latest command of this period, None (the MCU's timeout runs)
    run_episode(twin, lambda obs: link.command(), None, int(round(time_limit_s / dt)), before=before, stop=send,
                after=drift, record_final=False)  # fmt: skip
    res = {"mission": mission, "time_s": float(twin.state.t), "distance_m": dist[0], "log": log, **link.close()}
    if goals:
        res.update(trials.result())
    else:
        res.update({"captured": int(tg.captured.sum()), "targets": len(tg.pos), "capture_times": tg.capture_t.tolist()})
    Path(result_path).write_text(json.dumps(res))
