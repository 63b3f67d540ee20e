"""Evaluation and training conditions as plain data: the paper's 14 and the training stacks.

A :class:`Condition` is a declarative, serialisable description of what a trial or a training run
experiences: the MCU slew limit, a thruster loss of effectiveness, a localization delay, image-plane
perception noise and calibration pitch bias, vessel-dynamics overrides by
:data:`~asvrl.spec.PARAM_KEYS` name, domain randomization, and the task. It is the
evaluation protocol, not a transform: two builders read it, :func:`asvrl.transforms.make_env`
(stage 1, the transform stack) and :func:`asvrl.envs.twin.setup.twin_setup` (stage 2, the
twin's configuration), so the two stages cannot disagree about what a condition means. An effect a
stage cannot represent raises there, never silently dropped.

This module imports nothing of torch or torchrl (test: ``tests/test_conditions.py``).

Register your own from Python (:func:`register_condition`) or YAML (:func:`load_conditions`)::

    - name: my-crosswind
      kind: transitions
      description: constant 2 N push to port
      dynamics: {external_wrench: [0.0, 2.0, 0.0]}
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from asvrl.spec.io import from_dict, to_dict
from asvrl.spec.task import TaskParams
from asvrl.spec.vessel import PARAM_KEYS

__all__ = [
    "DomainRandomizationConfig",
    "LossOfEffectiveness",
    "PerceptionSpec",
    "FlowSpec",
    "Condition",
    "CONDITIONS",
    "PAPER_CONDITIONS",
    "FLOW_CONDITIONS",
    "RATE_LIMITED",
    "NO_RATE_LIMIT",
    "register_condition",
    "get_condition",
    "load_conditions",
    "save_conditions",
    "check_finite",
    "check_dynamics",
]

RATE_LIMITED = "rate_limited"
NO_RATE_LIMIT = "no_rate_limit"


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
            slot is zero) or ``"shared_observed"`` (asvrl before issue 11: one draw for both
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
        if entries is None or len(entries) != (shape[0] if shape else 1) or (shape == () and val is None):
            raise ValueError(f"dynamics override {key!r} needs {'a number' if not shape else f'{shape[0]} entries (null keeps the nominal)'}, got {val!r}")  # fmt: skip
        check_finite(f"dynamics override {key!r}", *entries)
        given = [float(x) for x in entries if x is not None]
        if key in ("mass", "izz") and any(x <= 0 for x in given):
            raise ValueError(f"dynamics override {key!r} must be > 0, got {val!r}")
        if key in ("linear_damping", "quadratic_damping", "thrust_gain") and any(x < 0 for x in given):
            raise ValueError(f"dynamics override {key!r} must be >= 0, got {val!r}")


@dataclass
class Condition:
    """A named evaluation (or training) setting, as data.

    Attributes:
        name: e.g. ``"07-ThrLoE50"``.
        kind: the paper's perturbation type (none, states, actions, transitions, combined, train).
        description: one line.
        policy: which trained policy it evaluates (``"rate_limited"`` or ``"no_rate_limit"``).
        rate_limit: MCU slew limit [1/s] of the normalised command; ``None``: no limiter.
        loe: thruster loss of effectiveness.
        delay_s: localization delay [s] of everything the policy sees of the boat's state.
        perception: the goal through the simulated camera (``None``: the true goal in stage 1;
            stage 2 always perceives, with no pixel noise then).
        dynamics: absolute vessel-parameter overrides by :data:`PARAM_KEYS` name; a vector's
            ``None`` entries keep the nominal value (``{"cog": [None, -0.1]}``).
        randomization: domain randomization (training conditions).
        flow: water current and wind (``None``: still water, no wind).
        task: task parameters (``None``: defaults).
        rate_limit_substeps: ramp the stage-1 rate limiter per physics substep (the authors'
            training code: 0.02 per 0.02 s) instead of per control step; see
            :class:`~asvrl.transforms.ActuatorRateLimit`.
    """

    name: str
    kind: str = "none"
    description: str = ""
    policy: str = RATE_LIMITED
    rate_limit: float | None = 1.0
    loe: LossOfEffectiveness | None = None
    delay_s: float = 0.0
    perception: PerceptionSpec | None = None
    dynamics: dict[str, Any] = field(default_factory=dict)
    randomization: DomainRandomizationConfig | None = None
    flow: FlowSpec | None = None
    task: TaskParams | None = None
    rate_limit_substeps: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"a condition needs a non-empty name, got {self.name!r}")
        if self.policy not in (RATE_LIMITED, NO_RATE_LIMIT):
            raise ValueError(f"policy must be {RATE_LIMITED!r} or {NO_RATE_LIMIT!r}, got {self.policy!r}")
        check_finite(f"{self.name}: delay_s", self.delay_s)
        check_finite(f"{self.name}: rate_limit", self.rate_limit)
        if self.rate_limit is not None and self.rate_limit <= 0:
            raise ValueError(f"{self.name}: rate_limit must be > 0 (or None), got {self.rate_limit}")
        if self.delay_s < 0:
            raise ValueError(f"{self.name}: delay_s must be >= 0, got {self.delay_s}")
        check_dynamics(self.dynamics)

    def to_dict(self) -> dict[str, Any]:
        return to_dict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Condition:
        return from_dict(cls, data, f"condition {data.get('name', '?')!r}" if isinstance(data, dict) else None)

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False)

    @classmethod
    def from_yaml(cls, text: str) -> Condition:
        return cls.from_dict(yaml.safe_load(text))


CONDITIONS: dict[str, Condition] = {}


def register_condition(cond: Condition, overwrite: bool = False) -> Condition:
    """Adds a condition to :data:`CONDITIONS` (researchers' own conditions too)."""
    if not isinstance(cond, Condition):
        raise TypeError(f"expected a Condition, got {type(cond).__name__}")
    if cond.name in CONDITIONS and not overwrite:
        raise KeyError(f"condition {cond.name!r} already registered")
    CONDITIONS[cond.name] = cond
    return cond


def get_condition(condition: str | Condition) -> Condition:
    """The registered condition of that name (a :class:`Condition` passes through)."""
    if isinstance(condition, Condition):
        return condition
    if condition not in CONDITIONS:
        raise KeyError(f"unknown condition {condition!r}; known: {list(CONDITIONS)}")
    return CONDITIONS[condition]


def load_conditions(path: str | Path, overwrite: bool = False) -> list[Condition]:
    """Registers every condition of a YAML file (a list of condition mappings, or one)."""
    data = yaml.safe_load(Path(path).read_text())
    items = data if isinstance(data, list) else [data]
    conds = [Condition.from_dict(d) for d in items]
    return [register_condition(c, overwrite=overwrite) for c in conds]


def save_conditions(conditions, path: str | Path) -> None:
    """Writes conditions (names or objects) as a YAML list that :func:`load_conditions` reads."""
    items = [get_condition(c).to_dict() for c in conditions]
    Path(path).write_text(yaml.safe_dump(items, sort_keys=False))


# ------------------------------------------------------------------ the paper's 14 conditions
_DYN = {
    "08": {"mass": 41.25, "cog": [None, -0.10], "quadratic_damping": [25.89, None, None]},
    "09": {"mass": 41.25, "cog": [None, -0.20], "quadratic_damping": [34.52, None, None]},
}


def _px(r: float) -> PerceptionSpec:
    return PerceptionSpec(radius_px=r)


def _right(alpha: float) -> LossOfEffectiveness:
    return LossOfEffectiveness(alpha, "right")


for _c in (
    Condition("01-Ideal", "none", "nominal"),
    Condition("02-LocDelay", "states", "fixed 100 ms delay of the localization fed to the policy", delay_s=0.1),
    Condition("03-NoRateLim", "actions", "policy trained without the rate limiter, on the rate-limited boat",
              policy=NO_RATE_LIMIT),
    Condition("04-LDandNRL", "states + actions", "02 + 03", policy=NO_RATE_LIMIT, delay_s=0.1),
    Condition("05-ThrLoE10", "actions", "right thruster command x (1 - 0.10)", loe=_right(0.10)),
    Condition("06-ThrLoE30", "actions", "right thruster command x (1 - 0.30) (the paper's table says 20)",
              loe=_right(0.30)),
    Condition("07-ThrLoE50", "actions", "right thruster command x (1 - 0.50)", loe=_right(0.50)),
    Condition("08-DynPert", "transitions", "mass 41.25 kg, cog_y -0.10 m, surge D_q 25.89", dynamics=_DYN["08"]),
    Condition("09-DynPertStr", "transitions", "mass 41.25 kg, cog_y -0.20 m, surge D_q 34.52", dynamics=_DYN["09"]),
    Condition("10-PNoise05px", "states", "image-plane goal noise, radius 5 px at 2 Hz", perception=_px(5.0)),
    Condition("11-PNoise25px", "states", "image-plane goal noise, radius 25 px at 2 Hz", perception=_px(25.0)),
    Condition("12-PNoise50px", "states", "image-plane goal noise, radius 50 px at 2 Hz", perception=_px(50.0)),
    Condition("13-CombPert", "combined", "05 + 08 + 10", loe=_right(0.10), dynamics=_DYN["08"], perception=_px(5.0)),
    Condition("14-CombPertStr", "combined", "06 + 09 + 12", loe=_right(0.30), dynamics=_DYN["09"],
              perception=_px(50.0)),
):  # fmt: skip
    register_condition(_c)

#: The 14 paper conditions, in order.
PAPER_CONDITIONS: tuple[str, ...] = tuple(CONDITIONS)

# ------------------------------------------------------------------ beyond the paper: current and wind
#: the documented wind of the flow conditions: 5 m/s, a gentle breeze (Beaufort 3)
EVAL_WIND = 5.0
for _c in (
    Condition("15-Cur20Cross", "environment", "steady 0.2 m/s current toward the boat's port side (90 deg)",
              flow=FlowSpec.steady(0.2, 90.0)),
    Condition("16-Cur30Cross", "environment", "steady 0.3 m/s current toward 90 deg", flow=FlowSpec.steady(0.3, 90.0)),
    Condition("17-Cur30Head", "environment", "steady 0.3 m/s current against the start heading (180 deg)",
              flow=FlowSpec.steady(0.3, 180.0)),
    Condition("18-Cur30Follow", "environment", "steady 0.3 m/s current along the start heading (0 deg)",
              flow=FlowSpec.steady(0.3, 0.0)),
    Condition("19-Wind5Cross", "environment", "steady 5 m/s wind toward 90 deg",
              flow=FlowSpec.steady(wind=EVAL_WIND, wind_toward_deg=90.0)),
    Condition("20-CurWind", "environment", "0.3 m/s current toward 135 deg and 5 m/s wind toward 45 deg",
              flow=FlowSpec.steady(0.3, 135.0, EVAL_WIND, 45.0)),
):  # fmt: skip
    register_condition(_c)

#: The current-and-wind conditions after the paper's 14.
FLOW_CONDITIONS: tuple[str, ...] = tuple(k for k in CONDITIONS if k not in PAPER_CONDITIONS)

# ------------------------------------------------------------------ training conditions
_AUTHORS_TASK = TaskParams()
_AUTHORS_TASK = replace(_AUTHORS_TASK, rewards=replace(_AUTHORS_TASK.rewards, speed_min=-0.05))

for _name, _rl, _dr, _task, _desc in (
    ("train", True, DomainRandomizationConfig(), None, "paper DR, rate limiter"),
    ("train-norate", False, DomainRandomizationConfig(), None, "paper DR, no rate limiter"),
    ("train-authors", True, DomainRandomizationConfig.authors_code(), _AUTHORS_TASK,
     "authors' code DR (no obs/action noise, u0 in [0, 0.7], v_min -0.05), rate limiter"),
    ("train-authors-norate", False, DomainRandomizationConfig.authors_code(), _AUTHORS_TASK,
     "authors' code DR, no rate limiter"),
):  # fmt: skip
    register_condition(
        Condition(_name, "train", _desc, RATE_LIMITED if _rl else NO_RATE_LIMIT, rate_limit=1.0 if _rl else None,
                  randomization=_dr, task=_task)  # fmt: skip
    )

#: The training flow of ``train-current``: currents to 0.4 m/s and winds to 6 m/s from any
#: direction, slow OU variation of both, and a quarter of the goals drifting with the water.
TRAIN_FLOW = FlowSpec(current_speed=(0.0, 0.4), current_direction_deg=(-180.0, 180.0), current_std=0.02,
                      current_tau=60.0, goal_drift=0.25, wind_speed=(0.0, 6.0), wind_direction_deg=(-180.0, 180.0),
                      wind_std=0.5, wind_tau=10.0)  # fmt: skip
#: ``train-current``'s task: the authors' rewards with the bearing terms measured from the course
#: over ground (a crabbing approach is what a current needs; the paper's bow bearing fights it), and
#: episodes that end at the first approach, as the evaluation does.
_CURRENT_TASK = replace(_AUTHORS_TASK, first_approach=True,
                        rewards=replace(_AUTHORS_TASK.rewards, bearing_reference="course"))  # fmt: skip
for _name, _task, _desc in (
    ("train-current", _CURRENT_TASK, "authors' code DR, rate limiter, random current (0-0.4 m/s) and wind (0-6 m/s) "
     "from any direction, a quarter of the goals drifting; bearing rewards from the course over ground; episodes end "
     "at the first approach"),
    ("train-current-bow", replace(_CURRENT_TASK, rewards=_AUTHORS_TASK.rewards),
     "train-current with the paper's bearing rewards (from the bow)"),
):  # fmt: skip
    register_condition(
        Condition(_name, "train", _desc, RATE_LIMITED, rate_limit=1.0, randomization=DomainRandomizationConfig.authors_code(),
                  flow=TRAIN_FLOW, task=_task)  # fmt: skip
    )
