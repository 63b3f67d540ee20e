"""The single gymnasium env's fast path: one boat of ``make_env(condition, 1)`` stepped in plain Python.

At N = 1 torch's per-op cost dominates the torch stack (~11 ms a step through the transforms).
:class:`ScalarCapture` keeps the stack for what is rare (the reset: start states, domain
randomization draws, dynamics overrides, the rate limiter's initial command, the first camera
frame) and steps the same model in Python floats (float64): the action chain (loss of
effectiveness, the MCU rate limiter, domain randomization's action noise), ``decimation``
semi-implicit Euler substeps of the planar Fossen model with the episode's parameters and external
wrench, the seven reward terms on the true state, then the measurement chain (the camera frame at
its rate, domain randomization's pose noise, the localization delay) and the observation, in the
order of :func:`asvrl.transforms.condition_transforms`. Every random number is drawn from the
stack's own generators with the shapes the transforms use, so a seeded run is the torch stack's
run, key for key (a test holds them together in every condition it covers).

Water current and wind are covered too: their Ornstein-Uhlenbeck state steps after the boat, the
damping acts on the velocity through the water and the windage on the relative wind at every
substep, a drifting goal moves with the current. Not covered (:func:`scalar_supported` is False;
the torch stack runs): the per-substep rate-limiter ramp.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import torch

from asvrl.geometry import wrap_angle
from asvrl.spec import TaskParams
from asvrl.spec.conditions import Condition

__all__ = ["ScalarCapture", "scalar_supported"]


def scalar_supported(condition: Condition) -> bool:
    """Whether the plain-Python step covers ``condition``: every condition without the
    per-substep rate-limiter ramp, the authors' code quirks or obstacles (the paper's 14, the
    current and wind ones, the training stacks)."""
    obstacles = condition.ranges is not None or (condition.task is not None and condition.task.obstacles is not None)
    return not condition.rate_limit_substeps and (condition.quirks is None or not condition.quirks.active) and not obstacles


def _row(t: torch.Tensor) -> list[float]:
    return [float(x) for x in t.reshape(-1).tolist()]


class ScalarCapture:
    """One boat of a ``make_env(condition, 1, ...)`` stack, stepped in Python (see the module docstring).

    Args:
        env: the stack (``AutoResetTransformedEnv`` at N = 1); used at reset and for its generators.
        task: the stack's task.
    """

    def __init__(self, env, task: TaskParams):
        from asvrl.transforms import (
            ActuatorRateLimit,
            DomainRandomization,
            LocalizationDelay,
            PerceptionNoise,
            ThrusterLoE,
            WaterCurrent,
            Wind,
        )

        self.env, self.task, self.base = env, task, env.base_env
        by_type = {type(t): t for t in env.transform}
        self.limiter = by_type.get(ActuatorRateLimit)
        self.perception = by_type.get(PerceptionNoise)
        self.dr = by_type.get(DomainRandomization)
        delay = by_type.get(LocalizationDelay)
        loe = by_type.get(ThrusterLoE)
        self.flows = [f for f in (by_type.get(WaterCurrent), by_type.get(Wind)) if f is not None]
        self.drift = by_type.get(WaterCurrent) is not None and by_type[WaterCurrent].goal_drift > 0
        self.windage = self.base._windage
        self.loe = None if loe is None else _row(loe.scale)
        self.delay_steps = 0 if delay is None else delay.steps
        self.max_delta = None if self.limiter is None else self.limiter.max_delta
        self.period = None if self.perception is None else self.perception.period
        c = None if self.dr is None else self.dr.cfg
        self.action_noise = 0.0 if c is None else c.action_noise
        self.pose_amp = None if c is None or (c.obs_position_noise == 0 and c.obs_heading_noise == 0) else \
            (c.obs_position_noise, c.obs_position_noise, c.obs_heading_noise)  # fmt: skip
        v = self.base.vessel
        self.tables = [[float(t) for t in side] for side in v.thrusters.tables]
        self.ys = [float(p[1]) for p in v.thrusters.positions]

    # ------------------------------------------------------------------ reset
    def reset(self, options: dict[str, np.ndarray]) -> None:
        if options:
            self.base.set_reset_state(**{k: torch.as_tensor(v, dtype=torch.float32).reshape(1, -1)
                                         for k, v in options.items()})  # fmt: skip
        td = self.env.reset()
        b = self.base
        self.eta, self.nu, self.goal = _row(b._eta), _row(b._nu), _row(b._goal)
        self.start, self.d_prev, self.cos_prev = _row(b._start), float(b._d_prev), float(b._cos_beta_prev)
        self._params(b._params)
        self.steps = 0
        self.policy_prev = _row(td["prev_action"])
        self.applied = _row(td["applied_action"]) if self.limiter is not None else None
        if self.perception is not None:
            self.held, self.clock = _row(td["perceived_goal"]), int(float(td["frame_clock"]))
        if self.delay_steps:
            self.buffer = deque((_row(r) for r in td["loc_delay_buffer"][0]), maxlen=self.delay_steps)
        self.seen_pose, self.seen_velocity = _row(td["pose"]), _row(td["velocity"])
        self.seen_goal = _row(td["goal"])
        self.flow = {f.key: (_row(td[f.key]), _row(td[f"{f.key}_mean"])) for f in self.flows}
        self.goal_drift = float(td["goal_drift"]) if self.drift else 0.0
        self.obs = td["observation"][0].numpy().copy()

    def _params(self, p) -> None:
        """The episode's physical parameters (the stack's reset set them) as float64 coefficients."""
        self.m, izg = float(p["mass"]), float(p["izz"])
        self.xg, self.yg = _row(p["cog"])
        xg, yg, m = self.xg, self.yg, self.m
        iz = izg + m * (xg * xg + yg * yg)
        self.minv = ((iz - m * xg * xg) / (m * izg), -xg * yg / izg, yg / izg,
                     (iz - m * yg * yg) / (m * izg), -xg / izg, 1.0 / izg)  # fmt: skip
        self.dl, self.dq = _row(p["linear_damping"]), _row(p["quadratic_damping"])
        self.gain, self.wrench = _row(p["thrust_gain"]), _row(p["external_wrench"])

    # ------------------------------------------------------------------ step
    def _thrust(self, cmd: float, side: int) -> float:
        table = self.tables[side]
        n = len(table) - 1
        x = (min(max(cmd, -1.0), 1.0) + 1.0) * (n / 2.0)
        i = min(max(math.floor(x), 0), n - 1)
        return table[i] + (x - i) * (table[i + 1] - table[i])

    def _goal_in_body(self, pose, goal) -> tuple[float, float]:
        dx, dy, psi = goal[0] - pose[0], goal[1] - pose[1], pose[2]
        c, s = math.cos(psi), math.sin(psi)
        xb, yb = c * dx + s * dy, -s * dx + c * dy
        return math.hypot(xb, yb), math.atan2(yb, xb)

    def _reward_bearing(self, beta: float) -> float:
        if self.task.rewards.bearing_reference == "heading":
            return beta
        u, v = self.nu[0], self.nu[1]
        s = min(max(u / 0.2, 0.0), 1.0)
        return wrap_angle(beta - s * math.atan2(v, max(u, 1e-6)))

    def _command(self, action) -> list[float]:
        """The action chain: policy command -> loss of effectiveness -> MCU slew -> action noise."""
        x = [float(a) for a in action]
        if self.loe is not None:
            x = [a * s for a, s in zip(x, self.loe)]
        if self.max_delta is not None:
            k = self.max_delta
            target = [min(max(a, -1.0), 1.0) for a in x]
            x = self.applied = [p + min(max(a - p, -k), k) for a, p in zip(target, self.applied)]
        if self.action_noise > 0:
            n = torch.rand((1, 2), generator=self.dr._g("cpu")).reshape(-1).tolist()
            x = [a + self.action_noise * (2 * e - 1) for a, e in zip(x, n)]
        return [min(max(c, -1.0), 1.0) for c in x]

    def _integrate(self, cmd: list[float]) -> None:
        thrust = [self._thrust(c, side) * g for side, (c, g) in enumerate(zip(cmd, self.gain))]
        wx, wy, wn = self.wrench
        tx, ty, tn = thrust[0] + thrust[1] + wx, wy, -(thrust[0] * self.ys[0] + thrust[1] * self.ys[1]) + wn
        (m00, m01, m02, m11, m12, m22), m, xg, yg = self.minv, self.m, self.xg, self.yg
        (dlu, dlv, dlr), (dqu, dqv, dqr) = self.dl, self.dq
        x, y, psi = self.eta
        u, v, r = self.nu
        dt = self.task.physics_dt
        cx, cy = self.flow["current"][0] if "current" in self.flow else (0.0, 0.0)
        wind = self.flow["wind"][0] if "wind" in self.flow else None
        k = self.windage
        for _ in range(self.task.decimation):
            c, s = math.cos(psi), math.sin(psi)
            ur, vr = u - (c * cx + s * cy), v - (c * cy - s * cx)  # through the water: nu - R^T v_c
            fx, fy, fn = tx, ty, tn
            if wind is not None:  # the relative-wind loads at this substep
                uw, vw = u - (c * wind[0] + s * wind[1]), v - (c * wind[1] - s * wind[0])
                speed = math.sqrt(uw * uw + vw * vw)
                fy_w = -k.ky * speed * vw
                fx, fy, fn = tx - k.kx * speed * uw, ty + fy_w, tn + k.x_cp * fy_w - k.kn * uw * vw
            a, b = m * (v + xg * r), m * (u - yg * r)
            fu = fx + a * r - (dlu + dqu * abs(ur)) * ur
            fv = fy - b * r - (dlv + dqv * abs(vr)) * vr
            fr = fn - (a * u - b * v) - (dlr + dqr * abs(r)) * r
            u, v, r = (u + dt * (m00 * fu + m01 * fv + m02 * fr), v + dt * (m01 * fu + m11 * fv + m12 * fr),
                       r + dt * (m02 * fu + m12 * fv + m22 * fr))  # fmt: skip
            x, y, psi = x + dt * (c * u - s * v), y + dt * (s * u + c * v), psi + dt * r
        self.eta, self.nu = [x, y, wrap_angle(psi)], [u, v, r]
        if self.goal_drift:  # the bottle floats with the current of this step
            dt_c = self.task.control_dt
            self.goal = [self.goal[0] + dt_c * cx * self.goal_drift, self.goal[1] + dt_c * cy * self.goal_drift]

    def _flow_step(self) -> None:
        """The current's and the wind's exact OU update after the step (their transforms' draws)."""
        for f in self.flows:
            x, mean = self.flow[f.key]
            if f.std > 0:
                a = math.exp(-self.task.control_dt / f.tau)
                n = torch.randn((1, 2), generator=f._g("cpu")).reshape(-1).tolist()
                g = f.std * math.sqrt(1.0 - a * a)
                x = [mu + a * (xi - mu) + g * e for xi, mu, e in zip(x, mean, n)]
            self.flow[f.key] = (x, mean)

    def _measure(self) -> None:
        """The measurement chain after the step: the flow's update, camera frame, pose noise, delay."""
        self._flow_step()
        if self.perception is not None:
            self.clock += 1
            if self.clock >= self.period:
                est = self._frame(self.eta, self.goal)
                if est is not None:
                    self.held = est
                self.clock = 0
            self.seen_goal = list(self.held)
        else:
            self.seen_goal = list(self.goal)
        pose = list(self.eta)
        if self.pose_amp is not None:
            n = torch.rand((1, 3), generator=self.dr._g("cpu")).reshape(-1).tolist()
            pose = [p + (2 * e - 1) * a for p, e, a in zip(pose, n, self.pose_amp)]
        now = pose + list(self.nu)
        if self.delay_steps:
            seen = self.buffer[0]
            self.buffer.append(now)
            now = seen
        self.seen_pose, self.seen_velocity = now[:3], now[3:]

    def _frame(self, pose: list[float], goal: list[float]) -> list[float] | None:
        """One camera frame of the goal (:func:`~asvrl.perception.projection.perceive_targets` for one
        point, with NumPy projection and the same draws): its world estimate, or ``None`` (unseen)."""
        p = self.perception
        dx, dy, psi = goal[0] - pose[0], goal[1] - pose[1], pose[2]
        c, s = math.cos(psi), math.sin(psi)
        px, visible = p.camera.project_np(np.array([[c * dx + s * dy, -s * dx + c * dy, 0.0]]))
        if p.radius_px > 0:
            u0, u1 = torch.rand((1, 2), generator=p._g("cpu"), dtype=torch.float64).reshape(-1).tolist()
            r, th = p.radius_px * (u0 if p.noise == "authors" else math.sqrt(u0)), 2 * math.pi * u1
            ox, oy = r * math.cos(th), r * math.sin(th)
            if p.noise == "authors":
                ox, oy = math.trunc(ox), math.trunc(oy)
            cam = p.camera
            px = np.array([[min(max(px[0, 0] + ox, 0.0), cam.width - 1), min(max(px[0, 1] + oy, 0.0), cam.height - 1)]])
        xy, on_water = p.bp_camera.backproject_np(px)
        valid = bool(visible[0]) and bool(on_water[0])
        if p.miss_model:
            miss = torch.sigmoid(torch.tensor(0.4 * math.hypot(dx, dy) - 3.0, dtype=torch.float64)) ** 0.99
            valid = valid and float(torch.rand((1,), generator=p._g("cpu"), dtype=torch.float64)) >= float(miss)
        if not valid:
            return None
        bx, by = float(xy[0, 0]), float(xy[0, 1])
        return [pose[0] + c * bx - s * by, pose[1] + s * bx + c * by]

    def step(self, action) -> tuple[float, bool, bool, dict[str, float]]:
        t, w = self.task, self.task.rewards
        policy = [min(max(float(a), -1.0), 1.0) for a in action]
        self._integrate(self._command(action))
        self.steps += 1
        d, beta_bow = self._goal_in_body(self.eta, self.goal)
        beta = self._reward_bearing(beta_bow)
        cos_beta, u = math.cos(beta), self.nu[0]
        excess = max(u - w.speed_max, w.speed_min - u, 0.0)
        terms = {
            "distance_progress": self.d_prev - d,
            "bearing_progress": cos_beta - self.cos_prev,
            "bearing_bonus": max(0.0, 1.0 - (beta / w.bearing_threshold) ** 2),
            "energy": (policy[0] ** 2 + policy[1] ** 2) * t.control_dt / w.energy_max,
            "speed_window": math.expm1(w.speed_kappa * excess),
            "time": 1.0,
            "success": float(d < t.success_distance),
        }
        self.d_prev, self.cos_prev = d, cos_beta
        reward = sum(getattr(w, k) * val for k, val in terms.items())
        terminated = d < t.success_distance
        if t.first_approach:
            (x, y, _), (gx, gy) = self.eta, self.goal
            terminated = terminated or (x - gx) * (gx - self.start[0]) + (y - gy) * (gy - self.start[1]) >= 0
        truncated = self.steps >= t.max_steps and not terminated
        self.policy_prev = policy
        self._measure()
        d_seen, beta_seen = self._goal_in_body(self.seen_pose, self.seen_goal)
        self.obs = np.array([*policy, *self.seen_velocity, math.cos(beta_seen), math.sin(beta_seen), d_seen],
                            dtype=np.float32)  # fmt: skip
        return reward, bool(terminated), bool(truncated), terms

    def info(self, terms: dict[str, float]) -> dict:
        f32 = np.float32
        return {"pose": np.array(self.seen_pose, f32), "velocity": np.array(self.seen_velocity, f32),
                "goal": np.array(self.seen_goal, f32), **{f"reward_{k}": v for k, v in terms.items()}}  # fmt: skip
