"""Stage-1 env throughput against a plain raw-torch loop, all driven as a collector drives them.

For each N (default 1024, 4096, 16384; 2 threads) prints env-steps/s and the ratio to the same
dynamics and reward written plainly in raw torch (no TensorDict, no torchrl), measured in the same
run in interleaved blocks (the best block counts; this machine is noisy): ``ASVEnv`` and the
``"train"`` stack through ``step_and_maybe_reset`` with the native auto-reset and with torchrl's
generic chain, and with ``compile_step=True``. Also the single-env gymnasium adapter against a
plain NumPy single-env loop of the same model. Targets (the project's performance notes): base env >= 0.85 x
the raw loop at N = 4096, the training stack >= 0.7 x, the compiled step >= 2 x.

    python benchmarks/env_throughput.py [--num-envs 4096] [--steps 200] [--no-compile] [--device cpu]
"""

from __future__ import annotations

import argparse
import math
import time

import gymnasium as gym
import numpy as np
import torch

import asvrl.envs  # noqa: F401  (registers the gymnasium ids)
from asvrl.envs import ASVEnv, VesselParams
from asvrl.envs.gym_adapter import KingfisherCaptureGym
from asvrl.spec.conditions import PAPER_CONDITIONS
from asvrl.transforms import make_env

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


def steer(obs: torch.Tensor) -> torch.Tensor:
    """A cheap closed-loop pilot (turn toward the goal, cruise): episodes end at the goal at varied
    times, so, as in training, some envs reset at nearly every step (~10 us of the step)."""
    turn = 0.8 * obs[:, 6:7] * torch.tensor([-1.0, 1.0], device=obs.device)
    return (0.6 + turn).clamp(-1.0, 1.0)


class Blocks:
    """Steps an env through ``step_and_maybe_reset`` in blocks; keeps the best block's s/step."""

    def __init__(self, env, n: int, device: str, pilot: str = "steer", warmup: int = 10):
        self.env, self.td, self.pilot = env, env.reset(), pilot
        self.best, self.done, self.steps = float("inf"), 0, 0
        self.act = torch.rand(n, 2, device=device) * 2 - 1
        self.run(warmup)
        self.best = float("inf")

    def run(self, steps: int) -> None:
        t = time.perf_counter()
        for _ in range(steps):
            self.td["action"] = steer(self.td["observation"]) if self.pilot == "steer" else self.act
            nxt, self.td = self.env.step_and_maybe_reset(self.td)
            self.done += nxt["next", "done"].sum()
        self.best = min(self.best, (time.perf_counter() - t) / steps)
        self.steps += steps


class RawBlocks(Blocks):
    def __init__(self, n: int, device: str):
        self.n, self.device, self.best, self.done, self.steps = n, device, float("inf"), 0, 0

    def run(self, steps: int) -> None:
        self.best = min(self.best, self.n / raw_torch_loop(self.n, steps, self.device))  # s per step


class VecBlocks:
    """``gymnasium.make_vec`` of the same stack, NumPy in and out, the same pilot."""

    def __init__(self, n: int, pilot: str = "steer"):
        self.pilot = pilot
        self.env = gym.make_vec("asvrl/KingfisherCapture-v0", num_envs=n)
        self.obs, _ = self.env.reset(seed=0)
        self.act = np.random.default_rng(0).uniform(-1, 1, (n, 2)).astype(np.float32)
        self.best, self.done, self.steps = float("inf"), 0, 0

    def run(self, steps: int) -> None:
        t = time.perf_counter()
        for _ in range(steps):
            a = steer(torch.from_numpy(self.obs)).numpy() if self.pilot == "steer" else self.act
            self.obs, _, te, tr, _ = self.env.step(a)
            self.done += int((te | tr).sum())
        self.best = min(self.best, (time.perf_counter() - t) / steps)
        self.steps += steps


def _generic(env):
    env.native_autoreset = False  # torchrl's generic step / step_mdp / maybe_reset chain
    return env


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


def vec_table(n: int, threads: int, dev: str, pilot: str, steps: int, compile_step: bool) -> list[dict]:
    """One table of batched variants at N = n, timed in interleaved blocks of 20 steps (best block)."""
    torch.set_num_threads(threads)
    variants = {
        "raw torch loop (eager)": RawBlocks(n, dev),
        "ASVEnv, native auto-reset": Blocks(ASVEnv(num_envs=n, device=dev, seed=0), n, dev, pilot),
        "ASVEnv, torchrl generic chain": Blocks(_generic(ASVEnv(num_envs=n, device=dev, seed=0)), n, dev, pilot),
        "train stack, native auto-reset": Blocks(make_env("train", n, dev, seed=0), n, dev, pilot),
        "train stack, torchrl generic chain": Blocks(_generic(make_env("train", n, dev, seed=0)), n, dev, pilot),
        "gymnasium make_vec (01-Ideal)": VecBlocks(n, pilot),
        "torchrl stack (01-Ideal)": Blocks(make_env("01-Ideal", n, dev, seed=0), n, dev, pilot),
    }
    if compile_step:
        variants["ASVEnv(compile_step=True)"] = Blocks(ASVEnv(num_envs=n, device=dev, seed=0, compile_step=True), n, dev, pilot)
        variants["train stack, compiled step"] = Blocks(make_env("train", n, dev, seed=0, compile_step=True), n, dev, pilot)
    blocks = max(3, steps // 20)
    for _ in range(blocks):
        for v in variants.values():
            v.run(20)
    raw = variants["raw torch loop (eager)"].best
    print(f"\nthreads {threads}, N = {n}, actions: {pilot} (best of interleaved blocks of 20 steps)")
    print(f"{'variant':<36} {'env-steps/s':>13} {'x raw loop':>11} {'resets/step':>12}")
    rows = []
    for name, v in variants.items():
        resets = float(v.done) / v.steps if v.steps else float("nan")
        rate = f"{resets:12.1f}" if v.steps else f"{'-':>12}"
        print(f"{name:<36} {n / v.best:>13,.0f} {raw / v.best:>11.2f} {rate}")
        rows.append({"threads": threads, "num_envs": n, "actions": pilot, "variant": name, "blocks": blocks,
                     "steps_per_s": round(n / v.best), "x_raw": round(raw / v.best, 3),
                     "resets_per_step": "" if not v.steps else round(resets, 2)})  # fmt: skip
    return rows


def _write_csv(path: str, rows: list[dict]) -> None:
    import csv
    from pathlib import Path

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def gym_rows(conditions: list[str], csv_path: str | None) -> list[dict]:
    """The single-env rows: the plain NumPy loop, the adapter, ``gymnasium.make`` per condition (1 thread)."""
    np_gym = max(gym_loop(NumpyCaptureEnv(), 3000) for _ in range(3))
    adapter = gym_loop(KingfisherCaptureGym(), 500)
    print(f"single-env gymnasium, plain NumPy model          : {np_gym:10,.0f} steps/s")
    print(f"  ASVEnv through the torch adapter (N = 1)       : {adapter:10,.0f} steps/s  ({adapter / np_gym:.2f} x)")
    rows = []
    if conditions == ["all"]:
        from asvrl.spec import CONDITIONS

        conditions = list(CONDITIONS)
    for name in conditions:
        env = gym.make("asvrl/KingfisherCapture-v0", condition=name).unwrapped
        rate = max(gym_loop(env, 3000) for _ in range(3))
        ratio = rate / np_gym
        path = "plain Python" if env.scalar else "torch stack"
        rows.append({"condition": name, "path": path, "steps_per_s": round(rate), "numpy_steps_per_s": round(np_gym),
                     "ratio": round(ratio, 3)})  # fmt: skip
        print(f"gymnasium.make(..., condition={name!r:<17}): {rate:10,.0f} steps/s  ({ratio:.2f} x NumPy; {path})")
    if csv_path:
        _write_csv(csv_path, rows)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--num-envs", type=int, nargs="+", default=[1024, 4096, 16384], help="env counts N to time")
    ap.add_argument("--threads", type=int, nargs="+", default=[2])
    ap.add_argument("--steps", type=int, default=200, help="steps per variant, in interleaved blocks of 20")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--no-compile", action="store_true", help="skip the compiled step (~10 s to compile)")
    ap.add_argument("--actions", choices=["steer", "random"], nargs="+", default=["steer"],
                    help="steer: a closed-loop pilot, episodes end at the goal and some envs reset at nearly "
                         "every step (as in training); random: fixed random commands, resets only at the 60 s "
                         "time limit (the raw loop never resets)")  # fmt: skip
    ap.add_argument("--gym-conditions", nargs="+", default=[*PAPER_CONDITIONS, "train"],
                    help="conditions of the single-env gymnasium rows (default: the paper's 14 and train; "
                         "'all': every registered condition)")
    ap.add_argument("--gym-only", action="store_true", help="only the single-env gymnasium rows")
    ap.add_argument("--csv", help="write the gymnasium rows to this CSV")
    ap.add_argument("--vec-csv", help="write the batched rows (every N, thread count and action regime) to this CSV")
    ap.add_argument("--no-gym", action="store_true", help="skip the single-env gymnasium rows")
    args = ap.parse_args()

    torch.set_num_threads(1)
    if args.no_gym and args.gym_only:
        ap.error("--no-gym and --gym-only exclude each other")
    if not args.no_gym:
        gym_rows(args.gym_conditions, args.csv)
    if args.gym_only:
        return
    vec_rows = [row for th in args.threads for n in args.num_envs for pilot in args.actions
                for row in vec_table(n, th, args.device, pilot, args.steps, not args.no_compile)]  # fmt: skip
    if args.vec_csv:
        _write_csv(args.vec_csv, vec_rows)


if __name__ == "__main__":
    main()
