"""How far the twin (stage 2) drifts from stage 1 under the same commands, one effect at a time.

The same random command sequence (a clipped random walk, 30 s at 10 Hz) drives ``ASVEnv`` and the
twin from the same start; the table gives the largest horizontal position difference for the twin
with everything beyond stage 1 off (``TwinConfig.planar_reference()``) and with one effect on at a
time, then the full twin (its default, and with the Otter added mass). Seeds average the random walk.

A second table (``--steps``) holds the step responses that decide the twin's added mass: from rest,
both thrusters at 0.8 (surge: steady speed, time to 63 % of it) and, from 0.5 m/s, a turn command
(left 0.3, right 0.8: steady yaw rate, time to 63 %), for stage 1 (the identified model) and the
twin's calm planar dynamics with and without the Otter added mass.

    python recipes/stage_gap.py [--seeds 0 1 2] [--out docs/stage_gap.csv] [--step-responses docs/step_responses.csv]
"""

from __future__ import annotations

import argparse
import csv
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from asvrl.envs import ASVEnv
from asvrl.envs.twin import KingfisherTwin, MCUConfig, TwinConfig, WeatherConfig


def variants() -> dict[str, TwinConfig]:
    ref = TwinConfig.planar_reference()
    return {
        "everything beyond stage 1 off (planar_reference)": ref,
        "+ added mass and fluid Coriolis (Otter ratios, an option)": replace(ref, added_mass=True, fluid_coriolis=True),
        "+ heave, roll, pitch only": replace(ref, heave_roll_pitch=True),
        "+ MCU at 20 Hz only": replace(ref, mcu=MCUConfig()),
        "+ current and wind only": replace(ref, weather=WeatherConfig()),
        "full twin (default: no added mass; MCU, 6-DOF, weather, sensors on)": TwinConfig(),
        "full twin with the Otter added mass": TwinConfig(added_mass=True),
    }


def _response(trace: np.ndarray, dt: float) -> tuple[float, float]:
    """(steady value, time to 63 % of the change) of a step response."""
    final = float(trace[-1])
    start = float(trace[0])
    k = int(np.argmax((trace - start) / (final - start) >= 0.632))
    return final, k * dt


def step_responses(models: tuple[str, ...] | None = None) -> list[dict]:
    """Surge and yaw step responses of stage 1 and the twin (calm, planar, no MCU), 30 s each
    (``models``: only those of the three, by name; default all)."""
    rows = []
    steps = {"surge (0.8, 0.8) from rest": ((0.8, 0.8), (0.0, 0.0, 0.0), 0),
             "yaw rate (0.3, 0.8) from 0.5 m/s": ((0.3, 0.8), (0.5, 0.0, 0.0), 2)}  # fmt: skip
    ref = TwinConfig.planar_reference()
    every = {"stage 1 (identified model)": None, "twin, no added mass (default)": ref,
              "twin, Otter added mass": replace(ref, added_mass=True, fluid_coriolis=True)}  # fmt: skip
    if models is not None:
        unknown = set(models) - set(every)
        if unknown:
            raise KeyError(f"unknown model(s) {sorted(unknown)}; known: {list(every)}")
    for step, (cmd, v0, ch) in steps.items():
        for name, cfg in every.items():
            if models is not None and name not in models:
                continue
            tr = []
            if cfg is None:
                env = ASVEnv(num_envs=1, seed=0)
                env.set_reset_state(pose=torch.zeros(1, 3), velocity=torch.tensor([v0]), goal=torch.tensor([[1e4, 0.0]]))
                td = env.reset()
                for _ in range(300):
                    td["action"] = torch.tensor([cmd])
                    td = env.step(td)["next"]
                    tr.append(float(env.state()["nu"][0, ch]))
            else:
                twin = KingfisherTwin(cfg)
                twin.reset(velocity=v0)
                for _ in range(300):
                    twin.step(cmd)
                    tr.append(float(twin.state.nu[[0, 1, 5][ch]]))
            steady, t63 = _response(np.array([v0[ch], *tr]), 0.1)
            rows.append({"step": step, "model": name, "steady": round(steady, 4), "t63_s": round(t63, 2)})
    return rows


def largest_difference(cfg: TwinConfig, seed: int) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    cmds = np.clip(np.cumsum(rng.normal(0, 0.15, (300, 2)), 0), -1, 1)
    twin = KingfisherTwin(replace(cfg, seed=seed))
    twin.reset(pose=(0, 0, 0.3), velocity=(0.2, 0, 0), seed=seed)
    env = ASVEnv(num_envs=1, seed=0)
    env.set_reset_state(pose=torch.tensor([[0.0, 0.0, 0.3]]), velocity=torch.tensor([[0.2, 0.0, 0.0]]))
    td = env.reset()
    err, path, prev = [], 0.0, td["pose"][0, :2].numpy().copy()
    for c in cmds:
        twin.step(c)
        td["action"] = torch.tensor(c, dtype=torch.float32).view(1, 2)
        td = env.step(td)["next"]
        now = td["pose"][0, :2].numpy()
        path, prev = path + float(np.hypot(*(now - prev))), now.copy()
        err.append(float(np.hypot(*(twin.state.eta[:2] - now))))
    return max(err), path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    ap.add_argument("--out", default="runs/stage_gap/stage_gap.csv",
                    help="the shipped table is docs/stage_gap.csv (give it to regenerate that)")  # fmt: skip
    ap.add_argument("--step-responses", default="runs/stage_gap/step_responses.csv", help="shipped: docs/step_responses.csv")
    args = ap.parse_args()
    torch.set_num_threads(1)
    for p in (args.out, args.step_responses):
        Path(p).parent.mkdir(parents=True, exist_ok=True)
    steps = step_responses()
    for r in steps:
        print(r, flush=True)
    with open(args.step_responses, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(steps[0]))
        w.writeheader()
        w.writerows(steps)
    rows = []
    for name, cfg in variants().items():
        res = [largest_difference(cfg, s) for s in args.seeds]
        d = [r[0] for r in res]
        rows.append({"twin": name, "max_diff_mean_m": round(float(np.mean(d)), 3), "max_diff_min_m": round(min(d), 3),
                     "max_diff_max_m": round(max(d), 3), "path_m": round(float(np.mean([r[1] for r in res])), 1)})  # fmt: skip
        print(rows[-1], flush=True)
    with open(args.out, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


if __name__ == "__main__":
    main()
