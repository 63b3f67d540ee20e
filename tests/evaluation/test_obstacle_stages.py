"""Obstacles in both stages, on their own code each: the same buoy on the line, the same verdicts."""

import math

import pytest

from asvrl.baselines import LOSAvoidController, LOSCaptureController
from asvrl.evaluation import run_stage1, run_stage2
from asvrl.evaluation.goals import GoalSet
from asvrl.evaluation.result import batched
from asvrl.geometry.rays import beam_angles
from asvrl.spec.conditions import OBSTACLE_TASK
from asvrl.spec.obstacles import Disc, ObstacleLayout
from asvrl.transforms import Condition

LAYOUT = ObstacleLayout((Disc(4.0, 0.0, 0.4), Disc(4.0, 3.0, 0.4)), name="buoy on the line")


@pytest.mark.parametrize("run", [run_stage1, run_stage2])
def test_the_buoy_on_the_line_in_both_stages(run):
    los = LOSCaptureController()
    goals = GoalSet((8.0,), (0.0,))
    plain = run(batched(lambda obs: los(obs[..., :8])), "O1-Beams", goals=goals, layout=LAYOUT).numpy()
    avoid = run(LOSAvoidController(beam_angles(32, 2 * math.pi), 10.0), "O1-Beams", goals=goals, layout=LAYOUT).numpy()
    assert plain["collision"].tolist() == [1.0] and plain["captured"].tolist() == [0.0]
    assert avoid["collision"].tolist() == [0.0] and avoid["captured"].tolist() == [1.0]
    assert avoid["min_clearance"][0] > 0.1


def test_stage2_draws_a_layout_per_trial_from_the_conditions_sampler():
    from asvrl.spec.conditions import OBSTACLE_SENSOR

    cond = Condition("O1 drawn", ranges=OBSTACLE_SENSOR, task=OBSTACLE_TASK)
    r = run_stage2(LOSAvoidController(beam_angles(32, 2 * math.pi), 10.0), cond, goals=GoalSet((4.0, 6.0), (0.0, 20.0)), seed=3)
    assert len(r.trials) == 2 and all("clearance" in t for t in r.trials)
    assert r.trials[0]["clearance"].shape[1] == r.trials[0]["pose"].shape[1]
    assert set(r.summary()) >= {"captured", "collision", "min_clearance"}
