import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from torchrl.envs import Compose, TransformedEnv

from asvrl.envs import ASVEnv
from asvrl.perception.projection import pixel_noise
from asvrl.transforms import CaptureObservation, PerceptionNoise

from .helpers import run_checklist


def test_perception_noise_checklist():
    run_checklist(lambda: PerceptionNoise(radius_px=25, seed=0))


def _env(n, **kw):
    return TransformedEnv(ASVEnv(num_envs=n, seed=0), Compose(PerceptionNoise(seed=0, **kw), CaptureObservation()))


def _straight_ahead(env, n, dist=6.0):
    env.base_env.set_reset_state(pose=torch.zeros(n, 3), goal=torch.tensor([[dist, 0.0]]).expand(n, 2),
                                 velocity=torch.zeros(n, 3))  # fmt: skip


def test_zero_noise_recovers_the_true_goal():
    env = _env(4, radius_px=0.0)
    td = env.reset()
    torch.testing.assert_close(td["goal"], env.base_env.state()["goal"], atol=1e-4, rtol=0)


def test_goal_held_between_frames_and_resampled_at_2hz():
    env = _env(1, radius_px=50.0)
    _straight_ahead(env, 1)
    td = env.reset()
    goals = [td["goal"].clone()]
    for _ in range(15):
        td["action"] = torch.zeros(1, 2)
        td = env.step(td)["next"]
        goals.append(td["goal"].clone())
    g = torch.cat(goals)
    changes = [i for i in range(1, len(g)) if not torch.equal(g[i], g[i - 1])]
    assert set(changes) <= {5, 10, 15} and len(changes) >= 2


def test_ground_error_grows_with_range_and_radius():
    errs = {}
    for px in (5.0, 50.0):
        env = _env(500, radius_px=px)
        _straight_ahead(env, 500, 6.0)
        td = env.reset()
        errs[px] = (td["goal"] - torch.tensor([6.0, 0.0])).norm(dim=-1).mean().item()
    assert errs[50.0] > 5 * errs[5.0] > 0


def test_invisible_goal_keeps_last_estimate():
    env = _env(1, radius_px=10.0)
    env.base_env.set_reset_state(pose=torch.zeros(1, 3), goal=torch.tensor([[-5.0, 0.0]]))  # behind
    td = env.reset()
    torch.testing.assert_close(td["goal"], torch.tensor([[-5.0, 0.0]]))  # handed over at reset
    for _ in range(6):
        td["action"] = torch.zeros(1, 2)
        td = env.step(td)["next"]
    torch.testing.assert_close(td["goal"], torch.tensor([[-5.0, 0.0]]))


def test_pitch_bias_shifts_the_estimate():
    for mode in ("pure", "authors"):
        env = _env(1, radius_px=0.0, pitch_bias_deg=2.0, pitch_mode=mode)
        _straight_ahead(env, 1)
        td = env.reset()
        assert (td["goal"] - torch.tensor([6.0, 0.0])).norm().item() > 0.5


@settings(max_examples=5, deadline=None)
@given(st.sampled_from([5.0, 25.0, 50.0]))
def test_noise_mode_radius_distributions(radius):
    g = torch.Generator().manual_seed(0)
    a = pixel_noise((20000,), radius, "authors", g, "cpu")
    u = pixel_noise((20000,), radius, "uniform", g, "cpu")
    ra, ru = a.norm(dim=-1), u.norm(dim=-1)
    assert ra.max() <= radius and ru.max() <= radius
    assert torch.equal(a, a.round())  # whole pixels
    # uniform-over-disc: P(r < R/2) = 1/4; the authors' radius U(0, R): about 1/2
    assert (ru < radius / 2).float().mean().item() == pytest.approx(0.25, abs=0.02)
    assert (ra < radius / 2).float().mean().item() > 0.45
    # mean radius: 2R/3 for the disc
    assert ru.mean().item() == pytest.approx(2 * radius / 3, rel=0.03)


def test_miss_model_drops_far_goals_more():
    from asvrl.perception.projection import miss_probability

    p = miss_probability(torch.tensor([2.0, 6.0, 9.0]))
    assert p[0] < p[1] < p[2]
    assert p[2].item() == pytest.approx((1 / (1 + math.exp(-(0.4 * 9 - 3)))) ** 0.99)


def test_invalid_frame_rate():
    with pytest.raises(ValueError, match="frame_rate"):
        PerceptionNoise(frame_rate=3.0, control_dt=0.1)
    from asvrl.spec.conditions import Condition, PerceptionSpec
    from asvrl.transforms import make_env

    with pytest.raises(ValueError, match="frame_rate 3.0 Hz must divide the policy rate 10 Hz"):
        make_env(Condition("x", perception=PerceptionSpec(frame_rate=3.0)), num_envs=2, seed=0)
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="radius_px must be finite"):
            PerceptionNoise(radius_px=bad)
    with pytest.raises(ValueError, match="noise"):
        PerceptionNoise(noise="gaussian")
