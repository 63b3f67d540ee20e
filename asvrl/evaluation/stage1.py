"""Stage-1 runner of the evaluation protocol: every goal of a set in one batched env."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from asvrl.envs.params import VesselParams
from asvrl.evaluation.goals import GoalSet, paper_goals
from asvrl.evaluation.metrics import episode_metrics, first_crossing

__all__ = ["steady_command", "run_stage1"]


def steady_command(speed: float, vessel: VesselParams | None = None) -> float:
    """The equal command on both thrusters that holds surge ``speed`` [m/s] in calm water."""
    v = vessel or VesselParams()
    thrust = (v.planar_linear_damping[0] * speed + v.planar_quadratic_damping[0] * speed * speed) / 2.0
    table = np.asarray(v.thrusters.table)
    cmds = np.linspace(-1.0, 1.0, len(table))
    rising = slice(int(np.argmax(table > 0)) - 1, int(np.argmax(table)) + 1)  # dead band end .. saturation
    if not table[rising][0] <= thrust <= table[rising][-1]:
        raise ValueError(f"speed {speed} m/s needs {thrust:.2f} N per thruster, outside the table")
    return float(np.interp(thrust, table[rising], cmds[rising]))


@torch.no_grad()
def run_stage1(
    policy: Callable[[torch.Tensor], torch.Tensor],
    condition: str = "01-Ideal",
    goals: GoalSet | None = None,
    seed: int = 0,
    time_limit_s: float = 60.0,
    start_speed: float = 0.5,
    device: str = "cpu",
    success_radius: float = 0.15,
) -> dict:
    """Runs ``policy`` on every goal of ``goals`` under ``condition`` (stage 1, one batched env).

    The authors' harness first brings the boat to 0.5 m/s; here each trial starts in that steady
    state (surge ``start_speed``, both commands at :func:`steady_command`, heading 0 at the origin),
    then the goal is issued. The trial runs (ignoring the env's success termination) until every
    boat has crossed the line through its goal orthogonal to the start-goal segment, or
    ``time_limit_s``.

    Returns a dict with the trajectory (``pose`` true [G, T, 3], ``goal`` true [G, 2],
    ``perceived_goal`` [G, T, 2], ``command`` the policy's saturated commands [G, T, 2],
    ``applied_command`` what the thrusters got [G, T, 2], ``measured_distance`` [G, T], ``dt``)
    and ``metrics`` (:func:`episode_metrics`; NE on the policy's commands).
    """
    from asvrl.transforms import make_env

    goals = goals or paper_goals()
    g = len(goals)
    env = make_env(condition, num_envs=g, device=device, seed=seed)
    base = env.base_env
    dt = base.task.control_dt
    goal_xy = goals.positions().to(device)
    c0 = steady_command(start_speed, base.vessel)
    base.set_reset_state(
        pose=torch.zeros(g, 3, device=device),
        velocity=torch.tensor([[start_speed, 0.0, 0.0]], device=device).expand(g, 3),
        goal=goal_xy,
        prev_action=torch.full((g, 2), c0, device=device),
    )
    td = env.reset()
    poses, perceived, cmds, applied, mdist = [base.state()["eta"]], [td["goal"]], [], [], []
    steps = int(round(time_limit_s / dt))
    for _ in range(steps):
        obs = td["observation"]
        mdist.append(obs[:, 7])
        action = policy(obs)
        td["action"] = action
        td = env.step(td)["next"]
        cmds.append(action.clamp(-1.0, 1.0))
        applied.append(base.last_command)
        poses.append(base.state()["eta"])
        perceived.append(td["goal"])
        pos = torch.stack(poses, 1)[..., :2]
        if len(poses) % 10 == 0 and first_crossing(pos, pos[:, 0], goal_xy)[1].all():
            break
    mdist.append(td["observation"][:, 7])
    pose = torch.stack(poses, 1)
    zeros = torch.zeros(g, 1, 2, device=device)
    # commands aligned with samples: command[t] is what was sent after sample t (last one unused)
    command = torch.cat((torch.stack(cmds, 1), zeros), 1)
    applied_c = torch.cat((torch.stack(applied, 1), zeros), 1)
    traj = {
        "pose": pose,
        "goal": goal_xy,
        "perceived_goal": torch.stack(perceived, 1),
        "command": command,
        "applied_command": applied_c,
        "measured_distance": torch.stack(mdist, 1),
        "dt": dt,
    }
    traj["metrics"] = episode_metrics(traj, success_radius=success_radius)
    return traj
