"""The HIL wire format's authentication: a datagram is acted on only when it is authentic, new and
from the expected peer (MAVLink 2's signing model); every other one is dropped and counted."""

import os
import stat

import numpy as np
import pytest

from asvrl.deploy import messages as msg


@pytest.fixture
def key(tmp_path):
    return msg.load_key(msg.make_key(tmp_path / "mission.key"))


def test_a_signed_datagram_opens_and_the_key_file_is_the_owners_alone(tmp_path, key):
    assert stat.S_IMODE(os.stat(tmp_path / "mission.key").st_mode) == 0o600 and len(key) == 32
    v = msg.Verifier(key)
    kind, seq, stamp, cmd = v.open(msg.Signer(key, 2).sign(msg.pack_command(5, 1.5, (0.25, -0.5))))
    assert (kind, seq, stamp, cmd.tolist()) == (msg.COMMAND, 5, 1.5, [0.25, -0.5]) and v.accepted == 1
    with pytest.raises(FileExistsError):
        msg.make_key(tmp_path / "mission.key")  # never overwritten
    os.chmod(tmp_path / "mission.key", 0o644)
    with pytest.raises(ValueError, match="readable by others"):
        msg.load_key(tmp_path / "mission.key")
    (tmp_path / "short.key").write_text("abcd")
    os.chmod(tmp_path / "short.key", 0o600)
    with pytest.raises(ValueError, match="32 bytes in hex"):
        msg.load_key(tmp_path / "short.key")


def _reason(v, data, sender=None):
    with pytest.raises(msg.AuthError) as e:
        v.open(data, sender)
    return e.value.reason


def test_forged_replayed_stale_foreign_and_short_datagrams_are_dropped_and_counted(key):
    v = msg.Verifier(key, peer=("127.0.0.1", 9000))
    s = msg.Signer(key, 1)
    good = s.sign(msg.pack_stop(1, 2.0))
    assert _reason(v, good, ("127.0.0.1", 9001)) == "wrong_peer"
    assert v.open(good, ("127.0.0.1", 9000))[0] == msg.STOP
    assert _reason(v, good, ("127.0.0.1", 9000)) == "replayed"  # the same datagram again
    forged = bytearray(s.sign(msg.pack_command(2, 2.1, (1.0, 1.0))))
    forged[14] ^= 0x01  # one bit of the command changed after signing
    assert _reason(v, bytes(forged)) == "bad_tag"
    other = msg.Signer(os.urandom(32), 1)
    assert _reason(v, other.sign(msg.pack_stop())) == "bad_tag"  # signed with another key
    assert _reason(v, msg.pack_stop() + b"\x00" * 30) == "bad_tag"  # a crafted STOP with room for a signature
    assert _reason(v, msg.pack_stop() + b"\x00" * 13) == "short"  # the 13+ byte STOP that stopped the boat
    assert v.dropped == {"short": 1, "key_id": 0, "bad_tag": 3, "replayed": 1, "stale": 0, "wrong_peer": 1, "malformed": 0}


def test_stale_timestamps_are_refused():
    key = os.urandom(32)
    v = msg.Verifier(key, window_s=10.0)
    s = msg.Signer(key, 1)
    import time

    ts = int((time.time() - 60.0) * 1e6)
    body = msg.pack_stop()
    stale = body + msg._SIG.pack(0, 1, ts) + msg._tag(key, 0, body, 1, ts)
    assert _reason(v, stale) == "stale"
    assert v.open(s.sign(body))[0] == msg.STOP


def test_lengths_and_sizes_are_checked_per_type():
    with pytest.raises(ValueError, match="STOP datagram must be 13 bytes"):
        msg.unpack(msg.pack_stop() + b"\x00")
    assert msg.unpack(msg.pack_stop(-1))[1] == 0xFFFFFFFF  # wrapped like the other packers
    assert msg.MAX_DETECTIONS == 4091
    with pytest.raises(ValueError, match="one signed datagram carries 4091"):
        msg.pack_detections(1, 0.0, np.zeros((4092, 2)))
    assert len(msg.Signer(os.urandom(32), 1).sign(msg.pack_detections(1, 0.0, np.zeros((4091, 2))))) <= 65507


def test_the_trailer_and_tag_by_hand():
    """The signed datagram against its spec, computed with hmac directly: body, key id (u8), link id
    (u8), timestamp (u64 LE, us), then HMAC-SHA256(key, key id | body | link id | timestamp)[:16]."""
    import hashlib
    import hmac
    import struct

    key = bytes(range(32))
    body = msg.pack_command(7, 3.25, (0.5, -0.25))
    data = msg.Signer(key, link_id=5, key_id=2).sign(body)
    assert len(data) == len(body) + 1 + 1 + 8 + 16 and data[: len(body)] == body
    key_id, link_id, ts = struct.unpack_from("<BBQ", data, len(body))
    assert (key_id, link_id) == (2, 5)
    want = hmac.new(key, bytes([2]) + body + bytes([5]) + ts.to_bytes(8, "little"), hashlib.sha256).digest()[:16]
    assert data[-16:] == want
    v = msg.Verifier(key, key_id=2)
    # the timestamp is under the tag: a captured datagram restamped fresh does not open
    restamped = data[: len(body) + 2] + (ts + 1_000).to_bytes(8, "little") + data[-16:]
    assert _reason(v, restamped) == "bad_tag"
    # all 16 bytes of the tag count, the last 8 too
    tail = bytearray(data)
    tail[-1] ^= 0x80
    assert _reason(v, bytes(tail)) == "bad_tag"
    assert v.open(data)[3].tolist() == [0.5, -0.25]


def test_the_key_id_is_checked_even_when_the_tag_matches():
    key = os.urandom(32)
    v = msg.Verifier(key, key_id=0)
    assert _reason(v, msg.Signer(key, 1, key_id=1).sign(msg.pack_stop())) == "key_id"
    assert v.dropped["key_id"] == 1 and v.accepted == 0


def test_the_signer_forces_strictly_increasing_timestamps(monkeypatch):
    """A frozen or stepped-back wall clock still gives every datagram a newer timestamp (else the
    verifier drops the genuine ones as replayed)."""
    import struct
    import time as _time

    key = os.urandom(32)
    s, v = msg.Signer(key, 1), msg.Verifier(key, window_s=1e6)
    now = [_time.time()]
    monkeypatch.setattr(msg.time, "time", lambda: now[0])
    stamps = []
    for step in (0.0, 0.0, 0.0, -5.0, 0.0):
        now[0] += step
        d = s.sign(msg.pack_stop())
        stamps.append(struct.unpack_from("<Q", d, 13 + 2)[0])
        v.open(d)
    assert all(b > a for a, b in zip(stamps, stamps[1:])) and v.accepted == 5


def test_a_detections_datagram_with_trailing_bytes_is_refused(key):
    d = msg.pack_detections(3, 1.0, [[10.0, 20.0], [30.0, 40.0]])
    assert msg.unpack(d)[3].tolist() == [[10.0, 20.0], [30.0, 40.0]]
    for extra in (b"\x00", b"\x00" * 16):
        with pytest.raises(ValueError, match="DETECTIONS datagram for 2 detections must be"):
            msg.unpack(d + extra)
        v = msg.Verifier(key)
        assert _reason(v, msg.Signer(key, 1).sign(d + extra)) == "malformed"
