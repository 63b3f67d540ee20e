"""Configuration of the stage-2 twin as plain data: MCU, weather, sensors, and the twin itself.

The simulator that reads it is :class:`asvrl.envs.twin.KingfisherTwin`; every constant is a field
here, with the Kingfisher defaults (`shared/reference/kingfisher.md`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from asvrl.spec.vessel import HydrostaticParams, VesselParams

__all__ = ["MCUConfig", "WeatherConfig", "SensorConfig", "TwinConfig", "OTTER_ADDED_MASS_RATIOS",
           "SENSOR_ERROR_MODELS"]  # fmt: skip

#: Fossen's added-mass ratios for the Otter USV (a 2 m catamaran), used here scaled by the
#: Kingfisher's mass and inertia: (X_udot/m, Y_vdot/m, Z_wdot/m, K_pdot/I_x, M_qdot/I_y, N_rdot/I_z).
OTTER_ADDED_MASS_RATIOS = (0.1, 1.5, 1.0, 0.2, 0.8, 1.7)


@dataclass
class MCUConfig:
    """The thruster micro-controller: it ticks at ``tick_hz``, slews each command toward its target
    by at most ``slew_per_s / tick_hz`` per tick, and drops the target to 0 when no command has
    arrived for more than ``timeout_s``. ``enabled=False`` applies commands at once.

    ``phase_s`` in [0, 1 / tick_hz): how long after each command's arrival the MCU's next tick
    comes (0: ticks in step with the command stream; the real MCU's clock is not synchronised with
    the controller, so any phase can occur)."""

    enabled: bool = True
    tick_hz: float = 20.0
    slew_per_s: float = 1.0
    timeout_s: float = 0.1
    phase_s: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tick_hz) and self.tick_hz > 0):
            raise ValueError(f"MCUConfig.tick_hz must be positive and finite, got {self.tick_hz}")
        if math.isnan(self.slew_per_s) or self.slew_per_s <= 0:
            raise ValueError(f"MCUConfig.slew_per_s must be > 0 (inf: no limit), got {self.slew_per_s}")
        if not (math.isfinite(self.timeout_s) and self.timeout_s > 0):
            raise ValueError(f"MCUConfig.timeout_s must be positive and finite, got {self.timeout_s}")
        if not (math.isfinite(self.phase_s) and 0.0 <= self.phase_s < 1.0 / self.tick_hz):
            raise ValueError(f"MCUConfig.phase_s must be in [0, 1 / tick_hz), got {self.phase_s}")


@dataclass
class WeatherConfig:
    """Current (world-frame water velocity) and wind (wrench) as Ornstein-Uhlenbeck processes.

    Defaults are calibrated so the unactuated boat drifts within the paper's field measurement over
    7 minutes (surge -0.14 .. 0.29 m/s, sway -0.15 .. 0.06 m/s, yaw -0.15 .. 0.08 rad/s): over six
    seeds u spans -0.12 .. 0.11, v -0.05 .. 0.04, r -0.05 .. 0.07. The field's asymmetry (more
    forward surge than sway) suggests weathervaning in wind, which these heading-independent
    processes do not model; they stay inside the envelope rather than fill it. The weather is
    updated at the MCU tick (20 Hz), far faster than its correlation times. ``enabled=False`` is
    calm water.

    A mean wind ``wind_velocity`` (the air's world velocity) adds the relative-wind loads of
    ``vessel.windage`` (Fossen's coefficient form in the angle of attack, evaluated at every physics
    step on the hull's velocity and heading); the OU force and moment above stay as the gusts and
    the unmodelled rest.

    Attributes:
        current_mean: mean water velocity (x, y) [m/s] in the world frame.
        current_std, current_tau: stationary std [m/s] and correlation time [s] per component.
        wind_force_std, wind_force_tau: wind force on the hull (world x, y) [N], [s].
        wind_moment_std, wind_moment_tau: wind yaw moment [N m], [s].
        wind_velocity: mean air velocity (x, y) [m/s] in the world frame (where it blows toward).
    """

    enabled: bool = True
    wind_velocity: tuple[float, float] = (0.0, 0.0)
    current_mean: tuple[float, float] = (0.0, 0.0)
    current_std: float = 0.015
    current_tau: float = 120.0
    wind_force_std: float = 0.06
    wind_force_tau: float = 40.0
    wind_moment_std: float = 0.15
    wind_moment_tau: float = 30.0


#: sensor error models of :class:`SensorConfig`
SENSOR_ERROR_MODELS = ("gauss_markov", "white")


@dataclass
class SensorConfig:
    """RTK-GNSS / INS localization as the boat has it: a navigation filter's output.

    The accuracies are those of the Kingfisher's localization (``shared/reference/kingfisher.md``:
    RTK position 0.02 m, velocity 0.03 m/s, heading 0.5 deg). They describe a filter's output,
    which is smooth and correlated in time, so by default (``error_model="gauss_markov"``) each
    pose error is a second-order Gauss-Markov process (:class:`GaussMarkov2`, damping 1/sqrt 2)
    whose stationary std is the stated accuracy, and the reported rate's error is its derivative:
    the velocity error is d/dt of the position error (per world axis, at the GNSS rate), the
    body-rate error d/dt of the attitude error (at the IMU rate), so integrating the reported
    velocity drifts exactly as the reported pose does. The natural frequencies are assumptions
    (no datasheet gives them): ``position_omega`` 0.3 rad/s (errors correlated over ~5 s; velocity
    error std 0.3 * 0.02 = 0.006 m/s) and ``attitude_omega`` 0.2 rad/s (heading-rate error std
    0.1 deg/s). The datasheet's 0.03 m/s velocity accuracy is a bound on the receiver's raw Doppler
    velocity, used by ``error_model="white"`` (the earlier model: independent noise on
    every sample and a noise-free yaw rate). ``RESULTS.md`` measures how much the choice matters.

    Attributes:
        enabled: add errors and sample at the sensor rates (else the true state, every step).
        error_model: ``"gauss_markov"`` (default) or ``"white"``.
        position_std [m], velocity_std [m/s] (white model only), attitude_std_deg [deg] (heading),
        roll_pitch_std_deg [deg] (an IMU's roll and pitch are far better than the heading).
        position_omega, attitude_omega: natural frequencies of the Gauss-Markov errors [rad/s].
        gnss_rate_hz: position/velocity rate; imu_rate_hz: attitude rate.
        delay_s: extra localization delay of everything the controller sees [s].
    """

    enabled: bool = True
    error_model: str = "gauss_markov"
    position_std: float = 0.02
    velocity_std: float = 0.03
    attitude_std_deg: float = 0.5
    roll_pitch_std_deg: float = 0.1
    position_omega: float = 0.3
    attitude_omega: float = 0.2
    gnss_rate_hz: float = 10.0
    imu_rate_hz: float = 50.0
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        if self.error_model not in SENSOR_ERROR_MODELS:
            raise ValueError(f"SensorConfig.error_model must be one of {SENSOR_ERROR_MODELS}, got {self.error_model!r}")
        for name in ("position_std", "velocity_std", "attitude_std_deg", "roll_pitch_std_deg", "delay_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"SensorConfig.{name} must be finite and >= 0, got {v}")
        for name in ("gnss_rate_hz", "imu_rate_hz", "position_omega", "attitude_omega"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"SensorConfig.{name} must be positive and finite, got {v}")


@dataclass
class TwinConfig:
    """Everything the twin simulates; Kingfisher defaults.

    Attributes:
        vessel, hydrostatics: the shared parameter dataclasses.
        physics_dt: RK4 step [s] (100 Hz: 30 steps per period of the 0.29 s roll mode).
        control_dt: period at which commands arrive [s].
        added_mass: add M_A from ``added_mass_ratios`` (and its Coriolis C_A if ``fluid_coriolis``).
            Off by default: the Kingfisher's damping (and so its identified step responses) comes
            from models with zero added mass (the authors' Isaac and Gazebo models both set it to
            zero), so M_A on top double-counts inertia (Fossen's Otter ratios raise I_zz from 8.06
            to 21.8 kg m^2). ``added_mass=True`` with the Otter ratios is the documented option;
            ``RESULTS.md`` (stage 2 vs stage 1) has the evidence.
        heave_roll_pitch: simulate w, p, q (else the planar subsystem of the same equations).
        cog_height: CG height above the design waterline [m] (the public model puts the CoM at
            base_link, 0.22 m above the keel, i.e. 0.114 m above the waterline).
        thruster_depth: thrust line below the waterline [m].
        loss_of_effectiveness: (left, right) fraction lost, applied to the commands the MCU gets.
        thrust_gain: (left, right) factor on each thruster's table thrust (on top of the vessel's
            ``thrust_gain``).
        external_wrench: constant body-frame (F_x [N], F_y [N], M_z [N m]) on top of the weather.
        mcu, weather, sensors: sub-configs. seed: random seed of weather and sensor noise.
    """

    vessel: VesselParams = field(default_factory=VesselParams)
    hydrostatics: HydrostaticParams = field(default_factory=HydrostaticParams)
    physics_dt: float = 0.01
    control_dt: float = 0.1
    added_mass: bool = False
    added_mass_ratios: tuple[float, ...] = OTTER_ADDED_MASS_RATIOS
    fluid_coriolis: bool = True
    heave_roll_pitch: bool = True
    cog_height: float = 0.114
    thruster_depth: float = 0.10
    loss_of_effectiveness: tuple[float, float] = (0.0, 0.0)
    thrust_gain: tuple[float, float] = (1.0, 1.0)
    external_wrench: tuple[float, float, float] = (0.0, 0.0, 0.0)
    mcu: MCUConfig = field(default_factory=MCUConfig)
    weather: WeatherConfig = field(default_factory=WeatherConfig)
    sensors: SensorConfig = field(default_factory=SensorConfig)
    seed: int = 0

    def __post_init__(self) -> None:
        if self.physics_dt <= 0 or self.control_dt <= 0:
            raise ValueError("physics_dt and control_dt must be positive")
        k = self.control_dt / self.physics_dt
        if abs(k - round(k)) > 1e-9:
            raise ValueError(f"control_dt {self.control_dt} must be a multiple of physics_dt {self.physics_dt}")
        if any(not 0 <= a <= 1 for a in self.loss_of_effectiveness):
            raise ValueError("loss_of_effectiveness entries must be in [0, 1]")
        if any(not (math.isfinite(g) and g >= 0) for g in self.thrust_gain):
            raise ValueError(f"thrust_gain entries must be finite and >= 0, got {self.thrust_gain}")
        if not all(math.isfinite(w) for w in self.external_wrench):
            raise ValueError(f"external_wrench must be finite, got {self.external_wrench}")
        if self.mcu.enabled and self.mcu.tick_hz * self.physics_dt > 1.0 + 1e-9:
            raise ValueError(f"MCUConfig.tick_hz {self.mcu.tick_hz} is faster than the physics "
                             f"({1 / self.physics_dt:g} Hz): the MCU can only tick at physics steps")

    @classmethod
    def planar_reference(cls, **kw) -> TwinConfig:
        """Everything beyond stage 1 switched off: no added mass or fluid Coriolis, planar,
        no MCU, calm water, perfect sensors. Its trajectories should match stage 1's."""
        return cls(added_mass=False, fluid_coriolis=False, heave_roll_pitch=False, mcu=MCUConfig(enabled=False),
                   weather=WeatherConfig(enabled=False), sensors=SensorConfig(enabled=False), **kw)  # fmt: skip


