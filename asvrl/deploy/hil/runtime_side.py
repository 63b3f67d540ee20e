"""The HIL runtime process: UDP in, :class:`~asvrl.deploy.OnboardController` and its
:class:`~asvrl.deploy.Heartbeat`, UDP out; its log survives a kill."""

from __future__ import annotations

import gc
import json
import os
import socket
import time
from pathlib import Path

import numpy as np

from asvrl.deploy import messages as msg
from asvrl.deploy.hil.timing import HILFaults, mission_clock, sleep_until

__all__ = ["runtime_client"]


def runtime_client(bundle_dir: str, twin_port: int, ready_q, start_q, speedup: float, faults: dict, waypoints: list,
                   laps: int, state_path: str, log_path: str, key_path: str = "", mav_port: int | None = None) -> None:  # fmt: skip
    """The runtime process: UDP in, :class:`OnboardController` + :class:`Heartbeat`, UDP out.

    Puts ``("runtime", pid)`` on ``ready_q`` once the bundle is loaded, then waits for ``t0``. Only
    datagrams signed with the mission key (``key_path``) that come from the twin's address are
    acted on (a STOP included); the others are counted by reason in the log."""
    import torch

    from asvrl.deploy.runtime import Heartbeat, OnboardController

    torch.set_num_threads(1)
    f = HILFaults(**faults)
    from asvrl.deploy.bundle import load_bundle

    bundle = load_bundle(bundle_dir)
    # keep the start-up heap (torch, numpy, the bundle) out of the garbage collector's full passes
    gc.collect()
    gc.freeze()
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.002)
    key = msg.load_key(key_path)
    mav = None
    if mav_port is not None:  # the boat's autopilot speaks MAVLink: poses from it, commands as RC overrides
        from asvrl.deploy.mavlink import MavlinkLink

        mav = MavlinkLink(("127.0.0.1", mav_port), key=key, clock_rate=speedup)
    ready_q.put(("runtime", os.getpid(), sock.getsockname()[1], mav.sock.getsockname()[1] if mav is not None else None))
    t0 = start_q.get()
    base = mission_clock(t0, speedup)

    def clock() -> float:
        t = base()
        if f.frozen_clock is not None and f.frozen_clock[0] <= t < sum(f.frozen_clock):
            return f.frozen_clock[0]
        return t

    rt = OnboardController(bundle, waypoints, laps=laps, clock=clock, state_path=state_path)
    peer = ("127.0.0.1", twin_port)
    signer, verifier = msg.Signer(key, link_id=2), msg.Verifier(key, peer=peer)
    sent: list[float] = []
    send = _sender(sock, signer, peer, clock, mav, sent)

    hb = Heartbeat(send, period=0.025 / speedup,
                   stale_s=0.25 / speedup).start()  # fmt: skip
    period = 0.1
    k = int(max(0.0, base()) / period) + 1
    stop, told_done = False, False
    ages: list[float] = []
    n_rx, last_flush = 0, time.monotonic()
    try:
        while not stop:
            sleep_until(t0, speedup, (k + 0.5) * period)  # mid-period: the pose of this period is in
            k += 1
            n, stop = _drain(sock, verifier, rt)
            n_rx += n + (mav.poll(rt) if mav is not None else 0)
            hb.set(rt.tick())
            if rt.last_pose_stamp is not None:
                ages.append(clock() - rt.last_pose_stamp)
            if rt.mission_done and not told_done:  # the tour is over: tell the twin
                sock.sendto(signer.sign(msg.pack_stop(0, clock())), peer)
                told_done = True
            if time.monotonic() - last_flush > 0.5:  # the log survives a kill
                _write_log(log_path, rt, n_rx, ages, sent, verifier, mav)
                last_flush = time.monotonic()
    finally:
        hb.stop()
        sock.close()
        if mav is not None:
            mav.close()
        _write_log(log_path, rt, n_rx, ages, sent, verifier, mav)


def _sender(sock, signer, peer, clock, mav, sent: list):
    """The heartbeat's transport: COMMAND datagrams, or RC overrides over MAVLink plus, once a
    second, the camera hello (a signed COMMAND whose payload the twin ignores: where the detections go)."""

    def send(c, s):
        sent.append(time.monotonic())
        if mav is not None:
            mav.send_command(c)
            if s % 40 == 1:
                sock.sendto(signer.sign(msg.pack_command(s, clock(), np.zeros(2))), peer)
        else:
            sock.sendto(signer.sign(msg.pack_command(s, clock(), c)), peer)

    return send


def _drain(sock, verifier, rt) -> tuple[int, bool]:
    """Every datagram waiting on ``sock`` into the runtime; the authentic ones counted, and whether
    an authentic STOP came (the others are counted by reason in ``verifier``, never acted on)."""
    n, stop = 0, False
    while True:
        try:
            data, sender = sock.recvfrom(65536)
        except (TimeoutError, BlockingIOError):
            return n, stop
        try:
            kind, _, stamp, payload = verifier.open(data, sender)
        except msg.AuthError:
            continue
        n += 1
        if kind == msg.POSE:
            rt.on_pose(stamp, *payload)
        elif kind == msg.DETECTIONS:
            rt.on_detections(stamp, payload)
        elif kind == msg.STOP:
            stop = True


def _write_log(path: str, rt, n_rx: int, ages: list[float], sent: list[float], verifier, mav=None) -> None:
    a = np.asarray(ages) if ages else np.full(1, np.nan)
    g = np.diff(sent) if len(sent) > 2 else np.full(1, np.nan)
    Path(path).write_text(json.dumps({"rejections": rt.rejections, "received": n_rx, "pid": os.getpid(),
                                      "dropped": dict(verifier.dropped),
                                      "mavlink_dropped": mav.dropped if mav is not None else None,
                                      "pose_age_at_tick_s": {"median": float(np.median(a)), "p99": float(np.quantile(a, 0.99))},
                                      "send_gap_wall_s": {"max": float(g.max()), "p99": float(np.quantile(g, 0.99))},
                                      "timing": rt.timing.report()}))  # fmt: skip
