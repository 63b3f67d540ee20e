"""The scenario runner of the twin: a controller through a scripted run (goals, payload changes)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from asvrl.envs.twin.sim import KingfisherTwin, TwinConfig
from asvrl.geometry import goal_in_body

__all__ = ["Scenario", "run_scenario", "observation_from", "torchscript_controller"]


def observation_from(pose: np.ndarray, velocity: np.ndarray, goal: np.ndarray, prev_command: np.ndarray) -> np.ndarray:
    """The 8-dim policy input ``[a_L, a_R, u, v, r, cos beta, sin beta, d]`` from measurements."""
    d, beta = goal_in_body(np.asarray(pose, dtype=float), np.asarray(goal, dtype=float))
    d, beta = float(d), float(beta)
    return np.array([prev_command[0], prev_command[1], velocity[0], velocity[1], velocity[2],
                     math.cos(beta), math.sin(beta), d], dtype=np.float32)  # fmt: skip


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
    """Runs ``controller`` (obs [8] -> command [2]; a TorchScript policy works, see
    :func:`torchscript_controller`) through ``scenario`` on the twin.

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
    dt = tw.cfg.control_dt
    steps = int(round(sc.duration_s / dt))
    goals = None
    if sc.goals is not None:
        g = np.asarray(sc.goals, dtype=float)
        goals = g.reshape(-1, 2)
    if goals is None and sc.goal_fn is None:
        raise ValueError("a scenario needs goals or a goal_fn")
    events = sorted(sc.payload_events, key=lambda e: e[0])
    rec: dict[str, list] = {k: [] for k in ("t", "eta", "nu", "measured_pose", "measured_velocity", "attitude", "goal",
                                             "command", "thrust")}  # fmt: skip
    prev = np.asarray(sc.start_command, dtype=float)
    for k in range(steps + 1):
        t = tw.state.t
        while events and events[0][0] <= t + 1e-9:
            tw.set_payload(**events.pop(0)[1])
        m = tw.measured()
        if sc.goal_fn is not None:
            goal = np.asarray(sc.goal_fn(t, m), dtype=float)
        else:
            i = 0 if sc.goal_hold_s is None else min(int(t / sc.goal_hold_s), len(goals) - 1)
            goal = goals[i]
        cmd = np.asarray(controller(observation_from(m["pose"], m["velocity"], goal, prev)), dtype=float).reshape(2)
        cmd = np.clip(cmd, -1.0, 1.0)
        for key, val in (("t", t), ("eta", tw.state.eta.copy()), ("nu", tw.state.nu.copy()), ("measured_pose", m["pose"]),
                         ("measured_velocity", m["velocity"]), ("attitude", m["attitude"]), ("goal", goal),
                         ("thrust", tw.thrust.copy())):  # fmt: skip
            rec[key].append(val)
        if k == steps or tw.failure is not None or (sc.stop_fn is not None and k > 0 and sc.stop_fn(rec)):
            rec["command"].append(np.zeros(2))
            break
        rec["command"].append(cmd)
        tw.step(cmd)
        prev = cmd
    return {k: np.asarray(v) for k, v in rec.items()} | {"dt": dt, "failure": tw.failure,
                                                         "rejected_commands": tw.rejected_commands}


def torchscript_controller(policy) -> Callable[[np.ndarray], np.ndarray]:
    """Wraps a TorchScript (or any torch) policy ``obs [1, 8] -> action [1, 2]`` for the twin."""
    import torch

    def ctrl(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return policy(torch.from_numpy(np.asarray(obs, dtype=np.float32)).view(1, 8)).view(2).numpy()

    return ctrl
