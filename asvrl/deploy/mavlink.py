"""MAVLink for ArduPilot Rover boats (BlueBoat and other skid-steer boats), with pymavlink
(``pip install asvrl[mavlink]``).

:class:`MavlinkLink` is the companion computer's side of the autopilot link for
:class:`~asvrl.deploy.OnboardController`: it reads ``HEARTBEAT`` (the vehicle must say
``MAV_TYPE_SURFACE_BOAT``), ``ATTITUDE`` and ``LOCAL_POSITION_NED``, turns them from NED / FRD
into this library's frames (:mod:`asvrl.geometry.frames`) and hands the runtime timestamped poses;
it sends the runtime's thruster commands as ``RC_CHANNELS_OVERRIDE`` through the inverse of
ArduPilot's skid-steer mix (:func:`skid_unmix`: the autopilot mixes throttle and steering back
into the same left and right). With a key, every message out is signed and every message in
must be (MAVLink 2 signing: SHA-256 over a 32-byte secret, a link id and a 10 us timestamp; what
fails is counted in ``dropped``, never acted on).

:class:`AutopilotSide` is the autopilot's side (for hardware in the loop: the twin speaks
MAVLink as the boat's autopilot would, override handling and failsafe included). A real
ArduPilot SITL is used the same way: point :class:`MavlinkLink` at its UDP address, e.g.
``sim_vehicle.py -v Rover --frame motorboat-skid --out=udp:127.0.0.1:14551`` and
``MavlinkLink(("127.0.0.1", 14551))`` bound there.
"""

from __future__ import annotations

import math
import socket
import time
from dataclasses import dataclass

import numpy as np

from asvrl.geometry.frames import frd_attitude_to_flu, ned_to_world, world_to_ned

__all__ = ["skid_mix", "skid_unmix", "RoverRC", "MavlinkLink", "AutopilotSide", "mavlink_module"]

#: RC channel value meaning "leave this channel alone" in RC_CHANNELS_OVERRIDE
IGNORE = 65535


def mavlink_module():
    """pymavlink's MAVLink 2 ArduPilot dialect."""
    try:
        from pymavlink.dialects.v20 import ardupilotmega
    except ImportError as e:  # pragma: no cover - the extra is installed by make test
        raise ImportError("the MAVLink transport needs pymavlink: pip install 'asvrl[mavlink]'") from e
    return ardupilotmega


def skid_mix(throttle: float, steering: float) -> tuple[float, float]:
    """ArduPilot's skid-steer mix (``AP_MotorsUGV``): left = throttle + steering, right = throttle -
    steering (steering positive turns right), both scaled down together when one exceeds 1."""
    left, right = throttle + steering, throttle - steering
    sat = max(abs(left), abs(right))
    return (left / sat, right / sat) if sat > 1.0 else (left, right)


def skid_unmix(left: float, right: float) -> tuple[float, float]:
    """The inverse of :func:`skid_mix` on [-1, 1]^2: throttle = (l + r) / 2, steering = (l - r) / 2
    (|throttle| + |steering| = max(|l|, |r|) <= 1, so the mix never saturates them)."""
    if not (math.isfinite(left) and math.isfinite(right) and abs(left) <= 1 and abs(right) <= 1):
        raise ValueError(f"skid_unmix: commands must be finite and in [-1, 1], got ({left}, {right})")
    return 0.5 * (left + right), 0.5 * (left - right)


@dataclass(frozen=True)
class RoverRC:
    """Which RC channels carry steering and throttle, and their PWM trim and span (ArduPilot
    Rover: ``RCMAP_ROLL`` = 1, ``RCMAP_THROTTLE`` = 3; 1100..1900 us around 1500)."""

    steering_channel: int = 1
    throttle_channel: int = 3
    trim: int = 1500
    span: int = 400

    def __post_init__(self) -> None:
        if not (1 <= self.steering_channel <= 8 and 1 <= self.throttle_channel <= 8) or self.steering_channel == self.throttle_channel:
            raise ValueError("RoverRC: steering and throttle need two different channels in 1..8")

    def channels(self, left: float, right: float) -> list[int]:
        """The eight RC_CHANNELS_OVERRIDE values for a (left, right) command."""
        throttle, steering = skid_unmix(left, right)
        ch = [IGNORE] * 8
        ch[self.steering_channel - 1] = int(round(self.trim + self.span * steering))
        ch[self.throttle_channel - 1] = int(round(self.trim + self.span * throttle))
        return ch

    def command(self, channels) -> tuple[float, float] | None:
        """(left, right) the autopilot mixes from override channel values (``None``: not both set)."""
        s, t = channels[self.steering_channel - 1], channels[self.throttle_channel - 1]
        if s in (0, IGNORE) or t in (0, IGNORE):
            return None
        clip = lambda x: min(1.0, max(-1.0, (x - self.trim) / self.span))  # noqa: E731
        return skid_mix(clip(t), clip(s))


class _Codec:
    """One MAVLink 2 encoder / decoder over a UDP socket, signing when given a key."""

    def __init__(self, sock: socket.socket, system: int, component: int, key: bytes | None, link_id: int):
        m = mavlink_module()
        self.m, self.sock, self.peer = m, sock, None
        sink = self

        class _Out:
            def write(self, data):
                if sink.peer is not None:
                    sink.sock.sendto(data, sink.peer)

        self.tx = m.MAVLink(_Out(), srcSystem=system, srcComponent=component)
        self.rx = m.MAVLink(None)
        self.rx.robust_parsing = True
        if key is not None:
            if len(key) != 32:
                raise ValueError(f"a MAVLink signing key has 32 bytes, got {len(key)}")
            for side in (self.tx, self.rx):
                side.signing.secret_key = bytes(key)
                side.signing.link_id = link_id
                side.signing.allow_unsigned_callback = lambda mav, msgid: False
            self.tx.signing.sign_outgoing = True
        self.dropped = {"bad_signature": 0, "malformed": 0}

    def send(self, msg) -> None:
        if self.tx.signing.sign_outgoing:  # 10 us since 2015-01-01, increasing
            self.tx.signing.timestamp = max(self.tx.signing.timestamp + 1, int((time.time() - 1420070400) * 1e5))
        self.tx.send(msg)

    def receive(self, accept=None):
        """Every message waiting on the socket (from ``accept`` only, when given)."""
        out = []
        while True:
            try:
                data, addr = self.sock.recvfrom(4096)
            except (BlockingIOError, TimeoutError):
                return out
            if accept is not None and addr != accept:
                self.dropped["malformed"] += 1
                continue
            try:
                msgs = self.rx.parse_buffer(data) or []
            except self.m.MAVError as e:
                self.dropped["bad_signature" if "signature" in str(e).lower() else "malformed"] += 1
                continue
            for msg in msgs:
                if msg.get_type() == "BAD_DATA":  # robust parsing hands back what fails, with the reason
                    why = str(getattr(msg, "reason", "")).lower()
                    self.dropped["bad_signature" if "signature" in why else "malformed"] += 1
                else:
                    out.append((msg, addr))


class MavlinkLink:
    """The companion computer's link to an ArduPilot Rover (see the module).

    Args:
        autopilot: the autopilot's UDP address (host, port).
        key: the 32-byte MAVLink 2 signing key (``None``: unsigned, as most boats run today).
        rc: the RC channel mapping. target: the autopilot's (system, component).
        bind: the local address to listen on.
    """

    def __init__(self, autopilot: tuple[str, int], key: bytes | None = None, rc: RoverRC = RoverRC(),
                 target: tuple[int, int] = (1, 1), bind: tuple[str, int] = ("127.0.0.1", 0)):  # fmt: skip
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.codec = _Codec(self.sock, system=target[0], component=191, key=key, link_id=2)  # 191: onboard computer
        self.codec.peer = tuple(autopilot)
        self.rc, self.target = rc, target
        self.vehicle_type: int | None = None
        self.not_a_boat = 0
        self._att: tuple[float, float, float, float, float] | None = None  # (t, roll, pitch, yaw, yawspeed)
        self._offset: float | None = None  # autopilot boot time - local monotonic time [s]
        self._last_heartbeat = -math.inf

    @property
    def dropped(self) -> dict:
        return dict(self.codec.dropped)

    def clock(self) -> float:
        """The autopilot's boot time now [s] (the stamps' time base), from the earliest-arriving
        message offset (network delay only makes messages look older)."""
        return time.monotonic() + (self._offset if self._offset is not None else math.nan)

    def _stamp(self, boot_ms: int) -> float:
        t = boot_ms * 1e-3
        off = t - time.monotonic()
        self._offset = off if self._offset is None else max(self._offset, off)
        return t

    def poll(self, runtime) -> int:
        """Every message waiting: the vehicle's heartbeat, attitude and position into
        ``runtime.on_pose`` (stamped with the autopilot's boot time). Returns how many were read."""
        msgs = self.codec.receive(accept=self.codec.peer)
        m = self.codec.m
        for msg, _ in msgs:
            kind = msg.get_type()
            if kind == "HEARTBEAT":
                self.vehicle_type = msg.type
                if msg.type != m.MAV_TYPE_SURFACE_BOAT:
                    self.not_a_boat += 1
            elif kind == "ATTITUDE":
                self._att = (self._stamp(msg.time_boot_ms), msg.roll, msg.pitch, msg.yaw, msg.yawspeed)
            elif kind == "LOCAL_POSITION_NED" and self._att is not None and self.vehicle_type == m.MAV_TYPE_SURFACE_BOAT:
                t = self._stamp(msg.time_boot_ms)
                _, roll, pitch, yaw, yawspeed = self._att
                x, y, psi, u, v, r = ned_to_world(msg.x, msg.y, yaw, msg.vx, msg.vy, yawspeed)
                runtime.on_pose(t, (float(x), float(y), float(psi)), (float(u), float(v), float(r)),
                                frd_attitude_to_flu(roll, pitch))  # fmt: skip
        return len(msgs)

    def send_command(self, command) -> None:
        """The (left, right) command as RC_CHANNELS_OVERRIDE; a HEARTBEAT (onboard controller) once a second."""
        m = self.codec.m
        now = time.monotonic()
        if now - self._last_heartbeat >= 1.0:
            self.codec.send(m.MAVLink_heartbeat_message(m.MAV_TYPE_ONBOARD_CONTROLLER, m.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
            self._last_heartbeat = now
        ch = self.rc.channels(float(command[0]), float(command[1]))
        self.codec.send(m.MAVLink_rc_channels_override_message(self.target[0], self.target[1], *ch))

    def close(self) -> None:
        self.sock.close()


class AutopilotSide:
    """The autopilot's end of the link (hardware in the loop): HEARTBEAT as a surface boat,
    ATTITUDE and LOCAL_POSITION_NED from the twin's measurements, RC overrides in, mixed into
    (left, right); without an override for ``override_timeout`` seconds (ArduPilot's
    ``RC_OVERRIDE_TIME``) the throttle goes to zero (the failsafe)."""

    def __init__(self, key: bytes | None = None, rc: RoverRC = RoverRC(), override_timeout: float = 1.0,
                 system: int = 1):  # fmt: skip
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.codec = _Codec(self.sock, system=system, component=1, key=key, link_id=1)
        self.rc, self.override_timeout = rc, float(override_timeout)
        self.latest, self.last_override = np.zeros(2), -math.inf
        self.overrides = self.failsafes = 0
        self._failsafe = False

    def receive(self, t: float) -> np.ndarray | None:
        """The command of this moment (mission time ``t``): the latest override, or zero once the
        overrides stopped for ``override_timeout``; ``None`` before the first."""
        for msg, addr in self.codec.receive():
            if msg.get_type() == "RC_CHANNELS_OVERRIDE":
                cmd = self.rc.command([msg.chan1_raw, msg.chan2_raw, msg.chan3_raw, msg.chan4_raw, msg.chan5_raw,
                                       msg.chan6_raw, msg.chan7_raw, msg.chan8_raw])  # fmt: skip
                if cmd is not None:
                    self.codec.peer = addr
                    self.latest, self.last_override = np.asarray(cmd), t
                    self.overrides += 1
                    self._failsafe = False
            elif msg.get_type() == "HEARTBEAT":
                self.codec.peer = addr
        if not math.isfinite(self.last_override):
            return None
        if t - self.last_override > self.override_timeout:
            if not self._failsafe:
                self.failsafes += 1
                self._failsafe = True
            return np.zeros(2)
        return self.latest

    def send_state(self, boot_s: float, pose, velocity, attitude, heartbeat: bool) -> None:
        """HEARTBEAT (when due), ATTITUDE and LOCAL_POSITION_NED of a measurement (this library's
        frames in, NED / FRD out) stamped ``boot_s``."""
        if self.codec.peer is None:
            return
        m = self.codec.m
        if heartbeat:
            self.codec.send(m.MAVLink_heartbeat_message(m.MAV_TYPE_SURFACE_BOAT, m.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 4, 3))
        north, east, yaw, vn, ve, r_frd = world_to_ned(pose[0], pose[1], pose[2], velocity[0], velocity[1], velocity[2])
        ms = int(round(boot_s * 1e3))
        self.codec.send(m.MAVLink_attitude_message(ms, float(attitude[0]), -float(attitude[1]), float(yaw), 0.0, 0.0, float(r_frd)))
        self.codec.send(m.MAVLink_local_position_ned_message(ms, float(north), float(east), 0.0, float(vn), float(ve), 0.0))

    def close(self) -> None:
        self.sock.close()
