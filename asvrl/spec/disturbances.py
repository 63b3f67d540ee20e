"""The parts a :class:`~asvrl.spec.conditions.Condition` is made of, as plain data: domain
randomization, a thruster's loss of effectiveness, the perception noise, water current and wind,
and the checks of dynamics overrides by :data:`~asvrl.spec.vessel.PARAM_KEYS` name."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from asvrl.spec.vessel import PARAM_KEYS

__all__ = ["DomainRandomizationConfig", "AuthorsCodeQuirks", "LossOfEffectiveness", "PerceptionSpec", "FlowSpec",
           "check_finite", "check_dynamics", "INITIAL_COMMAND_MODES"]  # fmt: skip


def check_finite(name: str, *values: Any) -> None:
    """``ValueError`` naming ``name`` if any (nested) number in ``values`` is NaN or infinite."""
    for v in values:
        if isinstance(v, (list, tuple)):
            check_finite(name, *v)
        elif v is not None and not math.isfinite(float(v)):
            raise ValueError(f"{name} must be finite, got {v}")


#: how domain randomization sets the initial command (see ``DomainRandomizationConfig``)
INITIAL_COMMAND_MODES = ("per_thruster", "shared_observed")


@dataclass
class DomainRandomizationConfig:
    """Ranges of the paper's domain randomization (uniform; defaults from the paper's text).

    Per reset:
        thrust_gain: factor on each thruster's thrust.
        initial_command: range of each thruster's initial command (the rate limiter's state).
        initial_command_mode: ``"per_thruster"`` (the authors' env: each thruster draws its own
            command, the rate limiter starts from it, and the reset observation's previous-action
            slot is zero) or ``"shared_observed"`` (asvrl's earlier behaviour: one draw for both
            thrusters, also shown in the reset observation).
        initial_surge: u at reset [m/s] (paper U[-0.7, 0.7]; authors' code U[0, 0.7]).
        initial_yaw_rate: r at reset [rad/s].
        cog_y_offset: offset [m] added to the lateral CoG (never accumulated across resets).
        force_x, force_y: offset [N] added to the constant external body force; torque_z [N m].
    Per step (uniform +-):
        obs_position_noise [m], obs_heading_noise [rad] on the measured pose,
        action_noise on the commands the thrusters receive.
    """

    thrust_gain: tuple[float, float] = (0.9, 1.1)
    initial_command: tuple[float, float] = (-0.35, 0.35)
    initial_command_mode: str = "per_thruster"
    initial_surge: tuple[float, float] = (-0.7, 0.7)
    initial_yaw_rate: tuple[float, float] = (-1.0, 1.0)
    cog_y_offset: tuple[float, float] = (-0.05, 0.05)
    force_x: tuple[float, float] = (-0.3, 0.3)
    force_y: tuple[float, float] = (-0.3, 0.3)
    torque_z: tuple[float, float] = (-0.3, 0.3)
    obs_position_noise: float = 0.03
    obs_heading_noise: float = 0.025
    action_noise: float = 0.025

    _RANGES = ("thrust_gain", "initial_command", "initial_surge", "initial_yaw_rate", "cog_y_offset",
               "force_x", "force_y", "torque_z")  # fmt: skip

    def __post_init__(self) -> None:
        for name in self._RANGES:
            lo, hi = getattr(self, name)
            check_finite(f"DomainRandomizationConfig.{name}", lo, hi)
            if lo > hi:
                raise ValueError(f"{name}: low {lo} > high {hi}")
        if self.initial_command_mode not in INITIAL_COMMAND_MODES:
            raise ValueError(f"initial_command_mode must be one of {INITIAL_COMMAND_MODES}, got {self.initial_command_mode!r}")
        if self.thrust_gain[0] < 0:
            raise ValueError(f"thrust_gain must be >= 0, got {self.thrust_gain}")
        for name in ("obs_position_noise", "obs_heading_noise", "action_noise"):
            check_finite(f"DomainRandomizationConfig.{name}", getattr(self, name))
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0")

    @classmethod
    def authors_code(cls) -> DomainRandomizationConfig:
        """The authors' final training code: no observation or action noise, u0 ~ U[0, 0.7]."""
        return replace(cls(), initial_surge=(0.0, 0.7), obs_position_noise=0.0, obs_heading_noise=0.0,
                       action_noise=0.0)  # fmt: skip


@dataclass
class AuthorsCodeQuirks:
    """Details and defects of the authors' public training code, as opt-in *reproduction* switches.

    Never a default: the paper's text and the reference notes say these must not be copied into a
    faithful model. They exist to test whether the authors' training *as it ran* explains their
    no-rate-limit policy. Each ``None`` / ``False`` leaves asvrl's behaviour unchanged.

    Attributes:
        cog_random_walk: ``(low, high)`` of the lateral CoG offset [m] *added to the current
            offset* at every reset (the code's defect: over training the offset is a random walk).
            Use it with a randomization whose own ``cog_y_offset`` is ``(0, 0)``.
        legacy_thrust_lookup: the older thrust lookup, which read a command at the table's bottom
            (within ``LEGACY_LOOKUP_WIDTH`` of -1) as the table's last entry: full forward thrust.
        action_rescale: ``(low, high)`` of the authors' per-episode action rescaler: at each reset a
            lower bound ``m ~ U[low, high]`` and per thruster a factor ``s ~ U[m, 1]``; the policy's
            commands are multiplied by ``s`` (then saturated) for the episode (their config: 0.85, 1.0).
    """

    cog_random_walk: tuple[float, float] | None = None
    legacy_thrust_lookup: bool = False
    action_rescale: tuple[float, float] | None = None

    #: commands within this of -1 read the last table entry under ``legacy_thrust_lookup``
    LEGACY_LOOKUP_WIDTH = 1e-3

    def __post_init__(self) -> None:
        if self.cog_random_walk is not None:
            _pair("AuthorsCodeQuirks.cog_random_walk", self.cog_random_walk)
        if self.action_rescale is not None:
            _pair("AuthorsCodeQuirks.action_rescale", self.action_rescale, low=0.0)
            if self.action_rescale[1] > 1.0:
                raise ValueError(f"action_rescale bounds must lie in [0, 1], got {self.action_rescale!r}")
        if not isinstance(self.legacy_thrust_lookup, bool):
            raise ValueError(f"legacy_thrust_lookup must be a bool, got {self.legacy_thrust_lookup!r}")

    @property
    def active(self) -> bool:
        """Whether any switch is on."""
        return self.cog_random_walk is not None or self.legacy_thrust_lookup or self.action_rescale is not None


@dataclass
class LossOfEffectiveness:
    """One thruster's command scaled by ``1 - alpha`` (conditions 05-07: right, 0.1 / 0.3 / 0.5)."""

    alpha: float
    side: str = "right"

    def __post_init__(self) -> None:
        check_finite("LossOfEffectiveness.alpha", self.alpha)
        if not 0.0 <= self.alpha <= 1.0:
            raise ValueError(f"alpha must be in [0, 1], got {self.alpha}")
        if self.side not in ("left", "right"):
            raise ValueError(f"side must be 'left' or 'right', got {self.side!r}")

    @property
    def factors(self) -> tuple[float, float]:
        """(left, right) fraction lost."""
        return (self.alpha, 0.0) if self.side == "left" else (0.0, self.alpha)


@dataclass
class PerceptionSpec:
    """The goal through the simulated camera (conditions 10-12: radius 5 / 25 / 50 px).

    Attributes:
        radius_px: image-plane noise radius [px].
        pitch_bias_deg: pitch error of the back-projection's calibration [deg].
        frame_rate: detections per second.
        noise: ``"authors"`` or ``"uniform"`` pixel noise.
        miss_model: the authors' distance-dependent frame drops.
    """

    radius_px: float = 0.0
    pitch_bias_deg: float = 0.0
    frame_rate: float = 2.0
    noise: str = "authors"
    miss_model: bool = False

    def __post_init__(self) -> None:
        check_finite("PerceptionSpec", self.radius_px, self.pitch_bias_deg, self.frame_rate)
        if self.radius_px < 0 or self.frame_rate <= 0:
            raise ValueError(f"radius_px must be >= 0 and frame_rate > 0, got {self.radius_px}, {self.frame_rate}")


def _pair(name: str, value, low: float = -math.inf) -> None:
    if not (isinstance(value, (list, tuple)) and len(value) == 2):
        raise ValueError(f"{name} must be a (low, high) pair, got {value!r}")
    check_finite(name, *value)
    if not low <= value[0] <= value[1]:
        raise ValueError(f"{name} must satisfy {low} <= low <= high, got {value!r}")


@dataclass
class FlowSpec:
    """Water current and wind of a condition, world frame.

    Directions are where the flow goes *toward*, in degrees counter-clockwise from world +x (the
    heading every evaluation trial starts with: 0 flows with the boat, 90 to its port side, 180
    against it). Each speed and direction is a (low, high) range drawn per episode (training); an
    evaluation condition gives equal ends. Stage 1 builds :class:`~asvrl.transforms.WaterCurrent`
    and :class:`~asvrl.transforms.Wind` from it; stage 2 sets the twin's mean current and wind
    (fixed values only) on top of its own weather model.

    Attributes:
        current_speed [m/s], current_direction_deg: the mean current.
        current_std [m/s], current_tau [s]: its OU deviation (stage 1; 0: steady).
        goal_drift: probability that an episode's goal drifts with the current (stage 1 training).
        wind_speed [m/s], wind_direction_deg, wind_std [m/s], wind_tau [s]: the wind, likewise.
    """

    current_speed: tuple[float, float] = (0.0, 0.0)
    current_direction_deg: tuple[float, float] = (0.0, 0.0)
    current_std: float = 0.0
    current_tau: float = 60.0
    goal_drift: float = 0.0
    wind_speed: tuple[float, float] = (0.0, 0.0)
    wind_direction_deg: tuple[float, float] = (0.0, 0.0)
    wind_std: float = 0.0
    wind_tau: float = 10.0

    def __post_init__(self) -> None:
        _pair("FlowSpec.current_speed", self.current_speed, 0.0)
        _pair("FlowSpec.wind_speed", self.wind_speed, 0.0)
        _pair("FlowSpec.current_direction_deg", self.current_direction_deg)
        _pair("FlowSpec.wind_direction_deg", self.wind_direction_deg)
        check_finite("FlowSpec", self.current_std, self.current_tau, self.goal_drift, self.wind_std, self.wind_tau)
        if self.current_std < 0 or self.wind_std < 0 or self.current_tau <= 0 or self.wind_tau <= 0:
            raise ValueError("FlowSpec: std must be >= 0 and tau > 0")
        if not 0.0 <= self.goal_drift <= 1.0:
            raise ValueError(f"FlowSpec.goal_drift is a probability, got {self.goal_drift}")

    @classmethod
    def steady(cls, current: float = 0.0, current_toward_deg: float = 0.0, wind: float = 0.0,
               wind_toward_deg: float = 0.0) -> FlowSpec:  # fmt: skip
        """A fixed current and wind (an evaluation condition)."""
        return cls((current, current), (current_toward_deg, current_toward_deg), wind_speed=(wind, wind),
                   wind_direction_deg=(wind_toward_deg, wind_toward_deg))  # fmt: skip

    @property
    def has_current(self) -> bool:
        return self.current_speed[1] > 0 or self.current_std > 0

    @property
    def has_wind(self) -> bool:
        return self.wind_speed[1] > 0 or self.wind_std > 0

    @staticmethod
    def _vector(speed, direction_deg) -> tuple[float, float]:
        if speed[0] != speed[1] or direction_deg[0] != direction_deg[1]:
            raise ValueError(f"a fixed flow is needed here, got speed {speed} and direction {direction_deg} ranges")
        a = math.radians(direction_deg[0])
        return (speed[0] * math.cos(a), speed[0] * math.sin(a))

    def current_vector(self) -> tuple[float, float]:
        """The fixed mean current (x, y) [m/s] (``ValueError`` for a range)."""
        return self._vector(self.current_speed, self.current_direction_deg)

    def wind_vector(self) -> tuple[float, float]:
        """The fixed mean wind (x, y) [m/s] (``ValueError`` for a range)."""
        return self._vector(self.wind_speed, self.wind_direction_deg)


def check_dynamics(dyn: dict[str, Any]) -> None:
    """Validates dynamics overrides by :data:`PARAM_KEYS` name: known keys, shapes (``None``
    entries allowed in vectors), finite values, mass/inertia > 0, damping and gains >= 0."""
    for key, val in dyn.items():
        if key not in PARAM_KEYS:
            raise KeyError(f"unknown dynamics override {key!r}; known: {list(PARAM_KEYS)}")
        shape = PARAM_KEYS[key]
        entries = [val] if shape == () else list(val) if isinstance(val, (list, tuple)) else None
        for i, x in enumerate(entries or []):  # numbers only: a YAML true or "41.25" is not a number
            if x is not None and (isinstance(x, bool) or not isinstance(x, (int, float))):
                where = f"{key!r}" if shape == () else f"{key!r}[{i}]"
                raise ValueError(f"dynamics override {where} must be a number, got {type(x).__name__} {x!r}")
        if entries is None or len(entries) != (shape[0] if shape else 1) or (shape == () and val is None):
            raise ValueError(f"dynamics override {key!r} needs {'a number' if not shape else f'{shape[0]} entries (null keeps the nominal)'}, got {val!r}")  # fmt: skip
        check_finite(f"dynamics override {key!r}", *entries)
        given = [float(x) for x in entries if x is not None]
        if key in ("mass", "izz") and any(x <= 0 for x in given):
            raise ValueError(f"dynamics override {key!r} must be > 0, got {val!r}")
        if key in ("linear_damping", "quadratic_damping", "thrust_gain") and any(x < 0 for x in given):
            raise ValueError(f"dynamics override {key!r} must be >= 0, got {val!r}")
