"""The classical LOS capture controller: its feed-forward, its steering sign, its interface."""

import math

import pytest
import torch

from asvrl.baselines import LOSCaptureController


def obs(beta=0.0, d=5.0, u=0.5, v=0.0, r=0.0):
    return torch.tensor([[0.0, 0.0, u, v, r, math.cos(beta), math.sin(beta), d]])


def test_feed_forward_holds_the_speed_of_the_damping_and_thrust_table():
    # 0.4 m/s needs D_q u^2 / 2 = 17.2576 * 0.16 / 2 = 1.3806 N per thruster (D_l,u = 0); the table
    # gives 0.5 N at command 0.3 and 1.5 N at 0.4: command 0.3 + 0.08806 (shared/reference/kingfisher.md)
    c = LOSCaptureController()
    assert float(c.feed_forward(torch.tensor([0.4]))) == pytest.approx(0.38806, abs=2e-3)
    assert float(c.feed_forward(torch.tensor([0.0]))) == 0.0


def test_steers_toward_the_goal_and_saturates():
    c = LOSCaptureController()
    ahead = c(obs(0.0))
    assert ahead[0, 0] == pytest.approx(float(ahead[0, 1]))  # dead ahead at cruise: equal commands
    left = c(obs(0.5))  # goal to the left (beta > 0, counter-clockwise): right thruster pushes harder
    assert left[0, 1] > left[0, 0]
    right = c(obs(-0.5))
    assert right[0, 0] > right[0, 1]
    behind = c(obs(3.0, u=0.0))  # behind: turn on the spot, no forward speed asked
    assert behind[0, 0] == pytest.approx(-float(behind[0, 1]), abs=1e-6)
    many = c(torch.randn(64, 8) * 5)
    assert many.shape == (64, 2) and many.abs().max() <= 1.0


def test_scripted_equals_eager_and_rejects_bad_gains():
    c = LOSCaptureController()
    s = torch.jit.script(c)
    x = torch.randn(16, 8)
    torch.testing.assert_close(s(x), c(x))
    with pytest.raises(ValueError, match="u_max"):
        LOSCaptureController(u_max=0.0)
    with pytest.raises(ValueError, match="k_chi"):
        LOSCaptureController(k_chi=float("nan"))
    with pytest.raises(ValueError, match="u_min"):
        LOSCaptureController(u_min=0.6, u_max=0.5)


def test_the_gap_filter_goes_around_a_buoy_the_plain_los_hits():
    from asvrl.baselines import LOSAvoidController
    from asvrl.evaluation import run_stage1
    from asvrl.evaluation.goals import GoalSet
    from asvrl.evaluation.result import batched
    from asvrl.geometry.rays import beam_angles
    from asvrl.spec.obstacles import Disc, ObstacleLayout

    # a mooring buoy (0.4 m) on the straight line to a bottle 8 m ahead, another to the side
    lay = ObstacleLayout((Disc(4.0, 0.0, 0.4), Disc(4.0, 3.0, 0.4)), name="buoy on the line")
    goals = GoalSet((8.0,), (0.0,))
    los = LOSCaptureController()
    plain = run_stage1(batched(lambda obs: los(obs[..., :8])), "O1-Beams", goals=goals, layout=lay)
    avoid = run_stage1(LOSAvoidController(beam_angles(32, 2 * math.pi), 10.0), "O1-Beams", goals=goals, layout=lay)
    assert plain.numpy()["collision"].tolist() == [1.0] and plain.numpy()["captured"].tolist() == [0.0]
    m = avoid.numpy()
    assert m["collision"].tolist() == [0.0] and m["captured"].tolist() == [1.0] and m["min_clearance"][0] > 0.05
    # open water: the filter changes nothing (every beam at its maximum)
    free = torch.zeros(1, 40)
    free[0, 8:] = 1.0
    free[0, :8] = torch.tensor([0.3, 0.3, 0.4, 0.0, 0.0, math.cos(0.3), math.sin(0.3), 6.0])
    ctrl = LOSAvoidController(beam_angles(32, 2 * math.pi), 10.0)
    assert torch.allclose(ctrl(free), los(free[:, :8]))
    with pytest.raises(ValueError, match="look must be finite and > 0"):
        LOSAvoidController(beam_angles(32, 2 * math.pi), 10.0, look=0.0)
