"""Evaluation: goal sets, the paper's six metrics, first-approach logic, the sim-to-real gap, the
stage runners. Names load on first use (:mod:`asvrl._lazy`)."""

from asvrl._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    "GoalSet": "goals", "goal_set": "goals", "paper_goals": "goals", "METRICS": "metrics",
    "episode_metrics": "metrics", "first_crossing": "metrics", "sim_to_real_gap": "metrics", "run_stage1": "stage1",
    "StageResult": "result", "as_batch_controller": "result", "as_single_controller": "result", "batched": "result",
    "run_stage2": "stage2", "run_stage2_trial": "stage2",
})  # fmt: skip
