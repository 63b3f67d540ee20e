"""Stage-1 runner of the evaluation protocol: every goal of a set in one batched env."""

from __future__ import annotations

from collections.abc import Callable

import torch

from asvrl.envs.dynamics import steady_command
from asvrl.evaluation.goals import GoalSet, paper_goals
from asvrl.evaluation.metrics import episode_metrics, first_crossing
from asvrl.evaluation.result import StageResult, as_batch_controller
from asvrl.spec.conditions import Condition, get_condition
from asvrl.spec.obstacles import ObstacleLayout, get_layout
from asvrl.spec.vessel import VesselParams

__all__ = ["run_stage1"]

_PER_STEP = ("pose", "command", "applied_command", "perceived_goal", "measured_distance", "clearance")


def _split(traj: dict, success_radius: float) -> list[dict]:
    """A batched trajectory -> one dict per trial, each truncated to its own first crossing."""
    g = traj["pose"].shape[0]
    out = []
    for i in range(g):
        one = {k: (v[i : i + 1] if torch.is_tensor(v) and v.dim() >= 1 and v.shape[0] == g else v) for k, v in traj.items()}
        n = int(episode_metrics(one, success_radius=success_radius)["steps"][0])
        for k in _PER_STEP:
            if k in one:
                one[k] = one[k][:, :n]
        one["metrics"] = episode_metrics(one, success_radius=success_radius)
        out.append(one)
    return out


def _layout_entries(cond: Condition, layout, g: int, device) -> tuple[tuple[int, int] | None, dict]:
    """The env's obstacle slots and the reset entries of a fixed layout (none without one)."""
    if layout is None:
        return None, {}
    lay = get_layout(layout)
    sampler = cond.task.obstacles if cond.task is not None else None
    k = max(len(lay.discs), sampler.max_discs if sampler else 0, 1)
    m = max(len(lay.segment_array()), sampler.max_segments if sampler else 0, 1)
    d_np, s_np = lay.padded(k, m)
    return (k, m), {"discs": torch.tensor(d_np, dtype=torch.float32, device=device).expand(g, k, 3),
                    "segments": torch.tensor(s_np, dtype=torch.float32, device=device).expand(g, m, 4)}  # fmt: skip


@torch.no_grad()
def run_stage1(
    controller: Callable,
    condition: str | Condition = "01-Ideal",
    goals: GoalSet | None = None,
    seed: int = 0,
    time_limit_s: float = 60.0,
    start_speed: float = 0.5,
    success_radius: float = 0.15,
    device: str = "cpu",
    vessel: VesselParams | None = None,
    layout: str | ObstacleLayout | None = None,
) -> StageResult:
    """Runs ``controller`` on every goal of ``goals`` under ``condition`` (stage 1, one batched env).

    ``controller``: a torch module (``torch.jit.load("policy.pt")``) on ``[B, 8]`` observations, or a
    callable on one NumPy observation ``[8] -> [2]``; :func:`asvrl.evaluation.run_stage2` takes the
    same arguments and returns the same :class:`StageResult`.

    The authors' harness first brings the boat to 0.5 m/s; here each trial starts in that steady
    state (surge ``start_speed``, both commands at :func:`steady_command`, heading 0 at the origin),
    then the goal is issued. The trial runs (ignoring the env's success termination) until every
    boat has crossed the line through its goal orthogonal to the start-goal segment, or
    ``time_limit_s``.

    Each trial holds ``pose`` true [1, T, 3], ``goal`` true [1, 2], ``perceived_goal`` [1, T, 2],
    ``command`` the policy's saturated commands [1, T, 2], ``applied_command`` what the thrusters
    got, ``measured_distance`` [1, T], ``dt`` and its ``metrics`` (NE on the policy's commands).
    ``vessel``: the boat's parameters (default: the Kingfisher; e.g. identified by
    :mod:`asvrl.sysid`); the condition's dynamics overrides still apply on top. Obstacles:
    ``layout`` (a name of :data:`~asvrl.spec.obstacles.LAYOUTS` or an ``ObstacleLayout``, for every
    goal) or the condition's ``task.obstacles`` (a layout per goal, from ``seed``); each trial then
    holds ``clearance`` [1, T], its ``discs`` / ``segments`` and the metrics ``captured``,
    ``collision`` and ``min_clearance``; a condition with ``ranges`` appends the beams to the input.
    """
    from asvrl.transforms import make_env

    policy = as_batch_controller(controller)
    cond = get_condition(condition)
    goals = goals or paper_goals()
    g = len(goals)
    if vessel is not None and not isinstance(vessel, VesselParams):
        raise TypeError(f"vessel must be a VesselParams, got {type(vessel).__name__}")
    slots, entries = _layout_entries(cond, layout, g, device)
    env = make_env(cond, num_envs=g, device=device, seed=seed, vessel=vessel, obstacle_slots=slots)
    base = env.base_env
    dt = base.task.control_dt
    goal_xy = goals.positions().to(device)
    c0 = steady_command(start_speed, base.vessel)
    base.set_reset_state(
        pose=torch.zeros(g, 3, device=device),
        velocity=torch.tensor([[start_speed, 0.0, 0.0]], device=device).expand(g, 3),
        goal=goal_xy,
        prev_action=torch.full((g, 2), c0, device=device),
        **entries,
    )
    td = env.reset()
    poses, perceived, cmds, applied, mdist = [base.state()["eta"]], [td["goal"]], [], [], []
    clear = [base.clearance()] if base.has_obstacles else None
    layouts = base.obstacles() if base.has_obstacles else None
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
        if clear is not None:
            clear.append(base.clearance())
        pos = torch.stack(poses, 1)[..., :2]
        if len(poses) % 10 == 0 and first_crossing(pos, pos[:, 0], goal_xy)[1].all():
            break
    mdist.append(td["observation"][:, 7])
    traj = _trajectory(poses, goal_xy, perceived, cmds, applied, mdist, clear, dt)
    if layouts is not None:  # each trial's own layout (drawn or given), padded
        traj["discs"], traj["segments"] = layouts
    return StageResult(1, cond.name, goals, _split(traj, success_radius))


def _trajectory(poses, goal_xy, perceived, cmds, applied, mdist, clear, dt) -> dict:
    """The batched trajectory of the per-step lists (commands aligned with the samples: command[t]
    is what was sent after sample t, the last one unused)."""
    pose = torch.stack(poses, 1)
    zeros = torch.zeros(pose.shape[0], 1, 2, device=pose.device)
    traj = {
        "pose": pose,
        "goal": goal_xy,
        "perceived_goal": torch.stack(perceived, 1),
        "command": torch.cat((torch.stack(cmds, 1), zeros), 1),
        "applied_command": torch.cat((torch.stack(applied, 1), zeros), 1),
        "measured_distance": torch.stack(mdist, 1),
        "dt": dt,
    }
    if clear is not None:
        traj["clearance"] = torch.stack(clear, 1)
    return traj
