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
