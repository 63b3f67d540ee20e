"""The scenario runner of the twin: a controller through a scripted run (goals, payload changes)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from asvrl.envs.twin.episode import as_controller, run_episode
from asvrl.envs.twin.sim import KingfisherTwin
from asvrl.spec.twin import TwinConfig

__all__ = ["Scenario", "run_scenario", "torchscript_controller"]


@dataclass
class Scenario:
    """What a stage-2 run does.

    Attributes:
        duration_s: length of the run [s].
        start_pose: (x, y, psi); start_velocity: (u, v, r); start_command: MCU output at t = 0.
        goals: a goal (x, y) or a sequence of goals, each held for ``goal_hold_s`` (``None``: all run long).
        goal_fn: alternatively ``goal_fn(t, measured) -> (x, y)`` (e.g. a perception pipeline).
        payload_events: ``[(t, {"mass": .., "cog_xy": .., "drag_scale": ..}), ...]`` applied at t.
        stop_fn: ``stop_fn(record_so_far) -> bool`` ends the run early.
        seed: weather and sensor noise.
    """

    duration_s: float = 60.0
    start_pose: Sequence[float] = (0.0, 0.0, 0.0)
    start_velocity: Sequence[float] = (0.0, 0.0, 0.0)
    start_command: Sequence[float] = (0.0, 0.0)
    goals: Sequence[Sequence[float]] | Sequence[float] | None = None
    goal_hold_s: float | None = None
    goal_fn: Callable[[float, dict], Sequence[float]] | None = None
    payload_events: list = field(default_factory=list)
    stop_fn: Callable[[dict], bool] | None = None
    seed: int = 0


def run_scenario(controller: Callable[[np.ndarray], np.ndarray], scenario: Scenario,
                 config: TwinConfig | None = None, twin: KingfisherTwin | None = None) -> dict[str, np.ndarray]:  # fmt: skip
    """Runs ``controller`` (obs [8] -> command [2]; a torch or TorchScript policy is adapted by
    :func:`~asvrl.envs.twin.as_controller`) through ``scenario`` on the twin.

    Returns arrays over control steps (T + 1 samples, the first at t = 0): ``t``, ``eta`` [T+1, 6]
    and ``nu`` true, ``measured_pose`` [T+1, 3], ``measured_velocity``, ``attitude`` (measured
    phi, theta, psi), ``goal`` [T+1, 2] (what the controller was given), ``command`` [T+1, 2] (sent
    after each sample; the last is zero padding), ``thrust`` [T+1, 2] applied; ``failure``
    (``None``, ``"capsized"`` or ``"submerged"``: the run stops there) and ``rejected_commands``
    (non-finite commands the MCU ignored, as if none had arrived).
    """
    tw = twin if twin is not None else KingfisherTwin(config)
    sc = scenario
    tw.reset(pose=sc.start_pose, velocity=sc.start_velocity, command=sc.start_command, seed=sc.seed)
    goals = None if sc.goals is None else np.asarray(sc.goals, dtype=float).reshape(-1, 2)
    if goals is None and sc.goal_fn is None:
        raise ValueError("a scenario needs goals or a goal_fn")
    events = sorted(sc.payload_events, key=lambda e: e[0])

    def payload(k: int, t: float) -> None:
        while events and events[0][0] <= t + 1e-9:
            tw.set_payload(**events.pop(0)[1])

    def goal_of(t: float, m: dict) -> np.ndarray:
        if sc.goal_fn is not None:
            return np.asarray(sc.goal_fn(t, m), dtype=float)
        return goals[0 if sc.goal_hold_s is None else min(int(t / sc.goal_hold_s), len(goals) - 1)]

    keys = ("t", "eta", "nu", "measured_pose", "measured_velocity", "attitude", "goal", "thrust")

    def as_dict(rec) -> dict:
        return {k: np.asarray(rec.samples[k]) for k in keys} | {"command": rec.array("command")}

    def stop(k: int, rec) -> str | None:  # stop_fn sees the lists so far (the current sample, not its command)
        so_far = {key: rec.samples[key] for key in keys} | {"command": rec.command}
        return "stopped" if k > 0 and sc.stop_fn(so_far) else None

    rec = run_episode(tw, as_controller(controller), goal_of, int(round(sc.duration_s / tw.cfg.control_dt)),
                      before=payload, stop=stop if sc.stop_fn is not None else None, prev_command=sc.start_command)  # fmt: skip
    return as_dict(rec) | {"dt": tw.cfg.control_dt, "failure": tw.failure, "rejected_commands": tw.rejected_commands}


#: the controller adapter under its older name
torchscript_controller = as_controller
