"""A scripted start: drive the stage-1 boat to goals with a line-of-sight controller and plot it
(the main job is `make demo`, `asvrl reproduce`).

A line-of-sight controller (surge command from distance, differential from bearing) runs in a
batched ``ASVEnv`` on a ring of goals; the trajectories go to ``runs/demo/trajectories.png``.

    python recipes/demo.py [--out runs/demo] [--seed 0]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import torch  # noqa: E402

from asvrl.envs import ASVEnv  # noqa: E402


def line_of_sight(obs: torch.Tensor) -> torch.Tensor:
    """Scripted controller: forward thrust scaled by cos(beta), differential by beta."""
    beta = torch.atan2(obs[:, 6], obs[:, 5])
    fwd = 0.55 + 0.3 * torch.tanh(obs[:, 7] - 1.0) * obs[:, 5].clamp_min(0)
    turn = 0.8 * torch.tanh(2.0 * beta)
    return torch.stack((fwd - turn, fwd + turn), -1).clamp(-1, 1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/demo")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    angles = torch.linspace(-math.pi, math.pi, 9)[:-1]
    n = len(angles)
    goals = torch.stack((6 * torch.cos(angles), 6 * torch.sin(angles)), -1)
    env = ASVEnv(num_envs=n, seed=args.seed)
    env.set_reset_state(pose=torch.zeros(n, 3), velocity=torch.zeros(n, 3), goal=goals)
    td = env.reset()
    path, done = [td["pose"][:, :2].clone()], torch.zeros(n, dtype=torch.bool)
    for _ in range(300):
        td["action"] = line_of_sight(td["observation"])
        td = env.step(td)["next"]
        done |= td["done"].squeeze(-1)
        path.append(torch.where(done.unsqueeze(-1), path[-1], td["pose"][:, :2]))
        if done.all():
            break
    path = torch.stack(path).numpy()
    fig, ax = plt.subplots(figsize=(6, 6))
    for i in range(n):
        ax.plot(path[:, i, 0], path[:, i, 1], lw=1.5)
        ax.plot(*goals[i].numpy(), "kx")
    ax.plot(0, 0, "ko")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"Scripted line-of-sight controller, stage 1 ({int(done.sum())}/{n} goals reached)")
    fig.savefig(out / "trajectories.png", dpi=120, bbox_inches="tight")
    print(f"{int(done.sum())}/{n} goals reached; plot written to {out / 'trajectories.png'}")


if __name__ == "__main__":
    main()
