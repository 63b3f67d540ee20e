"""Stage-1 env throughput: ASVEnv vs a plain raw-torch loop vs single-env gymnasium loops.

Prints env-steps/s for N in {256, 1024, 4096, 16384} with 1 and 2 threads. Baselines, measured in
the same run: (a) the same dynamics and reward written plainly in raw torch (no TensorDict, no
torchrl); (b) a plain NumPy single-env gymnasium loop of the same model; (c) our gymnasium
adapter. Targets (shared/performance.md): >= 2 M steps/s at N = 4096 with 2 threads, >= 0.5 x
the raw loop, >= 300 x the NumPy gymnasium loop.

    python benchmarks/env_throughput.py [--sizes 256 4096] [--steps 200] [--device cpu]
"""

from __future__ import annotations

import argparse
import math
import time

import gymnasium as gym
import numpy as np
import torch

from asvrl.envs import ASVEnv, VesselParams
from asvrl.envs.gym_adapter import KingfisherCaptureGym

V = VesselParams()
TABLE = V.thrusters.table
DT, DEC = 0.02, 5


def raw_torch_loop(n: int, steps: int, device: str) -> float:
    """Hand-written batched loop: thrust table, 5 Euler substeps, distance/bearing, a reward."""
    table = torch.tensor(TABLE, device=device)
    x = torch.zeros(n, 3, device=device)
    nu = torch.zeros(n, 3, device=device)
    goal = torch.rand(n, 2, device=device) * 10
    m, iz = V.mass, V.izz
    dl = torch.tensor(V.planar_linear_damping, device=device)
    dq = torch.tensor(V.planar_quadratic_damping, device=device)
    act = torch.rand(n, 2, device=device) * 2 - 1
    d_prev = torch.zeros(n, device=device)

    def one():
        nonlocal x, nu, d_prev
        idx = ((act + 1) * 10).clamp(0, 19.999)
        i = idx.long()
        thrust = table[i] + (idx - i) * (table[i + 1] - table[i])
        fx = thrust[:, 0] + thrust[:, 1]
        mz = 0.377654 * (thrust[:, 1] - thrust[:, 0])
        for _ in range(DEC):
            u, v, r = nu[:, 0], nu[:, 1], nu[:, 2]
            drag = (dl + dq * nu.abs()) * nu
            du = (fx + m * v * r - drag[:, 0]) / m
            dv = (-m * u * r - drag[:, 1]) / m
            dr = (mz - drag[:, 2]) / iz
            nu = nu + DT * torch.stack((du, dv, dr), 1)
            c, s = torch.cos(x[:, 2]), torch.sin(x[:, 2])
            x = x + DT * torch.stack((c * nu[:, 0] - s * nu[:, 1], s * nu[:, 0] + c * nu[:, 1], nu[:, 2]), 1)
        dxy = goal - x[:, :2]
        d = dxy.norm(dim=1)
        beta = torch.atan2(dxy[:, 1], dxy[:, 0]) - x[:, 2]
        obs = torch.cat((act, nu, torch.stack((beta.cos(), beta.sin(), d), 1)), 1)
        rew = (d_prev - d) + 0.01 * (1 - beta**2 / 0.01).clamp_min(0) - 0.05
        d_prev = d
        return obs, rew

    for _ in range(10):
        one()
    t = time.perf_counter()
    for _ in range(steps):
        one()
    return n * steps / (time.perf_counter() - t)


def asvrl_loop(n: int, steps: int, device: str) -> float:
    env = ASVEnv(num_envs=n, device=device, seed=0)
    td = env.reset()
    act = torch.rand(n, 2, device=device) * 2 - 1
    for _ in range(10):
        td["action"] = act
        _, td = env.step_and_maybe_reset(td)
    t = time.perf_counter()
    for _ in range(steps):
        td["action"] = act
        _, td = env.step_and_maybe_reset(td)
    return n * steps / (time.perf_counter() - t)


class NumpyCaptureEnv(gym.Env):
    """The naive single-env gymnasium baseline: the same planar model in plain NumPy."""

    def __init__(self):
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (8,), np.float32)
        self.action_space = gym.spaces.Box(-1, 1, (2,), np.float32)
        self.grid = np.linspace(-1, 1, len(TABLE))
        self.dl = np.array(V.planar_linear_damping)
        self.dq = np.array(V.planar_quadratic_damping)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.eta, self.nu = np.zeros(3), np.zeros(3)
        self.goal = self.np_random.uniform(-10, 10, 2)
        self.t = 0
        return self._obs(np.zeros(2)), {}

    def _obs(self, a):
        dx, dy = self.goal - self.eta[:2]
        beta = math.atan2(dy, dx) - self.eta[2]
        return np.array([*a, *self.nu, math.cos(beta), math.sin(beta), math.hypot(dx, dy)], np.float32)

    def step(self, a):
        thrust = np.interp(a, self.grid, TABLE)
        tau = np.array([thrust.sum(), 0.0, 0.377654 * (thrust[1] - thrust[0])])
        for _ in range(DEC):
            u, v, r = self.nu
            drag = (self.dl + self.dq * np.abs(self.nu)) * self.nu
            acc = (tau + np.array([V.mass * v * r, -V.mass * u * r, 0.0]) - drag) / np.array([V.mass, V.mass, V.izz])
            self.nu = self.nu + DT * acc
            c, s = math.cos(self.eta[2]), math.sin(self.eta[2])
            self.eta = self.eta + DT * np.array([c * self.nu[0] - s * self.nu[1], s * self.nu[0] + c * self.nu[1], self.nu[2]])
        self.t += 1
        obs = self._obs(a)
        return obs, -0.05, bool(obs[7] < 0.1), self.t >= 600, {}


def gym_loop(env: gym.Env, steps: int) -> float:
    env.reset(seed=0)
    a = np.array([0.6, 0.5], np.float32)
    t = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            env.reset()
    return steps / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[256, 1024, 4096, 16384])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--device", default="cpu")
    args = ap.parse_args()

    np_gym = gym_loop(NumpyCaptureEnv(), 3000)
    adapter = gym_loop(KingfisherCaptureGym(), 1000)
    print(f"single-env gymnasium, plain NumPy model : {np_gym:12,.0f} steps/s")
    print(f"single-env gymnasium, asvrl adapter     : {adapter:12,.0f} steps/s")
    print(f"{'threads':>7} {'N':>6} {'asvrl steps/s':>15} {'raw torch':>13} {'ratio':>6} {'x numpy gym':>12}")
    for th in args.threads:
        torch.set_num_threads(th)
        for n in args.sizes:
            steps = max(20, args.steps * 4096 // max(n, 4096)) if n > 4096 else args.steps
            ours = asvrl_loop(n, steps, args.device)
            raw = raw_torch_loop(n, steps, args.device)
            print(f"{th:>7} {n:>6} {ours:>15,.0f} {raw:>13,.0f} {ours / raw:>6.2f} {ours / np_gym:>12.0f}")


if __name__ == "__main__":
    main()
