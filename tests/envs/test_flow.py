"""Water current and wind in the stage-1 physics (and the twin's wind loads), against closed forms."""

import math

import numpy as np
import pytest
import torch

from asvrl.envs import ASVEnv, VesselParams, WindageParams
from asvrl.envs import dynamics as fd

# the Kingfisher's identified figures (shared/reference/kingfisher.md), written out
MASS, DQ_SURGE, DL_SWAY, DQ_SWAY = 35.0, 17.257603, 99.99, 99.99
# the documented windage of WindageParams: rho_a 1.225, c_x 0.6, A_F 0.245, c_y 0.8, A_L 0.405, x_cp 0.10
KX, KY = 0.5 * 1.225 * 0.6 * 0.245, 0.5 * 1.225 * 0.8 * 0.405


def _drift(env: ASVEnv, steps: int, current=None, wind=None, pose=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0)):
    n = env.num_envs
    env.set_reset_state(pose=torch.tensor([pose] * n), velocity=torch.tensor([velocity] * n),
                        goal=torch.full((n, 2), 50.0))  # fmt: skip
    td = env.reset()
    for _ in range(steps):
        td["action"] = torch.zeros(n, 2)
        if current is not None:
            td["current"] = torch.tensor([current] * n, dtype=torch.float32)
        if wind is not None:
            td["wind"] = torch.tensor([wind] * n, dtype=torch.float32)
        td = env.step(td)["next"]
    return env.state()


def test_windage_defaults_are_the_documented_figures():
    w = WindageParams()
    assert (w.air_density, w.frontal_area, w.lateral_area, w.length, w.cx, w.cy, w.x_cp) == (1.225, 0.245, 0.405, 1.35, 0.6, 0.8, 0.10)
    assert w.surge_coefficient == pytest.approx(KX) and w.sway_coefficient == pytest.approx(KY)
    with pytest.raises(ValueError, match="finite"):
        WindageParams(cx=float("nan"))
    with pytest.raises(ValueError, match=">= 0"):
        WindageParams(lateral_area=-1.0)


def test_thrusters_off_sway_drift_reaches_the_current_exactly():
    """A boat already drifting with a beam current keeps exactly the current's speed over ground."""
    env = ASVEnv(num_envs=2, seed=0)
    s = _drift(env, 100, current=(0.0, 0.2), velocity=(0.0, 0.2, 0.0))  # 10 s
    torch.testing.assert_close(s["nu"], torch.tensor([[0.0, 0.2, 0.0]] * 2), atol=1e-6, rtol=0)
    torch.testing.assert_close(s["eta"][:, :2], torch.tensor([[0.0, 2.0]] * 2), atol=1e-4, rtol=0)
    # from rest the sway (linear + quadratic damping, time constant 0.35 s) catches up in seconds
    s = _drift(env, 100, current=(0.0, 0.2))
    assert abs(float(s["nu"][0, 1]) - 0.2) < 1e-5 and abs(float(s["nu"][0, 2])) < 1e-7


def test_thrusters_off_surge_lag_decays_as_the_quadratic_damping_closed_form():
    """Surge has quadratic damping only: m du_r/dt = -D_q |u_r| u_r, so from rest in a current c along
    the heading the lag is u_r(t) = -c / (1 + (D_q / m) c t); the boat's speed tends to the current."""
    env = ASVEnv(num_envs=1, seed=0)
    c = 0.2
    for t in (10.0, 60.0):
        s = _drift(env, int(round(t / 0.1)), current=(c, 0.0))
        lag = float(s["nu"][0, 0]) - c
        expected = -c / (1 + DQ_SURGE / MASS * c * t)
        assert lag == pytest.approx(expected, rel=0.01)
    assert abs(float(s["nu"][0, 1])) < 1e-6  # no sway, no yaw


def test_zero_current_is_still_water_exactly_and_zero_wind_adds_only_still_air_drag():
    envs = [ASVEnv(num_envs=3, seed=4) for _ in range(3)]
    tds = [e.reset() for e in envs]
    for _ in range(20):
        act = torch.rand(3, 2) * 2 - 1
        for td in tds:
            td["action"] = act.clone()
        tds[1]["current"] = torch.zeros(3, 2)
        tds[2]["wind"] = torch.zeros(3, 2)
        tds = [e.step(td)["next"] for e, td in zip(envs, tds)]
    assert torch.equal(envs[0].state()["eta"], envs[1].state()["eta"])
    diff = (envs[0].state()["eta"] - envs[2].state()["eta"]).abs().max()
    assert 0 < float(diff) < 1e-3  # the still-air drag over 2 s


def test_integrate_matches_the_matrix_reference_step_in_current_and_wind():
    g = torch.Generator().manual_seed(0)
    n = 16
    eta = torch.randn(n, 3, generator=g)
    nu = torch.randn(n, 3, generator=g) * 0.3
    tau = torch.randn(n, 3, generator=g) * 5
    current = torch.randn(n, 2, generator=g) * 0.2
    wind = torch.randn(n, 2, generator=g) * 4
    v = VesselParams()
    mass, izz = torch.full((n,), v.mass), torch.full((n,), v.izz)
    xg, yg = torch.zeros(n), torch.full((n,), 0.03)
    dl, dq = torch.tensor(v.planar_linear_damping).expand(n, 3), torch.tensor(v.planar_quadratic_damping).expand(n, 3)
    k = fd.planar_coefficients(mass, izz, xg, yg, dl, dq)
    wk = fd.windage_coefficients(v.windage)
    m_inv = torch.linalg.inv(fd.mass_matrix_rb(mass, izz, xg, yg))
    e_ref, n_ref = eta, nu
    for _ in range(5):
        e_ref, n_ref = fd.semi_implicit_euler_step(e_ref, n_ref, 0.02, tau, m_inv, mass, xg, yg, dl, dq,
                                                   current=current, wind=wind, windage=wk)  # fmt: skip
    e, nn_ = fd.integrate(eta, nu, tau, k, 0.02, 5, wrap_yaw=False, current=current, wind=wind, windage=wk)
    torch.testing.assert_close(nn_, n_ref, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(e, e_ref, atol=1e-5, rtol=1e-5)
    with pytest.raises(ValueError, match="windage"):
        fd.integrate(eta, nu, tau, k, 0.02, 1, wind=wind)


def test_wind_loads_hand_computed():
    """Boat at rest, heading 0: a 5 m/s wind from astern pushes X = k_x 25 forward; a beam wind
    toward -y pushes Y = -k_y 25 with the moment x_cp Y; a head-on boat speed is pure drag."""
    k = fd.windage_coefficients(WindageParams())
    zero = torch.zeros(3)
    out = fd.wind_loads(zero, torch.tensor(0.0), torch.tensor([5.0, 0.0]), k)
    torch.testing.assert_close(out, torch.tensor([KX * 25, 0.0, 0.0]), atol=1e-6, rtol=1e-6)
    out = fd.wind_loads(zero, torch.tensor(0.0), torch.tensor([0.0, -5.0]), k)
    torch.testing.assert_close(out, torch.tensor([0.0, -KY * 25, -0.10 * KY * 25]), atol=1e-6, rtol=1e-6)
    out = fd.wind_loads(torch.tensor([2.0, 0.0, 0.0]), torch.tensor(1.0), torch.zeros(2), k)
    torch.testing.assert_close(out, torch.tensor([-KX * 4, 0.0, 0.0]), atol=1e-6, rtol=1e-6)


def test_steady_downwind_drift_speed_closed_form():
    """Wind 5 m/s from astern, thrusters off: D_q u^2 = k_x (5 - u)^2, u = 5 sqrt(k_x) / (sqrt(D_q) + sqrt(k_x))."""
    env = ASVEnv(num_envs=1, seed=0)
    s = _drift(env, 3000, wind=(5.0, 0.0))  # 300 s
    expected = 5 * math.sqrt(KX) / (math.sqrt(DQ_SURGE) + math.sqrt(KX))
    assert expected == pytest.approx(0.3368, abs=1e-4)
    assert float(s["nu"][0, 0]) == pytest.approx(expected, rel=0.01)


def test_beam_wind_sway_drift_closed_form():
    """Beam wind 5 m/s toward +y: D_l v + D_q v^2 = k_y (5 - v)^2 (a quadratic in v); with x_cp = 0
    there is no yaw moment, so the heading stays."""
    env = ASVEnv(num_envs=1, seed=0, vessel=VesselParams(windage=WindageParams(x_cp=0.0)))
    s = _drift(env, 200, wind=(0.0, 5.0))
    a, b, c = DQ_SWAY - KY, DL_SWAY + 10 * KY, -25 * KY  # (D_q - k_y) v^2 + (D_l + 10 k_y) v - 25 k_y = 0
    v = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    assert float(s["nu"][0, 1]) == pytest.approx(v, rel=0.01)
    assert abs(float(s["eta"][0, 2])) < 1e-6


def test_drifting_boat_weathervanes_bow_downwind():
    """With the lateral centre of pressure ahead of the origin (x_cp > 0), the one stable heading of
    the unactuated boat is bow downwind; from any start it turns toward it (and first in the right
    sense). Four starts, one boat each, in one batched run."""
    psi0 = torch.tensor([0.6, -1.2, 2.4, -2.9])
    env = ASVEnv(num_envs=4, seed=0)
    env.set_reset_state(pose=torch.stack([torch.zeros(4), torch.zeros(4), psi0], 1), velocity=torch.zeros(4, 3),
                        goal=torch.full((4, 2), 50.0))  # fmt: skip
    td = env.reset()
    wrap = lambda a: torch.remainder(a + math.pi, 2 * math.pi) - math.pi  # noqa: E731
    for step in range(1, 2401):  # 4 min
        td["action"] = torch.zeros(4, 2)
        td["wind"] = torch.tensor([[0.0, 5.0]] * 4)  # blowing toward +y: the stable heading is +pi/2
        td = env.step(td)["next"]
        if step == 20:
            early = env.state()["eta"][:, 2].clone()
            assert torch.all(wrap(early - math.pi / 2).abs() < wrap(psi0 - math.pi / 2).abs()), early
    late = env.state()["eta"][:, 2]
    assert torch.all(wrap(late - math.pi / 2).abs() < 0.05), late


def test_negative_x_cp_turns_the_bow_into_the_wind():
    env = ASVEnv(num_envs=1, seed=0, vessel=VesselParams(windage=WindageParams(x_cp=-0.10)))
    late = _drift(env, 2400, wind=(0.0, 5.0), pose=(0.0, 0.0, 0.5))
    assert abs(math.remainder(float(late["eta"][0, 2]) + math.pi / 2, 2 * math.pi)) < 0.05


def test_goal_velocity_moves_the_goal():
    env = ASVEnv(num_envs=2, seed=0)
    td = env.reset()
    g0 = td["goal"].clone()
    for _ in range(10):
        td["action"] = torch.zeros(2, 2)
        td["goal_velocity"] = torch.tensor([[0.1, -0.2], [0.0, 0.0]])
        td = env.step(td)["next"]
    torch.testing.assert_close(td["goal"] - g0, torch.tensor([[0.1, -0.2], [0.0, 0.0]]), atol=1e-5, rtol=0)


def test_non_finite_flow_raises_naming_it():
    env = ASVEnv(num_envs=3, seed=0)
    td = env.reset()
    td["action"] = torch.zeros(3, 2)
    td["current"] = torch.tensor([[0.0, 0.0], [float("nan"), 0.0], [0.0, 0.0]])
    with pytest.raises(ValueError, match=r"current is not finite for env\(s\) \[1\]"):
        env.step(td)


def test_twin_wind_loads_agree_with_stage_one():
    """Two implementations: the twin's angle-of-attack form (NumPy) and stage 1's (torch)."""
    from asvrl.envs.twin import KingfisherTwin, TwinConfig

    twin = KingfisherTwin(TwinConfig())
    k = fd.windage_coefficients(VesselParams().windage)
    rng = np.random.default_rng(0)
    for _ in range(20):
        u, v, psi = rng.normal(0, 0.5), rng.normal(0, 0.2), rng.uniform(-math.pi, math.pi)
        wx, wy = rng.normal(0, 4, 2)
        a = twin.windage_loads(u, v, psi, wx, wy)
        b = fd.wind_loads(torch.tensor([u, v, 0.0], dtype=torch.float64), torch.tensor(psi, dtype=torch.float64),
                          torch.tensor([wx, wy], dtype=torch.float64), k)  # fmt: skip
        np.testing.assert_allclose(a, b.numpy(), rtol=1e-9, atol=1e-12)


def test_twin_unactuated_drifts_with_its_current():
    from asvrl.envs.twin import KingfisherTwin, TwinConfig
    from asvrl.spec.twin import MCUConfig, SensorConfig, WeatherConfig

    w = WeatherConfig(current_mean=(0.0, 0.2), current_std=0.0, wind_force_std=0.0, wind_moment_std=0.0)
    twin = KingfisherTwin(TwinConfig(weather=w, mcu=MCUConfig(enabled=False), sensors=SensorConfig(enabled=False)))
    twin.reset(pose=(0, 0, 0), velocity=(0.0, 0.2, 0.0))
    for _ in range(100):
        twin.step((0.0, 0.0))
    assert twin.state.nu[1] == pytest.approx(0.2, abs=1e-3) and abs(twin.state.nu[0]) < 1e-3
