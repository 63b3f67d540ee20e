import pytest
import torch
from torchrl.envs import Compose, TransformedEnv

from asvrl.envs import ASVEnv
from asvrl.transforms import (
    ActuatorRateLimit,
    CaptureObservation,
    DomainRandomization,
    DomainRandomizationConfig,
    DynamicsPerturbation,
)

from .helpers import run_checklist


def test_dr_checklist():
    run_checklist(lambda: DomainRandomization(seed=0))


def test_dynamics_perturbation_checklist():
    run_checklist(lambda: DynamicsPerturbation(mass=41.25, cog_y=-0.1, surge_quad_damping=25.89))


def _env(n, *ts):
    return TransformedEnv(ASVEnv(num_envs=n, seed=0), Compose(*ts, CaptureObservation()))


def test_dr_samples_stay_in_range_and_cog_never_drifts():
    cfg = DomainRandomizationConfig(initial_command_mode="shared_observed")
    env = _env(64, DomainRandomization(cfg, seed=1), ActuatorRateLimit())
    cog_means = []
    for _ in range(1000 // 64 + 1):
        td = env.reset()
        p = env.base_env.params
        assert p["thrust_gain"].min() >= 0.9 and p["thrust_gain"].max() <= 1.1
        assert p["cog"][:, 1].abs().max() <= 0.05 + 1e-7 and (p["cog"][:, 0] == 0).all()
        assert p["external_wrench"].abs().max() <= 0.3 + 1e-7
        assert td["prev_action"].abs().max() <= 0.35 + 1e-7
        torch.testing.assert_close(td["applied_action"], td["prev_action"])  # the limiter starts there
        assert td["velocity"][:, 0].abs().max() <= 0.7 and td["velocity"][:, 2].abs().max() <= 1.0
        cog_means.append(p["cog"][:, 1].mean().item())
    # 1,000+ resets: each draw is around the nominal 0, no random walk
    assert abs(sum(cog_means) / len(cog_means)) < 0.005


def test_dr_partial_reset_redraws_only_reset_rows():
    env = _env(4, DomainRandomization(seed=2))
    td = env.reset()
    before = env.base_env.params
    td["action"] = torch.zeros(4, 2)
    td = env.step(td)["next"]
    td["_reset"] = torch.tensor([[True], [False], [False], [True]])
    env.reset(td)
    after = env.base_env.params
    torch.testing.assert_close(after["thrust_gain"][1:3], before["thrust_gain"][1:3])
    assert not torch.equal(after["thrust_gain"][0], before["thrust_gain"][0])


def test_dr_observation_noise_amplitude():
    env = _env(2000, DomainRandomization(seed=3))
    td = env.reset()
    true = env.base_env.state()["eta"]
    err = td["pose"] - true
    assert err[:, :2].abs().max() <= 0.03 + 1e-6 and err[:, 2].abs().max() <= 0.025 + 1e-6
    assert err[:, 0].abs().max() > 0.025  # uniform over the full range
    assert err[:, 0].std().item() == pytest.approx(0.03 / 3**0.5, rel=0.1)


def test_dr_authors_variant_has_no_noise():
    cfg = DomainRandomizationConfig.authors_code()
    env = _env(50, DomainRandomization(cfg, seed=4))
    td = env.reset()
    torch.testing.assert_close(td["pose"], env.base_env.state()["eta"])
    assert td["velocity"][:, 0].min() >= 0


def test_dr_rejects_bad_ranges():
    with pytest.raises(ValueError, match="thrust_gain"):
        DomainRandomizationConfig(thrust_gain=(1.1, 0.9))


def test_dynamics_perturbation_sets_fixed_values_every_reset():
    env = _env(3, DynamicsPerturbation(mass=41.25, cog_y=-0.2, surge_quad_damping=34.52))
    for _ in range(2):
        env.reset()
        p = env.base_env.params
        assert p["mass"].tolist() == [41.25] * 3
        assert p["cog"][:, 1].tolist() == pytest.approx([-0.2] * 3)
        assert p["quadratic_damping"][:, 0].tolist() == pytest.approx([34.52] * 3)
        assert p["quadratic_damping"][:, 1].tolist() == pytest.approx([99.99] * 3)  # others nominal


def test_heavier_boat_is_slower():
    speeds = []
    for t in (None, DynamicsPerturbation(surge_quad_damping=34.52)):
        env = _env(1, *([t] if t else []))
        td = env.reset()
        for _ in range(200):
            td["action"] = torch.ones(1, 2)
            td = env.step(td)["next"]
        speeds.append(td["velocity"][0, 0].item())
    assert speeds[1] == pytest.approx((39 / 34.52) ** 0.5, rel=0.01) and speeds[1] < speeds[0]


def test_dr_and_dynamics_perturbation_compose_in_either_order():
    cfg = DomainRandomizationConfig()
    pert = dict(mass=41.25, cog_y=-0.2, thrust_gain=[0.8, None], external_wrench=[1.0, 0.0, 0.5])
    params = []
    for order in ("dr_first", "pert_first"):
        dr, dp = DomainRandomization(cfg, seed=5), DynamicsPerturbation(**pert)
        env = _env(64, *((dr, dp) if order == "dr_first" else (dp, dr)))
        env.reset()
        params.append(env.base_env.params)
    a, b = params
    for k in a.keys():
        torch.testing.assert_close(a[k], b[k], rtol=0, atol=0)
    # (absolute or nominal) * factor + offset, hand-checked on the parameters both set
    assert a["mass"].unique().tolist() == [41.25]
    assert ((a["cog"][:, 1] >= -0.25 - 1e-6) & (a["cog"][:, 1] <= -0.15 + 1e-6)).all()  # -0.2 + U[-0.05, 0.05]
    assert ((a["thrust_gain"][:, 0] >= 0.72 - 1e-6) & (a["thrust_gain"][:, 0] <= 0.88 + 1e-6)).all()  # 0.8 x U[0.9, 1.1]
    assert ((a["thrust_gain"][:, 1] >= 0.9) & (a["thrust_gain"][:, 1] <= 1.1)).all()
    assert ((a["external_wrench"][:, 0] >= 0.7 - 1e-6) & (a["external_wrench"][:, 0] <= 1.3 + 1e-6)).all()
    assert a["cog"][:, 1].std() > 0.01  # DR still draws around the perturbed value


def test_the_kept_entries_of_a_perturbed_vector_are_the_nominal_ones_at_every_reset():
    """thrust_gain=[0.8, None] keeps the right gain nominal (1.0): with domain randomization on top
    it stays 1.0 x U[0.9, 1.1] at every reset, never a product of the earlier resets' draws."""
    env = _env(64, DynamicsPerturbation(thrust_gain=[0.8, None]), DomainRandomization(DomainRandomizationConfig(), seed=9))
    for _ in range(12):
        env.reset()
        right = env.base_env.params["thrust_gain"][:, 1]
        assert ((right >= 0.9 - 1e-6) & (right <= 1.1 + 1e-6)).all(), right.min().item()


def test_two_absolute_overrides_of_one_parameter_are_an_error():
    env = _env(2, DynamicsPerturbation(mass=40.0), DynamicsPerturbation(mass=41.0))
    with pytest.raises(ValueError, match="two transforms set the absolute value of 'mass'"):
        env.reset()


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(mass=float("nan")), "finite"),
        (dict(izz=0.0), "must be > 0"),
        (dict(sway_quad_damping=-1.0), ">= 0"),
        (dict(external_wrench=[0.0, float("inf"), 0.0]), "finite"),
        (dict(inertia=2.0), "unknown dynamics override"),
    ],
)
def test_dynamics_perturbation_rejects_bad_values(kwargs, match):
    with pytest.raises((ValueError, KeyError), match=match):
        DynamicsPerturbation(**kwargs)


@pytest.mark.parametrize("field", ["thrust_gain", "force_x", "initial_surge"])
def test_dr_config_rejects_non_finite_ranges(field):
    with pytest.raises(ValueError, match=f"DomainRandomizationConfig.{field} must be finite"):
        DomainRandomizationConfig(**{field: (0.0, float("nan"))})
    with pytest.raises(ValueError, match="obs_position_noise must be finite"):
        DomainRandomizationConfig(obs_position_noise=float("inf"))


def test_initial_command_per_thruster_is_unobserved_as_in_the_authors_env():
    """The default (the authors' env): each thruster starts from its own U[-0.35, 0.35] command in
    the rate limiter, and the reset observation's previous-action slot is zero."""
    from asvrl.transforms import make_env

    env = make_env("train-authors", num_envs=4000, seed=5)
    td = env.reset()
    a = td["applied_action"]
    assert a.abs().max() <= 0.35 + 1e-7 and a.abs().max() > 0.34
    assert (a[:, 0] != a[:, 1]).all()  # independent draws
    assert abs(torch.corrcoef(a.T)[0, 1].item()) < 0.05
    assert a.std(0).tolist() == pytest.approx([0.7 / 12**0.5] * 2, rel=0.05)  # uniform on 0.7 m wide
    assert (td["prev_action"] == 0).all() and (td["observation"][:, :2] == 0).all()
    # the first step starts from that command: a zero action moves it by at most 0.1 toward 0
    td["action"] = torch.zeros(4000, 2)
    nxt = env.step(td)["next"]
    assert torch.allclose(nxt["applied_action"], a - (a.clamp(-0.1, 0.1)), atol=1e-6)


def test_initial_command_mode_is_validated():
    with pytest.raises(ValueError, match="initial_command_mode"):
        DomainRandomizationConfig(initial_command_mode="both")
