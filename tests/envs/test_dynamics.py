"""Planar Fossen model against closed-form results and against its own matrix form."""

import math

import numpy as np
import pytest
import torch

from asvrl.envs import BOLLARD_PULL_TABLE, ASVEnv, VesselParams
from asvrl.envs import dynamics as fd


def test_thrust_table_matches_numpy_interp_and_is_exact_at_points():
    table = torch.tensor(BOLLARD_PULL_TABLE)
    grid = np.linspace(-1, 1, 21)
    exact = fd.thrust_from_command(torch.tensor(grid, dtype=torch.float32), table)
    np.testing.assert_allclose(exact.numpy(), BOLLARD_PULL_TABLE, atol=1e-5)
    assert exact[0].item() == -4.0  # the -1 end is full reverse, not full forward
    cmds = np.random.default_rng(0).uniform(-1, 1, 1000)
    ours = fd.thrust_from_command(torch.tensor(cmds, dtype=torch.float32), table).numpy()
    np.testing.assert_allclose(ours, np.interp(cmds, grid, BOLLARD_PULL_TABLE), atol=1e-4)


@pytest.mark.parametrize("cmd", [-0.39, -0.2, 0.0, 0.1, 0.2])
def test_dead_band_gives_zero_thrust_and_no_motion(cmd):
    table = torch.tensor(BOLLARD_PULL_TABLE)
    assert fd.thrust_from_command(torch.tensor([cmd]), table).abs().max() < 1e-6
    env = ASVEnv(num_envs=1, seed=0)
    td = env.reset()
    td["action"] = torch.full((1, 2), cmd)
    for _ in range(20):
        td = env.step(td)["next"]
        td["action"] = torch.full((1, 2), cmd)
    assert td["velocity"].abs().max() < 1e-6


def test_full_thrust_reaches_closed_form_surge_speed():
    v = VesselParams()
    expected = math.sqrt(2 * 19.5 / v.quadratic_damping[0])
    assert expected == pytest.approx(1.503, abs=1e-3)
    env = ASVEnv(num_envs=2, seed=0)
    td = env.reset()
    for _ in range(300):  # 30 s, the surge time constant is < 1 s
        td["action"] = torch.ones(2, 2)
        td = env.step(td)["next"]
    assert td["velocity"][:, 0].numpy() == pytest.approx([expected] * 2, rel=0.01)
    assert td["velocity"][:, 1:].abs().max() < 1e-4


def test_more_left_thrust_turns_clockwise():
    env = ASVEnv(num_envs=1, seed=0)
    td = env.reset()
    psi0 = td["pose"][0, 2].item()
    for _ in range(10):
        td["action"] = torch.tensor([[1.0, 0.3]])
        td = env.step(td)["next"]
    assert td["velocity"][0, 2] < 0
    dpsi = math.remainder(td["pose"][0, 2].item() - psi0, 2 * math.pi)
    assert dpsi < -0.05


@pytest.mark.parametrize("force", [(0.3, 0.0), (0.0, 0.3), (-0.3, 0.0)])
def test_external_force_alone_drifts_along_it(force):
    env = ASVEnv(num_envs=1, seed=0)
    env.set_reset_state(pose=torch.zeros(1, 3), external_wrench=torch.tensor([[*force, 0.0]]))
    td = env.reset()
    for _ in range(100):
        td["action"] = torch.zeros(1, 2)
        td = env.step(td)["next"]
    disp = td["pose"][0, :2].numpy()
    f = np.array(force)
    cos = disp @ f / (np.linalg.norm(disp) * np.linalg.norm(f))
    assert cos > 0.999
    assert abs(td["pose"][0, 2].item()) < 1e-4  # no moment, no turn


def test_oblique_force_gives_closed_form_drift_velocity():
    """With anisotropic damping the drift is not along an oblique force; each axis balances alone."""
    fx, fy = -0.2, 0.25
    env = ASVEnv(num_envs=1, seed=0)
    env.set_reset_state(pose=torch.zeros(1, 3), external_wrench=torch.tensor([[fx, fy, 0.0]]))
    td = env.reset()
    for _ in range(600):
        td["action"] = torch.zeros(1, 2)
        td = env.step(td)["next"]
    v = VesselParams()
    dl, dq = v.planar_linear_damping, v.planar_quadratic_damping
    u_ss = -math.sqrt(-fx / dq[0]) if dl[0] == 0 else None  # dq u|u| = fx
    v_ss = (-dl[1] + math.sqrt(dl[1] ** 2 + 4 * dq[1] * fy)) / (2 * dq[1])  # dl v + dq v^2 = fy
    assert td["velocity"][0, 0].item() == pytest.approx(u_ss, rel=0.02)
    assert td["velocity"][0, 1].item() == pytest.approx(v_ss, rel=0.02)


def _kinetic_energy(nu, m_rb):
    return 0.5 * torch.einsum("ni,nij,nj->n", nu, m_rb, nu)


@pytest.mark.parametrize("cog", [(0.0, 0.0), (0.05, -0.1)])
def test_coasting_energy_decays_monotonically(cog):
    vessel = VesselParams(cog=(*cog, 0.0))
    env = ASVEnv(num_envs=1, seed=0, vessel=vessel)
    env.set_reset_state(velocity=torch.tensor([[1.2, 0.3, 0.8]]))
    td = env.reset()
    p = env.params
    m_rb = fd.mass_matrix_rb(p["mass"], p["izz"], p["cog"][:, 0], p["cog"][:, 1])
    energies = [_kinetic_energy(td["velocity"], m_rb).item()]
    for _ in range(100):
        td["action"] = torch.zeros(1, 2)
        td = env.step(td)["next"]
        energies.append(_kinetic_energy(td["velocity"], m_rb).item())
    assert all(b < a for a, b in zip(energies, energies[1:]) if a > 1e-9)
    assert energies[-1] < 0.05 * energies[0]  # surge has quadratic damping only: u ~ 1/t


def test_coriolis_is_skew_and_matches_product_form():
    g = torch.Generator().manual_seed(0)
    nu = torch.randn(64, 3, generator=g, dtype=torch.float64)
    m = 30 + 10 * torch.rand(64, generator=g, dtype=torch.float64)
    xg, yg = 0.1 * torch.randn(2, 64, generator=g, dtype=torch.float64)
    c = fd.coriolis_rb(m, xg, yg, nu)
    torch.testing.assert_close(c, -c.transpose(-1, -2))
    torch.testing.assert_close((c @ nu.unsqueeze(-1)).squeeze(-1), fd.coriolis_rb_times_nu(m, xg, yg, nu))
    # Fossen's surge equation written out: m (u_dot - v r - x_g r^2 - y_g r_dot) = X
    u, v, r = nu.unbind(-1)
    torch.testing.assert_close(fd.coriolis_rb_times_nu(m, xg, yg, nu)[:, 0], -m * (v * r + xg * r * r))


def test_hot_path_integrator_equals_matrix_form():
    g = torch.Generator().manual_seed(1)
    n = 32
    eta = torch.randn(n, 3, generator=g, dtype=torch.float64)
    nu = torch.randn(n, 3, generator=g, dtype=torch.float64)
    tau = 10 * torch.randn(n, 3, generator=g, dtype=torch.float64)
    mass = 35 + torch.rand(n, generator=g, dtype=torch.float64)
    izz = 8 + torch.rand(n, generator=g, dtype=torch.float64)
    xg, yg = 0.1 * torch.randn(2, n, generator=g, dtype=torch.float64)
    dl = torch.rand(n, 3, generator=g, dtype=torch.float64) * 50
    dq = torch.rand(n, 3, generator=g, dtype=torch.float64) * 20
    m_inv = torch.linalg.inv(fd.mass_matrix_rb(mass, izz, xg, yg))
    e1, n1 = eta, nu
    for _ in range(5):
        e1, n1 = fd.semi_implicit_euler_step(e1, n1, 0.02, tau, m_inv, mass, xg, yg, dl, dq)
    k = fd.planar_coefficients(mass, izz, xg, yg, dl, dq)
    mi = torch.stack(k.m_inv, -1)
    torch.testing.assert_close(mi, m_inv[:, [0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2]])
    e2, n2 = fd.integrate(eta, nu, tau, k, 0.02, 5, wrap_yaw=False)
    torch.testing.assert_close(n2, n1)
    torch.testing.assert_close(e2, e1)


def test_rotation_matches_kinematics():
    eta = torch.tensor([[1.0, 2.0, 0.7]])
    nu = torch.tensor([[0.5, -0.2, 0.1]])
    expected = (fd.rotation_yaw(eta[:, 2]) @ nu.unsqueeze(-1)).squeeze(-1)
    torch.testing.assert_close(fd.eta_dot(eta, nu), expected)


def test_mass_matrix_parallel_axis():
    m = fd.mass_matrix_rb(torch.tensor([35.0]), torch.tensor([8.0]), torch.tensor([0.1]), torch.tensor([-0.2]))
    assert m[0, 2, 2].item() == pytest.approx(8.0 + 35.0 * (0.01 + 0.04))
    assert m[0, 0, 2].item() == pytest.approx(35.0 * 0.2)
    torch.testing.assert_close(m, m.transpose(-1, -2))
