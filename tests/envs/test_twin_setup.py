"""Stage 2 reads the same condition objects as stage 1; every dynamics override reaches both."""

import math

import numpy as np
import pytest
import torch

from asvrl.envs.twin import KingfisherTwin, TwinConfig, twin_setup
from asvrl.spec.conditions import CONDITIONS, PAPER_CONDITIONS, Condition, LossOfEffectiveness, PerceptionSpec
from asvrl.transforms import make_env


@pytest.mark.parametrize("name", PAPER_CONDITIONS)
def test_every_paper_condition_has_a_twin_setup(name):
    s = twin_setup(name)
    c = CONDITIONS[name]
    assert s.config.mcu.slew_per_s == 1.0 and s.config.sensors.delay_s == c.delay_s
    assert s.config.loss_of_effectiveness == (c.loe.factors if c.loe else (0.0, 0.0))
    assert s.perception.radius_px == (c.perception.radius_px if c.perception else 0.0)


def test_all_dynamics_overrides_reach_both_stages_with_the_same_values():
    cond = Condition("all-dyn", dynamics={
        "mass": 40.0, "izz": 9.5, "cog": [0.02, -0.1], "linear_damping": [1.0, None, 7.0],
        "quadratic_damping": [20.0, 90.0, None], "thrust_gain": [0.9, 1.1], "external_wrench": [0.5, -0.3, 0.2],
    }, loe=LossOfEffectiveness(0.2, "left"), delay_s=0.2, perception=PerceptionSpec(radius_px=10, pitch_bias_deg=1.5))  # fmt: skip
    env = make_env(cond, num_envs=1, seed=0)
    env.reset()
    p1 = env.base_env.params
    s = twin_setup(cond)
    twin = KingfisherTwin(s.config)
    twin.reset()
    twin.set_payload(**s.payload, resettle=True)
    m = twin.model
    assert m.mass == pytest.approx(float(p1["mass"][0])) == 40.0
    assert m.m_rb[5, 5] - m.mass * (0.02**2 + 0.1**2) == pytest.approx(float(p1["izz"][0]))  # I_z about the CG
    np.testing.assert_allclose(m.cog[:2], p1["cog"][0].numpy(), rtol=1e-6)
    np.testing.assert_allclose(m.d_lin[[0, 1, 5]], p1["linear_damping"][0].numpy(), rtol=1e-6)
    np.testing.assert_allclose(m.d_quad[[0, 1, 5]], p1["quadratic_damping"][0].numpy(), rtol=1e-6)
    assert s.config.thrust_gain == pytest.approx(tuple(p1["thrust_gain"][0].tolist()))
    assert s.config.external_wrench == pytest.approx(tuple(p1["external_wrench"][0].tolist()))
    assert s.config.loss_of_effectiveness == (0.2, 0.0) and s.config.sensors.delay_s == 0.2
    assert s.perception.pitch_bias_deg == 1.5


def test_thrust_gain_and_external_wrench_act_in_the_twin():
    cfg = TwinConfig.planar_reference(thrust_gain=(0.5, 0.5))
    twin = KingfisherTwin(cfg)
    twin.reset(command=(1.0, 1.0))
    twin.step((1.0, 1.0))
    assert twin.thrust.tolist() == pytest.approx([9.75, 9.75])  # 0.5 x 19.5 N
    push = KingfisherTwin(TwinConfig.planar_reference(external_wrench=(0.0, 2.0, 0.0)))
    push.reset()
    for _ in range(100):
        push.step((0.0, 0.0))
    assert push.state.nu[1] > 0.01  # pushed to port (body +y)


def test_what_stage_2_cannot_represent_raises():
    with pytest.raises(ValueError, match="no domain randomization"):
        twin_setup("train")
    assert math.isinf(twin_setup(Condition("free", rate_limit=None)).config.mcu.slew_per_s)


def test_non_finite_commands_are_no_commands_and_a_capsize_ends_the_run():
    twin = KingfisherTwin(TwinConfig())
    twin.reset(command=(0.5, 0.5))
    for _ in range(3):
        twin.step((0.5, 0.5))
    twin.step((float("nan"), 0.5))
    assert twin.rejected_commands == 1 and np.all(np.isfinite(twin.state.eta)) and np.all(np.isfinite(twin.mcu_output))
    for _ in range(3):
        twin.step(None)
    assert np.allclose(twin.mcu_target, 0.0)  # the timeout path: no command means zero
    heavy = KingfisherTwin(TwinConfig())
    heavy.reset()
    heavy.set_payload(mass=200.0)  # far past the hull's buoyancy: it goes under
    for _ in range(50):
        heavy.step((0.0, 0.0))
        if heavy.failure:
            break
    assert heavy.failure == "submerged"
    z = heavy.state.eta[2]
    heavy.step((0.0, 0.0))
    assert heavy.state.eta[2] == z  # frozen, not sinking for ever
    from asvrl.envs.twin import Scenario, run_scenario

    out = run_scenario(lambda o: np.zeros(2), Scenario(duration_s=20.0, goals=[(3.0, 0.0)],
                       payload_events=[(1.0, {"mass": 200.0})]))  # fmt: skip
    assert out["failure"] == "submerged" and out["t"][-1] < 20.0
    assert torch.isfinite(torch.as_tensor(out["eta"])).all()


@pytest.mark.parametrize("kwargs, match", [
    (dict(tick_hz=0.0), "tick_hz must be positive"),
    (dict(tick_hz=float("nan")), "tick_hz must be positive"),
    (dict(slew_per_s=-1.0), "slew_per_s must be > 0"),
    (dict(slew_per_s=float("nan")), "slew_per_s must be > 0"),
    (dict(timeout_s=0.0), "timeout_s must be positive"),
])
def test_mcu_config_is_range_checked(kwargs, match):
    from asvrl.envs.twin import MCUConfig

    with pytest.raises(ValueError, match=match):
        MCUConfig(**kwargs)


def test_twin_config_checks_gains_and_wrench():
    with pytest.raises(ValueError, match="thrust_gain"):
        TwinConfig(thrust_gain=(1.0, -0.1))
    with pytest.raises(ValueError, match="external_wrench must be finite"):
        TwinConfig(external_wrench=(0.0, float("nan"), 0.0))
    twin = KingfisherTwin(TwinConfig())
    with pytest.raises(ValueError, match="izz must be positive"):
        twin.set_payload(izz=0.0)
    with pytest.raises(ValueError, match="quadratic_damping needs 6 finite entries"):
        twin.set_payload(quadratic_damping=[1.0, -2.0, None, None, None, None])


def test_flow_conditions_set_the_twins_mean_current_and_wind():
    from dataclasses import replace

    from asvrl.envs.twin import WeatherConfig
    from asvrl.spec.conditions import Condition, FlowSpec

    w = twin_setup("20-CurWind").config.weather
    s = math.sqrt(0.5)
    assert w.current_mean == pytest.approx((-0.3 * s, 0.3 * s)) and w.wind_velocity == pytest.approx((5 * s, 5 * s))
    assert w.current_std == WeatherConfig().current_std  # the twin's own variation stays on top
    with pytest.raises(ValueError, match="fixed current and wind"):
        twin_setup(replace(CONDITIONS["16-Cur30Cross"], flow=FlowSpec(current_speed=(0.0, 0.3))))
    with pytest.raises(ValueError, match="do not drift"):
        twin_setup(Condition("x", flow=replace(FlowSpec.steady(0.2, 0.0), goal_drift=0.5)))
    with pytest.raises(ValueError, match="weather is disabled"):
        twin_setup("16-Cur30Cross", TwinConfig(weather=WeatherConfig(enabled=False)))
