"""Stage 2: ``KingfisherTwin``, the higher-fidelity single-boat simulator (NumPy).

On top of the 6-DOF hull model (:mod:`.model`): the MCU emulated at its own tick (slew limit,
command timeout), the bollard-pull thrust table, per-thruster loss of effectiveness, current and
wind as Ornstein-Uhlenbeck processes, an RTK/INS sensor model (its own rates, the Gauss-Markov
errors of a navigation filter's output), an optional localization delay, and payload changes
mid-run. Every constant is a config field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from asvrl.envs.twin.mcu import MotorController
from asvrl.envs.twin.model import HullGeometry, RigidBodyModel, ScalarModel, coriolis, euler_rate, rotation
from asvrl.envs.twin.sensors import GaussMarkov2, NavigationSensors
from asvrl.envs.twin.weather import SurfaceWeather
from asvrl.geometry import world_to_body, wrap_angle
from asvrl.spec.twin import TwinConfig

__all__ = ["KingfisherTwin", "TwinState", "GaussMarkov2"]


@dataclass
class TwinState:
    """True state: ``eta`` (x, y, z, phi, theta, psi) world, ``nu`` (u, v, w, p, q, r) body, time."""

    eta: np.ndarray
    nu: np.ndarray
    t: float = 0.0


class KingfisherTwin:
    """The stage-2 simulator of one boat.

    ``step(command)`` advances one control period with the command (left, right) in [-1, 1]
    arriving at the MCU now; ``command=None`` sends nothing (the MCU times out). ``measured()``
    is what the localization gives the controller, ``state`` the truth.

    Examples:
        >>> twin = KingfisherTwin(TwinConfig(weather=WeatherConfig(enabled=False)))
        >>> twin.reset(pose=(0, 0, 0), velocity=(0.5, 0, 0))
        >>> for _ in range(50):
        ...     twin.step((0.6, 0.6))
        >>> twin.state.nu[0]  # surge speed [m/s]
    """

    _PLANAR = np.array([0, 1, 5])

    def __init__(self, config: TwinConfig | None = None):
        self.cfg = config if config is not None else TwinConfig()
        c, v, h = self.cfg, self.cfg.vessel, self.cfg.hydrostatics
        self.keel_depth = v.mass / (h.water_density * h.waterplane_area)
        self.hull = HullGeometry(h.hull_length, h.hull_width, h.waterplane_area, h.max_draught)
        self._table = np.asarray(v.thrusters.table, dtype=float)
        self._tables = None if v.thrusters.table_right is None else np.asarray(v.thrusters.tables, dtype=float)
        self._grid = np.linspace(-1.0, 1.0, len(self._table))
        self._thr_pos = np.array([[x, y, -c.thruster_depth] for x, y in v.thrusters.positions])
        self._n_sub = int(round(c.control_dt / c.physics_dt))
        self._thrust_gain = np.asarray(c.thrust_gain, dtype=float) * np.asarray(v.thrust_gain, dtype=float)
        self._drag_scale = self._dq_override = self._dl_override = self._izz = None
        self.model = self._build_model(v.mass, v.cog, None)
        self.mcu = MotorController(c.mcu)
        self.weather = SurfaceWeather(c.weather)
        self.sensors = NavigationSensors(c.sensors)
        self.reset()

    # ---------------------------------------------------------------- construction
    def _build_model(self, mass: float, cog, drag_scale) -> RigidBodyModel:
        c, v, h = self.cfg, self.cfg.vessel, self.cfg.hydrostatics
        inertia = (v.ixx, v.iyy, self._izz or v.izz)
        ratios = np.asarray(c.added_mass_ratios) if c.added_mass else np.zeros(6)
        added = ratios * np.array([mass, mass, mass, *inertia])
        d_lin, d_quad = np.asarray(v.linear_damping, float), np.asarray(v.quadratic_damping, float)
        if self._dl_override is not None:
            d_lin = self._dl_override.copy()
        if self._dq_override is not None:
            d_quad = self._dq_override.copy()
        if drag_scale is not None:
            d_lin, d_quad = d_lin * drag_scale, d_quad * drag_scale
        r_g = (cog[0], cog[1], c.cog_height)
        model = RigidBodyModel(mass, inertia, r_g, added, d_lin, d_quad, self.hull, h.water_density, h.gravity,
                               self.keel_depth)  # fmt: skip
        self._fast = ScalarModel(model, c.fluid_coriolis and c.added_mass)
        return model

    def set_payload(self, mass: float | None = None, cog_xy=None, drag_scale=None, quadratic_damping=None,
                    linear_damping=None, izz: float | None = None, resettle: bool = False) -> None:  # fmt: skip
        """Changes mass, yaw inertia, CG (x, y) or drag mid-run (the net fills).

        ``drag_scale`` multiplies both damping vectors (a scalar or a 6-vector);
        ``quadratic_damping`` / ``linear_damping`` replace D_q / D_l (6 entries, ``None`` entries
        keep their value). The hull is unchanged, so a heavier boat floats deeper (live buoyancy).
        ``resettle`` puts it at its new equilibrium at once (a load present from the start rather
        than added). Non-finite values, a non-positive mass or inertia and negative damping raise.
        """
        m = self.model.mass if mass is None else float(mass)
        if not (math.isfinite(m) and m > 0):
            raise ValueError(f"mass must be positive and finite, got {m}")
        if izz is not None:
            if not (math.isfinite(izz) and izz > 0):
                raise ValueError(f"izz must be positive and finite, got {izz}")
            self._izz = float(izz)
        cog = self.model.cog[:2] if cog_xy is None else np.asarray(cog_xy, float)
        if not np.all(np.isfinite(cog)):
            raise ValueError(f"cog_xy must be finite, got {cog_xy}")
        if drag_scale is not None:
            self._drag_scale = np.broadcast_to(np.asarray(drag_scale, float), (6,)).copy()
        for name, given, attr in (("quadratic_damping", quadratic_damping, "_dq_override"),
                                  ("linear_damping", linear_damping, "_dl_override")):  # fmt: skip
            if given is None:
                continue
            current = getattr(self, attr)
            base = current if current is not None else np.asarray(getattr(self.cfg.vessel, name), float)
            new = np.array([b if q is None else float(q) for b, q in zip(base, given)])
            if len(given) != 6 or not np.all(np.isfinite(new)) or np.any(new < 0):
                raise ValueError(f"{name} needs 6 finite entries >= 0 (None keeps one), got {given}")
            setattr(self, attr, new)
        self.model = self._build_model(m, cog, self._drag_scale)
        if resettle and self.cfg.heave_roll_pitch:
            self.state.eta[2] = self._equilibrium_heave()
            self.state.eta[3:5] = 0.0

    # ---------------------------------------------------------------- reset
    def reset(self, pose=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0), command=(0.0, 0.0), seed: int | None = None,
              settle: bool = True, t: float = 0.0) -> None:  # fmt: skip
        """Starts at planar ``pose`` (x, y, psi) and ``velocity`` (u, v, r), MCU output ``command``,
        at time ``t`` (a later ``t`` keeps a running clock: stamps stay increasing across resets).

        With ``settle`` the hull starts at its hydrostatic equilibrium (no transient bob).
        """
        c = self.cfg
        self.rng = np.random.default_rng(c.seed if seed is None else seed)
        self._drag_scale = None
        self._dq_override = self._dl_override = self._izz = None
        self.model = self._build_model(c.vessel.mass, c.vessel.cog, None)
        x, y, psi = (float(a) for a in pose)
        u, v, r = (float(a) for a in velocity)
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"reset time must be finite, got {t}")
        self.state = TwinState(np.array([x, y, 0.0, 0.0, 0.0, psi]), np.array([u, v, 0.0, 0.0, 0.0, r]), t)
        if settle and c.heave_roll_pitch:
            self.state.eta[2] = self._equilibrium_heave()
        self.mcu.reset(command, t)
        self.weather.reset(self.rng)
        self.thrust = np.zeros(2)
        self.failure = None
        self.rejected_commands = 0
        self._thrust_wrench()
        self.sensors.reset(self.state, self.rng)

    def _equilibrium_heave(self) -> float:
        """Heave z where buoyancy balances weight for the level hull (solved on the prisms)."""
        m = self.model
        area = m.prism_area * len(m.prism_xy)
        h = m.mass / (m.rho * area)  # immersion at the keel
        return self.keel_depth - h

    # ---------------------------------------------------------------- actuation
    def thrust_from_command(self, command: np.ndarray) -> np.ndarray:
        """Bollard-pull table lookup (np.interp, saturating at the ends; each thruster its own table
        when the vessel has two)."""
        c = np.clip(command, -1.0, 1.0)
        if self._tables is None:
            return np.interp(c, self._grid, self._table)
        c = np.asarray(c, dtype=float)
        return np.stack([np.interp(c[..., i], self._grid, self._tables[i]) for i in range(2)], -1)

    @property
    def mcu_output(self) -> np.ndarray:
        """The MCU's output: the commands the thrusters run on (loss of effectiveness applied)."""
        return self.mcu.output

    @property
    def mcu_target(self) -> np.ndarray:
        """The latest command the MCU received (zero after its timeout)."""
        return self.mcu.target

    @property
    def current(self) -> np.ndarray:
        """The surface current (world x, y) [m/s]."""
        return self.weather.current

    @property
    def wind(self) -> np.ndarray:
        """The wind force and moment (world X, Y [N], N [N m])."""
        return self.weather.wind

    def _thrust_wrench(self) -> None:
        """Body wrench of the two thrusters for the current MCU output (constant between ticks)."""
        thrust = self.thrust_from_command(self.mcu_output) * self._thrust_gain
        self.thrust = thrust
        f = np.zeros(6)
        for k in range(2):
            force = np.array([thrust[k], 0.0, 0.0])
            f[:3] += force
            f[3:] += np.cross(self._thr_pos[k], force)
        fx, fy, mz = self.cfg.external_wrench
        f[0], f[1], f[5] = f[0] + fx, f[1] + fy, f[5] + mz
        self._tau_thr = tuple(float(x) for x in f)

    def _tau(self) -> tuple:
        """Thrusters plus wind; the wind force is horizontal, rotated into body axes by the yaw."""
        t = self._tau_thr
        if not self.cfg.weather.enabled:
            return t
        fx, fy, mz = (float(w) for w in self.wind)
        psi = float(self.state.eta[5])
        bx, by = world_to_body(fx, fy, psi)
        wx, wy = self.cfg.weather.wind_velocity
        if wx or wy:
            lx, ly, ln = self.windage_loads(float(self.state.nu[0]), float(self.state.nu[1]), psi, wx, wy)
            bx, by, mz = bx + lx, by + ly, mz + ln
        return (t[0] + bx, t[1] + by, t[2], t[3], t[4], t[5] + mz)

    def windage_loads(self, u: float, v: float, psi: float, wind_x: float, wind_y: float) -> tuple[float, float, float]:
        """Body (X, Y, N) of the air velocity (wind_x, wind_y) on the hull moving at (u, v), heading psi.

        Fossen's form: relative wind u_rw = u - u_w, v_rw = v - v_w (the wind in body axes),
        gamma = -atan2(v_rw, u_rw), q = rho_a V_rw^2 / 2; X = -q c_x cos(gamma) A_F,
        Y = q c_y sin(gamma) A_L, N = x_cp Y + q c_n sin(2 gamma) A_L L.
        """
        w = self.cfg.vessel.windage
        c, s = math.cos(psi), math.sin(psi)
        u_rw = u - (c * wind_x + s * wind_y)
        v_rw = v - (-s * wind_x + c * wind_y)
        q = 0.5 * w.air_density * (u_rw * u_rw + v_rw * v_rw)
        gamma = -math.atan2(v_rw, u_rw)
        y = q * w.cy * math.sin(gamma) * w.lateral_area
        return (-q * w.cx * math.cos(gamma) * w.frontal_area, y,
                w.x_cp * y + q * w.cn * math.sin(2.0 * gamma) * w.lateral_area * w.length)  # fmt: skip

    # ---------------------------------------------------------------- dynamics
    def _deriv(self, eta: np.ndarray, nu: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c, m = self.cfg, self.model
        r_nb = rotation(eta[3], eta[4], eta[5])
        nu_c = np.zeros(6)
        if c.weather.enabled:
            nu_c[:3] = r_nb.T @ np.array([self.current[0], self.current[1], 0.0])
        nu_r = nu - nu_c
        rhs = tau + m.hydrostatics(eta[2], r_nb) - coriolis(m.m_rb, nu) - m.damping(nu_r)
        if c.fluid_coriolis and c.added_mass:
            rhs = rhs - coriolis(m.m_a, nu_r)
        if c.heave_roll_pitch:
            nu_dot = m.m_inv @ rhs
        else:
            idx = self._PLANAR
            mm = (m.m_rb + m.m_a)[np.ix_(idx, idx)]
            nu_dot = np.zeros(6)
            nu_dot[idx] = np.linalg.solve(mm, rhs[idx])
        eta_dot = np.concatenate((r_nb @ nu[:3], euler_rate(eta[3], eta[4]) @ nu[3:]))
        if not c.heave_roll_pitch:
            eta_dot[2:5] = 0.0
        return eta_dot, nu_dot

    def _rk4(self, dt: float) -> None:
        s, tau = self.state, self._tau()
        if not self.cfg.heave_roll_pitch:  # planar subsystem: matrix form (reference path)
            e0, n0, tv = s.eta, s.nu, np.asarray(tau)
            k1e, k1n = self._deriv(e0, n0, tv)
            k2e, k2n = self._deriv(e0 + 0.5 * dt * k1e, n0 + 0.5 * dt * k1n, tv)
            k3e, k3n = self._deriv(e0 + 0.5 * dt * k2e, n0 + 0.5 * dt * k2n, tv)
            k4e, k4n = self._deriv(e0 + dt * k3e, n0 + dt * k3n, tv)
            s.eta = e0 + dt / 6.0 * (k1e + 2 * k2e + 2 * k3e + k4e)
            s.nu = n0 + dt / 6.0 * (k1n + 2 * k2n + 2 * k3n + k4n)
        else:
            f, cur = self._fast.derivative, (float(self.current[0]), float(self.current[1]))
            e0, n0 = tuple(s.eta.tolist()), tuple(s.nu.tolist())
            k1e, k1n = f(e0, n0, tau, cur)
            h = 0.5 * dt
            k2e, k2n = f(tuple(a + h * b for a, b in zip(e0, k1e)), tuple(a + h * b for a, b in zip(n0, k1n)), tau, cur)
            k3e, k3n = f(tuple(a + h * b for a, b in zip(e0, k2e)), tuple(a + h * b for a, b in zip(n0, k2n)), tau, cur)
            k4e, k4n = f(tuple(a + dt * b for a, b in zip(e0, k3e)), tuple(a + dt * b for a, b in zip(n0, k3n)), tau, cur)
            w = dt / 6.0
            s.eta = np.array([a + w * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(e0, k1e, k2e, k3e, k4e)])
            s.nu = np.array([a + w * (b + 2 * c + 2 * d + e) for a, b, c, d, e in zip(n0, k1n, k2n, k3n, k4n)])
        s.eta[5] = wrap_angle(float(s.eta[5]))

    #: roll or pitch beyond which the hull counts as capsized [rad]
    CAPSIZE_ANGLE = math.radians(60.0)

    def hull_failure(self) -> str | None:
        """``"capsized"`` (roll or pitch past 60 deg), ``"submerged"`` (every buoyancy prism fully
        under water: the deck is awash and buoyancy cannot grow), else ``None``."""
        if self.failure is not None:
            return self.failure
        e = self.state.eta
        if not np.all(np.isfinite(e)) or abs(e[3]) > self.CAPSIZE_ANGLE or abs(e[4]) > self.CAPSIZE_ANGLE:
            return "capsized"
        if self.cfg.heave_roll_pitch:
            m = self.model
            keel = np.column_stack((m.prism_xy, np.full(len(m.prism_xy), -m.keel_depth)))
            zw = e[2] + keel @ rotation(e[3], e[4], e[5])[2]
            if np.all(-zw >= m.hull.height - 1e-9):
                return "submerged"
        return None

    def step(self, command=None) -> None:
        """One control period: the command reaches the MCU now, then physics at ``physics_dt``.

        A command with a NaN or an infinity is treated as no command at all (the MCU's timeout
        path: it holds, then drops to zero), so it never enters the state. After a capsize or a
        submersion (:meth:`hull_failure`) the state is frozen and ``failure`` names it.
        """
        c = self.cfg
        s = self.state
        if self.failure is not None:
            return
        if command is not None and not np.all(np.isfinite(np.asarray(command, dtype=float))):
            self.rejected_commands += 1
            command = None
        if command is not None:
            cmd = np.clip(np.asarray(command, dtype=float), -1.0, 1.0)
            cmd = cmd * (1.0 - np.asarray(c.loss_of_effectiveness))
            self.mcu.receive(cmd, s.t)
        for _ in range(self._n_sub):
            if self.mcu.due(s.t):  # MCU tick: slew, and the slow weather update
                self.mcu.tick(s.t)
                self._thrust_wrench()
                self.weather.step(1.0 / c.mcu.tick_hz)
            elif not c.mcu.enabled and command is not None and s.t == self.mcu.last_command_t:
                self._thrust_wrench()  # without an MCU the new command acts at once
            try:
                self._rk4(c.physics_dt)
            except FloatingPointError:  # Euler-angle singularity: pitch reached 90 deg
                self.failure = "capsized"
                return
            s.t += c.physics_dt
            self.sensors.sample(s)
        self.failure = self.hull_failure()

    # ---------------------------------------------------------------- sensing
    def measured(self) -> dict:
        """The localization as the controller sees it (:meth:`NavigationSensors.measured`)."""
        return self.sensors.measured()
