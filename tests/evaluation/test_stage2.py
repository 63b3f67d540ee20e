"""Both stage runners on a chosen vessel."""



def test_both_stages_take_the_vessel():
    """A boat with half the thrust on each side (an identified, weaker boat) is slower to the same
    goal in both stages than the nominal Kingfisher, under the same controller."""
    from dataclasses import replace as _replace

    import pytest
    import torch

    from asvrl.evaluation import run_stage1, run_stage2
    from asvrl.evaluation.goals import goal_set
    from asvrl.spec.vessel import VesselParams
    from asvrl.testing.controllers import HeadingController

    ctrl = torch.jit.script(HeadingController())
    weak = _replace(VesselParams(), thrust_gain=(0.5, 0.5))
    goals = goal_set((4.0,), (0.0,))
    for run in (run_stage1, run_stage2):
        nominal = run(ctrl, "01-Ideal", goals=goals, time_limit_s=40.0)
        slow = run(ctrl, "01-Ideal", goals=goals, time_limit_s=40.0, vessel=weak)
        assert slow.metrics["NT"][0] > 1.2 * nominal.metrics["NT"][0], run.__name__
    with pytest.raises(TypeError, match="vessel must be a VesselParams"):
        run_stage1(ctrl, "01-Ideal", goals=goals, vessel={"mass": 30.0})


class _Stateful:
    """A NumPy controller with its own state (steps since reset): full ahead for 5 steps, then a
    gentle left turn; logs (trial, step) so a test sees every trial start from step 0."""

    log: list = []

    def __init__(self):
        self.trial, self.k = None, 0

    def reset(self, trial: int) -> None:
        self.trial, self.k = trial, 0

    def __call__(self, obs):
        import numpy as np

        _Stateful.log.append((self.trial, self.k))
        self.k += 1
        return np.array([0.6, 0.6]) if self.k <= 5 else np.array([0.4, 0.6])


def test_a_stateful_controller_is_reset_before_every_trial_in_both_stages():
    from asvrl.evaluation import run_stage1, run_stage2
    from asvrl.evaluation.goals import goal_set

    goals = goal_set((2.0, 3.0), (0.0,))
    for run in (run_stage1, run_stage2):
        _Stateful.log = []
        run(_Stateful(), "01-Ideal", goals=goals, time_limit_s=3.0)
        firsts = {}
        for trial, k in _Stateful.log:
            firsts.setdefault(trial, k)
        assert firsts == {0: 0, 1: 0}, run.__name__  # each trial's first call saw a fresh state
        per = {t: [k for tt, k in _Stateful.log if tt == t] for t in (0, 1)}
        assert all(ks == list(range(len(ks))) for ks in per.values())  # and its own, unmixed
