import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from tensordict import TensorDict
from torchrl.envs import Compose, TransformedEnv

from asvrl.envs import ASVEnv
from asvrl.transforms import ActuatorRateLimit, CaptureObservation, ThrusterLoE

from .helpers import run_checklist


def test_rate_limit_checklist():
    run_checklist(ActuatorRateLimit)


def test_loe_checklist():
    run_checklist(lambda: ThrusterLoE(0.3))


def _received(env, actions, init=None):
    """Commands the base env received (its prev_action before CaptureObservation rewrites it)."""
    if init is not None:
        env.base_env.set_reset_state(prev_action=init)
    td = env.reset()
    got = []
    for a in actions:
        td["action"] = a
        td = env.step(td)["next"]
        got.append(env.base_env._prev_action.clone())
    return torch.stack(got)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-1.5, 1.5), min_size=2 * 15, max_size=2 * 15), st.floats(-0.35, 0.35))
def test_rate_limit_never_exceeds_slew(values, start):
    env = TransformedEnv(ASVEnv(num_envs=1, seed=0), Compose(ActuatorRateLimit(), CaptureObservation()))
    acts = torch.tensor(values, dtype=torch.float32).reshape(15, 1, 2)
    got = _received(env, acts, init=torch.full((1, 2), start))
    prev = torch.cat((torch.full((1, 1, 2), start), got[:-1]))
    assert ((got - prev).abs() <= 0.1 + 1e-6).all()
    assert (got.abs() <= 1.0 + 1e-6).all()


def test_rate_limit_reaches_constant_target_in_expected_time():
    env = TransformedEnv(ASVEnv(num_envs=1, seed=0), Compose(ActuatorRateLimit(), CaptureObservation()))
    acts = torch.ones(25, 1, 2)
    got = _received(env, acts, init=-torch.ones(1, 2))  # -1 -> +1 at 1.0/s: 2 s = 20 steps
    torch.testing.assert_close(got[:, 0, 0], torch.clamp(-1 + 0.1 * torch.arange(1, 26), max=1.0))
    assert got[18, 0, 0] < 1.0 and got[19, 0, 0] == pytest.approx(1.0)


def test_rate_limit_partial_reset_only_resets_masked_rows():
    env = TransformedEnv(ASVEnv(num_envs=2, seed=0), Compose(ActuatorRateLimit(), CaptureObservation()))
    td = env.reset()
    for _ in range(3):
        td["action"] = torch.ones(2, 2)
        td = env.step(td)["next"]
    before = td["applied_action"].clone()
    td["_reset"] = torch.tensor([[True], [False]])
    out = env.reset(td)
    assert out["applied_action"][0].abs().max() == 0  # back to the reset command (0)
    torch.testing.assert_close(out["applied_action"][1], before[1])


@pytest.mark.parametrize("side,idx", [("right", 1), ("left", 0)])
def test_loe_scales_exactly_one_side(side, idx):
    env = TransformedEnv(ASVEnv(num_envs=3, seed=0), Compose(ThrusterLoE(0.5, side=side), CaptureObservation()))
    acts = torch.rand(6, 3, 2) * 2 - 1
    got = _received(env, acts)
    expected = acts.clone()
    expected[..., idx] *= 0.5
    torch.testing.assert_close(got, expected)


def test_invalid_arguments():
    with pytest.raises(ValueError, match="alpha"):
        ThrusterLoE(1.5)
    with pytest.raises(ValueError, match="side"):
        ThrusterLoE(0.1, side="middle")
    with pytest.raises(ValueError, match="positive"):
        ActuatorRateLimit(rate=0)


def test_rate_limit_requires_state():
    t = ActuatorRateLimit()
    with pytest.raises(KeyError, match="applied_action"):
        t._inv_call(TensorDict({"action": torch.zeros(1, 2)}, batch_size=[1]))


def test_slew_is_per_second_whatever_the_task_decimation():
    from asvrl.envs import TaskParams

    env = TransformedEnv(ASVEnv(num_envs=1, seed=0, task=TaskParams(decimation=10)),
                         Compose(ActuatorRateLimit(1.0), CaptureObservation()))  # fmt: skip
    got = _received(env, torch.ones(12, 1, 2), init=-torch.ones(1, 2))  # 0.2 s period: 0.2 per step
    torch.testing.assert_close(got[:, 0, 0], torch.clamp(-1 + 0.2 * torch.arange(1, 13), max=1.0))
    assert got[8, 0, 0] < 1.0 and got[9, 0, 0] == pytest.approx(1.0)  # -1 -> +1 still takes 2 s


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_commands_and_rates_raise(bad):
    with pytest.raises(ValueError, match="rate must be positive and finite"):
        ActuatorRateLimit(rate=bad)
    env = TransformedEnv(ASVEnv(num_envs=2, seed=0), Compose(ActuatorRateLimit(), CaptureObservation()))
    td = env.reset()
    td["action"] = torch.tensor([[0.1, 0.2], [bad, 0.0]])
    with pytest.raises(ValueError, match="ActuatorRateLimit: action must be finite"):
        env.step(td)
    plain = ASVEnv(num_envs=2, seed=0)
    td = plain.reset()
    td["action"] = torch.tensor([[0.1, 0.2], [0.0, bad]])
    with pytest.raises(ValueError, match=r"action is not finite for env\(s\) \[1\]"):
        plain.step(td)


def test_energy_reward_is_on_the_policy_action_not_the_rate_limited_command():
    """The authors' env penalises (a_L^2 + a_R^2) dt / E_max of the policy's saturated action,
    dt = 0.1 s, E_max = 2, weight -0.1 (shared/reference/kingfisher.md)."""
    env = TransformedEnv(ASVEnv(num_envs=2, seed=0), Compose(ActuatorRateLimit(), CaptureObservation()))
    env.base_env.set_reset_state(prev_action=torch.zeros(2, 2))
    td = env.reset()
    td["action"] = torch.tensor([[1.0, -1.0], [3.0, 0.5]])  # saturated to (1, -1), (1, 0.5)
    nxt = env.step(td)["next"]
    expected = torch.tensor([[2.0 * 0.1 / 2.0], [1.25 * 0.1 / 2.0]])
    torch.testing.assert_close(nxt["reward_terms", "energy"], expected)
    # the reward is the weighted sum of the terms it reports, energy weight -0.1 included
    w = {"distance_progress": 1.0, "bearing_progress": 5.0, "bearing_bonus": 0.01, "energy": -0.1,
         "speed_window": 1.0, "time": -0.05, "success": 10.0}  # fmt: skip
    total = sum(wt * nxt["reward_terms", k] for k, wt in w.items())
    torch.testing.assert_close(nxt["reward"], total)
    # the base env itself received the slewed command (0.1, -0.1) and (0.1, 0.1)
    torch.testing.assert_close(env.base_env._prev_action, torch.tensor([[0.1, -0.1], [0.1, 0.1]]))


def test_rate_limit_initial_command_draws_validated():
    with pytest.raises(ValueError, match="initial_command"):
        ActuatorRateLimit(initial_command=(-2.0, 0.3))
    with pytest.raises(ValueError, match="initial_command"):
        ActuatorRateLimit(initial_command=(0.3, -0.3))


def test_substep_rate_limit_checklist():
    run_checklist(lambda: ActuatorRateLimit(substeps=True))


def test_command_from_thrust_inverts_the_table():
    from asvrl.envs.dynamics import thrust_from_command
    from asvrl.spec import BOLLARD_PULL_TABLE
    from asvrl.transforms.actuation import command_from_thrust

    table = torch.tensor(BOLLARD_PULL_TABLE)
    thrust = torch.linspace(-4.0, 19.5, 501)
    torch.testing.assert_close(thrust_from_command(command_from_thrust(thrust, table), table), thrust, atol=3e-5, rtol=0)


def test_substep_ramp_hand_computed():
    """prev 0.5, target 1.0, 1/s over five 0.02 s substeps: 0.52 .. 0.60, table thrusts 5.45, 6.15,
    6.85, 7.55, 8.25 N (between 4.75 N at 0.5 and 8.25 N at 0.6), mean 6.85 N, i.e. command 0.56;
    the limiter's state ends at 0.60. The per-step limiter sends 0.60 at once."""
    for substeps, sent in ((True, 0.56), (False, 0.60)):
        env = TransformedEnv(ASVEnv(num_envs=1, seed=0), Compose(ActuatorRateLimit(substeps=substeps), CaptureObservation()))
        got = _received(env, [torch.tensor([[1.0, 0.5]])], init=torch.tensor([[0.5, 0.5]]))
        torch.testing.assert_close(got[0], torch.tensor([[sent, 0.5]]), atol=1e-5, rtol=0)
