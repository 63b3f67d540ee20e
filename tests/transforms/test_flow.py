"""WaterCurrent and Wind: the transform checklist, draws, the OU law, partial resets, drifting goals."""

import math

import pytest
import torch
from torchrl.envs import Compose, TransformedEnv

from asvrl.envs import ASVEnv
from asvrl.transforms import ActuatorRateLimit, CaptureObservation, WaterCurrent, Wind, make_env

from .helpers import run_checklist


def test_current_checklist():
    run_checklist(lambda: WaterCurrent(std=0.05, goal_drift=0.5, seed=0))


def test_wind_checklist():
    run_checklist(lambda: Wind(std=0.5, seed=0))


def _env(*ts, n=256, seed=0):
    return TransformedEnv(ASVEnv(num_envs=n, seed=seed), Compose(*ts, CaptureObservation()))


def test_mean_speed_and_direction_are_drawn_in_their_ranges():
    env = _env(WaterCurrent(speed=(0.1, 0.3), direction=(0.5, 1.0), seed=1), n=2048)
    td = env.reset()
    c = td["current"]
    speed, direction = c.norm(dim=-1), torch.atan2(c[:, 1], c[:, 0])
    assert float(speed.min()) >= 0.1 - 1e-6 and float(speed.max()) <= 0.3 + 1e-6
    assert float(direction.min()) >= 0.5 - 1e-6 and float(direction.max()) <= 1.0 + 1e-6
    assert float(speed.mean()) == pytest.approx(0.2, abs=0.005)  # uniform
    torch.testing.assert_close(td["current_mean"], c)  # std 0: steady


def test_steady_current_reaches_the_base_env():
    """The transform's current is what the physics runs in: thrusters off, the boat drifts with it."""
    env = _env(WaterCurrent(speed=(0.2, 0.2), direction=(math.pi / 2, math.pi / 2)), n=2)
    env.base_env.set_reset_state(velocity=torch.tensor([[0.0, 0.2, 0.0]] * 2), pose=torch.zeros(2, 3),
                                 goal=torch.full((2, 2), 50.0))  # fmt: skip
    td = env.reset()
    for _ in range(50):
        td["action"] = torch.zeros(2, 2)
        td = env.step(td)["next"]
    torch.testing.assert_close(env.base_env.state()["eta"][:, 1], torch.full((2,), 1.0), atol=1e-4, rtol=0)
    torch.testing.assert_close(td["velocity"][:, 1], torch.full((2,), 0.2), atol=1e-5, rtol=0)  # over ground


def test_ou_stationary_std_and_autocorrelation():
    """Exact OU discretisation at dt = 0.1 s: stationary std ``std``, lag-1 correlation exp(-dt / tau)."""
    std, tau = 0.05, 2.0
    env = _env(WaterCurrent(speed=(0.0, 0.0), std=std, tau=tau, seed=3), n=4096)
    td = env.reset()
    xs = [td["current"]]
    for _ in range(10):
        td["action"] = torch.zeros(4096, 2)
        td = env.step(td)["next"]
        xs.append(td["current"])
    x = torch.stack(xs)
    assert float(x.std()) == pytest.approx(std, rel=0.03)
    a = float((x[1:] * x[:-1]).mean() / (x * x).mean())
    assert a == pytest.approx(math.exp(-0.1 / tau), abs=0.01)
    torch.testing.assert_close(td["current_mean"], torch.zeros(4096, 2))


def test_partial_reset_draws_new_flow_only_for_the_reset_rows():
    env = _env(WaterCurrent(seed=0), Wind(seed=1), n=6)
    td = env.reset()
    before = td.select("current", "wind").clone()
    td["_reset"] = torch.tensor([True, False, False, True, False, False]).unsqueeze(-1)
    out = env.reset(td)
    keep = torch.tensor([1, 2, 4, 5])
    for k in ("current", "wind"):
        torch.testing.assert_close(out[k][keep], before[k][keep], rtol=0, atol=0)
        assert not torch.equal(out[k][[0, 3]], before[k][[0, 3]])


def test_goal_drift_moves_the_goals_of_a_fraction_of_episodes():
    env = _env(WaterCurrent(speed=(0.3, 0.3), direction=(0.0, 0.0), goal_drift=0.5, seed=2), n=2000)
    td = env.reset()
    g0, drift = td["goal"].clone(), td["goal_drift"].squeeze(-1).bool()
    assert 0.45 < float(drift.float().mean()) < 0.55
    for _ in range(10):
        td["action"] = torch.zeros(2000, 2)
        td = env.step(td)["next"]
    moved = td["goal"] - g0
    torch.testing.assert_close(moved[drift], torch.tensor([0.3, 0.0]).expand(int(drift.sum()), 2), atol=1e-5, rtol=0)
    assert float(moved[~drift].abs().max()) == 0.0


def test_flow_composes_with_the_other_transforms_in_any_position():
    a = _env(WaterCurrent(seed=0), ActuatorRateLimit(), n=8, seed=5)
    b = _env(ActuatorRateLimit(), WaterCurrent(seed=0), n=8, seed=5)
    ta, tb = a.reset(), b.reset()
    for _ in range(15):
        act = torch.rand(8, 2) * 2 - 1
        ta["action"], tb["action"] = act, act.clone()
        ta, tb = a.step(ta)["next"], b.step(tb)["next"]
    torch.testing.assert_close(ta["pose"], tb["pose"], rtol=0, atol=0)


def test_two_currents_in_one_stack_raise():
    with pytest.raises(ValueError, match="two transforms write 'current'"):
        _env(WaterCurrent(), WaterCurrent(), n=2).reset()


@pytest.mark.parametrize(
    "kwargs, match",
    [({"speed": (-0.1, 0.2)}, "speed"), ({"speed": (0.3, 0.1)}, "speed"), ({"direction": (0.0, float("nan"))}, "direction"),
     ({"std": -1.0}, "std"), ({"tau": 0.0}, "tau"), ({"goal_drift": 1.5}, "goal_drift")],
)  # fmt: skip
def test_bad_arguments_raise_naming_them(kwargs, match):
    with pytest.raises(ValueError, match=match):
        WaterCurrent(**kwargs)


def test_flow_condition_builds_the_transforms():
    env = make_env("20-CurWind", num_envs=4, seed=0)
    names = [type(t).__name__ for t in env.transform]
    assert names[:2] == ["WaterCurrent", "Wind"]
    td = env.reset()
    s = math.sqrt(0.5)
    torch.testing.assert_close(td["current"], torch.tensor([[-0.3 * s, 0.3 * s]] * 4), atol=1e-6, rtol=0)
    torch.testing.assert_close(td["wind"], torch.tensor([[5 * s, 5 * s]] * 4), atol=1e-5, rtol=0)
    assert "current" not in make_env("01-Ideal", num_envs=2, seed=0).reset().keys()
