"""Stage-2 twin: closed forms, stage-1 agreement with the extras off, MCU, drift, interfaces."""

import math
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

from asvrl.envs import ASVEnv, VesselParams
from asvrl.envs.twin import (
    KingfisherTwin,
    KingfisherTwinEnv,
    MCUConfig,
    Scenario,
    SensorConfig,
    TwinConfig,
    WeatherConfig,
    run_scenario,
)
from asvrl.envs.twin.model import ScalarModel, coriolis, rotation

CALM = dict(weather=WeatherConfig(enabled=False), sensors=SensorConfig(enabled=False))


@pytest.mark.parametrize("seed", [0])  # one random command sequence: the stage-gap section runs three
def test_planar_reference_matches_stage1(seed):
    rng = np.random.default_rng(seed)
    cmds = np.clip(np.cumsum(rng.normal(0, 0.15, (300, 2)), 0), -1, 1)  # 30 s
    twin = KingfisherTwin(TwinConfig.planar_reference())
    twin.reset(pose=(0, 0, 0.3), velocity=(0.2, 0, 0))
    env = ASVEnv(num_envs=1, seed=0)
    env.set_reset_state(pose=torch.tensor([[0.0, 0.0, 0.3]]), velocity=torch.tensor([[0.2, 0.0, 0.0]]))
    td = env.reset()
    err = []
    for c in cmds:
        twin.step(c)
        td["action"] = torch.tensor(c, dtype=torch.float32).view(1, 2)
        td = env.step(td)["next"]
        err.append(np.hypot(*(twin.state.eta[:2] - td["pose"][0, :2].numpy())))
    assert max(err) < 0.05


def test_scalar_model_equals_matrix_form():
    twin = KingfisherTwin(TwinConfig(added_mass=True))
    m = twin.model
    fast = ScalarModel(m, True)
    rng = np.random.default_rng(0)
    for _ in range(10):
        eta = np.concatenate((rng.normal(0, 2, 2), rng.normal(0, 0.02, 1), rng.normal(0, 0.1, 2), rng.normal(0, 2, 1)))
        nu, tau, cur = rng.normal(0, 0.5, 6), rng.normal(0, 5, 6), rng.normal(0, 0.1, 2)
        r = rotation(*eta[3:])
        nu_r = nu.copy()
        nu_r[:3] -= r.T @ np.array([*cur, 0.0])
        ref = m.m_inv @ (tau + m.hydrostatics(eta[2], r) - coriolis(m.m_rb, nu) - coriolis(m.m_a, nu_r) - m.damping(nu_r))
        _, nd = fast.derivative(tuple(eta), tuple(nu), tuple(tau), tuple(cur))
        np.testing.assert_allclose(nd, ref, atol=1e-10)


def test_coriolis_does_no_work():
    twin = KingfisherTwin(TwinConfig(added_mass=True))
    nu = np.random.default_rng(1).normal(size=6)
    for m in (twin.model.m_rb, twin.model.m_a):
        assert abs(nu @ coriolis(m, nu)) < 1e-10


def test_full_thrust_steady_surge_speed():
    twin = KingfisherTwin(TwinConfig(**CALM))
    twin.reset()
    for _ in range(300):
        twin.step((1.0, 1.0))
    expected = math.sqrt(39.0 / VesselParams().quadratic_damping[0])
    assert twin.state.nu[0] == pytest.approx(expected, rel=0.01)


def test_static_draught_from_live_buoyancy():
    twin = KingfisherTwin(TwinConfig(**CALM))
    twin.reset(settle=False)
    twin.state.eta[2] = 0.05  # dropped from 5 cm too high
    for _ in range(100):
        twin.step((0.0, 0.0))
    keel_immersion = twin.keel_depth - twin.state.eta[2]
    assert twin.keel_depth == pytest.approx(35.0 / (997.0 * 0.33), rel=1e-6)
    assert keel_immersion == pytest.approx(0.106, abs=0.001)
    twin.set_payload(mass=41.25)  # the net fills: the boat sinks deeper by dm / (rho A)
    for _ in range(100):
        twin.step((0.0, 0.0))
    assert twin.keel_depth - twin.state.eta[2] == pytest.approx(41.25 / (997.0 * 0.33), abs=0.001)


def _period(signal, dt):
    s = np.asarray(signal) - np.mean(signal[-len(signal) // 4 :])
    crossings = [i * dt for i in range(1, len(s)) if s[i - 1] < 0 <= s[i]]
    return np.diff(crossings).mean()


@pytest.mark.parametrize("mode", ["heave", "roll", "pitch"])
def test_small_amplitude_periods_match_linear_hydrostatics(mode):
    cfg = TwinConfig(cog_height=0.0, mcu=MCUConfig(enabled=False), physics_dt=0.002, control_dt=0.002, **CALM)
    twin = KingfisherTwin(cfg)
    twin.reset()
    m, h = twin.model, cfg.hydrostatics
    rho_g, d0 = h.water_density * h.gravity, twin.keel_depth
    xy, a = m.prism_xy, m.prism_area
    idx = {"heave": 2, "roll": 3, "pitch": 4}[mode]
    twin.state.eta[idx] += {"heave": 0.005, "roll": 0.01, "pitch": 0.01}[mode]
    trace = []
    for _ in range(2500):  # 5 s
        twin.step(None if trace else (0.0, 0.0))
        trace.append(twin.state.eta[idx])
    if mode == "heave":
        k, inertia, c = rho_g * a * len(xy), m.mass + m.m_a[2, 2], m.d_lin[2]
    else:
        arm = xy[:, 1] if mode == "roll" else xy[:, 0]
        k = rho_g * a * (arm**2).sum() - m.mass * h.gravity * d0 / 2  # rho g I - m g (z_G - z_B), z_G = 0
        i_g = (cfg.vessel.ixx, cfg.vessel.iyy)[idx - 3]
        inertia, c = i_g + m.m_a[idx, idx], m.d_lin[idx]
    wn = math.sqrt(k / inertia)
    zeta = c / (2 * math.sqrt(k * inertia))
    expected = 2 * math.pi / (wn * math.sqrt(1 - zeta**2))
    assert _period(trace, 0.002) == pytest.approx(expected, rel=0.03)


def test_mcu_slew_and_timeout():
    twin = KingfisherTwin(TwinConfig(**CALM))
    twin.reset()
    outs = []
    for _ in range(3):  # 0.3 s of +1 commands: ticks at 0, 0.05, ... -> +0.05 each
        twin.step((1.0, 1.0))
        outs.append(twin.mcu_output[0])
    assert outs == pytest.approx([0.10, 0.20, 0.30])
    twin.step(None)  # no command: the tick at 0.30 still slews up (0.1 s since the last command),
    assert twin.mcu_output[0] == pytest.approx(0.30)  # the one at 0.35 has timed out: back down
    twin.step(None)
    assert twin.mcu_output[0] == pytest.approx(0.20)
    twin.step((-1.0, -1.0))
    assert twin.mcu_output[0] == pytest.approx(0.10)


def test_loss_of_effectiveness_scales_one_command():
    twin = KingfisherTwin(TwinConfig(loss_of_effectiveness=(0.0, 0.5), mcu=MCUConfig(enabled=False), **CALM))
    twin.reset()
    twin.step((0.8, 0.8))
    assert twin.mcu_output.tolist() == pytest.approx([0.8, 0.4])


@pytest.mark.parametrize("seed", [0])  # one weather seed: 7 minutes of drift (the suite's time budget)
def test_unactuated_drift_stays_within_the_field_ranges(seed):
    twin = KingfisherTwin(TwinConfig(sensors=SensorConfig(enabled=False), seed=seed))
    twin.reset()
    nu = []
    for _ in range(4200):  # 7 minutes
        twin.step(None)
        nu.append(twin.state.nu.copy())
    nu = np.array(nu)[300:]  # after the first 30 s
    u, v, r = nu[:, 0], nu[:, 1], nu[:, 5]
    assert -0.14 <= u.min() and u.max() <= 0.29
    assert -0.15 <= v.min() and v.max() <= 0.06
    assert -0.15 <= r.min() and r.max() <= 0.08
    assert np.ptp(u) > 0.02 and np.ptp(r) > 0.02  # it does drift


def test_camera_attitude_moves_with_the_hull():
    twin = KingfisherTwin(TwinConfig(**CALM))
    twin.reset()
    pitch = []
    for _ in range(40):  # full thrust below the CG pitches the bow up (negative theta here)
        twin.step((1.0, 1.0))
        pitch.append(twin.measured()["attitude"][1])
    assert min(pitch) < -0.002


def test_sensor_noise_and_rates():
    twin = KingfisherTwin(TwinConfig(weather=WeatherConfig(enabled=False)))
    twin.reset()
    errs = []
    for _ in range(3000):
        twin.step((0.5, 0.5))
        errs.append(twin.measured()["pose"][:2] - twin.state.eta[:2])
    e = np.array(errs)
    assert np.std(e) == pytest.approx(0.02, rel=0.2)


def test_localization_delay():
    cfg = TwinConfig(sensors=SensorConfig(enabled=True, position_std=0.0, velocity_std=0.0, attitude_std_deg=0.0,
                                          roll_pitch_std_deg=0.0, delay_s=0.2), weather=WeatherConfig(enabled=False))  # fmt: skip
    twin = KingfisherTwin(cfg)
    twin.reset(velocity=(0.5, 0, 0))
    xs = []
    for _ in range(20):
        twin.step((0.5, 0.5))
        xs.append(twin.state.eta[0])
    assert twin.measured()["pose"][0] == pytest.approx(xs[-3], abs=1e-9)


def test_gymnasium_checker_and_registration():
    check_env(KingfisherTwinEnv(), skip_render_check=True)
    env = gym.make("asvrl/KingfisherTwin-v0").unwrapped
    obs, info = env.reset(seed=0, options={"pose": (0, 0, 0), "goal": (5.0, 0.0)})
    assert obs.shape == (8,) and obs[7] == pytest.approx(5.0, abs=0.1)
    obs, r, term, trunc, info = env.step(np.array([0.5, 0.5], np.float32))
    assert {"eta", "nu", "measured_pose", "thrust"} <= set(info)


def test_run_scenario_with_a_torchscript_policy(tmp_path):
    from asvrl.deploy import export_controller
    from asvrl.envs.twin import torchscript_controller
    from asvrl.training import GaussianActor

    torch.manual_seed(0)
    policy = export_controller(GaussianActor(), tmp_path / "p.pt")
    sc = Scenario(duration_s=5.0, goals=[(5.0, 0.0), (5.0, 5.0)], goal_hold_s=2.5,
                  payload_events=[(2.0, {"mass": 41.25})])  # fmt: skip
    out = run_scenario(torchscript_controller(policy), sc)
    assert out["eta"].shape == (51, 6) and out["command"].shape == (51, 2)
    assert np.allclose(out["goal"][0], [5, 0]) and np.allclose(out["goal"][-1], [5, 5])
    assert np.all(np.abs(out["command"]) <= 1)


def test_added_mass_is_off_by_default():
    """The Kingfisher's damping was identified with zero added mass (the authors' models):
    the default twin adds none; the Otter ratios are an option."""
    assert TwinConfig().added_mass is False
    assert np.all(KingfisherTwin(TwinConfig()).model.m_a == 0)
    m_a = KingfisherTwin(TwinConfig(added_mass=True)).model.m_a
    assert m_a[5, 5] + VesselParams().izz == pytest.approx(21.8, abs=0.1)  # 8.06 * (1 + 1.7)


@pytest.mark.parametrize("lag", [1, 10])
def test_gauss_markov_stationary_stds_and_autocorrelation(lag):
    from asvrl.envs.twin.sim import GaussMarkov2

    dt, sx, sv = 0.1, 0.02, 0.03
    g = GaussMarkov2([sx] * 4, sv, dt, np.random.default_rng(0))
    xs, vs = zip(*(g.step() for _ in range(40000)))
    x, v = np.array(xs), np.array(vs)
    assert x.std() == pytest.approx(sx, rel=0.05) and v.std() == pytest.approx(sv, rel=0.05)
    # closed form of x'' + 2 zeta w x' + w^2 x = noise: R(tau) / R(0) = e^{-zeta w tau}
    # (cos(w_d tau) + zeta w / w_d sin(w_d tau)), w = sv / sx, zeta = 1 / sqrt 2
    w, zeta, tau = sv / sx, 1 / math.sqrt(2), lag * dt
    wd = w * math.sqrt(1 - zeta**2)
    expected = math.exp(-zeta * w * tau) * (math.cos(wd * tau) + zeta * w / wd * math.sin(wd * tau))
    got = np.mean([np.corrcoef(x[:-lag, i], x[lag:, i])[0, 1] for i in range(4)])
    assert got == pytest.approx(expected, abs=0.03)
    # the rate is the derivative of the error: central differences agree with it
    fd = (x[2:] - x[:-2]) / (2 * dt)
    assert np.corrcoef(fd[:, 0], v[1:-1, 0])[0, 1] > 0.95


def test_heading_and_yaw_rate_errors_are_consistent():
    """Heading error std 0.5 deg, yaw-rate error std 0.2 rad/s * 0.5 deg = 0.1 deg/s, the rate
    error the heading error's derivative; position error 0.02 m with velocity error 0.3 * 0.02 m/s;
    the white model keeps a noise-free yaw rate."""
    cfg = TwinConfig(weather=WeatherConfig(enabled=False))
    twin = KingfisherTwin(cfg)
    twin.reset()
    e_psi, e_r, e_v = [], [], []
    for _ in range(6000):
        twin.step((0.5, 0.52))
        m = twin.measured()
        e_psi.append(math.remainder(m["pose"][2] - twin.state.eta[5], 2 * math.pi))
        e_r.append(m["velocity"][2] - twin.state.nu[5])
        e_v.append(np.hypot(*(m["velocity"][:2] - twin.state.nu[:2])))
    assert np.sqrt(np.mean(np.square(e_v)) / 2) == pytest.approx(0.006, rel=0.35)
    e_psi, e_r = np.degrees(e_psi), np.degrees(e_r)
    assert np.std(e_psi) == pytest.approx(0.5, rel=0.35)  # ~5 s correlation: few independent samples
    assert np.std(e_r) == pytest.approx(0.1, rel=0.25)
    fd = (e_psi[2:] - e_psi[:-2]) / 0.2
    assert np.corrcoef(fd, e_r[1:-1])[0, 1] > 0.8
    white = KingfisherTwin(replace(cfg, sensors=SensorConfig(error_model="white")))
    white.reset()
    white.step((0.5, 0.52))
    assert white.measured()["velocity"][2] == white.state.nu[5]


def test_sensor_config_rejects_bad_values():
    with pytest.raises(ValueError, match="error_model"):
        SensorConfig(error_model="pink")
    with pytest.raises(ValueError, match="position_std"):
        SensorConfig(position_std=-0.1)
    with pytest.raises(ValueError, match="position_omega"):
        SensorConfig(position_omega=0.0)


def test_mcu_tick_phase_delays_the_slew_within_the_period():
    """With its ticks 0.03 s after each command, the MCU reaches the same output by the end of
    the period (two ticks of 0.05), but the thrust rises later, so the boat gains less speed."""
    speeds, outs = [], []
    for phase in (0.0, 0.03):
        twin = KingfisherTwin(TwinConfig(mcu=MCUConfig(phase_s=phase), **CALM))
        twin.reset(command=(0.5, 0.5))
        twin.step((1.0, 1.0))
        outs.append(twin.mcu_output[0])
        speeds.append(twin.state.nu[0])
    assert outs == pytest.approx([0.6, 0.6])
    assert speeds[1] < speeds[0]
    with pytest.raises(ValueError, match="phase_s"):
        MCUConfig(phase_s=0.05)


def test_mcu_faster_than_the_physics_is_refused():
    with pytest.raises(ValueError, match="faster than the physics"):
        TwinConfig(mcu=MCUConfig(tick_hz=200.0))
