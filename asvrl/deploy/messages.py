"""The hardware-in-the-loop wire format: small little-endian UDP datagrams.

Every message starts with ``type`` (uint8), ``seq`` (uint32, per sender, +1 per message) and
``stamp`` (float64 seconds on the mission clock):

===========  ====  ==========================================================================
message      type  payload after the header
===========  ====  ==========================================================================
POSE         1     x, y, psi [m, rad], u, v, r [m/s, rad/s], roll, pitch [rad]: 8 x float64
DETECTIONS   2     n (uint16), then n x (u, v) pixel float64 pairs; ``stamp`` is the image time
COMMAND      3     left, right thruster commands in [-1, 1]: 2 x float64
STOP         4     none (twin -> runtime: the run is over; runtime -> twin: the tour is done)
===========  ====  ==========================================================================

:func:`unpack` raises ``ValueError`` naming the problem for a datagram of the wrong size or type.

Over the wire every datagram is signed (:class:`Signer`) and checked (:class:`Verifier`) with a
per-mission 32-byte key kept in a file only its owner can read (:func:`make_key`,
:func:`load_key`): a datagram with a bad tag, a replayed or stale timestamp, a wrong length for its
type or from another peer is dropped and counted, never acted on.
"""

from __future__ import annotations

import hashlib
import hmac
import math
import os
import secrets
import stat
import struct
import time
from pathlib import Path

import numpy as np

__all__ = ["POSE", "DETECTIONS", "COMMAND", "STOP", "pack_pose", "pack_detections", "pack_command", "pack_stop",
           "unpack", "MAX_DETECTIONS", "AuthError", "Signer", "Verifier", "make_key", "load_key"]  # fmt: skip

POSE, DETECTIONS, COMMAND, STOP = 1, 2, 3, 4
_HEAD = struct.Struct("<BId")
_POSE = struct.Struct("<BId8d")
_DETS = struct.Struct("<BIdH")
_CMD = struct.Struct("<BId2d")
#: detections one signed UDP datagram (65507 bytes of payload at most) can carry
MAX_DETECTIONS = (65507 - 15 - 26) // 16


def pack_pose(seq: int, stamp: float, pose, velocity, attitude) -> bytes:
    return _POSE.pack(POSE, seq & 0xFFFFFFFF, stamp, *map(float, pose), *map(float, velocity), *map(float, attitude))


def pack_detections(seq: int, stamp: float, pixels) -> bytes:
    px = np.asarray(pixels, dtype="<f8").reshape(-1, 2)
    if len(px) > MAX_DETECTIONS:
        raise ValueError(f"too many detections in one message: {len(px)} (one signed datagram carries {MAX_DETECTIONS})")
    return _DETS.pack(DETECTIONS, seq & 0xFFFFFFFF, stamp, len(px)) + px.tobytes()


def pack_command(seq: int, stamp: float, command) -> bytes:
    left, right = (float(c) for c in np.asarray(command, float).reshape(2))
    return _CMD.pack(COMMAND, seq & 0xFFFFFFFF, stamp, left, right)


def pack_stop(seq: int = 0, stamp: float = 0.0) -> bytes:
    return _HEAD.pack(STOP, seq & 0xFFFFFFFF, stamp)


def unpack(data: bytes) -> tuple[int, int, float, object]:
    """``(type, seq, stamp, payload)``: payload is ``(pose, velocity, attitude)`` arrays for POSE,
    the pixels [n, 2] for DETECTIONS, the command [2] for COMMAND, ``None`` for STOP."""
    if len(data) < _HEAD.size:
        raise ValueError(f"datagram of {len(data)} bytes is shorter than the {_HEAD.size}-byte header")
    kind, seq, stamp = _HEAD.unpack_from(data)
    if kind == POSE:
        if len(data) != _POSE.size:
            raise ValueError(f"POSE datagram must be {_POSE.size} bytes, got {len(data)}")
        v = np.array(_POSE.unpack(data)[3:])
        return kind, seq, stamp, (v[0:3], v[3:6], v[6:8])
    if kind == DETECTIONS:
        if len(data) < _DETS.size:
            raise ValueError(f"DETECTIONS datagram shorter than its {_DETS.size}-byte header")
        n = _DETS.unpack_from(data)[3]
        if len(data) != _DETS.size + 16 * n:
            raise ValueError(f"DETECTIONS datagram for {n} detections must be {_DETS.size + 16 * n} bytes, got {len(data)}")
        return kind, seq, stamp, np.frombuffer(data, dtype="<f8", offset=_DETS.size).reshape(n, 2).copy()
    if kind == COMMAND:
        if len(data) != _CMD.size:
            raise ValueError(f"COMMAND datagram must be {_CMD.size} bytes, got {len(data)}")
        return kind, seq, stamp, np.array(_CMD.unpack(data)[3:])
    if kind == STOP:
        if len(data) != _HEAD.size:
            raise ValueError(f"STOP datagram must be {_HEAD.size} bytes, got {len(data)}")
        return kind, seq, stamp, None
    raise ValueError(f"unknown message type {kind}")


# ---------------------------------------------------------------------------- authentication
#: the signature trailer after a message body: key id (uint8), link id (uint8), timestamp (uint64,
#: microseconds on the sender's clock, strictly increasing per link), tag (16 bytes: HMAC-SHA256
#: over the key id, body, link id and timestamp, truncated), as MAVLink 2's message signing
_SIG = struct.Struct("<BBQ")
TAG_BYTES = 16
TRAILER_BYTES = _SIG.size + TAG_BYTES
KEY_BYTES = 32


class AuthError(ValueError):
    """A datagram that must not be acted on; ``reason`` is the counter it goes to."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason = reason


def make_key(path) -> Path:
    """A new random 32-byte mission key in ``path`` (hex, created 0600; an existing file is refused)."""
    p = Path(path)
    fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(secrets.token_hex(KEY_BYTES) + "\n")
    return p


def load_key(path) -> bytes:
    """The key in ``path``: refused unless a regular file readable by its owner alone (mode 0600 or
    0400) holding 32 bytes in hex."""
    p = Path(path)
    st = p.stat()
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(f"key file {p} is not a regular file")
    if st.st_mode & 0o077:
        raise ValueError(f"key file {p} is readable by others (mode {stat.S_IMODE(st.st_mode):o}); chmod 600 it")
    text = p.read_text().strip()
    try:
        key = bytes.fromhex(text)
    except ValueError:
        raise ValueError(f"key file {p} must hold {KEY_BYTES} bytes in hex") from None
    if len(key) != KEY_BYTES:
        raise ValueError(f"key file {p} must hold {KEY_BYTES} bytes in hex, got {len(key)}")
    return key


def _tag(key: bytes, key_id: int, body: bytes, link_id: int, timestamp: int) -> bytes:
    msg = bytes([key_id]) + body + bytes([link_id]) + timestamp.to_bytes(8, "little")
    return hmac.new(key, msg, hashlib.sha256).digest()[:TAG_BYTES]


class Signer:
    """Signs the datagrams of one link (``link_id``) with ``key``; timestamps in microseconds of
    ``time.time()``, forced strictly increasing (a restarted sender keeps increasing)."""

    def __init__(self, key: bytes, link_id: int, key_id: int = 0):
        if len(key) != KEY_BYTES:
            raise ValueError(f"Signer: the key must be {KEY_BYTES} bytes, got {len(key)}")
        if not (0 <= link_id <= 255 and 0 <= key_id <= 255):
            raise ValueError(f"Signer: link_id and key_id must be in [0, 255], got {link_id}, {key_id}")
        self.key, self.link_id, self.key_id, self._last = key, link_id, key_id, 0

    def sign(self, body: bytes) -> bytes:
        ts = max(self._last + 1, int(time.time() * 1e6))
        self._last = ts
        return body + _SIG.pack(self.key_id, self.link_id, ts) + _tag(self.key, self.key_id, body, self.link_id, ts)


class Verifier:
    """Checks signed datagrams: the tag, the key id, a timestamp newer than the last one of its link
    and within ``window_s`` of this clock, and (``peer`` given) the sender's address. Every drop
    is counted by reason in ``dropped``; :meth:`open` raises :class:`AuthError` for one."""

    REASONS = ("short", "key_id", "bad_tag", "replayed", "stale", "wrong_peer", "malformed")

    def __init__(self, key: bytes, key_id: int = 0, window_s: float = 10.0, peer=None):
        if len(key) != KEY_BYTES:
            raise ValueError(f"Verifier: the key must be {KEY_BYTES} bytes, got {len(key)}")
        if not (math.isfinite(window_s) and window_s > 0):
            raise ValueError(f"Verifier: window_s must be positive and finite, got {window_s}")
        self.key, self.key_id, self.window_us, self.peer = key, key_id, int(window_s * 1e6), peer
        self._last: dict[int, int] = {}
        self.dropped = dict.fromkeys(self.REASONS, 0)
        self.accepted = 0

    def _drop(self, reason: str, detail: str):
        self.dropped[reason] += 1
        raise AuthError(reason, detail)

    def open(self, data: bytes, sender=None) -> tuple[int, int, float, object]:
        """``unpack`` of the body of an authentic datagram from ``sender``."""
        if self.peer is not None and sender is not None and tuple(sender) != tuple(self.peer):
            self._drop("wrong_peer", f"from {sender}, expected {self.peer}")
        if len(data) < _HEAD.size + TRAILER_BYTES:
            self._drop("short", f"{len(data)} bytes cannot hold a header and a signature")
        body, sig, tag = data[:-TRAILER_BYTES], data[-TRAILER_BYTES:-TAG_BYTES], data[-TAG_BYTES:]
        key_id, link_id, ts = _SIG.unpack(sig)
        if key_id != self.key_id:
            self._drop("key_id", f"key id {key_id}, expected {self.key_id}")
        if not hmac.compare_digest(tag, _tag(self.key, key_id, body, link_id, ts)):
            self._drop("bad_tag", "the signature does not match")
        if ts <= self._last.get(link_id, -1):
            self._drop("replayed", f"timestamp {ts} not after the last ({self._last[link_id]}) of link {link_id}")
        if abs(ts - int(time.time() * 1e6)) > self.window_us:
            self._drop("stale", f"timestamp {ts / 1e6:.3f} s is outside the {self.window_us / 1e6:g} s window")
        try:
            out = unpack(body)
        except ValueError as e:
            self._drop("malformed", str(e))
        self._last[link_id] = ts
        self.accepted += 1
        return out
