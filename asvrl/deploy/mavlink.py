"""MAVLink for ArduPilot Rover boats (BlueBoat and other skid-steer boats), with pymavlink
(``pip install asvrl[mavlink]``).

:class:`MavlinkLink` is the companion computer's side of the autopilot link for
:class:`~asvrl.deploy.OnboardController`: ``HEARTBEAT`` (the vehicle must say
``MAV_TYPE_SURFACE_BOAT``), ``ATTITUDE`` and ``LOCAL_POSITION_NED`` become timestamped poses in
this library's frames (:mod:`asvrl.geometry.frames`), a rangefinder's ``OBSTACLE_DISTANCE`` range
scans; the commands go out as ``RC_CHANNELS_OVERRIDE`` through the inverse of ArduPilot's
skid-steer mix (:func:`skid_unmix`). With a key every message out is signed and every message in
must be (MAVLink 2 signing; what fails is counted in ``dropped``, never acted on).

:class:`AutopilotSide` is the autopilot's side (for hardware in the loop: the twin speaks
MAVLink as the boat's autopilot would, override handling and failsafe included). A real
ArduPilot SITL is used the same way: point :class:`MavlinkLink` at its UDP address, e.g.
``sim_vehicle.py -v Rover --frame motorboat-skid --out=udp:127.0.0.1:14551`` and
``MavlinkLink(("127.0.0.1", 14551))`` bound there.
"""

from __future__ import annotations

import hashlib
import hmac
import math
import socket
import struct
import time
from dataclasses import dataclass

import numpy as np

from asvrl.geometry.frames import frd_attitude_to_flu, ned_to_world, world_to_ned

__all__ = ["skid_mix", "skid_unmix", "RoverRC", "MavlinkLink", "AutopilotSide", "SigningState", "split_frames", "mavlink_module"]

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


#: MAVLink 2 framing: magic, header, CRC and the signature block (link id, 48-bit timestamp, 6-byte tag)
_V2, _V1, _V2_HEADER, _V1_HEADER, _CRC, _SIGNATURE, _SIGNED = 0xFD, 0xFE, 10, 6, 2, 13, 0x01
#: a new signed stream may start at most this far behind our own timestamp (MAVLink 2 signing: one minute)
_NEW_STREAM_WINDOW = 60 * 100_000


def split_frames(data: bytes) -> tuple[list[bytes], int]:
    """The MAVLink frames of one UDP datagram and the count of bytes that frame nothing.

    A datagram is read on its own: a frame cut short at its end is dropped, never completed by the
    next datagram (one 3-byte ``FD FF 01`` must not swallow the genuine frames that follow)."""
    frames, i, junk = [], 0, 0
    while i < len(data):
        magic = data[i]
        if magic == _V2 and i + 3 <= len(data):
            n = _V2_HEADER + data[i + 1] + _CRC + (_SIGNATURE if data[i + 2] & _SIGNED else 0)
        elif magic == _V1 and i + 2 <= len(data):
            n = _V1_HEADER + data[i + 1] + _CRC
        else:
            n = 0
        if n == 0 or i + n > len(data):
            return frames, junk + len(data) - i
        frames.append(bytes(data[i : i + n]))
        i += n
    return frames, junk


class SigningState:
    """MAVLink 2 signing's receive side, checked before any state moves.

    The tag is the first 6 bytes of SHA-256(key + frame up to the timestamp); per stream (link id,
    system, component) the timestamp must strictly increase, and a new stream may start at most a
    minute behind our own timestamp. A stream's timestamp advances only on a verified frame (pymavlink's
    ``check_signature`` records it before the tag is checked: one forged frame stamped near 2^48
    would lock the genuine sender out)."""

    def __init__(self, key: bytes):
        self.key, self.streams, self.timestamp = bytes(key), {}, 0

    def check(self, frame: bytes, now: int) -> str | None:
        """``None`` when ``frame`` is signed with the key and new (``now``: our own signing
        timestamp, 10 us since 2015); else why it is refused. Only a verified frame moves the state."""
        if frame[0] != _V2 or not frame[2] & _SIGNED or len(frame) < _V2_HEADER + _CRC + _SIGNATURE:
            return "unsigned"
        if not hmac.compare_digest(hashlib.sha256(self.key + frame[:-6]).digest()[:6], frame[-6:]):
            return "bad_signature"
        self.timestamp = max(self.timestamp, now)
        link_id, stamp = frame[-13], int.from_bytes(frame[-12:-6], "little")
        stream = (link_id, frame[5], frame[6])
        last = self.streams.get(stream)
        if (last is not None and stamp <= last) or (last is None and stamp + _NEW_STREAM_WINDOW < self.timestamp):
            return "replayed"
        self.streams[stream] = stamp
        return None


def _now_stamp() -> int:
    """MAVLink 2 signing's clock: 10 us since 2015-01-01 00:00 UTC."""
    return int((time.time() - 1420070400) * 1e5)


class _Codec:
    """MAVLink 2 over a UDP socket: one parser per peer, each datagram read on its own, signed
    when given a key (every frame in must then be signed with it and new; see
    :class:`SigningState`). ``dropped`` counts what is refused, by reason; nothing refused changes
    any state."""

    REASONS = ("bad_signature", "unsigned", "replayed", "malformed", "wrong_peer", "wrong_source")

    def __init__(self, sock: socket.socket, system: int, component: int, key: bytes | None, link_id: int):
        m = mavlink_module()
        self.m, self.sock, self.peer = m, sock, None
        sink = self

        class _Out:
            def write(self, data):
                if sink.peer is not None:
                    sink.sock.sendto(data, sink.peer)

        self.tx = m.MAVLink(_Out(), srcSystem=system, srcComponent=component)
        self.parsers: dict = {}  # peer address -> its own decoder (sequence numbers are per sender)
        self.signing = None
        if key is not None:
            if len(key) != 32:
                raise ValueError(f"a MAVLink signing key has 32 bytes, got {len(key)}")
            self.tx.signing.secret_key = bytes(key)
            self.tx.signing.link_id = link_id
            self.tx.signing.sign_outgoing = True
            self.signing = SigningState(key)
        self.dropped = dict.fromkeys(self.REASONS, 0)

    def send(self, msg) -> None:
        if self.signing is not None:  # strictly increasing, from the wall clock
            self.tx.signing.timestamp = max(self.tx.signing.timestamp + 1, _now_stamp())
        self.tx.send(msg)

    def _parser(self, addr):
        p = self.parsers.get(addr)
        if p is None:
            if len(self.parsers) >= 64:  # a flood of spoofed source addresses cannot grow this without bound
                self.parsers.pop(next(iter(self.parsers)))
            p = self.parsers[addr] = self.m.MAVLink(None)
        return p

    def decode(self, data: bytes, addr) -> list:
        """The messages of one datagram from ``addr`` that pass framing, signature and CRC."""
        frames, junk = split_frames(data)
        if junk:
            self.dropped["malformed"] += 1
        out = []
        for frame in frames:
            if self.signing is not None:
                why = self.signing.check(frame, _now_stamp())
                if why is not None:
                    self.dropped[why] += 1
                    continue
            try:
                out.append(self._parser(addr).decode(bytearray(frame)))
            except (self.m.MAVError, struct.error, KeyError, ValueError, TypeError):
                self.dropped["malformed"] += 1
        return out

    def receive(self, accept=None):
        """Every message waiting on the socket as (message, sender address); from ``accept`` only, when given."""
        out = []
        while True:
            try:
                data, addr = self.sock.recvfrom(4096)
            except (BlockingIOError, TimeoutError):
                return out
            if accept is not None and addr != accept:
                self.dropped["wrong_peer"] += 1
                continue
            out += [(msg, addr) for msg in self.decode(data, addr)]


class MavlinkLink:
    """The companion computer's link to an ArduPilot Rover (see the module).

    Args:
        autopilot: the autopilot's UDP address (host, port).
        key: the 32-byte MAVLink 2 signing key (``None``: unsigned, as most boats run today).
        rc: the RC channel mapping. target: the autopilot's (system, component): messages from
            any other system or component (a ground station's forwarded heartbeat, a second
            vehicle's position) are counted in ``dropped["wrong_source"]`` and ignored.
        bind: the local address to listen on.
        clock_jump_s, clock_confirm: a message stamped more than ``clock_jump_s`` ahead of the clock
            is ignored (counted in ``clock_jumps``) unless ``clock_confirm`` consecutive ones agree
            (the clock re-anchors, counted in ``clock_reanchors``); one stamped behind it is kept
            (delay, a reboot: the clock follows within ``CLOCK_WINDOW_S``).
        clock_rate: autopilot seconds per local second (1 on a boat; the speed-up in a
            faster-than-real-time HIL run).
        rangefinder: the (system, component) whose ``OBSTACLE_DISTANCE`` goes to ``runtime.on_scan``
            (default: the target's) when the policy reads beams; a malformed one is counted in
            ``scans_refused``.
    """

    #: the clock's offset is the largest of the last this many (autopilot) seconds (network delay only lowers it)
    CLOCK_WINDOW_S = 5.0

    def __init__(self, autopilot: tuple[str, int], key: bytes | None = None, rc: RoverRC = RoverRC(),
                 target: tuple[int, int] = (1, 1), bind: tuple[str, int] = ("127.0.0.1", 0),
                 clock_jump_s: float = 2.0, clock_confirm: int = 10, clock_rate: float = 1.0,
                 rangefinder: tuple[int, int] | None = None):  # fmt: skip
        if not (math.isfinite(clock_jump_s) and clock_jump_s > 0 and clock_confirm >= 2):
            raise ValueError(f"MavlinkLink: clock_jump_s must be finite and > 0 and clock_confirm >= 2, got {clock_jump_s}, {clock_confirm}")
        if not (math.isfinite(clock_rate) and clock_rate > 0):
            raise ValueError(f"MavlinkLink: clock_rate must be finite and > 0, got {clock_rate}")
        self.clock_rate = float(clock_rate)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.codec = _Codec(self.sock, system=target[0], component=191, key=key, link_id=2)  # 191: onboard computer
        self.codec.peer = tuple(autopilot)
        self.rc, self.target = rc, target
        self.rangefinder, self.scans_refused = tuple(rangefinder if rangefinder is not None else target), 0
        self.vehicle_type: int | None = None
        self.not_a_boat = 0
        self._att: tuple[float, float, float, float, float] | None = None  # (t, roll, pitch, yaw, yawspeed)
        self._offset: float | None = None  # autopilot boot time - local monotonic time [s]
        self._window: list[tuple[float, float]] = []  # (arrival, offset) of the last CLOCK_WINDOW_S
        self._jump: list[float] = []  # offsets of consecutive stamps off the clock
        self.clock_jump_s, self.clock_confirm = float(clock_jump_s), int(clock_confirm)
        self.clock_jumps = self.clock_reanchors = 0
        self._last_heartbeat = -math.inf

    @property
    def dropped(self) -> dict:
        return dict(self.codec.dropped)

    def clock(self) -> float:
        """The autopilot's boot time now [s] (the stamps' time base): local monotonic time plus the
        offset of the earliest-arriving message of the last ``CLOCK_WINDOW_S`` (network delay only
        makes messages look older). NaN before the first stamp."""
        return self.clock_rate * time.monotonic() + (self._offset if self._offset is not None else math.nan)

    def _stamp(self, boot_ms: int) -> float | None:
        """The boot time of a message [s], or ``None`` when it lies more than ``clock_jump_s``
        ahead of the clock (a glitch, another system's stamp: one such stamp must not latch the
        clock ahead, which would make every genuine pose look stale). A forward jump confirmed by
        ``clock_confirm`` consecutive messages that agree with each other re-anchors the clock there.
        A stamp behind the clock (network delay, a loaded autopilot, a reboot) is returned as it is:
        the runtime judges its age; the clock, the largest offset of the last ``CLOCK_WINDOW_S``,
        follows a reboot once the window has passed."""
        t, now = boot_ms * 1e-3, self.clock_rate * time.monotonic()
        off = t - now
        if self._offset is None or off <= self._offset + self.clock_jump_s:
            self._window = [(s, o) for s, o in self._window if now - s <= self.CLOCK_WINDOW_S] + [(now, off)]
            self._offset = max(o for _, o in self._window)
            self._jump = []
            return t
        self._jump = [o for o in self._jump if abs(o - off) <= self.clock_jump_s] + [off]
        self.clock_jumps += 1
        if len(self._jump) >= self.clock_confirm:
            self._offset, self._window, self._att = max(self._jump), [(now, max(self._jump))], None
            self._jump = []
            self.clock_reanchors += 1
            return t
        return None

    def _ours(self, msg) -> bool:
        """Whether a message comes from the autopilot we fly (its system and component)."""
        if (msg.get_srcSystem(), msg.get_srcComponent()) == tuple(self.target):
            return True
        self.codec.dropped["wrong_source"] += 1
        return False

    def poll(self, runtime) -> int:
        """Every message waiting: the vehicle's heartbeat, attitude and position into
        ``runtime.on_pose`` (stamped with the autopilot's boot time). Only the target system and
        component are listened to; a pose counts only once that vehicle said it is a surface boat.
        Returns how many messages were read."""
        msgs = self.codec.receive(accept=self.codec.peer)
        m = self.codec.m
        for msg, _ in msgs:
            kind = msg.get_type()
            if kind == "OBSTACLE_DISTANCE":  # from the rangefinder alone, and only to a policy that reads beams
                if (msg.get_srcSystem(), msg.get_srcComponent()) != self.rangefinder:
                    self.codec.dropped["wrong_source"] += 1
                elif getattr(runtime, "ranges_spec", None) is not None:
                    self._scan(msg, runtime)
                continue
            if not self._ours(msg):
                continue
            if kind == "HEARTBEAT":
                self.vehicle_type = msg.type
                if msg.type != m.MAV_TYPE_SURFACE_BOAT:
                    self.not_a_boat += 1
            elif kind == "ATTITUDE":
                t = self._stamp(msg.time_boot_ms)
                if t is not None:
                    self._att = (t, msg.roll, msg.pitch, msg.yaw, msg.yawspeed)
            elif kind == "LOCAL_POSITION_NED" and self._att is not None and self.vehicle_type == m.MAV_TYPE_SURFACE_BOAT:
                t = self._stamp(msg.time_boot_ms)
                if t is None or self._att is None:  # off the clock, or the clock re-anchored
                    continue
                _, roll, pitch, yaw, yawspeed = self._att
                x, y, psi, u, v, r = ned_to_world(msg.x, msg.y, yaw, msg.vx, msg.vy, yawspeed)
                runtime.on_pose(t, (float(x), float(y), float(psi)), (float(u), float(v), float(r)),
                                frd_attitude_to_flu(roll, pitch))  # fmt: skip
        return len(msgs)

    def _scan(self, msg, runtime) -> None:
        """OBSTACLE_DISTANCE -> ``runtime.on_scan``, at its boot time (``time_usec`` < ~31 years) or arrival."""
        from asvrl.geometry.scans import from_obstacle_distance

        try:
            scan = from_obstacle_distance(msg)
        except ValueError:
            self.scans_refused += 1
            return
        t = self._stamp(int(msg.time_usec) // 1000) if msg.time_usec < 10**15 else self.clock()
        if t is not None and math.isfinite(t):
            runtime.on_scan(t, scan)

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
    ``RC_OVERRIDE_TIME``) the throttle goes to zero (the failsafe). Overrides and heartbeats count
    only from the ``companion`` (system, component) and only when addressed to this autopilot
    (``RC_CHANNELS_OVERRIDE``'s target system and component); the others are counted in
    ``codec.dropped["wrong_source"]``."""

    def __init__(self, key: bytes | None = None, rc: RoverRC = RoverRC(), override_timeout: float = 1.0,
                 system: int = 1, companion: tuple[int, int] | None = None):  # fmt: skip
        self.system, self.companion = int(system), tuple(companion) if companion is not None else (int(system), 191)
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
            kind = msg.get_type()
            ours = (msg.get_srcSystem(), msg.get_srcComponent()) == self.companion
            if kind == "RC_CHANNELS_OVERRIDE":
                ours = ours and msg.target_system == self.system and msg.target_component in (0, 1)
            if not ours:
                self.codec.dropped["wrong_source"] += 1
                continue
            if kind == "RC_CHANNELS_OVERRIDE":
                cmd = self.rc.command([msg.chan1_raw, msg.chan2_raw, msg.chan3_raw, msg.chan4_raw, msg.chan5_raw,
                                       msg.chan6_raw, msg.chan7_raw, msg.chan8_raw])  # fmt: skip
                if cmd is not None:
                    self.codec.peer = addr
                    self.latest, self.last_override = np.asarray(cmd), t
                    self.overrides += 1
                    self._failsafe = False
            elif kind == "HEARTBEAT":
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
