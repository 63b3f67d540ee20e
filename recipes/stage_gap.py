"""How far the twin (stage 2) drifts from stage 1 under the same commands, one effect at a time.

The same random command sequence (a clipped random walk, 30 s at 10 Hz) drives ``ASVEnv`` and the
twin from the same start; the table gives the largest horizontal position difference for the twin
with everything beyond stage 1 off (``TwinConfig.planar_reference()``) and with one effect on at a
time, then the full twin. Seeds average the random walk.

    python recipes/stage_gap.py [--seeds 0 1 2] [--out docs/stage_gap.csv]
"""

from __future__ import annotations

import argparse
import csv
from dataclasses import replace

import numpy as np
import torch

from asvrl.envs import ASVEnv
from asvrl.envs.twin import KingfisherTwin, MCUConfig, SensorConfig, TwinConfig, WeatherConfig


def variants() -> dict[str, TwinConfig]:
    ref = TwinConfig.planar_reference()
    return {
        "everything beyond stage 1 off (planar_reference)": ref,
        "+ added mass and fluid Coriolis (Otter ratios)": replace(ref, added_mass=True, fluid_coriolis=True),
        "+ heave, roll, pitch only": replace(ref, heave_roll_pitch=True),
        "+ MCU at 20 Hz only": replace(ref, mcu=MCUConfig()),
        "+ current and wind only": replace(ref, weather=WeatherConfig()),
        "full twin (all on, sensor noise on)": TwinConfig(sensors=SensorConfig()),
    }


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
    ap.add_argument("--out", default="docs/stage_gap.csv")
    args = ap.parse_args()
    torch.set_num_threads(1)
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
