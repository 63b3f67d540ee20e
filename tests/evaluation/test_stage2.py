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


def test_results_as_plain_python_and_a_batch_function_as_a_controller():
    """A plain function over the batch, marked batched, runs in both stages; the metrics have one
    dtype in both, summary() gives floats and table() a line per goal; an unmarked batch function
    fails with a TypeError that says how to mark it."""
    import numpy as np
    import pytest
    import torch

    from asvrl.evaluation import batched, goal_set, run_stage1, run_stage2

    goals = goal_set((3.0,), (0.0, 30.0))
    steer = batched(lambda obs: torch.stack([0.5 - 0.4 * obs[:, 6], 0.5 + 0.4 * obs[:, 6]], -1))
    results = [run(steer, "01-Ideal", goals, time_limit_s=12.0) for run in (run_stage1, run_stage2)]
    for res in results:
        assert {v.dtype for k, v in res.metrics.items() if k not in ("crossed", "steps")} == {torch.float64}
        s = res.summary()
        assert all(type(v) is float for v in s.values()) and {"NT", "NE_20Hz", "PD_path", "SR"} <= set(s)
        assert s["NE_20Hz"] == pytest.approx(2 * s["NE"]) and s["SR"] == pytest.approx(float(np.mean(res.numpy()["SR"])))
        lines = res.table().splitlines()
        assert len(lines) == 3 and lines[0].split()[:3] == ["range_m", "bearing_deg", "NT"]
    assert results[0].summary()["SR"] == 1.0  # the steering function reaches both goals in stage 1
    with pytest.raises(TypeError, match=r"asvrl.evaluation.batched\(fn\)"):
        run_stage1(lambda obs: torch.stack([obs[:, 6], obs[:, 6]], -1), "01-Ideal", goals, time_limit_s=2.0)
