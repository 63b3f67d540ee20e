"""Parameter dataclasses of the point-goal capture task: timing, goals, and the paper's reward.

Defaults from the paper's reward table and the authors' training code
(`shared/reference/kingfisher.md`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from asvrl.spec.obstacles import LayoutSampler

__all__ = ["TaskParams", "RewardWeights", "PAPER_GOAL_RANGES", "PAPER_GOAL_BEARINGS_DEG", "PAPER_COLUMNS", "START_LIMITS",
           "check_start_options"]  # fmt: skip

#: The one mapping from the paper's table to ours, used by every table, figure and print that sets
#: our numbers beside the paper's: the paper's NE counts the authors' 20 Hz command stream
#: (``NE_20Hz``; our ``NE`` is the same sum at the policy's 10 Hz, half of it), and its PD is read
#: as the excess path length (``PD_path``; ``PD`` is the paper's printed formula, ~0 by construction).
PAPER_COLUMNS = {"NT": "NT", "NE": "NE_20Hz", "ER": "ER", "FD": "FD", "PD": "PD_path", "SR": "SR"}


#: what a start state given to a gymnasium env's ``reset(options=...)`` may be, per entry: positions
#: within 10 km, headings and bearings within 100 rad, body speeds up to 10 m/s and yaw rates up
#: to 10 rad/s (the Kingfisher tops out near 2 m/s; far beyond, float32 dynamics overflow into
#: NaN), commands in [-1, 1], a goal range in (0, 10 km]
START_LIMITS = {"pose": (1e4, 1e4, 100.0), "velocity": (10.0, 10.0, 10.0), "goal": (1e4, 1e4), "command": (1.0, 1.0),
                "goal_range": (1e4,), "goal_bearing": (100.0,)}  # fmt: skip


def check_start_options(options: dict, allowed: tuple[str, ...]) -> dict:
    """``options`` with each entry as a tuple of floats, after checking the names (``allowed``),
    the lengths, finiteness and :data:`START_LIMITS`; a ``ValueError`` names the entry otherwise."""
    unknown = set(options) - set(allowed)
    if unknown:
        raise ValueError(f"unknown reset options {sorted(unknown)}; use {', '.join(allowed)}")
    out = {}
    for k, v in options.items():
        lim = START_LIMITS[k]
        try:
            vals = () if isinstance(v, (str, bytes)) else tuple(float(x) for x in (v if hasattr(v, "__len__") else [v]))
        except (TypeError, ValueError):
            vals = ()
        if len(vals) != len(lim) or not all(math.isfinite(x) for x in vals):
            raise ValueError(f"reset option {k!r} must be {len(lim)} finite number(s), got {v!r}")
        if any(abs(x) > m for x, m in zip(vals, lim)) or (k == "goal_range" and vals[0] <= 0):
            raise ValueError(f"reset option {k!r} must lie within +-{list(lim)}{' and be > 0' if k == 'goal_range' else ''} "
                             f"(a boat on a stretch of water), got {v!r}")  # fmt: skip
        out[k] = vals
    return out

#: the paper's evaluation goals: every range [m] at every bearing from the start heading [deg]
PAPER_GOAL_RANGES: tuple[float, ...] = (3.0, 6.0, 9.0)
PAPER_GOAL_BEARINGS_DEG: tuple[float, ...] = (-30.0, -15.0, 0.0, 15.0, 30.0)


@dataclass
class RewardWeights:
    """Weights lambda_1..7 and parameters of the seven reward terms (paper table, final code).

    Attributes:
        distance_progress: lambda_1 of d(t-1) - d(t).
        bearing_progress: lambda_2 of cos beta(t) - cos beta(t-1).
        bearing_bonus: lambda_3 of max(0, 1 - (beta / bearing_threshold)^2).
        energy: lambda_4 of (a_L^2 + a_R^2) dt / energy_max.
        speed_window: lambda_5 of exp(kappa max(0, u - v_max, v_min - u)) - 1.
        time: lambda_6 of the constant 1.
        success: lambda_7 of 1 once when d < success_distance.
        bearing_threshold: delta_thr [rad].
        energy_max: E_max.
        speed_kappa: kappa.
        speed_min, speed_max: the surge-speed window [m/s] (paper 0; authors' code -0.05).
        bearing_reference: what the bearing terms measure the goal's bearing from: ``"heading"``
            (the paper: the bow) or ``"course"`` (the velocity over ground, see
            :func:`asvrl.envs.capture.reward_bearing`; for training in currents).
        collision: weight of the collision indicator (1 once, when the hull touches an obstacle;
            the episode ends there). Only in an env with obstacle slots; 0 leaves the reward as it was.
        proximity: weight of max(0, 1 - clearance / proximity_margin), each step the hull is
            within ``proximity_margin`` [m] of an obstacle (a weight < 0 keeps it away).
    """

    distance_progress: float = 1.0
    bearing_progress: float = 5.0
    bearing_bonus: float = 0.01
    energy: float = -0.1
    speed_window: float = 1.0
    time: float = -0.05
    success: float = 10.0
    bearing_threshold: float = 0.1
    energy_max: float = 2.0
    speed_kappa: float = -10.0
    speed_min: float = 0.0
    speed_max: float = 0.6
    bearing_reference: str = "heading"
    collision: float = 0.0
    proximity: float = 0.0
    proximity_margin: float = 0.5

    def __post_init__(self) -> None:
        if not (math.isfinite(self.proximity_margin) and self.proximity_margin > 0):
            raise ValueError(f"proximity_margin must be finite and > 0, got {self.proximity_margin}")
        if self.bearing_reference not in ("heading", "course"):
            raise ValueError(f"bearing_reference must be 'heading' or 'course', got {self.bearing_reference!r}")


@dataclass
class TaskParams:
    """Timing and goal distribution of the point-goal capture task.

    Attributes:
        physics_dt: integration step [s].
        decimation: physics steps per policy step (0.02 s x 5 = 10 Hz policy).
        episode_length_s: time limit [s]; reaching it truncates the episode.
        goal_range: (min, max) [m] of the goal distance from the start pose.
        goal_bearing: (min, max) [rad] of the goal bearing relative to the start heading.
        spawn_heading: (min, max) [rad] of the start heading (the paper: any; an older version of
            the authors' code drew it in [0, pi), a switch for reproducing that code).
        success_distance: d_thr [m]; d below it terminates the episode with success.
        rewards: reward weights and parameters.
        first_approach: also end the episode (terminated, no success) when the boat first crosses
            the line through the goal orthogonal to the start-goal segment, the evaluation
            protocol's first approach (off in the paper's training; a missed pass can then be retried).
        obstacles: the layout distribution of each episode (:class:`~asvrl.spec.obstacles.LayoutSampler`;
            ``None``: open water, the paper's task). A collision of the hull ends the episode.
        capture: what a success is: ``"distance"`` (the paper: d < success_distance, the boat's
            origin on the bottle) or ``"net"`` (the bottle inside the net opening between the hulls,
            :data:`~asvrl.spec.vessel.NET_OPENING`, as the missions decide a capture): a bottle
            0.4 m from a quay can be netted with the hull parallel to it, never reached by the
            origin (the hull's half beam is 0.49 m).
    """

    physics_dt: float = 0.02
    decimation: int = 5
    episode_length_s: float = 60.0
    goal_range: tuple[float, float] = (1.0, 10.0)
    goal_bearing: tuple[float, float] = (-3.141592653589793, 3.141592653589793)
    spawn_heading: tuple[float, float] = (-3.141592653589793, 3.141592653589793)
    success_distance: float = 0.1
    rewards: RewardWeights = field(default_factory=RewardWeights)
    first_approach: bool = False
    obstacles: LayoutSampler | None = None
    capture: str = "distance"

    def __post_init__(self) -> None:
        if self.capture not in ("distance", "net"):
            raise ValueError(f"capture must be 'distance' or 'net', got {self.capture!r}")
        if self.physics_dt <= 0 or self.decimation < 1:
            raise ValueError("physics_dt must be > 0 and decimation >= 1")
        if not 0 <= self.goal_range[0] <= self.goal_range[1]:
            raise ValueError(f"goal_range must be 0 <= min <= max, got {self.goal_range}")
        for name in ("goal_bearing", "spawn_heading"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                raise ValueError(f"{name} must be finite with min <= max, got {getattr(self, name)}")

    @property
    def control_dt(self) -> float:
        """Policy period [s]."""
        return self.physics_dt * self.decimation

    @property
    def max_steps(self) -> int:
        """Policy steps per episode."""
        return int(round(self.episode_length_s / self.control_dt))
