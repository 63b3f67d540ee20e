"""ArduPilot DataFlash logs (``.bin``, read with pymavlink's ``DFReader``; ``pip install asvrl[mavlink]``)
into the identification log.

A Rover boat (BlueBoat and other skid-steer ArduPilot boats) logs its EKF state in ``XKF1``
(``PN``, ``PE`` [m] north/east of the EKF origin, ``VN``, ``VE`` [m/s], ``Yaw`` [deg] clockwise
from north; core ``C`` 0), its gyro in ``IMU`` (``GyrZ`` [rad/s] about the body's down axis) and
its servo outputs in ``RCOU`` (``C1`` ... [us] PWM; the skid-steer throttle of each side on the
channels set to ``SERVOn_FUNCTION`` 73 / 74). These are NED and FRD frames; this library's are a
world with z up and yaw counter-clockwise from world x, and a body with x forward and y left, so:
world x = east, y = north, psi = pi/2 - yaw; the body velocity is the world velocity rotated by
-psi; r = -GyrZ. A PWM of ``pwm_neutral`` +- ``pwm_range`` is a command of 0 +- 1.

pymavlink has no DataFlash writer; the tests write the format ArduPilot documents (``FMT``
records, then messages) byte by byte and read it back through ``DFReader``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from asvrl.geometry import frames
from asvrl.logs.sample import check_stamps, to_manoeuvre_log
from asvrl.sysid.logs import ManoeuvreLog

__all__ = ["DataFlashFields", "read_dataflash", "ned_to_world"]


@dataclass(frozen=True)
class DataFlashFields:
    """Which messages and channels hold the boat's state and commands (ArduPilot Rover defaults;
    BlueBoat: throttle left on servo 1, right on servo 3)."""

    ekf: str = "XKF1"
    ekf_core: int = 0
    imu: str = "IMU"
    outputs: str = "RCOU"
    left_channel: int = 1
    right_channel: int = 3
    pwm_neutral: float = 1500.0
    pwm_range: float = 400.0


def ned_to_world(north, east, yaw_deg, v_north, v_east, yaw_rate_frd):
    """NED position / velocity, heading [deg, clockwise from north, as DataFlash logs it] and FRD
    yaw rate -> this library's (x, y, psi) and body (u, v, r) (:func:`asvrl.geometry.frames.ned_to_world`)."""
    return frames.ned_to_world(north, east, np.radians(np.asarray(yaw_deg, dtype=float)), v_north, v_east, yaw_rate_frd)


def _mavlink():
    try:
        from pymavlink import DFReader
    except ImportError as e:  # pragma: no cover - the extra is installed by make test
        raise ImportError("reading DataFlash logs needs pymavlink: pip install 'asvrl[mavlink]'") from e
    return DFReader


def read_dataflash(path: str | Path, fields: DataFlashFields = DataFlashFields(), period: float | None = None) -> ManoeuvreLog:
    """A :class:`~asvrl.sysid.ManoeuvreLog` from an ArduPilot DataFlash ``.bin`` (see the module).
    ``period``: the log's control period [s] (default: the median interval of the outputs)."""
    DFReader = _mavlink()
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"DataFlash log not found: {path}")
    try:
        log = DFReader.DFReader_binary(str(path), zero_time_base=True)
    except Exception as e:  # noqa: BLE001 - whatever the parser raises, the file is named
        raise ValueError(f"{path.name}: not a readable DataFlash log ({type(e).__name__}: {e})") from e
    ekf, imu, out = [], [], []
    lc, rc = f"C{fields.left_channel}", f"C{fields.right_channel}"
    try:
        while (m := log.recv_match(type=[fields.ekf, fields.imu, fields.outputs])) is not None:
            kind = m.get_type()
            t = float(m.TimeUS) * 1e-6
            if kind == fields.ekf and int(getattr(m, "C", 0)) == fields.ekf_core:
                ekf.append((t, m.PN, m.PE, m.Yaw, m.VN, m.VE))
            elif kind == fields.imu and int(getattr(m, "I", 0)) == 0:
                imu.append((t, m.GyrZ))
            elif kind == fields.outputs:
                out.append((t, (getattr(m, lc) - fields.pwm_neutral) / fields.pwm_range,
                            (getattr(m, rc) - fields.pwm_neutral) / fields.pwm_range))  # fmt: skip
    except AttributeError as e:
        raise ValueError(f"{path.name}: a {kind} message has no field {e.name!r}") from None
    if not ekf:
        raise ValueError(f"{path.name}: no {fields.ekf} (core {fields.ekf_core}) messages")
    if not imu:
        raise ValueError(f"{path.name}: no {fields.imu} messages (the yaw rate)")
    e, g = np.asarray(ekf, dtype=float), np.asarray(imu, dtype=float)
    check_stamps(path.name, fields.ekf, e[:, 0])
    check_stamps(path.name, fields.imu, g[:, 0])  # interpolated below: unsorted stamps would give any yaw rate
    gz = np.interp(e[:, 0], g[:, 0], g[:, 1])
    x, y, psi, u, v, r = ned_to_world(e[:, 1], e[:, 2], e[:, 3], e[:, 4], e[:, 5], gz)
    odo = np.column_stack([e[:, 0], x, y, psi, u, v, r])
    return to_manoeuvre_log(path.name, odo, np.asarray(out, dtype=float).reshape(-1, 3), period,
                            streams=(fields.ekf, fields.outputs))  # fmt: skip
