"""Manoeuvre logs for identification: the CSV format, reading and writing it, and twin-made logs.

A log is one CSV file with a header and one row per control period (uniform spacing):

==========  ====================================================================================
column      meaning
==========  ====================================================================================
t           time [s], strictly increasing with a constant step (the control period)
cmd_left    left thruster command in [-1, 1] sent at ``t`` (held until the next row)
cmd_right   right thruster command in [-1, 1]
x, y        measured position [m] in a world frame (any origin; x/y right-handed, z up)
psi         measured heading [rad], counter-clockwise from world x (any wrapping)
u, v        measured body-frame surge and sway velocity [m/s] (x forward, y left)
r           measured yaw rate [rad/s], counter-clockwise
==========  ====================================================================================

The measurements of row k are taken at ``t_k``, before the command of row k acts. Extra columns
are ignored; a missing column, a non-numeric or non-finite value, a command outside [-1, 1] or an
irregular time step raise ``ValueError`` naming the row.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["LOG_COLUMNS", "ManoeuvreLog", "read_log_csv", "write_log_csv", "random_commands", "simulate_twin_log"]

LOG_COLUMNS = ("t", "cmd_left", "cmd_right", "x", "y", "psi", "u", "v", "r")


@dataclass
class ManoeuvreLog:
    """One log: ``t`` [T], ``command`` [T, 2], ``pose`` [T, 3] (x, y, psi), ``velocity`` [T, 3] (u, v, r)."""

    t: np.ndarray
    command: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float)
        self.command = np.asarray(self.command, dtype=float)
        self.pose = np.asarray(self.pose, dtype=float)
        self.velocity = np.asarray(self.velocity, dtype=float)
        n = len(self.t)
        if n < 2:
            raise ValueError(f"a log needs at least 2 rows, got {n}")
        for name, a, w in (("command", self.command, 2), ("pose", self.pose, 3), ("velocity", self.velocity, 3)):
            if a.shape != (n, w):
                raise ValueError(f"{name} must be [{n}, {w}], got {a.shape}")
        for name in ("t", "command", "pose", "velocity"):
            a = getattr(self, name)
            bad = ~np.isfinite(a).reshape(n, -1).all(-1)
            if bad.any():
                raise ValueError(f"{name} is not finite in row(s) {np.flatnonzero(bad)[:8].tolist()}")
        out = np.abs(self.command) > 1.0 + 1e-9
        if out.any():
            raise ValueError(f"commands must be in [-1, 1]; row(s) {np.flatnonzero(out.any(-1))[:8].tolist()} are not")
        dt = np.diff(self.t)
        if (dt <= 0).any():
            raise ValueError(f"t must increase strictly; it does not after row(s) {np.flatnonzero(dt <= 0)[:8].tolist()}")
        if np.abs(dt - dt.mean()).max() > 1e-3 * dt.mean() + 1e-9:
            raise ValueError(f"t must have a constant step (the control period); steps range {dt.min():.4g} .. {dt.max():.4g} s")

    @property
    def dt(self) -> float:
        """The control period [s]."""
        return float(np.diff(self.t).mean())

    def __len__(self) -> int:
        return len(self.t)


def read_log_csv(path: str | Path) -> ManoeuvreLog:
    """Reads a log in the format above."""
    with open(path, newline="", encoding="utf-8-sig") as f:  # a spreadsheet's byte-order mark is not a name
        reader = csv.DictReader(f)
        reader.fieldnames = [n.strip() for n in (reader.fieldnames or [])]  # "t, x" spreadsheets write spaces
        missing = [c for c in LOG_COLUMNS if c not in reader.fieldnames]
        if missing:
            raise ValueError(f"{Path(path).name}: missing column(s) {missing}; a log needs {list(LOG_COLUMNS)}")
        rows = []
        for i, row in enumerate(reader):
            try:
                rows.append([float(row[c]) for c in LOG_COLUMNS])
            except (TypeError, ValueError) as e:
                raise ValueError(f"{Path(path).name}: row {i}: not a number ({e})") from None
    if not rows:
        raise ValueError(f"{Path(path).name}: no data rows")
    a = np.asarray(rows)
    return ManoeuvreLog(t=a[:, 0], command=a[:, 1:3], pose=a[:, 3:6], velocity=a[:, 6:9])


def write_log_csv(log: ManoeuvreLog, path: str | Path) -> None:
    """Writes ``log`` in the format above."""
    a = np.column_stack((log.t, log.command, log.pose, log.velocity))
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(LOG_COLUMNS)
        w.writerows([[f"{x:.6f}" for x in row] for row in a])


def random_commands(duration_s: float, dt: float, rng: np.random.Generator, hold_s=(1.0, 4.0)) -> np.ndarray:
    """Piecewise-constant random manoeuvres ``[T, 2]``: a forward level U[0.3, 1] and a turn
    U[-0.6, 0.6] held for U[hold_s] seconds, with occasional stops and reversals, so surge, turn
    and the thrust table's whole range are excited."""
    n = int(round(duration_s / dt))
    out = np.zeros((n, 2))
    k = 0
    while k < n:
        m = max(1, int(round(rng.uniform(*hold_s) / dt)))
        kind = rng.uniform()
        if kind < 0.1:
            level, turn = 0.0, 0.0
        elif kind < 0.2:
            level, turn = rng.uniform(-1.0, -0.5), rng.uniform(-0.3, 0.3)
        else:
            level, turn = rng.uniform(0.3, 1.0), rng.uniform(-0.6, 0.6)
        out[k : k + m] = np.clip([level - turn, level + turn], -1.0, 1.0)
        k += m
    return out


def simulate_twin_log(config=None, duration_s: float = 120.0, seed: int = 0, commands: np.ndarray | None = None) -> ManoeuvreLog:
    """A log of the stage-2 twin (``TwinConfig``, default sensors on) under ``commands`` [T, 2]
    (default :func:`random_commands`), as the boat's logger would write it: commands sent and the
    localization's measurements, at the control rate."""
    from asvrl.envs.twin import KingfisherTwin, TwinConfig

    cfg = config if config is not None else TwinConfig()
    rng = np.random.default_rng(seed)
    cmds = random_commands(duration_s, cfg.control_dt, rng) if commands is None else np.asarray(commands, dtype=float)
    twin = KingfisherTwin(cfg)
    twin.reset(seed=seed)
    t, pose, vel = [], [], []
    for c in cmds:
        m = twin.measured()
        t.append(twin.state.t)
        pose.append(m["pose"])
        vel.append(m["velocity"])
        twin.step(c)
    psi = np.unwrap(np.array(pose)[:, 2])
    pose = np.column_stack((np.array(pose)[:, :2], psi))
    t = np.round(np.array(t) / cfg.control_dt) * cfg.control_dt  # the logger's clock: exact periods
    if not math.isclose(t[1] - t[0], cfg.control_dt, rel_tol=1e-6):
        raise RuntimeError("twin clock out of step with its control period")
    return ManoeuvreLog(t=t, command=cmds, pose=pose, velocity=np.array(vel))
