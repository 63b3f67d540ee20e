"""Hardware-in-the-loop: the onboard runtime in one process, the twin with its MCU in another,
talking over loopback UDP (:mod:`asvrl.deploy.messages`), in real time or at a fixed speed-up.

:func:`run_hil` starts both processes and returns the mission's outcome and the fault log. Both
sides share a mission clock, ``(time.monotonic() - t0) * speedup`` with a common ``t0``: the twin
steps its physics in step with it and stamps its messages with it; the runtime's injected clock
reads it (so a frozen-clock fault freezes only the runtime's view). The twin sends POSE at the
policy's 10 Hz and DETECTIONS (the simulated camera's pixels, 2 Hz, stamped with the image time,
delivered after the processing delay) to whatever address its commands come from; the runtime
sends COMMAND from its heartbeat at 40 Hz, and STOP once its tour is over. The twin's MCU applies the latest command of each
control period and times out, as on the boat, when none arrived for 0.1 s.

Faults (:class:`HILFaults`): random and burst pose drops, extra delay and reordering of the
detection messages, NaN poses, a frozen runtime clock, and the runtime process killed and
restarted mid-mission (it resumes its tour from its state file).
"""

from __future__ import annotations

import json
import math
import multiprocessing as mp
import socket
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from asvrl.deploy import messages as msg
from asvrl.deploy.hil.runtime_side import runtime_client
from asvrl.deploy.hil.timing import HILFaults
from asvrl.deploy.hil.twin_side import twin_server

__all__ = ["HILFaults", "HILResult", "run_hil", "twin_server", "runtime_client", "max_thrust"]


@dataclass
class HILResult:
    """Outcome of one HIL run (see :func:`run_hil`): captures (goals: successes), mission time and
    distance, the commands the twin received (how many outside [-1, 1], the largest and 99th
    percentile gap between them in mission seconds), the runtime's rejections, the twin's log, and
    the datagrams each side dropped unread, by reason (``dropped["twin"]``, ``dropped["runtime"]``:
    bad tag, replayed, stale, wrong peer, ...; over MAVLink also ``dropped["twin_mavlink"]`` and
    ``dropped["runtime_mavlink"]``: bad signature, unsigned, replayed, malformed, wrong peer or source)."""

    mission: str
    faults: dict
    captured: int
    targets: int
    time_s: float
    distance_m: float
    commands: int
    out_of_range: int
    max_command_gap_s: float
    command_gap_p99_s: float
    gaps_over_mcu_timeout: int
    rejections: list = field(default_factory=list)
    log: dict = field(default_factory=dict)
    final_distance: list = field(default_factory=list)
    wall_s: float = 0.0
    dropped: dict = field(default_factory=dict)
    hostile_sent: int = 0
    timing: list = field(default_factory=list)  # per runtime process: the bundle's timing contract against measured
    hostile_mavlink_sent: int = 0  # per side, over MAVLink (forged overrides and poses, fragments)


def run_hil(bundle_dir: str | Path, out_dir: str | Path, faults: HILFaults | None = None, speedup: float = 4.0,
            seed: int = 0, mission: str = "E2-small", laps: int = 2, time_limit_s: float = 400.0,
            transport: str = "udp") -> HILResult:  # fmt: skip
    """Runs ``mission`` (``"E2-small"``, ``"E2-large"`` or ``"goals"``, see :func:`twin_server`) with
    the runtime and the twin in two processes over loopback UDP; ``out_dir`` receives the
    runtime's state and logs. ``transport``: ``"udp"`` (this library's messages both ways) or
    ``"mavlink"`` (the twin is an ArduPilot Rover autopilot: poses as MAVLink ATTITUDE and
    LOCAL_POSITION_NED, commands as RC_CHANNELS_OVERRIDE, both signed with the mission key; the
    camera's detections stay on the library's link, as a camera on the companion computer)."""
    from asvrl.integration.experiments import e2_mission

    if transport not in ("udp", "mavlink"):
        raise ValueError(f"transport must be 'udp' or 'mavlink', got {transport!r}")
    f = faults or HILFaults()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    state, result, key = out / "runtime_state.json", out / "twin_result.json", out / "mission.key"
    for p in (state, result, key):
        p.unlink(missing_ok=True)
    msg.make_key(key)  # this run's shared key (0600), read by both processes, never in the bundle
    # the goal protocol: one waypoint 6 m ahead of the start, within r_d = 5 m of every paper goal
    wps = [[6.0, 0.0]] if mission == "goals" else e2_mission(mission.split("-")[1]).waypoints.tolist()
    ctx = mp.get_context("spawn")
    ready = ctx.Queue()
    t_wall = time.monotonic()
    twin_start = ctx.Queue()
    twin = ctx.Process(target=twin_server, args=(ready, twin_start, speedup, asdict(f), seed, str(result), mission,
                                                 laps, time_limit_s, str(key), transport))  # fmt: skip
    twin.start()
    kind, port, mav_port = ready.get(timeout=120)
    if kind != "twin":
        raise RuntimeError(f"unexpected start-up message {kind!r}")
    t0_box: list[float] = []
    hostile = _HostileSender(f, seed)

    def start_runtime(i: int):
        start = ctx.Queue()
        p = ctx.Process(target=runtime_client, args=(str(bundle_dir), port, ready, start, speedup, asdict(f), wps, laps,
                                                     str(state), str(out / f"runtime_log_{i}.json"), str(key),
                                                     mav_port))  # fmt: skip
        p.start()
        started = ready.get(timeout=120)
        if started[0] != "runtime":
            raise RuntimeError("the runtime process did not start")
        hostile.targets = [port, started[2]]
        hostile.mav_targets = [mav_port, started[3]] if mav_port is not None else []
        if not t0_box:  # the first start: the mission begins now, for both processes
            t0_box.append(time.monotonic() + 0.5)
            twin_start.put(t0_box[0])
        start.put(t0_box[0])
        return p

    rt = start_runtime(0)
    t0 = t0_box[0]
    killed = f.kill_at is None
    restarted = f.kill_at is None
    while twin.is_alive():
        hostile.send_due((time.monotonic() - t0) * speedup)
        t_sim = (time.monotonic() - t0) * speedup
        if not killed and t_sim >= f.kill_at:
            rt.kill()
            rt.join()
            killed = True
        if killed and not restarted and t_sim >= f.kill_at + f.restart_after:
            rt = start_runtime(1)
            restarted = True
        time.sleep(0.01)
    twin.join()
    hostile.close()
    rt.join(timeout=10)
    if rt.is_alive():
        rt.kill()
    if not result.is_file():
        raise RuntimeError("the twin process ended without a result (see its stderr)")
    res = _collect(mission, f, result, out, time.monotonic() - t_wall, hostile.sent // 2)
    res.hostile_mavlink_sent = hostile.mav_sent // 2
    return res


def _collect(mission: str, f: HILFaults, result: Path, out: Path, wall_s: float, hostile_sent: int) -> HILResult:
    """The run's outcome from the twin's result file and every runtime process's log."""
    r = json.loads(result.read_text())
    rej, dropped, timing, mav_dropped = [], dict.fromkeys(msg.Verifier.REASONS, 0), [], {}
    for lp in sorted(out.glob("runtime_log_*.json")):
        log = json.loads(lp.read_text())
        rej += log["rejections"]
        timing.append(log.get("timing", {}))
        dropped = {k: dropped[k] + log["dropped"][k] for k in dropped}
        for k, v in (log.get("mavlink_dropped") or {}).items():
            mav_dropped[k] = mav_dropped.get(k, 0) + v
    all_dropped = {"twin": r["dropped"], "runtime": dropped}
    if "mavlink" in r:
        all_dropped.update({"twin_mavlink": r["mavlink"]["dropped"], "runtime_mavlink": mav_dropped})
    return HILResult(mission, asdict(f), r["captured"], r["targets"], r["time_s"], r["distance_m"], r["commands"],
                     r["out_of_range"], r["max_command_gap_s"], r["command_gap_p99_s"], r["gaps_over_mcu_timeout"], rej, r["log"],
                     r.get("final_distance", []), wall_s, all_dropped,
                     hostile_sent, timing)  # fmt: skip


class _HostileSender:
    """The attacker on the boat's network (:attr:`HILFaults.hostile`): a third socket that sends
    random datagrams, crafted STOPs and spoofed COMMANDs to both processes on a fixed schedule."""

    def __init__(self, f: HILFaults, seed: int):
        rng = np.random.default_rng(seed + 7919)
        n, (a, b) = f.hostile, f.hostile_window
        other = msg.Signer(bytes(rng.integers(0, 256, msg.KEY_BYTES, dtype=np.uint8)), link_id=2)
        self.plan = sorted(
            [(float(t), rng.integers(1, 5).item().to_bytes(1, "little") + rng.bytes(int(rng.integers(0, 120))))
             for t in rng.uniform(a, b, 10 * n)]
            + [(float(t), msg.pack_stop(0, float(t)) + rng.bytes(int(rng.integers(0, 40)))) for t in rng.uniform(a, b, n)]
            + [(float(t), (msg.pack_command(1, float(t), (1.0, -1.0)) if i % 2 else other.sign(msg.pack_command(1, float(t), (1.0, -1.0)))))
               for i, t in enumerate(rng.uniform(a, b, n))],
            key=lambda p: p[0],
        )  # fmt: skip
        self.sent, self.targets, self.mav_sent, self.mav_targets = 0, [], 0, []
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM) if n else None
        self.mav_plan = _mavlink_attack(rng, n, a, b) if n else []

    def send_due(self, t: float) -> None:
        while self.sock is not None and self.plan and self.plan[0][0] <= t and self.targets:
            dgram = self.plan.pop(0)[1]
            for port in self.targets:
                self.sock.sendto(dgram, ("127.0.0.1", port))
                self.sent += 1
        while self.sock is not None and self.mav_plan and self.mav_plan[0][0] <= t and self.mav_targets:
            dgram = self.mav_plan.pop(0)[1]
            for port in self.mav_targets:
                self.sock.sendto(dgram, ("127.0.0.1", port))
                self.mav_sent += 1

    def close(self) -> None:
        if self.sock is not None:
            self.sock.close()


def _mavlink_attack(rng, n: int, a: float, b: float) -> list[tuple[float, bytes]]:
    """The MAVLink attacker (only sent when the transport is MAVLink): ``n`` full-astern overrides
    signed with another key under the companion's stream id (link 2, system 1, component 191) and
    timestamps near 2^48, ``n`` positions signed likewise under the autopilot's stream, and ``n``
    3-byte fragments ``FD FF 01``; every one must be dropped and counted."""
    from asvrl.deploy.mavlink import RoverRC, mavlink_module

    m = mavlink_module()
    wrong = bytes(rng.integers(0, 256, 32, dtype=np.uint8))

    def signer(system, component, link_id):
        enc = m.MAVLink(None, srcSystem=system, srcComponent=component)
        enc.signing.secret_key, enc.signing.link_id, enc.signing.sign_outgoing = wrong, link_id, True
        enc.signing.timestamp = 2**48 - 10 * n - 10
        return enc

    comp, auto = signer(1, 191, 2), signer(1, 1, 1)
    plan = [(float(t), bytes(m.MAVLink_rc_channels_override_message(1, 1, *RoverRC().channels(-1.0, -1.0)).pack(comp)))
            for t in rng.uniform(a, b, n)]
    plan += [(float(t), bytes(m.MAVLink_local_position_ned_message(10**9, 500.0, -300.0, 0, 0, 0, 0).pack(auto)))
             for t in rng.uniform(a, b, n)]
    plan += [(float(t), b"\xfd\xff\x01") for t in rng.uniform(a, b, n)]
    return sorted(plan, key=lambda p: p[0])


def max_thrust(result: HILResult, t_from: float, t_to: float) -> float:
    """The largest |MCU output| the twin ran on in [t_from, t_to] (mission seconds)."""
    t = np.asarray(result.log.get("t", []))
    th = np.asarray(result.log.get("thrust", []))
    sel = (t >= t_from) & (t <= t_to)
    return float(th[sel].max()) if sel.any() else math.nan
