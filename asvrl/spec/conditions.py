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

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import yaml

from asvrl.spec.disturbances import (
    AuthorsCodeQuirks,
    DomainRandomizationConfig,
    FlowSpec,
    LossOfEffectiveness,
    PerceptionSpec,
    check_dynamics,
    check_finite,
)
from asvrl.spec.io import from_dict, to_dict
from asvrl.spec.obstacles import LayoutSampler, RangeSensorSpec
from asvrl.spec.task import RewardWeights, TaskParams

__all__ = [
    "DomainRandomizationConfig",
    "AuthorsCodeQuirks",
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
        quirks: the authors' training code as it ran (:class:`AuthorsCodeQuirks`; stage 1
            training only, never a default).
        ranges: the range beams the policy observes (:class:`~asvrl.spec.obstacles.RangeSensorSpec`,
            appended to the observation; ``None``: the paper's 8 inputs). The obstacles themselves
            are the task's (``task.obstacles``) or an evaluation's layouts.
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
    quirks: AuthorsCodeQuirks | None = None
    ranges: RangeSensorSpec | None = None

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
        task = self.task if self.task is not None else TaskParams()
        if self.delay_s > task.episode_length_s:  # a buffer sized from it is allocated per env
            raise ValueError(f"{self.name}: delay_s {self.delay_s} s is longer than the episode "
                             f"({task.episode_length_s} s)")  # fmt: skip
        periods = self.delay_s / task.control_dt
        if abs(periods - round(periods)) > 1e-9:  # both stages delay by whole policy periods
            raise ValueError(f"{self.name}: delay_s {self.delay_s} s must be a whole number of policy periods "
                             f"({task.control_dt:g} s)")  # fmt: skip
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
_PROTECTED: frozenset[str] = frozenset()  # filled once the library's own are registered (end of module)


def register_condition(cond: Condition, overwrite: bool = False) -> Condition:
    """Adds a condition to :data:`CONDITIONS` (researchers' own conditions too)."""
    if not isinstance(cond, Condition):
        raise TypeError(f"expected a Condition, got {type(cond).__name__}")
    if cond.name in CONDITIONS and not overwrite:
        raise KeyError(f"condition {cond.name!r} already registered")
    if cond.name in _PROTECTED and CONDITIONS.get(cond.name) != cond:
        raise KeyError(f"condition {cond.name!r} is one of the library's own (the paper's 14, the flow and training "
                       "conditions) and cannot be replaced: register yours under another name")  # fmt: skip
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
    conds = []
    for i, d in enumerate(items):  # every condition checked before any is registered: all or nothing
        if not isinstance(d, dict):
            raise ValueError(f"{path}: entry {i} must be a condition mapping, got {type(d).__name__}")
        try:
            conds.append(Condition.from_dict(d))
        except (TypeError, ValueError, KeyError) as e:
            raise ValueError(f"{path}: condition {d.get('name', i)!r}: {e}") from e
    names = [c.name for c in conds]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"{path}: condition names appear twice: {dup}")
    for c in conds:
        if c.name in CONDITIONS and not overwrite:
            raise KeyError(f"{path}: condition {c.name!r} already registered")
        if c.name in _PROTECTED and CONDITIONS.get(c.name) != c:
            raise KeyError(f"{path}: condition {c.name!r} is one of the library's own and cannot be replaced")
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

#: The authors' training code as it ran (for the study of why their no-rate-limit policy weaves): their DR with the CoG offset accumulated over
#: resets, the older thrust lookup (command -1 read as full forward thrust), the per-episode action
#: rescaler (0.85-1.0) and the older spawn heading in [0, pi). Reproduction only, never a default.
AS_RAN_QUIRKS = AuthorsCodeQuirks(cog_random_walk=(-0.05, 0.05), legacy_thrust_lookup=True, action_rescale=(0.85, 1.0))
_AS_RAN_DR = replace(DomainRandomizationConfig.authors_code(), cog_y_offset=(0.0, 0.0))
_AS_RAN_TASK = replace(_AUTHORS_TASK, spawn_heading=(0.0, 3.141592653589793))
for _name, _rl in (("train-authors-asran", True), ("train-authors-norate-asran", False)):
    register_condition(
        Condition(_name, "train", "the authors' training code as it ran (CoG random walk, older thrust lookup, action "
                  f"rescaler 0.85-1.0, spawn heading in [0, pi)), {'rate limiter' if _rl else 'no rate limiter'}",
                  RATE_LIMITED if _rl else NO_RATE_LIMIT, rate_limit=1.0 if _rl else None, randomization=_AS_RAN_DR,
                  task=_AS_RAN_TASK, quirks=AS_RAN_QUIRKS)  # fmt: skip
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

# ------------------------------------------------------------------ obstacles
#: ``train-obstacles``' task: a layout drawn per episode (a quay behind half the goals, 0.4-1.5 m
#: from it, and up to 8 discs), capture by the net (a bottle by a quay cannot be reached by the
#: boat's origin), a collision -25 (2.5 captures) and a push off obstacles within 0.5 m (chosen
#: over -10 / -0.1 and -50 / -0.2 on the training success of one seed at 250-300 iterations)
OBSTACLE_TASK = TaskParams(obstacles=LayoutSampler(), capture="net",
                           rewards=RewardWeights(collision=-25.0, proximity=-0.5, proximity_margin=0.5))  # fmt: skip
#: the range sensor of the obstacle-aware policy: 32 beams all round to 10 m (a 2D lidar)
OBSTACLE_SENSOR = RangeSensorSpec()
register_condition(
    Condition("train-obstacles", "train", "paper DR, rate limiter, random obstacle layouts (a quay behind half the "
              "goals, up to 8 buoys and moored boats), 32 range beams, net capture, collision -25",
              RATE_LIMITED, rate_limit=1.0, randomization=DomainRandomizationConfig(), task=OBSTACLE_TASK,
              ranges=OBSTACLE_SENSOR)  # fmt: skip
)
#: the obstacle evaluation conditions: the sensor as trained, then each of its disturbances
OBSTACLE_CONDITIONS: tuple[str, ...] = ("O1-Beams", "O2-RangeNoise", "O3-RangeDropout", "O4-RangeLatency")
for _name, _sensor, _desc in (
    ("O1-Beams", OBSTACLE_SENSOR, "32 range beams as trained (the layout: the evaluation's)"),
    ("O2-RangeNoise", replace(OBSTACLE_SENSOR, noise_std=0.1), "range noise 0.1 m on every beam"),
    ("O3-RangeDropout", replace(OBSTACLE_SENSOR, dropout=0.2), "20 % of the beams return nothing each step"),
    ("O4-RangeLatency", replace(OBSTACLE_SENSOR, latency_s=0.2), "the ranges 0.2 s late"),
):  # fmt: skip
    register_condition(Condition(_name, "obstacles", _desc, RATE_LIMITED, rate_limit=1.0,
                                 task=replace(OBSTACLE_TASK, obstacles=None), ranges=_sensor))  # fmt: skip

#: the library's own conditions: registered above, never replaced (``overwrite`` covers users' own)
_PROTECTED = frozenset(CONDITIONS)
