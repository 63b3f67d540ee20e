"""Evaluation: goal sets, the paper's six metrics, first-approach logic, the sim-to-real gap."""

from asvrl.evaluation.goals import GoalSet, goal_set, paper_goals
from asvrl.evaluation.metrics import METRICS, episode_metrics, first_crossing, sim_to_real_gap
from asvrl.evaluation.stage1 import run_stage1, steady_command
from asvrl.evaluation.stage2 import run_stage2, run_stage2_trial, twin_config_for

__all__ = [
    "GoalSet",
    "goal_set",
    "paper_goals",
    "METRICS",
    "episode_metrics",
    "first_crossing",
    "sim_to_real_gap",
    "run_stage1",
    "steady_command",
    "run_stage2",
    "run_stage2_trial",
    "twin_config_for",
]
