"""Planar 3-DOF rigid-body dynamics of a surface vessel, as pure batched torch functions.

The model is Fossen's horizontal-plane manoeuvring model (Fossen, *Handbook of Marine Craft
Hydrodynamics and Motion Control*, 2nd ed., 2021, Sec. 6.5 and 3.3):

    eta_dot = R(psi) nu
    M_RB nu_dot + C_RB(nu) nu + D(nu) nu = tau_thrusters + tau_external

with eta = (x, y, psi) in the world (north-east style but x/y-up, psi counter-clockwise),
nu = (u, v, r) in the body frame (x forward, y left), r_g = (x_g, y_g) the centre of gravity
relative to the body origin CO, and diagonal linear + quadratic damping
D(nu) nu = (D_l + D_q |nu|) nu. There is no added mass or fluid Coriolis here, as in the
authors' training environment; the stage-2 twin adds them.

Water current and wind (Fossen 2021, Sec. 10.3 and 10.1). A world-frame current v_c enters through
the velocity relative to the water, nu_r = nu - (R(psi)^T v_c, 0), in the damping only:

    M_RB nu_dot + C_RB(nu) nu + D(nu_r) nu_r = tau + tau_wind(nu, psi, v_wind)

(with no added mass the rigid-body terms keep nu, the velocity over ground; eta_dot = R(psi) nu), so
with the thrusters off the boat ends up drifting at exactly the current. The wind loads are those
of :class:`~asvrl.spec.WindageParams` on the relative wind (u, v) - R(psi)^T v_wind.

Every function takes tensors with any leading batch shape ``[...]`` and is free of host syncs.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from asvrl.geometry import body_to_world
from asvrl.geometry.tensor import wrap_angle
from asvrl.spec import VesselParams, WindageParams

__all__ = [
    "thrust_from_command",
    "steady_command",
    "thruster_wrench",
    "mass_matrix_rb",
    "mass_matrix_rb_inverse",
    "coriolis_rb",
    "coriolis_rb_times_nu",
    "damping_times_nu",
    "relative_velocity",
    "WindageCoefficients",
    "windage_coefficients",
    "wind_loads",
    "rotation_yaw",
    "eta_dot",
    "nu_dot",
    "semi_implicit_euler_step",
    "PlanarCoefficients",
    "planar_coefficients",
    "integrate",
]


def thrust_from_command(command: torch.Tensor, table: torch.Tensor) -> torch.Tensor:
    """Bollard-pull thrust [N] of each command by linear interpolation in ``table``.

    Args:
        command: thruster commands in [-1, 1], shape ``[..., k]``; values outside are saturated
            at the table ends (the ESC cannot exceed full scale).
        table: thrust [N] at ``len(table)`` equally spaced commands from -1 to +1, shared by the
            thrusters ``[n]``, or one per thruster ``[k, n]``.

    Returns:
        Thrust of the same shape as ``command``; exact at the table points.
    """
    if table.dim() == 2:  # a table per thruster (the last axis of command)
        return torch.stack([thrust_from_command(command[..., i], table[i]) for i in range(table.shape[0])], -1)
    n = table.shape[-1] - 1
    x = (command.clamp(-1.0, 1.0) + 1.0) * (n / 2.0)
    idx = x.floor().clamp(0, n - 1)
    frac = x - idx
    idx = idx.long()
    lo = table[idx]
    hi = table[idx + 1]
    return lo + frac * (hi - lo)


def steady_command(speed: float, vessel: VesselParams | None = None) -> float:
    """The equal command on both thrusters that holds surge ``speed`` [m/s] in calm water."""
    v = vessel or VesselParams()
    thrust = (v.planar_linear_damping[0] * speed + v.planar_quadratic_damping[0] * speed * speed) / 2.0
    table = np.asarray(v.thrusters.tables).mean(0)  # per-thruster tables: the command of their mean
    cmds = np.linspace(-1.0, 1.0, len(table))
    rising = slice(int(np.argmax(table > 0)) - 1, int(np.argmax(table)) + 1)  # dead band end .. saturation
    if not table[rising][0] <= thrust <= table[rising][-1]:
        raise ValueError(f"speed {speed} m/s needs {thrust:.2f} N per thruster, outside the table")
    return float(np.interp(thrust, table[rising], cmds[rising]))


def thruster_wrench(thrust: torch.Tensor, positions: torch.Tensor) -> torch.Tensor:
    """Body-frame wrench tau = (X, Y, N) of thrusters pushing along body +x.

    Args:
        thrust: thrust of each thruster [N], shape ``[..., k]``.
        positions: (x, y) of each thruster [m], shape ``[k, 2]``.

    Returns:
        ``[..., 3]``: X = sum T_i, Y = 0, N = sum (x_i * 0 - y_i * T_i) = -sum y_i T_i.
    """
    x_force = thrust.sum(-1)
    yaw_moment = -(thrust * positions[:, 1]).sum(-1)
    return torch.stack((x_force, torch.zeros_like(x_force), yaw_moment), dim=-1)


def mass_matrix_rb(
    mass: torch.Tensor, iz_cg: torch.Tensor, x_g: torch.Tensor, y_g: torch.Tensor
) -> torch.Tensor:
    """Rigid-body mass matrix M_RB about CO for a CG at (x_g, y_g) (Fossen eq. 6.93, 3 DOF).

    I_z about CO follows from the parallel-axis theorem: I_z = I_z,cg + m (x_g^2 + y_g^2).
    Returns ``[..., 3, 3]``.
    """
    i_z = iz_cg + mass * (x_g * x_g + y_g * y_g)
    zero = torch.zeros_like(mass)
    rows = (
        torch.stack((mass, zero, -mass * y_g), -1),
        torch.stack((zero, mass, mass * x_g), -1),
        torch.stack((-mass * y_g, mass * x_g, i_z), -1),
    )
    return torch.stack(rows, -2)


def mass_matrix_rb_inverse(
    mass: torch.Tensor, iz_cg: torch.Tensor, x_g: torch.Tensor, y_g: torch.Tensor
) -> tuple[torch.Tensor, ...]:
    """The six distinct entries (00, 01, 02, 11, 12, 22) of M_RB^-1 in closed form.

    From the cofactors of :func:`mass_matrix_rb`: det M_RB = m^2 I_z,cg, and with
    I_z = I_z,cg + m (x_g^2 + y_g^2),

        M^-1 = [[(I_z - m x_g^2) / (m I_z,cg), -x_g y_g / I_z,cg,          y_g / I_z,cg],
                [.,                             (I_z - m y_g^2) / (m I_z,cg), -x_g / I_z,cg],
                [.,                             .,                            1 / I_z,cg ]].

    Cheaper than a batched ``linalg.inv`` by two orders of magnitude at N = 4096.
    """
    i_z = iz_cg + mass * (x_g * x_g + y_g * y_g)
    inv_izg = 1.0 / iz_cg
    return (
        (i_z - mass * x_g * x_g) * inv_izg / mass,
        -x_g * y_g * inv_izg,
        y_g * inv_izg,
        (i_z - mass * y_g * y_g) * inv_izg / mass,
        -x_g * inv_izg,
        inv_izg,
    )


def coriolis_rb(mass: torch.Tensor, x_g: torch.Tensor, y_g: torch.Tensor, nu: torch.Tensor):
    """Rigid-body Coriolis-centripetal matrix C_RB(nu) (Fossen eq. 6.99, 3 DOF), ``[..., 3, 3]``.

    C_RB = [[0, 0, -m (x_g r + v)], [0, 0, m (u - y_g r)], [m (x_g r + v), -m (u - y_g r), 0]]
    is skew-symmetric, so it does no work: nu^T C_RB(nu) nu = 0.
    """
    u, v, r = nu.unbind(-1)
    a = mass * (x_g * r + v)
    b = mass * (u - y_g * r)
    zero = torch.zeros_like(a)
    rows = (
        torch.stack((zero, zero, -a), -1),
        torch.stack((zero, zero, b), -1),
        torch.stack((a, -b, zero), -1),
    )
    return torch.stack(rows, -2)


def coriolis_rb_times_nu(
    mass: torch.Tensor, x_g: torch.Tensor, y_g: torch.Tensor, nu: torch.Tensor
) -> torch.Tensor:
    """C_RB(nu) nu without forming the matrix (the hot-path form of :func:`coriolis_rb`)."""
    u, v, r = nu.unbind(-1)
    a = mass * (x_g * r + v)
    b = mass * (u - y_g * r)
    return torch.stack((-a * r, b * r, a * u - b * v), dim=-1)


def damping_times_nu(d_lin: torch.Tensor, d_quad: torch.Tensor, nu: torch.Tensor) -> torch.Tensor:
    """Diagonal linear + quadratic damping D(nu) nu = (D_l + D_q |nu|) nu, ``[..., 3]``."""
    return (d_lin + d_quad * nu.abs()) * nu


def relative_velocity(nu: torch.Tensor, psi: torch.Tensor, current: torch.Tensor) -> torch.Tensor:
    """nu_r = nu - (R(psi)^T v_c, 0): the body velocity relative to the water, ``[..., 3]``.

    ``current`` is the world-frame water velocity (x, y) [m/s], ``[..., 2]`` (irrotational: r_r = r).
    """
    c, s = torch.cos(psi), torch.sin(psi)
    cx, cy = current.unbind(-1)
    u, v, r = nu.unbind(-1)
    return torch.stack((u - (c * cx + s * cy), v - (c * cy - s * cx), r), dim=-1)


class WindageCoefficients(NamedTuple):
    """k_x, k_y, k_n and x_cp of :class:`~asvrl.spec.WindageParams` (floats)."""

    kx: float
    ky: float
    kn: float
    x_cp: float


def windage_coefficients(w: WindageParams) -> WindageCoefficients:
    return WindageCoefficients(w.surge_coefficient, w.sway_coefficient, w.yaw_coefficient, w.x_cp)


def wind_loads(nu: torch.Tensor, psi: torch.Tensor, wind: torch.Tensor, k: WindageCoefficients) -> torch.Tensor:
    """Body-frame wind wrench (X, Y, N) ``[..., 3]`` of a world-frame wind velocity ``[..., 2]``.

    The relative wind (u_rw, v_rw) = (u, v) - R(psi)^T v_wind, V_rw its speed; then
    X = -k_x V_rw u_rw, Y = -k_y V_rw v_rw, N = x_cp Y - k_n u_rw v_rw (see ``WindageParams``:
    the coefficient form q C(gamma_rw) A with cos / sin / sin 2 gamma_rw written without the angle).
    """
    rel = relative_velocity(nu, psi, wind)
    uw, vw = rel[..., 0], rel[..., 1]
    speed = torch.sqrt(uw * uw + vw * vw)
    y = -k.ky * speed * vw
    return torch.stack((-k.kx * speed * uw, y, k.x_cp * y - k.kn * uw * vw), dim=-1)


def rotation_yaw(psi: torch.Tensor) -> torch.Tensor:
    """R(psi), body to world, ``[..., 3, 3]`` (Fossen eq. 2.60)."""
    c, s = torch.cos(psi), torch.sin(psi)
    zero, one = torch.zeros_like(psi), torch.ones_like(psi)
    rows = (
        torch.stack((c, -s, zero), -1),
        torch.stack((s, c, zero), -1),
        torch.stack((zero, zero, one), -1),
    )
    return torch.stack(rows, -2)


def eta_dot(eta: torch.Tensor, nu: torch.Tensor) -> torch.Tensor:
    """Kinematics eta_dot = R(psi) nu, written out (no matrix), ``[..., 3]``."""
    u, v, r = nu.unbind(-1)
    return torch.stack((*body_to_world(u, v, eta[..., 2]), r), dim=-1)


def nu_dot(
    nu: torch.Tensor,
    tau: torch.Tensor,
    m_inv: torch.Tensor,
    mass: torch.Tensor,
    x_g: torch.Tensor,
    y_g: torch.Tensor,
    d_lin: torch.Tensor,
    d_quad: torch.Tensor,
    nu_r: torch.Tensor | None = None,
) -> torch.Tensor:
    """nu_dot = M_RB^-1 (tau - C_RB(nu) nu - D(nu_r) nu_r), ``[..., 3]``.

    ``m_inv`` is M_RB^-1 ``[..., 3, 3]``, computed once when the parameters change; ``nu_r`` the
    velocity relative to the water (default ``nu``: still water).
    """
    nu_r = nu if nu_r is None else nu_r
    rhs = tau - coriolis_rb_times_nu(mass, x_g, y_g, nu) - damping_times_nu(d_lin, d_quad, nu_r)
    return (m_inv @ rhs.unsqueeze(-1)).squeeze(-1)


def semi_implicit_euler_step(
    eta: torch.Tensor,
    nu: torch.Tensor,
    dt: float,
    tau: torch.Tensor,
    m_inv: torch.Tensor,
    mass: torch.Tensor,
    x_g: torch.Tensor,
    y_g: torch.Tensor,
    d_lin: torch.Tensor,
    d_quad: torch.Tensor,
    current: torch.Tensor | None = None,
    wind: torch.Tensor | None = None,
    windage: WindageCoefficients | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """One semi-implicit (symplectic) Euler step: nu first, then eta with the new nu.

    ``current`` and ``wind`` are world-frame water and air velocities ``[..., 2]`` (``None``: none);
    a wind needs ``windage``.

    This is the integrator of rigid-body engines such as PhysX (which ran the authors' training
    environment). It is first order, stable for this strongly damped vessel at dt = 0.02 s
    (the fastest mode, sway, has a time constant m / D_l,v = 0.35 s), and exact at equilibrium,
    so steady speeds match the closed form.
    """
    psi = eta[..., 2]
    nu_r = None if current is None else relative_velocity(nu, psi, current)
    if wind is not None:
        if windage is None:
            raise ValueError("a wind needs windage coefficients")
        tau = tau + wind_loads(nu, psi, wind, windage)
    nu_next = nu + dt * nu_dot(nu, tau, m_inv, mass, x_g, y_g, d_lin, d_quad, nu_r)
    eta_next = eta + dt * eta_dot(eta, nu_next)
    return eta_next, nu_next


# --------------------------------------------------------------------------- hot path
class PlanarCoefficients(NamedTuple):
    """Per-env constants of the planar model, unpacked into ``[N]`` columns once per reset.

    ``m_inv`` holds the six distinct entries of the symmetric M_RB^-1 (row-major upper triangle:
    00, 01, 02, 11, 12, 22, see :func:`mass_matrix_rb_inverse`); ``mass``, ``x_g``, ``y_g`` enter C_RB; ``dl_*``/``dq_*`` are the
    diagonal damping coefficients of u, v, r.
    """

    m_inv: tuple[torch.Tensor, ...]
    mass: torch.Tensor
    x_g: torch.Tensor
    y_g: torch.Tensor
    dl: tuple[torch.Tensor, torch.Tensor, torch.Tensor]
    dq: tuple[torch.Tensor, torch.Tensor, torch.Tensor]
    #: False when every env has its CG at the CO (x_g = y_g = 0): M_RB^-1 is diagonal and C_RB
    #: reduces to m (-v r, u r, 0), so :func:`integrate` skips the terms that are exactly zero
    coupled: bool = True


def planar_coefficients(
    mass: torch.Tensor,
    iz_cg: torch.Tensor,
    x_g: torch.Tensor,
    y_g: torch.Tensor,
    d_lin: torch.Tensor,
    d_quad: torch.Tensor,
) -> PlanarCoefficients:
    """Builds :class:`PlanarCoefficients` from ``[N]`` rigid-body and ``[N, 3]`` damping values."""
    return PlanarCoefficients(
        tuple(c.contiguous() for c in mass_matrix_rb_inverse(mass, iz_cg, x_g, y_g)),
        mass.contiguous(),
        x_g.contiguous(),
        y_g.contiguous(),
        tuple(c.contiguous() for c in d_lin.unbind(-1)),
        tuple(c.contiguous() for c in d_quad.unbind(-1)),
        bool(((x_g != 0) | (y_g != 0)).any()),  # one host sync per parameter change
    )


def integrate(
    eta: torch.Tensor,
    nu: torch.Tensor,
    tau: torch.Tensor,
    k: PlanarCoefficients,
    dt: float,
    steps: int,
    wrap_yaw: bool = True,
    current: torch.Tensor | None = None,
    wind: torch.Tensor | None = None,
    windage: WindageCoefficients | None = None,
) -> tuple[torch.Tensor, torch.Tensor]:
    """``steps`` semi-implicit Euler steps of the planar model under a constant wrench ``tau``.

    Numerically the same model as :func:`semi_implicit_euler_step` (a test checks it), written
    component-wise on ``[N]`` columns: at N = 4096 a 3x3 batched matmul or a ``stack`` costs
    more than the arithmetic, so the hot path avoids both. Symbols as in Fossen:

        a = m (x_g r + v),  b = m (u - y_g r)           (C_RB(nu) nu = (-a r, b r, a u - b v))
        f = tau - C_RB(nu) nu - (D_l + D_q |nu|) nu
        nu <- nu + dt M_RB^-1 f,   eta <- eta + dt R(psi) nu

    With ``wrap_yaw`` the returned psi is wrapped to (-pi, pi]. ``current`` / ``wind``: world-frame
    water and air velocities ``[N, 2]`` held over the ``steps`` (``None``: still water / no wind);
    the damping then acts on (u_r, v_r) = (u, v) - R^T v_c and the wind loads of
    :func:`wind_loads` join tau at every substep.
    """
    if wind is not None and windage is None:
        raise ValueError("a wind needs windage coefficients")
    x, y, psi = eta.unbind(-1)
    u, v, r = nu.unbind(-1)
    tx, ty, tn = tau.unbind(-1)
    (m00, m01, m02, m11, m12, m22), mass = k.m_inv, k.mass
    (dlu, dlv, dlr), (dqu, dqv, dqr) = k.dl, k.dq
    if current is not None:
        cx, cy = current.unbind(-1)
    if wind is not None:
        wx, wy = wind.unbind(-1)
    for _ in range(steps):
        c, s = torch.cos(psi), torch.sin(psi)
        ur, vr, fx, fy, fn = u, v, tx, ty, tn
        if current is not None:  # velocity relative to the water: nu - R^T v_c
            ur = u - torch.addcmul(c * cx, s, cy)
            vr = v - torch.addcmul(c * cy, s, cx, value=-1.0)
        if wind is not None:  # relative-wind loads at this substep's heading and velocity
            uw = u - torch.addcmul(c * wx, s, wy)
            vw = v - torch.addcmul(c * wy, s, wx, value=-1.0)
            speed = torch.sqrt(torch.addcmul(uw * uw, vw, vw))
            fy_w = -windage.ky * speed * vw
            fx = tx - windage.kx * speed * uw
            fy = ty + fy_w
            fn = tn + windage.x_cp * fy_w - windage.kn * uw * vw
        if k.coupled:
            a = mass * torch.addcmul(v, k.x_g, r)
            b = mass * torch.addcmul(u, k.y_g, r, value=-1.0)
            fu = torch.addcmul(fx, a, r) - torch.addcmul(dlu, dqu, ur.abs()) * ur
            fv = torch.addcmul(fy, b, r, value=-1.0) - torch.addcmul(dlv, dqv, vr.abs()) * vr
            fr = fn - torch.addcmul(a * u, b, v, value=-1.0) - torch.addcmul(dlr, dqr, r.abs()) * r
            u = torch.add(u, torch.addcmul(torch.addcmul(m00 * fu, m01, fv), m02, fr), alpha=dt)
            v = torch.add(v, torch.addcmul(torch.addcmul(m01 * fu, m11, fv), m12, fr), alpha=dt)
            r = torch.add(r, torch.addcmul(torch.addcmul(m02 * fu, m12, fv), m22, fr), alpha=dt)
        else:  # CG at CO: a = m v, b = m u, M^-1 = diag(1/m, 1/m, 1/I_z); bit-identical to the above
            a, b = mass * v, mass * u
            fu = torch.addcmul(fx, a, r) - torch.addcmul(dlu, dqu, ur.abs()) * ur
            fv = torch.addcmul(fy, b, r, value=-1.0) - torch.addcmul(dlv, dqv, vr.abs()) * vr
            fr = fn - torch.addcmul(a * u, b, v, value=-1.0) - torch.addcmul(dlr, dqr, r.abs()) * r
            u = torch.add(u, m00 * fu, alpha=dt)
            v = torch.add(v, m11 * fv, alpha=dt)
            r = torch.add(r, m22 * fr, alpha=dt)
        x = torch.add(x, torch.addcmul(c * u, s, v, value=-1.0), alpha=dt)
        y = torch.add(y, torch.addcmul(s * u, c, v), alpha=dt)
        psi = torch.add(psi, r, alpha=dt)
    if wrap_yaw:
        psi = wrap_angle(psi)
    # [N, 3] views of [3, N] storage: the next call's columns are contiguous (vectorized, ~15 %
    # faster eager, and what lets torch.compile emit SIMD code)
    return torch.stack((x, y, psi), 0).mT, torch.stack((u, v, r), 0).mT
