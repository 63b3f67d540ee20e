"""The twin's localization: an RTK/INS unit at its own rates, with a navigation filter's errors.

:class:`NavigationSensors` samples the true state at the GNSS rate (position, velocity) and the IMU
rate (attitude, angular rates), adds the errors of :class:`~asvrl.spec.SensorConfig` (second-order
Gauss-Markov processes, :class:`GaussMarkov2`, whose rates are their derivatives; or white
datasheet noise), and hands out the measurement ``delay_s`` old.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from asvrl.geometry import world_to_body
from asvrl.spec.twin import SensorConfig

__all__ = ["GaussMarkov2", "NavigationSensors"]


class GaussMarkov2:
    """Second-order Gauss-Markov errors ``(e, e_dot)`` of ``n`` channels, sampled every ``dt``.

    x'' = -2 zeta omega x' - omega^2 x + w (white w): stationary, E[x x'] = 0 and
    std(x') = omega std(x), so ``(std, rate_std)`` fix omega = rate_std / std. Discretised exactly:
    x_{k+1} = Phi x_k + L n_k with Phi = expm(A dt) and L L^T = P - Phi P Phi^T, P = diag(std^2,
    rate_std^2) the stationary covariance; it starts in the stationary distribution. A channel
    with ``std == 0`` or ``rate_std == 0`` stays at zero error.
    """

    def __init__(self, std, rate_std, dt: float, rng: np.random.Generator, zeta: float = 1.0 / math.sqrt(2.0)):
        from scipy.linalg import expm

        self.std = np.asarray(std, dtype=float)
        self.rate_std = np.broadcast_to(np.asarray(rate_std, dtype=float), self.std.shape).copy()
        self.rng = rng
        n = self.std.size
        self.phi = np.zeros((n, 2, 2))
        self.chol = np.zeros((n, 2, 2))
        self.state = np.zeros((n, 2))
        self._coef = None
        for i in range(n):
            sx, sv = float(self.std.flat[i]), float(self.rate_std.flat[i])
            if sx == 0.0 or sv == 0.0:
                continue
            w = sv / sx
            a = np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]])
            phi = expm(a * dt)
            p = np.diag([sx * sx, sv * sv])
            q = p - phi @ p @ phi.T
            self.phi[i] = phi
            self.chol[i] = np.linalg.cholesky(0.5 * (q + q.T) + 1e-18 * np.eye(2))
            self.state[i] = (sx * rng.normal(), sv * rng.normal())

    def step(self) -> tuple[np.ndarray, np.ndarray]:
        """Advances one ``dt``; returns the errors and their rates, ``[n]`` each."""
        # x <- Phi x + L n per channel in plain floats: for 2-3 channels of 2x2 blocks NumPy's
        # per-call overhead would cost more than the arithmetic (this runs at the sensor rates)
        if self._coef is None:
            self._coef = [(*p.ravel().tolist(), c[0, 0], c[1, 0], c[1, 1]) for p, c in zip(self.phi, self.chol)]
        n = self.rng.normal(size=2 * len(self._coef)).tolist()
        x = self.state.tolist()
        out = [(p00 * e + p01 * r + l00 * n[2 * i], p10 * e + p11 * r + (l10 * n[2 * i] + l11 * n[2 * i + 1]))
               for i, ((p00, p01, p10, p11, l00, l10, l11), (e, r)) in enumerate(zip(self._coef, x))]
        self.state = np.array(out)
        return self.state[:, 0].copy(), self.state[:, 1].copy()


class NavigationSensors:
    """The measurement the controller gets from the true ``state`` (``eta``, ``nu``, ``t``).

    :meth:`reset` at a new start (it draws the Gauss-Markov errors' initial states from ``rng``,
    the twin's generator, so weather and sensors share one seeded stream), :meth:`sample` after
    every physics step, :meth:`measured` for the controller.
    """

    def __init__(self, config: SensorConfig):
        self.cfg = config
        self.rng: np.random.Generator | None = None
        self._gm_pos = self._gm_att = None
        self._meas: dict = {}
        self._hist: deque = deque()
        self._next_gnss = self._next_imu = 0.0

    def reset(self, state, rng: np.random.Generator) -> None:
        sc, t = self.cfg, state.t
        self.rng = rng
        self._gm_pos = self._gm_att = None
        if sc.enabled and sc.error_model == "gauss_markov":
            p = [sc.position_std] * 2
            self._gm_pos = GaussMarkov2(p, [sc.position_omega * x for x in p], 1.0 / sc.gnss_rate_hz, rng)
            att = np.radians([sc.roll_pitch_std_deg, sc.roll_pitch_std_deg, sc.attitude_std_deg])
            self._gm_att = GaussMarkov2(att, sc.attitude_omega * att, 1.0 / sc.imu_rate_hz, rng)
        self._meas = self._truth(state)
        self._hist = deque()
        self._next_gnss = self._next_imu = t
        self.sample(state)

    @staticmethod
    def _truth(state) -> dict:
        return {"t": state.t, "position": state.eta[:3].copy(), "attitude": state.eta[3:].copy(),
                "velocity": state.nu.copy()}  # fmt: skip

    def sample(self, st) -> None:
        """Samples the sensors that are due (GNSS: position, velocity; IMU: attitude, rates)."""
        sc, t = self.cfg, st.t
        if not sc.enabled:
            self._meas = self._truth(st)
            return
        changed = False
        if t + 1e-9 >= self._next_gnss:
            pos = st.eta[:3].copy()
            vel = self._meas["velocity"].copy()
            vel[:3] = st.nu[:3]
            if self._gm_pos is not None:  # a filter's output: position error and its derivative
                e, e_dot = self._gm_pos.step()
                pos[:2] += e
                bx, by = world_to_body(float(e_dot[0]), float(e_dot[1]), float(st.eta[5]))
                vel[0] += bx
                vel[1] += by
            else:
                n = self.rng.normal(0.0, 1.0, 5)
                pos[:2] += sc.position_std * n[:2]
                vel[:3] += sc.velocity_std * n[2:]
            self._meas = {**self._meas, "t": t, "position": pos, "velocity": vel}
            self._next_gnss += 1.0 / sc.gnss_rate_hz
            changed = True
        if t + 1e-9 >= self._next_imu:
            vel = self._meas["velocity"].copy()
            if self._gm_att is not None:  # attitude error and, consistent with it, the rate error
                e, e_dot = self._gm_att.step()
                att = st.eta[3:] + e
                vel[3:] = st.nu[3:] + e_dot
            else:
                std = np.radians([sc.roll_pitch_std_deg, sc.roll_pitch_std_deg, sc.attitude_std_deg])
                att = st.eta[3:] + std * self.rng.normal(0.0, 1.0, 3)
                vel[3:] = st.nu[3:]
            self._meas = {**self._meas, "attitude": att, "velocity": vel}
            self._next_imu += 1.0 / sc.imu_rate_hz
            changed = True
        if changed and sc.delay_s > 0:
            self._hist.append((t, self._meas))
            while len(self._hist) > 1 and t - self._hist[1][0] >= sc.delay_s - 1e-9:
                self._hist.popleft()

    def measured(self) -> dict:
        """The localization as the controller sees it (``delay_s`` old): ``pose`` (x, y, psi),
        ``velocity`` (u, v, r), ``attitude`` (phi, theta, psi), ``position`` (x, y, z), ``t``."""
        delayed = self.cfg.enabled and self.cfg.delay_s > 0 and self._hist
        m = self._hist[0][1] if delayed else self._meas
        return {
            "t": m["t"],
            "pose": np.array([m["position"][0], m["position"][1], m["attitude"][2]]),
            "velocity": np.array([m["velocity"][0], m["velocity"][1], m["velocity"][5]]),
            "attitude": m["attitude"].copy(),
            "position": m["position"].copy(),
        }
