"""Reward terms and observation on hand-computed cases."""

import math

import pytest
import torch

from asvrl.envs import capture as cap


def t(*x):
    return torch.tensor(x, dtype=torch.float32)


def test_goal_in_body_hand_computed():
    pose = t(1.0, 1.0, math.pi / 2)  # at (1, 1) facing +y
    d, beta = cap.goal_in_body(pose, t(1.0, 3.0))
    assert d.item() == pytest.approx(2.0)
    assert beta.item() == pytest.approx(0.0, abs=1e-6)
    d, beta = cap.goal_in_body(pose, t(0.0, 1.0))  # to the boat's left
    assert beta.item() == pytest.approx(math.pi / 2)
    d, beta = cap.goal_in_body(pose, t(2.0, 1.0))  # to the right
    assert beta.item() == pytest.approx(-math.pi / 2)


def test_observation_layout():
    obs = cap.capture_observation(t(0.0, 0.0, 0.0), t(0.5, 0.1, -0.2), t(3.0, 4.0), t(0.3, -0.4))
    expected = [0.3, -0.4, 0.5, 0.1, -0.2, 0.6, 0.8, 5.0]
    assert obs.tolist() == pytest.approx(expected, abs=1e-6)


def test_reward_terms_hand_computed():
    assert cap.distance_progress(t(5.0), t(4.8)).item() == pytest.approx(0.2)
    assert cap.bearing_progress(t(0.5), t(0.8)).item() == pytest.approx(0.3)
    assert cap.bearing_bonus(t(0.05), 0.1).item() == pytest.approx(0.75)
    assert cap.bearing_bonus(t(-0.2), 0.1).item() == 0.0
    assert cap.energy(t(1.0, -0.5), 0.1, 2.0).item() == pytest.approx(1.25 * 0.1 / 2.0)
    assert cap.speed_window(t(0.3), 0.0, 0.6, -10.0).item() == 0.0
    assert cap.speed_window(t(0.7), 0.0, 0.6, -10.0).item() == pytest.approx(math.exp(-1.0) - 1)
    assert cap.speed_window(t(-0.05), 0.0, 0.6, -10.0).item() == pytest.approx(math.exp(-0.5) - 1)
    assert cap.speed_window(t(-0.05), -0.05, 0.6, -10.0).item() == 0.0
    assert cap.time_penalty(t(3.0, 1.0)).tolist() == [1.0, 1.0]
    assert cap.success_bonus(t(0.09, 0.1, 0.2), 0.1).tolist() == [1.0, 0.0, 0.0]


def test_reward_bearing_heading_is_the_papers_and_course_is_from_the_velocity_over_ground():
    import math

    from asvrl.envs.capture import reward_bearing

    beta = torch.tensor([0.5, 0.5, 0.5, 3.0])
    nu = torch.tensor([[0.4, 0.4 * math.tan(0.3), 0.0],   # at speed: beta - atan2(v, u) = 0.5 - 0.3
                       [0.1, 0.1 * math.tan(0.3), 0.0],   # half the blend speed: 0.5 - 0.5 * 0.3
                       [-0.3, 0.2, 0.0],                  # backing: the paper's beta
                       [0.5, -0.5, 0.0]])  # 3.0 + pi/4 wraps to 3.785 - 2 pi  # fmt: skip
    assert torch.equal(reward_bearing(beta, nu, "heading"), beta)
    out = reward_bearing(beta, nu, "course")
    expected = torch.tensor([0.2, 0.35, 0.5, 3.0 + math.pi / 4 - 2 * math.pi])
    torch.testing.assert_close(out, expected, atol=1e-6, rtol=0)
    with pytest.raises(ValueError, match="bearing reference"):
        reward_bearing(beta, nu, "bow")


def test_course_bearing_does_not_depend_on_the_memory_layout_of_nu():
    # the integrator hands out column-major [N, 3] views; the stored results were made row-major
    import torch

    from asvrl.envs.capture import reward_bearing

    g = torch.Generator().manual_seed(0)
    nu = torch.randn(4096, 3, generator=g) * 0.4
    beta = (torch.rand(4096, generator=g) * 2 - 1) * 3.1
    col_major = nu.mT.contiguous().mT
    assert col_major.stride() != nu.stride()
    assert torch.equal(reward_bearing(beta, col_major, "course"), reward_bearing(beta, nu, "course"))
