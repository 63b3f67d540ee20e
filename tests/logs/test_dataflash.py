"""ArduPilot DataFlash logs into the identification log, through pymavlink's DFReader.

pymavlink has no DataFlash writer (it reads them: ``DFReader``), so ``_write_dataflash`` writes the
format ArduPilot documents byte by byte: ``FMT`` records (type 128: type, length, name, format,
columns), then messages, each behind the header 0xA3 0x95 and its type."""

import math
import struct

import numpy as np
import pytest

from asvrl.logs.dataflash import DataFlashFields, ned_to_world, read_dataflash
from asvrl.sysid import simulate_twin_log

_PACK = {"Q": "Q", "B": "B", "f": "f", "H": "H", "n": "4s", "N": "16s", "Z": "64s"}


def _fmt(mtype: int, name: str, fmt: str, cols: str) -> bytes:
    length = 3 + struct.calcsize("<" + "".join(_PACK[c] for c in fmt))
    return b"\xa3\x95\x80" + struct.pack("<BB4s16s64s", mtype, length, name.encode(), fmt.encode(), cols.encode())


def _msg(mtype: int, fmt: str, *values) -> bytes:
    return bytes([0xA3, 0x95, mtype]) + struct.pack("<" + "".join(_PACK[c] for c in fmt), *values)


def _write_dataflash(path, log, left_ch=1, right_ch=3, t0_us=5_000_000, extra=b""):
    """A Rover log of ``log`` (this library's frames) in NED/FRD, as ArduPilot writes it."""
    out = [_fmt(128, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns"), _fmt(200, "XKF1", "QBfffff", "TimeUS,C,Yaw,VN,VE,PN,PE"),
           _fmt(201, "IMU", "QBf", "TimeUS,I,GyrZ"), _fmt(202, "RCOU", "QHHHH", "TimeUS,C1,C2,C3,C4")]  # fmt: skip
    for t, c, p, v in zip(log.t, log.command, log.pose, log.velocity):
        us = t0_us + int(round(t * 1e6))
        cs, sn = math.cos(p[2]), math.sin(p[2])
        ve, vn = cs * v[0] - sn * v[1], sn * v[0] + cs * v[1]  # body (forward, left) -> world (east, north)
        yaw = math.degrees(math.pi / 2 - p[2])
        out.append(_msg(200, "QBfffff", us, 0, yaw, vn, ve, p[1], p[0]))
        out.append(_msg(200, "QBfffff", us, 1, 0.0, 0.0, 0.0, 99.0, 99.0))  # the second EKF core: ignored
        out.append(_msg(201, "QBf", us, 0, -v[2]))
        pwm = [1500] * 4
        pwm[left_ch - 1], pwm[right_ch - 1] = (int(round(1500 + 400 * x)) for x in c)
        out.append(_msg(202, "QHHHH", us, *pwm))
    path.write_bytes(b"".join(out) + extra)
    return path


def test_ned_to_this_librarys_frames_in_all_four_quadrants_by_hand():
    # heading north (yaw 0) is psi = 90 deg; east (yaw 90) is psi = 0; south is -90; west is 180
    for yaw, psi in ((0.0, 90.0), (90.0, 0.0), (180.0, -90.0), (270.0, -180.0)):
        x, y, p, *_ = ned_to_world(0.0, 0.0, yaw, 0.0, 0.0, 0.0)
        assert math.degrees(float(p)) == pytest.approx(psi)
    # a point 3 m north and 4 m east is world (4, 3); one south-west is (-4, -3)
    assert tuple(map(float, ned_to_world(3.0, 4.0, 0.0, 0.0, 0.0, 0.0)[:2])) == (4.0, 3.0)
    assert tuple(map(float, ned_to_world(-3.0, -4.0, 0.0, 0.0, 0.0, 0.0)[:2])) == (-4.0, -3.0)
    # heading north-east (yaw 45) moving north at 1 m/s: forward 1/sqrt2, to the left 1/sqrt2
    _, _, _, u, v, r = ned_to_world(0.0, 0.0, 45.0, 1.0, 0.0, 0.2)
    assert (float(u), float(v), float(r)) == pytest.approx((math.sqrt(0.5), math.sqrt(0.5), -0.2))
    # heading south-west (yaw 225) moving west at 2 m/s: forward sqrt2, to the right sqrt2
    _, _, _, u, v, _ = ned_to_world(0.0, 0.0, 225.0, 0.0, -2.0, 0.0)
    assert (float(u), float(v)) == pytest.approx((math.sqrt(2.0), -math.sqrt(2.0)))


def test_a_rover_log_reads_back_as_the_log_it_was_written_from(tmp_path):
    log = simulate_twin_log(duration_s=8.0, seed=5)
    back = read_dataflash(_write_dataflash(tmp_path / "00000001.BIN", log))
    assert len(back) == len(log) and back.dt == pytest.approx(0.1, abs=1e-9)
    np.testing.assert_allclose(back.pose[:, :2], log.pose[:, :2], atol=1e-5)  # float32 in the log
    np.testing.assert_allclose(np.unwrap(back.pose[:, 2]) - np.unwrap(log.pose[:, 2]), 0.0, atol=1e-5)
    np.testing.assert_allclose(back.velocity, log.velocity, atol=1e-5)
    np.testing.assert_allclose(back.command, log.command, atol=1.3e-3)  # whole microseconds of PWM: 1/400 steps
    other = DataFlashFields(left_channel=2, right_channel=4)
    again = read_dataflash(_write_dataflash(tmp_path / "b.bin", log, left_ch=2, right_ch=4), other)
    np.testing.assert_allclose(again.command, back.command)


def test_a_broken_dataflash_log_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="DataFlash log not found"):
        read_dataflash(tmp_path / "none.bin")
    (tmp_path / "empty.bin").write_bytes(_fmt(128, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns"))
    with pytest.raises(ValueError, match="no XKF1"):
        read_dataflash(tmp_path / "empty.bin")
    log = simulate_twin_log(duration_s=2.0, seed=6)
    with pytest.raises(ValueError, match="no IMU"):
        read_dataflash(_write_dataflash(tmp_path / "x.bin", log), DataFlashFields(imu="IMU2"))
    # garbage after the last message (as ArduPilot's logs often end) is skipped, not trusted
    tail = _write_dataflash(tmp_path / "tail.bin", log, extra=bytes(range(256)) * 3)
    assert len(read_dataflash(tail)) == len(log)


def test_a_timeus_reset_is_refused_not_interleaved(tmp_path):
    """An autopilot reboot mid-log restarts TimeUS: the two halves would interleave when sorted
    (and they did); the reader names the stream and the index instead."""
    from asvrl.sysid import ManoeuvreLog

    log = simulate_twin_log(duration_s=20.0, seed=2)
    half = lambda a, b: ManoeuvreLog(log.t[a:b] - log.t[a], log.command[a:b], log.pose[a:b], log.velocity[a:b])  # noqa: E731
    first = _write_dataflash(tmp_path / "a.bin", half(0, 100), t0_us=5_000_000)
    second = _write_dataflash(tmp_path / "b.bin", half(100, 200), t0_us=2_000_000)  # after the reboot: earlier TimeUS
    body = second.read_bytes()
    header_len = 4 * (3 + struct.calcsize("<BB4s16s64s"))
    (tmp_path / "reset.bin").write_bytes(first.read_bytes() + body[header_len:])
    with pytest.raises(ValueError, match=r"reset.bin: XKF1 stamp 100 \(2\.0+ s\) is before stamp 99"):
        read_dataflash(tmp_path / "reset.bin")
    assert len(read_dataflash(first)) == 100
