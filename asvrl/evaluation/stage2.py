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

from asvrl.envs.dynamics import steady_command
from asvrl.envs.twin import KingfisherTwin, TwinConfig, run_episode, twin_setup
from asvrl.envs.twin.obstacles import LidarConfig
from asvrl.evaluation.goals import GoalSet, paper_goals
from asvrl.evaluation.metrics import episode_metrics
from asvrl.evaluation.result import StageResult, as_single_controller, reset_trial
from asvrl.geometry import wrap_angle
from asvrl.perception.simulated import make_perception
from asvrl.spec.conditions import Condition, get_condition
from asvrl.spec.obstacles import ObstacleLayout, get_layout
from asvrl.spec.vessel import VesselParams

__all__ = ["run_stage2_trial", "run_stage2", "trial_layout"]


def cond_of(condition) -> Condition:
    return get_condition(condition)


class _Obstacles:
    """A trial's obstacles on the twin: its lidar sampled each control period, the hull's clearance
    recorded with each sample, a collision ending the trial."""

    def __init__(self, twin: KingfisherTwin, layout: ObstacleLayout, cond: Condition, lidar, seed: int):
        from asvrl.envs.twin.obstacles import Lidar2D, LidarConfig, TwinObstacles

        self.twin, self.spec = twin, cond.ranges
        eta = twin.state.eta
        self.world = TwinObstacles.from_layout(layout, (eta[0], eta[1], eta[5]))
        cfg = lidar if lidar is not None else LidarConfig()
        if self.spec is not None:  # the condition's sensor disturbances on the twin's own lidar
            cfg = replace(cfg, noise_std=max(cfg.noise_std, self.spec.noise_std), dropout=max(cfg.dropout, self.spec.dropout),
                          latency_s=cfg.latency_s + self.spec.latency_s)  # fmt: skip
            from asvrl.geometry.rays import beam_angles

            self.angles = beam_angles(self.spec.num_beams, math.radians(self.spec.fov_deg)).double().numpy()
        self.lidar = Lidar2D(cfg, self.world, seed=seed + 29)
        self.lidar.sample(twin.state.t - cfg.latency_s, eta)  # a scan is ready when the goal is issued
        self.clearances: list[float] = []

    def check(self) -> str | None:
        c = self.world.clearance(self.twin.state.eta)
        self.clearances.append(c)
        self.lidar.sample(self.twin.state.t, self.twin.state.eta)
        return "collision" if c <= 0 else None

    def features(self, t: float, m: dict) -> np.ndarray:
        from asvrl.geometry.scans import beams_from_scan

        scan = self.lidar.latest(t)
        if scan is None:  # no scan: as close as the sensor sees, all round (the runtime would stop)
            return np.zeros(len(self.angles), dtype=np.float32)
        beams, _ = beams_from_scan(scan, self.angles, self.spec.max_range)
        return (beams / self.spec.max_range).astype(np.float32)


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
        dpsi = wrap_angle(float(psi_ref - m["pose"][2]))
        base = c0 + 0.8 * err + 0.2 * integ
        turn = 1.5 * dpsi - 0.5 * m["velocity"][2]
        twin.step((base - turn, base + turn))
        held = held + dt if abs(err) < tol else 0.0
        if held >= hold_s:
            break
    return twin.state.t


def run_stage2_trial(
    policy: Callable[[np.ndarray], np.ndarray],
    condition: str | Condition,
    goal_range: float,
    goal_bearing_deg: float,
    seed: int = 0,
    time_limit_s: float = 60.0,
    start_speed: float = 0.5,
    base_config: TwinConfig | None = None,
    layout: ObstacleLayout | None = None,
    lidar: LidarConfig | None = None,
) -> dict:
    """One trial: run-up to ``start_speed``, issue the goal relative to the measured pose, then let
    ``policy`` (obs [8] -> command [2]) drive until the first crossing or ``time_limit_s``.

    With ``layout`` (in the start frame: x along the heading the goal is issued from) the twin's
    own obstacles are placed there and a collision of its hull ends the trial; a condition with
    ``ranges`` hands the policy the beams of the twin's lidar (``lidar``, default
    :class:`~asvrl.envs.twin.obstacles.LidarConfig` with the condition's noise, dropout and latency),
    read through :func:`~asvrl.geometry.scans.beams_from_scan` as the boat's runtime reads them."""
    setup = twin_setup(condition, base_config)
    cfg, payload, p = replace(setup.config, seed=seed), setup.payload, setup.perception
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
    sp = make_perception(p, seed)
    t0 = twin.state.t
    # the goal is issued with the image taken now; the next images follow at the frame rate
    first = sp.capture(t0, twin.state.eta, goal, m0["pose"])
    held = [np.array(first[0].world) if first else goal.copy()]
    sp.reset(t0, first_frame=t0 + sp.frame_period)
    axis = goal - start

    def perceived(t: float, m: dict) -> np.ndarray:
        for det in sp.update(t, twin.state.eta, goal, m["pose"]):
            held[0] = np.array(det.world)
        return held[0].copy()

    def crossed(k: int, rec) -> str | None:  # the first crossing ends the trial (metrics truncate here too)
        return "crossed" if np.dot(twin.state.eta[:2] - goal, axis) >= 0 else None

    sense = _Obstacles(twin, layout, cond_of(condition), lidar, seed) if layout is not None else None

    def stop(k: int, rec) -> str | None:
        if sense is not None and (hit := sense.check()):
            return hit
        return crossed(k, rec)

    # the trial's record ends at its last command: steps + 1 commands, the state after the last unrecorded
    rec = run_episode(twin, policy, perceived, int(round(time_limit_s / cfg.control_dt)) + 1, stop=stop,
                      prev_command=twin.mcu_output, record_final=False,
                      features=sense.features if sense is not None and sense.spec is not None else None)  # fmt: skip
    eta = rec.array("eta")
    pose = np.ascontiguousarray(eta[:, [0, 1, 5]])  # row-major, as the metrics' reductions expect
    f64 = lambda a: torch.tensor(np.asarray(a, dtype=np.float64)).unsqueeze(0)  # noqa: E731
    traj = {
        "pose": f64(pose), "goal": torch.tensor(goal).view(1, 2), "start": torch.tensor(start).view(1, 2),
        "command": f64(rec.array("command")), "applied_command": f64(rec.array("applied")),
        "perceived_goal": f64(np.stack(rec.samples["goal"])),
        "measured_distance": f64([o[7] for o in rec.samples["observation"]]),
        "attitude": f64(np.ascontiguousarray(eta[:, 3:5])), "dt": cfg.control_dt,
    }  # fmt: skip
    if sense is not None:
        traj["clearance"] = f64(sense.clearances[: len(pose)])
    # delta_1: bearing of the goal from the true heading when it is issued
    traj["initial_bearing"] = torch.tensor([wrap_angle(math.atan2(goal[1] - start[1], goal[0] - start[0]) - float(pose[0, 2]))])
    return traj


def run_stage2(
    controller: Callable,
    condition: str | Condition = "01-Ideal",
    goals: GoalSet | None = None,
    seed: int = 0,
    time_limit_s: float = 60.0,
    start_speed: float = 0.5,
    success_radius: float = 0.15,
    base_config: TwinConfig | None = None,
    vessel: VesselParams | None = None,
    layout: str | ObstacleLayout | None = None,
) -> StageResult:
    """All goals of ``goals`` under ``condition`` on the twin, one trial each (trial ``i`` seeded
    ``seed * 1000 + i``). Same arguments and result as :func:`asvrl.evaluation.run_stage1`;
    ``controller`` is a torch module on ``[1, 8]`` observations or a NumPy callable ``[8] -> [2]``.
    ``vessel``: the boat's parameters (e.g. identified by :mod:`asvrl.sysid`), replacing
    ``base_config``'s; the condition's dynamics overrides still apply on top. Obstacles as in
    stage 1: ``layout`` for every goal, or the condition's ``task.obstacles`` (a layout per trial,
    drawn with the trial's seed), on the twin's own collision check and lidar."""
    if vessel is not None:
        if not isinstance(vessel, VesselParams):
            raise TypeError(f"vessel must be a VesselParams, got {type(vessel).__name__}")
        base_config = replace(base_config if base_config is not None else TwinConfig(), vessel=vessel)
    policy = as_single_controller(controller)
    cond = get_condition(condition)
    goals = goals or paper_goals()
    trials = []
    for i in range(len(goals)):
        reset_trial(controller, i)
        traj = run_stage2_trial(policy, cond, goals.ranges[i], goals.bearings_deg[i], seed=seed * 1000 + i,
                                time_limit_s=time_limit_s, start_speed=start_speed, base_config=base_config,
                                layout=trial_layout(cond, layout, goals, i, seed * 1000 + i))  # fmt: skip
        traj["metrics"] = episode_metrics(traj, success_radius=success_radius)
        trials.append(traj)
    return StageResult(2, cond.name, goals, trials)


def trial_layout(cond: Condition, layout, goals: GoalSet, i: int, seed: int) -> ObstacleLayout | None:
    """The layout of trial ``i``: the one given, or one drawn from the condition's sampler around
    its goal (start frame), or none."""
    if layout is not None:
        return get_layout(layout)
    sampler = cond.task.obstacles if cond.task is not None else None
    if sampler is None:
        return None
    from asvrl.spec.obstacles import FAR, Disc, Wall

    b = math.radians(goals.bearings_deg[i])
    d, s = sampler.sample(np.random.default_rng(seed), [[goals.ranges[i] * math.cos(b), goals.ranges[i] * math.sin(b)]])
    discs = tuple(Disc(float(x), float(y), float(r)) for x, y, r in d[0] if r > 0)
    walls = tuple(Wall(((float(x0), float(y0)), (float(x1), float(y1)))) for x0, y0, x1, y1 in s[0] if abs(x0) < FAR / 2)
    return ObstacleLayout(discs, walls, name=f"drawn {i}")
