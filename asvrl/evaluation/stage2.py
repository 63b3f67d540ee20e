"""Stage-2 runner: the same trials on the twin, with simulated perception, as the field trials.

Every condition gets its goal through :class:`~asvrl.perception.SimulatedPerception` (2 Hz, 100 ms
processing delay, the condition's pixel noise, the twin's live heave/roll/pitch moving the
camera); its other effects use the twin's own mechanisms: localization delay in the sensor model,
loss of effectiveness on the commands the MCU receives, payload through mass, CG and drag.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np
import torch

from asvrl.envs.twin import KingfisherTwin, TwinConfig, observation_from
from asvrl.evaluation.goals import GoalSet, paper_goals
from asvrl.evaluation.metrics import episode_metrics
from asvrl.evaluation.stage1 import steady_command
from asvrl.perception import SimulatedPerception

__all__ = ["twin_config_for", "run_stage2_trial", "run_stage2"]


def twin_config_for(condition: str, base: TwinConfig | None = None) -> tuple[TwinConfig, dict, float]:
    """The twin configuration of a named condition: ``(config, payload, pixel_radius)``."""
    from asvrl.transforms import CONDITIONS

    if condition not in CONDITIONS:
        raise KeyError(f"unknown condition {condition!r}")
    cond = CONDITIONS[condition]
    cfg = base if base is not None else TwinConfig()
    if cond.delay:
        cfg = replace(cfg, sensors=replace(cfg.sensors, delay_s=cond.delay))
    if cond.loe:
        side, alpha = cond.loe
        cfg = replace(cfg, loss_of_effectiveness=(alpha, 0.0) if side == "left" else (0.0, alpha))
    payload: dict = {}
    if cond.dynamics:
        d = cond.dynamics
        if "mass" in d:
            payload["mass"] = d["mass"]
        if "cog_y" in d or "cog_x" in d:
            payload["cog_xy"] = (d.get("cog_x", cfg.vessel.cog[0]), d.get("cog_y", cfg.vessel.cog[1]))
        if "surge_quad_damping" in d:
            payload["quadratic_damping"] = (d["surge_quad_damping"], None, None, None, None, None)
    return cfg, payload, cond.perception_px


def _speed_up(twin: KingfisherTwin, speed: float, hold_s: float, tol: float, max_s: float) -> float:
    """The harness's run-up: hold heading and bring the measured surge to ``speed`` for ``hold_s``."""
    dt = twin.cfg.control_dt
    c0 = steady_command(speed, twin.cfg.vessel)
    psi_ref = twin.measured()["pose"][2]
    held, integ = 0.0, 0.0
    for _ in range(int(max_s / dt)):
        m = twin.measured()
        err = speed - m["velocity"][0]
        integ += err * dt
        dpsi = math.atan2(math.sin(psi_ref - m["pose"][2]), math.cos(psi_ref - m["pose"][2]))
        base = c0 + 0.8 * err + 0.2 * integ
        turn = 1.5 * dpsi - 0.5 * m["velocity"][2]
        twin.step((base - turn, base + turn))
        held = held + dt if abs(err) < tol else 0.0
        if held >= hold_s:
            break
    return twin.state.t


def run_stage2_trial(
    policy: Callable[[np.ndarray], np.ndarray],
    condition: str,
    goal_range: float,
    goal_bearing_deg: float,
    seed: int = 0,
    time_limit_s: float = 60.0,
    start_speed: float = 0.5,
    base_config: TwinConfig | None = None,
) -> dict:
    """One trial: run-up to ``start_speed``, issue the goal relative to the measured pose, then let
    ``policy`` (obs [8] -> command [2]) drive until the first crossing or ``time_limit_s``."""
    cfg, payload, radius = twin_config_for(condition, base_config)
    cfg = replace(cfg, seed=seed)
    twin = KingfisherTwin(cfg)
    twin.reset(seed=seed)
    if payload:
        twin.set_payload(**payload, resettle=True)
    _speed_up(twin, start_speed, hold_s=2.0, tol=0.05, max_s=30.0)
    m0 = twin.measured()
    x0, y0, psi0 = m0["pose"]
    b = psi0 + math.radians(goal_bearing_deg)
    goal = np.array([x0 + goal_range * math.cos(b), y0 + goal_range * math.sin(b)])
    start = twin.state.eta[:2].copy()
    sp = SimulatedPerception(radius_px=radius, seed=seed)
    t0 = twin.state.t
    # the goal is issued with the image taken now; the next images follow at the frame rate
    first = sp.capture(t0, twin.state.eta, goal, m0["pose"])
    held = np.array(first[0].world) if first else goal.copy()
    sp.reset(t0, first_frame=t0 + sp.frame_period)
    prev = twin.mcu_output.copy()
    axis = goal - start
    rec = {k: [] for k in ("pose", "perceived_goal", "command", "applied_command", "measured_distance", "attitude")}
    for _ in range(int(round(time_limit_s / cfg.control_dt)) + 1):
        m = twin.measured()
        for det in sp.update(twin.state.t, twin.state.eta, goal, m["pose"]):
            held = np.array(det.world)
        obs = observation_from(m["pose"], m["velocity"], held, prev)
        e = twin.state.eta
        rec["pose"].append((e[0], e[1], e[5]))
        rec["attitude"].append((e[3], e[4]))
        rec["perceived_goal"].append(held.copy())
        rec["measured_distance"].append(obs[7])
        if np.dot(e[:2] - goal, axis) >= 0:  # first crossing: stop (metrics truncate here too)
            rec["command"].append((0.0, 0.0))
            rec["applied_command"].append(tuple(twin.mcu_output))
            break
        cmd = np.clip(np.asarray(policy(obs), dtype=float).reshape(2), -1.0, 1.0)
        rec["command"].append(tuple(cmd))
        twin.step(cmd)
        # what the thrusters ran on: the MCU output (loss of effectiveness and slew applied)
        rec["applied_command"].append(tuple(twin.mcu_output))
        prev = cmd
    out = {k: torch.tensor(np.asarray(v, dtype=np.float64)).unsqueeze(0) for k, v in rec.items()}
    traj = {
        "pose": out["pose"], "goal": torch.tensor(goal).view(1, 2), "start": torch.tensor(start).view(1, 2),
        "command": out["command"], "applied_command": out["applied_command"],
        "perceived_goal": out["perceived_goal"], "measured_distance": out["measured_distance"],
        "attitude": out["attitude"], "dt": cfg.control_dt,
    }  # fmt: skip
    # delta_1: bearing of the goal from the true heading when it is issued
    traj["initial_bearing"] = torch.tensor(
        [math.atan2(math.sin(math.atan2(goal[1] - start[1], goal[0] - start[0]) - rec["pose"][0][2]),
                    math.cos(math.atan2(goal[1] - start[1], goal[0] - start[0]) - rec["pose"][0][2]))]
    )  # fmt: skip
    return traj


def run_stage2(
    policy: Callable[[np.ndarray], np.ndarray],
    condition: str = "01-Ideal",
    goals: GoalSet | None = None,
    seed: int = 0,
    time_limit_s: float = 60.0,
    success_radius: float = 0.15,
    base_config: TwinConfig | None = None,
) -> list[dict]:
    """All goals of ``goals`` under ``condition`` on the twin; one trajectory (with ``metrics``) each."""
    goals = goals or paper_goals()
    trials = []
    for i in range(len(goals)):
        traj = run_stage2_trial(policy, condition, goals.ranges[i], goals.bearings_deg[i], seed=seed * 1000 + i,
                                time_limit_s=time_limit_s, base_config=base_config)  # fmt: skip
        traj["metrics"] = episode_metrics(traj, success_radius=success_radius)
        trials.append(traj)
    return trials

