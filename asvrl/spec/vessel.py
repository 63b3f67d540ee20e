"""Parameter dataclasses of the Kingfisher ASV (the capture task's are in :mod:`asvrl.spec.task`).

Every physical constant of the library lives here, with the defaults of the reference
(`shared/reference/kingfisher.md`): the authors' training code and Gazebo description, where the
paper and code disagree the default is the one marked **default** there. Both simulation stages
read these dataclasses; nothing else is shared between them.

Units are SI. Frames: body x forward, y left, z up; yaw counter-clockwise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = [
    "BOLLARD_PULL_TABLE",
    "PARAM_KEYS",
    "ThrusterParams",
    "WindageParams",
    "VesselParams",
    "HydrostaticParams",
    "HULL_FOOTPRINT",
    "NET_OPENING",
]

#: The Kingfisher's hull footprint on the water, (length, beam) [m], centred on the body origin
#: (reference/kingfisher.md: a 1.35 m x 0.98 m catamaran).
HULL_FOOTPRINT: tuple[float, float] = (1.35, 0.98)

#: The net opening between the Kingfisher's hulls, body frame (x forward, y left) [m]: the hulls
#: are 0.98 m apart outside (the twin's hydrostatic box: 1.0 m) with pontoons 0.127 m wide (its
#: waterplane area 0.33 m^2 over 2 x 1.3 m), leaving a 0.75 m gap; less a bottle's diameter
#: (~0.07 m) and a margin for the pontoon's rounding, a bottle whose centre is within 0.30 m of the
#: centre line is inside. Along x the opening runs from the bows (x = +0.65 m, half the 1.3 m
#: pontoon) back to the net's closed end, taken at x = -0.10 m just behind the boat's centre.
NET_OPENING = {"x_min": -0.10, "x_max": 0.65, "half_width": 0.30}

#: Bollard-pull thrust [N] of one thruster at commands -1.0, -0.9, ..., +1.0 (21 points).
BOLLARD_PULL_TABLE: tuple[float, ...] = (
    -4.0, -4.0, -4.0, -4.0, -2.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.5, 1.5, 4.75, 8.25, 16.0, 19.5, 19.5, 19.5,
)  # fmt: skip


#: Per-env physical parameters of stage 1 and their trailing shapes; the names by which conditions,
#: domain randomization and ``("params", key)`` reset entries refer to the vessel's physics.
PARAM_KEYS: dict[str, tuple[int, ...]] = {
    "mass": (),  # m [kg]
    "izz": (),  # yaw inertia about the CG [kg m^2]
    "cog": (2,),  # (x_g, y_g) [m]
    "linear_damping": (3,),  # D_l for (u, v, r)
    "quadratic_damping": (3,),  # D_q for (u, v, r)
    "thrust_gain": (2,),  # multiplier of each thruster's table thrust (left, right)
    "external_wrench": (3,),  # constant body-frame (F_x [N], F_y [N], M_z [N m])
}


@dataclass
class ThrusterParams:
    """The two fixed thrusters of the Kingfisher.

    Attributes:
        table: thrust [N] at equally spaced commands from -1 to +1 (linear interpolation); the left
            thruster's, and the right one's too unless ``table_right`` is given.
        positions: (x, y) [m] of the left and right thruster in the body frame.
        table_right: the right thruster's own table (same length; e.g. identified separately by
            :mod:`asvrl.sysid`). ``None``: both thrusters share ``table``.
    """

    table: tuple[float, ...] = BOLLARD_PULL_TABLE
    positions: tuple[tuple[float, float], tuple[float, float]] = (
        (-0.53, 0.377654),
        (-0.53, -0.377654),
    )
    table_right: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if len(self.table) < 2:
            raise ValueError(f"thrust table needs at least 2 points, got {len(self.table)}")
        for name, t in (("table", self.table), ("table_right", self.table_right)):
            if t is None:
                continue
            a = [float(x) for x in t]
            if not all(math.isfinite(x) for x in a) or any(b < x for x, b in zip(a, a[1:])):
                raise ValueError(f"thrust {name} must be finite and non-decreasing in the command, got {t}")
        if self.table_right is not None and len(self.table_right) != len(self.table):
            raise ValueError(f"table_right needs the {len(self.table)} points of table, got {len(self.table_right)}")
        try:
            pos = [[float(c) for c in p] for p in self.positions]
        except (TypeError, ValueError):
            pos = None
        if pos is None or len(pos) != 2 or any(len(p) != 2 or not all(map(math.isfinite, p)) for p in pos):
            raise ValueError(f"positions must be ((x_left, y_left), (x_right, y_right)) in finite metres, got {self.positions!r}")

    @property
    def tables(self) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(left, right) thrust tables."""
        return self.table, (self.table if self.table_right is None else self.table_right)

    def table_array(self):
        """The table as stage 1 and the twin take it: ``[n]`` shared, or ``[2, n]`` (left, right)."""
        import numpy as np

        return np.asarray(self.table if self.table_right is None else (self.table, self.table_right), dtype=float)


@dataclass
class WindageParams:
    """Wind loads on the hull above the water (Fossen 2021, Sec. 10.1, coefficient form).

    With the relative wind (u_rw, v_rw) = (u, v) - R(psi)^T v_wind in body axes, its speed V_rw and
    angle of attack gamma_rw = -atan2(v_rw, u_rw), the loads are

        X = q C_X A_F,  Y = q C_Y A_L,  N = x_cp Y + q C_N2 A_L L,   q = rho_a V_rw^2 / 2
        C_X = -c_x cos gamma_rw,  C_Y = c_y sin gamma_rw,  C_N2 = c_n sin 2 gamma_rw,

    i.e. X = -(rho_a c_x A_F / 2) V_rw u_rw and Y = -(rho_a c_y A_L / 2) V_rw v_rw (smooth at
    V_rw = 0). The yaw moment is the lateral force acting at ``x_cp`` ahead of the body origin (the
    centroid of the lateral area, Blendermann's s_L) plus an optional sin 2 gamma term. With
    x_cp > 0 the one stable drifting heading is bow downwind (the wind from astern): the field's
    7-minute drift log of the unactuated boat (surge -0.14 .. 0.29 m/s, sway -0.15 .. 0.06 m/s) is
    dominated by forward surge, which is what a boat drifting bow first shows. x_cp < 0 turns the bow
    into the wind instead.

    Figures for the Kingfisher (1.35 m x 0.98 m, about 0.3 m of hull, deck box and camera mast above
    the waterline): A_F = 0.98 m x 0.25 m, A_L = 1.35 m x 0.30 m; c_x, c_y inside Fossen's ranges for
    small craft (0.5-0.9, 0.7-0.95). A 5 m/s beam wind on the boat at rest gives Y = 5.0 N, which
    the sway damping balances at 0.05 m/s; from astern X = 2.25 N, a surge drift of 0.35 m/s. The
    still-air drag of the moving boat (0.02 N at 0.6 m/s) is part of the identified hydrodynamic
    damping, so the loads are applied only where a wind is simulated.

    Attributes:
        air_density: rho_a [kg/m^3].
        frontal_area: A_F [m^2]; lateral_area: A_L [m^2]; length: L_oa [m].
        cx, cy: surge and sway coefficients; cn: the sin 2 gamma yaw coefficient.
        x_cp: centroid of the lateral area ahead of the body origin [m].
    """

    air_density: float = 1.225
    frontal_area: float = 0.245
    lateral_area: float = 0.405
    length: float = 1.35
    cx: float = 0.6
    cy: float = 0.8
    cn: float = 0.0
    x_cp: float = 0.10

    def __post_init__(self) -> None:
        values = (self.air_density, self.frontal_area, self.lateral_area, self.length, self.cx, self.cy, self.cn, self.x_cp)
        if not all(math.isfinite(float(x)) for x in values):
            raise ValueError("WindageParams values must be finite")
        if min(self.air_density, self.frontal_area, self.lateral_area, self.length, self.cx, self.cy) < 0:
            raise ValueError("WindageParams densities, areas, length and cx, cy must be >= 0")

    @property
    def surge_coefficient(self) -> float:
        """k_x = rho_a c_x A_F / 2: X = -k_x V_rw u_rw."""
        return 0.5 * self.air_density * self.cx * self.frontal_area

    @property
    def sway_coefficient(self) -> float:
        """k_y = rho_a c_y A_L / 2: Y = -k_y V_rw v_rw."""
        return 0.5 * self.air_density * self.cy * self.lateral_area

    @property
    def yaw_coefficient(self) -> float:
        """k_n = rho_a c_n A_L L: the sin 2 gamma moment is -k_n u_rw v_rw."""
        return self.air_density * self.cn * self.lateral_area * self.length


@dataclass
class VesselParams:
    """Rigid body and hydrodynamics of the vessel (diagonal Fossen damping, body frame).

    Attributes:
        mass: rigid-body mass m [kg] (training code and Gazebo: 35.0; paper text: 35.82).
        izz: yaw inertia about the centre of gravity [kg m^2].
        ixx, iyy: roll and pitch inertia about the CG [kg m^2] (6-DOF stage only).
        cog: centre of gravity (x_g, y_g, z_g) [m] relative to the body origin.
        linear_damping: D_l for [u, v, w, p, q, r] (system identification, final).
        quadratic_damping: D_q for [u, v, w, p, q, r]; drag is -(D_l + D_q |nu|) nu.
        thrusters: thruster geometry and bollard-pull table.
        windage: wind loads on the hull (used only where a wind is simulated).
        thrust_gain: (left, right) factor on each thruster's table thrust (1: the table as
            measured; :mod:`asvrl.sysid` identifies it from logs).

    ``VesselParams.from_yaml(path)`` / ``params.to_yaml(path)`` read and write the YAML that
    ``recipes/identify.py`` produces (``yaml.safe_load``, every field type-checked).
    """

    mass: float = 35.0
    izz: float = 8.061
    ixx: float = 1.0
    iyy: float = 2.0
    cog: tuple[float, float, float] = (0.0, 0.0, 0.0)
    linear_damping: tuple[float, ...] = (0.0, 99.99, 99.99, 13.0, 13.0, 5.83)
    quadratic_damping: tuple[float, ...] = (17.257603, 99.99, 10.0, 5.0, 5.0, 17.33600724)
    thrusters: ThrusterParams = field(default_factory=ThrusterParams)
    windage: WindageParams = field(default_factory=WindageParams)
    thrust_gain: tuple[float, float] = (1.0, 1.0)

    def __post_init__(self) -> None:
        if len(self.thrust_gain) != 2 or not all(math.isfinite(float(g)) and g >= 0 for g in self.thrust_gain):
            raise ValueError(f"thrust_gain must be two finite factors >= 0, got {self.thrust_gain}")
        if self.mass <= 0 or self.izz <= 0:
            raise ValueError(f"mass and izz must be positive, got {self.mass}, {self.izz}")
        if len(self.linear_damping) != 6 or len(self.quadratic_damping) != 6:
            raise ValueError("damping vectors must have 6 entries [u, v, w, p, q, r]")
        if len(self.cog) != 3:
            raise ValueError("cog must be (x_g, y_g, z_g)")
        values = (self.mass, self.izz, self.ixx, self.iyy, *self.cog, *self.linear_damping, *self.quadratic_damping)
        if not all(math.isfinite(float(x)) for x in values):
            raise ValueError("VesselParams values must be finite")
        if min(self.linear_damping) < 0 or min(self.quadratic_damping) < 0:
            raise ValueError("damping coefficients must be >= 0")
        if self.ixx <= 0 or self.iyy <= 0:
            raise ValueError(f"ixx and iyy must be positive, got {self.ixx}, {self.iyy}")

    @classmethod
    def from_yaml(cls, path) -> VesselParams:
        """Reads a vessel YAML (``to_yaml``'s, ``recipes/identify.py``'s); never executes code."""
        from asvrl.spec.io import load_yaml

        return load_yaml(path, cls)

    def to_yaml(self, path) -> None:
        """Writes every field as YAML (atomically)."""
        from asvrl.spec.io import save_yaml

        save_yaml(self, path)

    @property
    def planar_linear_damping(self) -> tuple[float, float, float]:
        """D_l for (u, v, r)."""
        d = self.linear_damping
        return (d[0], d[1], d[5])

    @property
    def planar_quadratic_damping(self) -> tuple[float, float, float]:
        """D_q for (u, v, r)."""
        d = self.quadratic_damping
        return (d[0], d[1], d[5])


@dataclass
class HydrostaticParams:
    """Hull geometry for the 6-DOF stage (the stage-1 planar model does not use it).

    Attributes:
        water_density: rho [kg/m^3].
        gravity: g [m/s^2].
        hull_length, hull_width: the hydrostatic box of the catamaran [m].
        waterplane_area: A_wp [m^2] of the two pontoons.
        max_draught: the hull's depth below the deck line [m].
    """

    water_density: float = 997.0
    gravity: float = 9.81
    hull_length: float = 1.3
    hull_width: float = 1.0
    waterplane_area: float = 0.33
    max_draught: float = 0.20
