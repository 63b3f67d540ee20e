"""6-DOF Kingfisher model of the stage-2 twin, in Fossen's matrix-vector form (NumPy).

    eta_dot = J(eta) nu
    (M_RB + M_A) nu_dot + C_RB(nu) nu + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau

Frames: world x/y on the water, z up; body x forward, y left, z up, origin on the design
waterline above the centre of the hull footprint (so at rest eta_z = 0 and the camera extrinsics,
which put the water at z = 0, apply directly). Euler angles (phi, theta, psi) in the ZYX
convention, R = Rz(psi) Ry(theta) Rx(phi); with z up a positive theta tips the bow down.
nu_r = nu - (R^T v_current, 0) is the velocity relative to the water.

Nothing here is shared with the stage-1 code (:mod:`asvrl.envs.dynamics`): the two models are
written independently so that a mistake in one shows up as a gap, not as agreement.

References: Fossen (2021), Handbook of Marine Craft Hydrodynamics and Motion Control, 2nd ed.:
eq. 2.18 (J), 3.44 (M_RB with CG offset), Thm 3.2 / eq. 3.46 (C from a symmetric M), 6.1 (model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from asvrl.geometry import rotation_zyx

__all__ = ["skew", "rotation", "euler_rate", "coriolis", "RigidBodyModel", "HullGeometry"]


def skew(a: np.ndarray) -> np.ndarray:
    """S(a) with S(a) b = a x b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


#: R_b^n (body -> world), the shared definition of :mod:`asvrl.geometry`
rotation = rotation_zyx


def euler_rate(phi: float, theta: float) -> np.ndarray:
    """T(Theta) mapping body rates (p, q, r) to (phi_dot, theta_dot, psi_dot) (Fossen eq. 2.41)."""
    cf, sf, ct, tt = math.cos(phi), math.sin(phi), math.cos(theta), math.tan(theta)
    if abs(ct) < 1e-6:
        raise FloatingPointError("Euler-angle singularity: pitch reached +-90 deg")
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def coriolis(m: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C(nu) nu for a symmetric positive 6x6 inertia ``m`` (Fossen Thm 3.2):

    C(nu) = [[0, -S(M11 nu1 + M12 nu2)], [-S(M11 nu1 + M12 nu2), -S(M21 nu1 + M22 nu2)]], so
    C(nu) nu = (-a1 x nu2, -a1 x nu1 - a2 x nu2) with (a1, a2) = M nu. It does no work.
    """
    a = m @ nu
    a1, a2, v1, v2 = a[:3], a[3:], nu[:3], nu[3:]
    return np.concatenate((-np.cross(a1, v2), -np.cross(a1, v1) - np.cross(a2, v2)))


@dataclass
class HullGeometry:
    """Two pontoons discretised into vertical prisms for the live buoyancy.

    Attributes:
        length: pontoon length [m]. beam: hull width between pontoon outer edges [m].
        waterplane_area: total A_wp of both pontoons [m^2] (sets each pontoon's width).
        height: pontoon height above the keel [m] (buoyancy saturates when submerged).
        segments: prisms per pontoon along x.
    """

    length: float = 1.3
    beam: float = 1.0
    waterplane_area: float = 0.33
    height: float = 0.30
    segments: int = 4

    def prisms(self) -> tuple[np.ndarray, float]:
        """(x, y) of each prism centre ``[2 * segments, 2]`` and the area of one prism."""
        width = self.waterplane_area / (2 * self.length)
        y = self.beam / 2 - width / 2
        xs = (np.arange(self.segments) + 0.5) / self.segments * self.length - self.length / 2
        pts = np.array([(x, s * y) for s in (1.0, -1.0) for x in xs])
        return pts, self.waterplane_area / (2 * self.segments)


class RigidBodyModel:
    """Inertia, damping and hydrostatics of the hull; ``nu_dot(...)`` evaluates the 6-DOF model.

    Args:
        mass: m [kg]; inertia: (I_xx, I_yy, I_zz) about the CG [kg m^2];
        cog: CG in the body frame [m] (z measured from the design waterline);
        added_mass: diagonal of M_A (positive) [kg, kg m^2]; d_lin, d_quad: diagonal damping;
        hull: the buoyancy prisms; rho, g: water density and gravity; keel_depth: design draught [m].
    """

    def __init__(self, mass, inertia, cog, added_mass, d_lin, d_quad, hull: HullGeometry, rho, g, keel_depth):
        self.hull, self.rho, self.g, self.keel_depth = hull, float(rho), float(g), float(keel_depth)
        self.prism_xy, self.prism_area = hull.prisms()
        self.d_lin = np.asarray(d_lin, dtype=float)
        self.d_quad = np.asarray(d_quad, dtype=float)
        self.m_a = np.diag(np.asarray(added_mass, dtype=float))
        self.set_mass(mass, inertia, cog)

    def set_mass(self, mass: float, inertia, cog) -> None:
        """Rigid-body inertia about the body origin, M_RB = [[m I, -m S(r_g)], [m S(r_g), I_o]]."""
        self.mass = float(mass)
        self.cog = np.asarray(cog, dtype=float)
        s = skew(self.cog)
        i_g = np.diag(np.asarray(inertia, dtype=float))
        i_o = i_g - self.mass * s @ s  # parallel axes (Fossen eq. 3.37)
        m_rb = np.block([[self.mass * np.eye(3), -self.mass * s], [self.mass * s, i_o]])
        self.m_rb = m_rb
        self.m_inv = np.linalg.inv(m_rb + self.m_a)

    def hydrostatics(self, z: float, r_nb: np.ndarray) -> np.ndarray:
        """Buoyancy of the immersed prisms plus gravity, as a body-frame wrench (-g(eta)).

        Each prism of area a at body (x_i, y_i) on the keel plane has immersion
        h_i = clamp(-(z + (R p_i)_z), 0, height); its buoyancy rho g a h_i acts up (world) at the
        centre of its immersed part. Gravity m g acts down at the CG.
        """
        keel = np.column_stack((self.prism_xy, np.full(len(self.prism_xy), -self.keel_depth)))
        zw = z + keel @ r_nb[2]  # world height of each prism's keel point
        h = np.clip(-zw, 0.0, self.hull.height)
        up_body = r_nb[2]  # world z axis in body coordinates (row 3 of R = R^T e_z)
        f = self.rho * self.g * self.prism_area * h  # [P]
        centres = keel.copy()
        centres[:, 2] += h / 2
        force = f.sum() * up_body - self.mass * self.g * up_body
        moment = np.cross(centres, np.outer(f, up_body)).sum(0) - np.cross(self.cog, self.mass * self.g * up_body)
        return np.concatenate((force, moment))

    def damping(self, nu_r: np.ndarray) -> np.ndarray:
        """D(nu_r) nu_r = (D_l + D_q |nu_r|) nu_r."""
        return (self.d_lin + self.d_quad * np.abs(nu_r)) * nu_r

    def nu_dot(self, nu: np.ndarray, nu_r: np.ndarray, z: float, r_nb: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """M^-1 (tau + g-wrench - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r)."""
        rhs = (
            tau
            + self.hydrostatics(z, r_nb)
            - coriolis(self.m_rb, nu)
            - coriolis(self.m_a, nu_r)
            - self.damping(nu_r)
        )
        return self.m_inv @ rhs


def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


class ScalarModel:
    """The same model as :meth:`RigidBodyModel.nu_dot` (plus kinematics), in plain Python floats.

    For one boat, NumPy's per-call overhead on 6-vectors costs more than the arithmetic; this
    straight-line form is ~10x faster and lets the twin run far faster than real time. A test
    checks it against the matrix form term by term.
    """

    def __init__(self, m: RigidBodyModel, added_coriolis: bool):
        self.m = m.mass
        self.rg = tuple(float(x) for x in m.cog)
        self.i_o = tuple(tuple(float(x) for x in row) for row in m.m_rb[3:, 3:])
        self.m_inv = tuple(tuple(float(x) for x in row) for row in m.m_inv)
        self.a = tuple(float(x) for x in np.diag(m.m_a))
        self.added_coriolis = added_coriolis and any(self.a)
        self.dl = tuple(float(x) for x in m.d_lin)
        self.dq = tuple(float(x) for x in m.d_quad)
        self.prisms = tuple((float(x), float(y)) for x, y in m.prism_xy)
        self.k_b = m.rho * m.g * m.prism_area
        self.height = m.hull.height
        self.keel = m.keel_depth
        self.mg = m.mass * m.g

    def derivative(self, eta, nu, tau, current_xy):
        """(eta_dot, nu_dot) as tuples; ``tau`` body wrench, ``current_xy`` world water velocity."""
        x, y, z, phi, theta, psi = eta
        u, v, w, p, q, r = nu
        cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
        cp, sp = math.cos(psi), math.sin(psi)
        r00, r01, r02 = cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st
        r10, r11, r12 = sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf
        r20, r21, r22 = -st, ct * sf, ct * cf
        # velocity relative to the water (current in body axes)
        cx, cy = current_xy
        ur, vr, wr = u - (r00 * cx + r10 * cy), v - (r01 * cx + r11 * cy), w - (r02 * cx + r12 * cy)
        # hydrostatics: prisms on the keel plane, buoyancy up (world) = (r20, r21, r22) in body
        fz = mx = my = mz = 0.0
        for px, py in self.prisms:
            h = -(z + r20 * px + r21 * py - r22 * self.keel)
            if h <= 0.0:
                continue
            if h > self.height:
                h = self.height
            f = self.k_b * h
            cz = -self.keel + 0.5 * h
            # (px, py, cz) x f (r20, r21, r22)
            fz += f
            mx += f * (py * r22 - cz * r21)
            my += f * (cz * r20 - px * r22)
            mz += f * (px * r21 - py * r20)
        net = fz - self.mg
        gx, gy, gz = _cross(*self.rg, self.mg * r20, self.mg * r21, self.mg * r22)
        hs = (net * r20, net * r21, net * r22, mx - gx, my - gy, mz - gz)
        # C_RB(nu) nu, general form: a1 = m nu1 - m r_g x nu2, a2 = m r_g x nu1 + I_o nu2
        m, (gx_, gy_, gz_) = self.m, self.rg
        c0, c1, c2 = _cross(gx_, gy_, gz_, p, q, r)
        a10, a11, a12 = m * (u - c0), m * (v - c1), m * (w - c2)
        d0, d1, d2 = _cross(gx_, gy_, gz_, u, v, w)
        io = self.i_o
        a20 = m * d0 + io[0][0] * p + io[0][1] * q + io[0][2] * r
        a21 = m * d1 + io[1][0] * p + io[1][1] * q + io[1][2] * r
        a22 = m * d2 + io[2][0] * p + io[2][1] * q + io[2][2] * r
        e0, e1, e2 = _cross(a10, a11, a12, p, q, r)
        k0, k1, k2 = _cross(a10, a11, a12, u, v, w)
        l0, l1, l2 = _cross(a20, a21, a22, p, q, r)
        crb = (-e0, -e1, -e2, -k0 - l0, -k1 - l1, -k2 - l2)
        if self.added_coriolis:
            a = self.a
            b10, b11, b12 = a[0] * ur, a[1] * vr, a[2] * wr
            b20, b21, b22 = a[3] * p, a[4] * q, a[5] * r
            e0, e1, e2 = _cross(b10, b11, b12, p, q, r)
            k0, k1, k2 = _cross(b10, b11, b12, ur, vr, wr)
            l0, l1, l2 = _cross(b20, b21, b22, p, q, r)
            ca = (-e0, -e1, -e2, -k0 - l0, -k1 - l1, -k2 - l2)
        else:
            ca = (0.0,) * 6
        nur = (ur, vr, wr, p, q, r)
        dl, dq = self.dl, self.dq
        f0, f1, f2, f3, f4, f5 = (
            tau[i] + hs[i] - crb[i] - ca[i] - (dl[i] + dq[i] * abs(nur[i])) * nur[i] for i in range(6)
        )
        nu_dot = tuple(
            m0 * f0 + m1 * f1 + m2 * f2 + m3 * f3 + m4 * f4 + m5 * f5 for m0, m1, m2, m3, m4, m5 in self.m_inv
        )
        tt = st / ct
        eta_dot = (
            r00 * u + r01 * v + r02 * w,
            r10 * u + r11 * v + r12 * w,
            r20 * u + r21 * v + r22 * w,
            p + (q * sf + r * cf) * tt,
            q * cf - r * sf,
            (q * sf + r * cf) / ct,
        )
        return eta_dot, nu_dot
