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
"""

from __future__ import annotations

import struct

import numpy as np

__all__ = ["POSE", "DETECTIONS", "COMMAND", "STOP", "pack_pose", "pack_detections", "pack_command", "pack_stop",
           "unpack"]  # fmt: skip

POSE, DETECTIONS, COMMAND, STOP = 1, 2, 3, 4
_HEAD = struct.Struct("<BId")
_POSE = struct.Struct("<BId8d")
_DETS = struct.Struct("<BIdH")
_CMD = struct.Struct("<BId2d")


def pack_pose(seq: int, stamp: float, pose, velocity, attitude) -> bytes:
    return _POSE.pack(POSE, seq & 0xFFFFFFFF, stamp, *map(float, pose), *map(float, velocity), *map(float, attitude))


def pack_detections(seq: int, stamp: float, pixels) -> bytes:
    px = np.asarray(pixels, dtype="<f8").reshape(-1, 2)
    if len(px) > 0xFFFF:
        raise ValueError(f"too many detections in one message: {len(px)}")
    return _DETS.pack(DETECTIONS, seq & 0xFFFFFFFF, stamp, len(px)) + px.tobytes()


def pack_command(seq: int, stamp: float, command) -> bytes:
    left, right = (float(c) for c in np.asarray(command, float).reshape(2))
    return _CMD.pack(COMMAND, seq & 0xFFFFFFFF, stamp, left, right)


def pack_stop(seq: int = 0, stamp: float = 0.0) -> bytes:
    return _HEAD.pack(STOP, seq, stamp)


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
        return kind, seq, stamp, None
    raise ValueError(f"unknown message type {kind}")
