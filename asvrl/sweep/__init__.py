"""Grids of train -> export -> evaluate trials (seeds x training variants x conditions x stages) on
Ray, or sequentially without it, aggregated into mean, std and 95 % intervals over seeds.

    from asvrl.sweep import SweepConfig, run_sweep
    run_sweep(SweepConfig(seeds=[0, 1, 2, 3, 4]), "runs/sweep")      # ray.init() starts a local cluster
"""

from asvrl.sweep.aggregate import (
    SUMMARY_METRICS,
    aggregate,
    load_trial_rows,
    read_trial_rows,
    write_summary,
    write_sweep_report,
    write_trial_rows,
)
from asvrl.sweep.grid import SweepConfig, TrainVariant, Trial
from asvrl.sweep.runner import ray_available, run_sweep
from asvrl.sweep.trial import run_trial, trial_done

__all__ = ["SweepConfig", "TrainVariant", "Trial", "run_sweep", "run_trial", "trial_done", "ray_available", "aggregate",
           "load_trial_rows", "write_trial_rows", "read_trial_rows", "write_summary", "write_sweep_report", "SUMMARY_METRICS"]
