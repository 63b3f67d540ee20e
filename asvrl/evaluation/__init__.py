"""Evaluation: goal sets, the paper's six metrics, first-approach logic, the sim-to-real gap."""

from asvrl.evaluation.goals import GoalSet, goal_set, paper_goals
from asvrl.evaluation.metrics import METRICS, episode_metrics, first_crossing, sim_to_real_gap
from asvrl.evaluation.result import StageResult, as_batch_controller, as_single_controller
from asvrl.evaluation.stage1 import run_stage1
from asvrl.evaluation.stage2 import run_stage2, run_stage2_trial

__all__ = [
    "GoalSet",
    "goal_set",
    "paper_goals",
    "METRICS",
    "episode_metrics",
    "first_crossing",
    "sim_to_real_gap",
    "run_stage1",
    "StageResult",
    "as_batch_controller",
    "as_single_controller",
    "run_stage2",
    "run_stage2_trial",
]
