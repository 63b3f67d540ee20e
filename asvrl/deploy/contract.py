"""The timing a policy was trained and evaluated with, declared in its bundle and checked on board.

The paper's practical lesson is timing: the control rate, the age of the pose the policy acts on,
the latency of the detections and the actuators' slew. :class:`TimingContract` states them in the
bundle's ``manifest.yaml`` (``timing:``); :class:`asvrl.deploy.OnboardController` refuses to start
when the host's configured rates cannot meet them and counts, at run time, every tick, pose and
detection that breaks them (:class:`TimingMonitor`); hardware in the loop reports measured
against declared.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

__all__ = ["TimingContract", "TimingMonitor", "timing_summary", "PAPER_DETECTION_LATENCY_S"]

#: the paper's end-to-end perception latency on the Jetson Xavier [s] (16 + 180 + 11.4 + 42.5 + 0.23 ms)
PAPER_DETECTION_LATENCY_S = 0.25013


@dataclass(frozen=True)
class TimingContract:
    """What the policy was trained and evaluated with.

    Attributes:
        control_period_s: the policy's step [s] (10 Hz: 0.1).
        max_pose_age_s: the oldest pose the policy may act on [s] (the authors' agent skips
            odometry older than 1.0 s; the evaluations' localization delays are at most 0.1 s).
        pose_delay_s: the localization delay the policy was trained with [s].
        detection_latency_s: image time to detection available, as evaluated [s] (the paper's
            measured 0.25 s).
        actuator_slew_per_s: the thrusters' command slew limit the policy was trained with
            [1/s of the normalised command]; ``None``: trained without a limiter.
    """

    control_period_s: float = 0.1
    max_pose_age_s: float = 1.0
    pose_delay_s: float = 0.0
    detection_latency_s: float = PAPER_DETECTION_LATENCY_S
    actuator_slew_per_s: float | None = 1.0

    def __post_init__(self) -> None:
        for key in ("control_period_s", "max_pose_age_s", "detection_latency_s"):
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise ValueError(f"TimingContract: {key} must be a positive number, got {v!r}")
        d = self.pose_delay_s
        if isinstance(d, bool) or not isinstance(d, (int, float)) or not (math.isfinite(d) and 0 <= d < self.max_pose_age_s):
            raise ValueError(f"TimingContract: pose_delay_s must be in [0, max_pose_age_s), got {d!r}")
        s = self.actuator_slew_per_s
        if s is not None and (isinstance(s, bool) or not isinstance(s, (int, float)) or not (math.isfinite(s) and s > 0)):
            raise ValueError(f"TimingContract: actuator_slew_per_s must be positive or None, got {s!r}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data) -> TimingContract:
        """From a manifest's ``timing:`` mapping (hostile: unknown keys and bad values raise)."""
        if not isinstance(data, dict):
            raise ValueError(f"timing must be a mapping, got {type(data).__name__}")
        unknown = set(data) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"timing: unknown key(s) {sorted(unknown)}")
        return cls(**data)

    @classmethod
    def from_condition(cls, condition, max_pose_age_s: float = 1.0,
                       detection_latency_s: float = PAPER_DETECTION_LATENCY_S) -> TimingContract:  # fmt: skip
        """The contract of a policy trained under ``condition`` (a :class:`~asvrl.spec.conditions.Condition`):
        its task's control period, its localization delay and its rate limiter."""
        from asvrl.spec.task import TaskParams

        task = condition.task if condition.task is not None else TaskParams()
        return cls(control_period_s=float(task.control_dt), max_pose_age_s=max_pose_age_s, pose_delay_s=float(condition.delay_s),
                   detection_latency_s=detection_latency_s, actuator_slew_per_s=condition.rate_limit)  # fmt: skip

    def check_host(self, control_period_s: float, pose_timeout_s: float, pose_rate_hz: float | None) -> list[str]:
        """Why a host configured with these rates cannot meet the contract (empty: it can)."""
        why = []
        if abs(control_period_s - self.control_period_s) > 0.05 * self.control_period_s:
            why.append(f"the control loop runs every {control_period_s} s; the policy was trained at {self.control_period_s} s")
        if pose_timeout_s > self.max_pose_age_s + 1e-12:
            why.append(f"poses up to {pose_timeout_s} s old would be acted on; the policy allows {self.max_pose_age_s} s")
        if pose_rate_hz is not None and 1.0 / pose_rate_hz > self.max_pose_age_s:
            why.append(f"poses every {1.0 / pose_rate_hz:.3g} s cannot be younger than {self.max_pose_age_s} s")
        return why


@dataclass
class TimingMonitor:
    """Run-time measurements against a contract: tick intervals, pose age at each tick, detection
    age on arrival and the commanded slew; ``violations`` counts each kind that broke it (a tick
    more than half a period late or early, a pose older than ``max_pose_age_s``, a detection later
    than ``detection_latency_s`` plus one period, a command step faster than the actuators' slew)."""

    contract: TimingContract
    ticks: list = field(default_factory=list)
    pose_ages: list = field(default_factory=list)
    detection_ages: list = field(default_factory=list)
    slews: list = field(default_factory=list)
    violations: dict = field(default_factory=lambda: {"tick_period": 0, "pose_age": 0, "detection_latency": 0,
                                                        "actuator_slew": 0})  # fmt: skip

    def tick(self, now: float) -> None:
        if self.ticks and math.isfinite(now):
            gap = now - self.ticks[-1]
            if abs(gap - self.contract.control_period_s) > 0.5 * self.contract.control_period_s:
                self.violations["tick_period"] += 1
        if math.isfinite(now):
            self.ticks.append(now)

    def pose_age(self, age: float) -> None:
        self.pose_ages.append(age)
        if age > self.contract.max_pose_age_s:
            self.violations["pose_age"] += 1

    def detection(self, age: float) -> None:
        self.detection_ages.append(age)
        if age > self.contract.detection_latency_s + self.contract.control_period_s:
            self.violations["detection_latency"] += 1

    def command(self, step: np.ndarray) -> None:
        slew = float(np.max(np.abs(step))) / self.contract.control_period_s
        self.slews.append(slew)
        limit = self.contract.actuator_slew_per_s
        if limit is not None and slew > limit * (1 + 1e-6):
            self.violations["actuator_slew"] += 1

    def report(self) -> dict:
        """Declared against measured (median, 99th percentile, largest) and the violation counts."""

        def stats(xs):
            a = np.asarray(xs, dtype=float)
            if not len(a):
                return {"n": 0}
            return {"n": len(a), "median": float(np.median(a)), "p99": float(np.quantile(a, 0.99)), "max": float(a.max())}

        return {"declared": self.contract.to_dict(), "tick_period_s": stats(np.diff(self.ticks)),
                "pose_age_s": stats(self.pose_ages), "detection_age_s": stats(self.detection_ages),
                "command_slew_per_s": stats(self.slews), "violations": dict(self.violations)}  # fmt: skip


def timing_summary(reports: list[dict]) -> dict:
    """One row from the :meth:`TimingMonitor.report` of each runtime process of a run (a restart
    makes several): the declared figures beside the worst measured ones and the violations."""
    reports = [r for r in reports if r]
    if not reports:
        return {}
    dec = reports[0]["declared"]

    def worst(key: str, stat: str) -> float:
        vals = [r[key][stat] for r in reports if r[key].get("n")]
        return round(max(vals), 4) if vals else math.nan

    out = {"declared_period_s": dec["control_period_s"], "tick_period_p99_s": worst("tick_period_s", "p99"),
           "declared_max_pose_age_s": dec["max_pose_age_s"], "pose_age_p99_s": worst("pose_age_s", "p99"),
           "pose_age_max_s": worst("pose_age_s", "max"), "declared_detection_latency_s": dec["detection_latency_s"],
           "detection_age_p99_s": worst("detection_age_s", "p99"), "declared_slew_per_s": dec["actuator_slew_per_s"],
           "command_slew_p99_per_s": worst("command_slew_per_s", "p99")}  # fmt: skip
    for k in reports[0]["violations"]:
        out[f"violations_{k}"] = sum(r["violations"][k] for r in reports)
    return out


def ranges_manifest(policy_mod, ranges, training_config) -> dict | None:
    """The bundle manifest's ``ranges`` of a policy that reads beams (None for the paper's 8
    inputs): beam count, body angles, field of view, maximum range, latency."""
    import math

    import torch

    from asvrl.geometry.rays import beam_angles
    from asvrl.spec.obstacles import RangeSensorSpec

    def reads(n: int) -> bool:  # the policy's width, probed (a frozen TorchScript keeps no layer objects)
        try:
            with torch.no_grad():
                policy_mod(torch.zeros(1, n))
            return True
        except RuntimeError:
            return False

    if ranges is None:
        cond = (training_config or {}).get("condition")
        if isinstance(cond, dict) and cond.get("ranges"):
            from asvrl.spec.io import from_dict

            ranges = from_dict(RangeSensorSpec, cond["ranges"])
    if reads(8):
        if ranges is not None:
            raise ValueError("export_bundle: a range sensor was given, but the policy reads the 8 capture inputs only")
        return None
    if ranges is None:
        raise ValueError("export_bundle: the policy does not read the 8 capture inputs alone (range beams?); "
                         "give ranges=RangeSensorSpec(...)")  # fmt: skip
    if not reads(8 + ranges.num_beams):
        raise ValueError(f"export_bundle: the policy does not read 8 + {ranges.num_beams} inputs (the sensor spec's beams)")
    angles = beam_angles(ranges.num_beams, math.radians(ranges.fov_deg)).tolist()
    return {"num_beams": ranges.num_beams, "angles_rad": [round(a, 9) for a in angles], "fov_deg": ranges.fov_deg,
            "max_range": ranges.max_range, "latency_s": ranges.latency_s}  # fmt: skip
