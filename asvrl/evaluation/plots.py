"""Figures of the ablation: first-approach trajectories, metric bars beside the paper, worst commands."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

__all__ = ["plot_trajectories", "plot_metric_bars", "plot_worst_commands"]


def plot_trajectories(rows: list[dict], path: Path, stage: int) -> None:
    """Paths up to the first crossing, one panel per condition (like the paper's path figure)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    conds = list(dict.fromkeys(r["condition"] for r in rows if r["stage"] == stage))
    cols = 5
    nrow = math.ceil(len(conds) / cols)
    fig, axes = plt.subplots(nrow, cols, figsize=(3.2 * cols, 3.0 * nrow), squeeze=False)
    for ax, c in zip(axes.flat, conds):
        for r in rows:
            if r["stage"] != stage or r["condition"] != c:
                continue
            tr = r["_traj"]
            n = int(tr["metrics"]["steps"][0])
            p = tr["pose"][0, :n].numpy()
            start = p[0]
            cs, sn = math.cos(-start[2]), math.sin(-start[2])
            rel = (p[:, :2] - start[:2]) @ np.array([[cs, sn], [-sn, cs]])
            g = (tr["goal"][0].numpy() - start[:2]) @ np.array([[cs, sn], [-sn, cs]])
            ax.plot(rel[:, 0], rel[:, 1], lw=1, color="tab:red" if r["SR"] < 1 else "tab:blue")
            ax.plot(*g, "kx", ms=4)
        ax.set_title(c, fontsize=9)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(conds):]:
        ax.axis("off")
    fig.suptitle(f"Stage {stage}: first approaches (red: miss)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_metric_bars(summary: list[dict], path: Path, paper: dict | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ms = ("NT", "NE", "ER", "FD", "PD", "SR")
    names = [r["experiment"] for r in summary]
    x = np.arange(len(names))
    fig, axes = plt.subplots(len(ms), 1, figsize=(12, 2.1 * len(ms)), sharex=True)
    from asvrl.evaluation.metrics import PAPER_COLUMNS

    for ax, m in zip(axes, ms):
        key = PAPER_COLUMNS[m]  # what stands for the paper's metric: NE at 20 Hz, PD as the excess path
        ax.bar(x - 0.3, [r[f"s1_{key}"] for r in summary], 0.2, label="ours stage 1")
        ax.bar(x - 0.1, [r[f"s2_{key}"] for r in summary], 0.2, label="ours stage 2")
        if paper:
            ax.bar(x + 0.1, [paper.get(n, {}).get(f"sim_{m}", np.nan) for n in names], 0.2, label="paper sim")
            ax.bar(x + 0.3, [paper.get(n, {}).get(f"field_{m}", np.nan) for n in names], 0.2, label="paper field")
        ax.set_ylabel(m if key == m else f"{m}\n(ours: {key})", fontsize=8 if key != m else None)
    axes[0].legend(ncol=4, fontsize=8)
    axes[-1].set_xticks(x, names, rotation=45, ha="right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_worst_commands(rows: list[dict], path: Path) -> dict:
    """Thruster commands of the worst trial (largest excess rotation); returns that row."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    worst = max(rows, key=lambda r: r["ER"] if math.isfinite(r["ER"]) else -math.inf)  # never-crossing: NaN
    tr = worst["_traj"]
    n = int(tr["metrics"]["steps"][0])
    t = np.arange(n) * tr["dt"]
    fig, ax = plt.subplots(figsize=(8, 3))
    ax.plot(t, tr["command"][0, :n, 0].numpy(), label="left (policy)")
    ax.plot(t, tr["command"][0, :n, 1].numpy(), label="right (policy)")
    ax.plot(t, tr["applied_command"][0, :n, 0].numpy(), ":", label="left (applied)")
    ax.plot(t, tr["applied_command"][0, :n, 1].numpy(), "--", label="right (applied: LoE, rate limit / MCU)")
    ax.set_xlabel("time since goal [s]")
    ax.set_ylabel("command")
    ax.set_title(f"Worst trial: stage {worst['stage']} {worst['condition']} {worst['goal_range']:g} m "
                 f"{worst['goal_bearing_deg']:+g} deg (ER {worst['ER']:.2f} rad)")  # fmt: skip
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return worst


def plot_replay(trial: dict, path: Path, title: str = "", success_radius: float = 0.15) -> None:
    """One trial as a figure: the path in the world frame (x east, y north, metres, equal axes)
    with the start, the goal and its success circle, and the commands over time (left, right,
    what the policy asked; what the thrusters got when the trial holds ``applied_command``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pose = np.asarray(trial["pose"]).reshape(-1, 3)
    goal = np.asarray(trial["goal"]).reshape(-1, 2)[0]
    dt = float(np.asarray(trial.get("dt", 0.1)).reshape(-1)[0])
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    a.plot(pose[:, 0], pose[:, 1], color="tab:blue", lw=1.5, label="boat (true position)")
    a.plot(*pose[0, :2], "o", color="tab:blue", ms=5, label="start")
    a.add_patch(plt.Circle(tuple(goal), success_radius, fill=False, color="tab:red"))
    a.plot(*goal, "x", color="tab:red", ms=8, label=f"goal ({success_radius:g} m circle)")
    a.set_xlabel("x (east) [m]")
    a.set_ylabel("y (north) [m]")
    a.set_aspect("equal", adjustable="datalim")
    a.grid(alpha=0.3)
    a.legend(fontsize=8, loc="best")
    for key, style in (("command", "-"), ("applied_command", ":")):
        if key in trial:
            c = np.asarray(trial[key]).reshape(-1, 2)
            t = dt * np.arange(len(c))
            b.plot(t, c[:, 0], style, color="tab:green", label=f"left ({key.replace('_', ' ')})")
            b.plot(t, c[:, 1], style, color="tab:purple", label=f"right ({key.replace('_', ' ')})")
    b.set_xlabel("time [s]")
    b.set_ylabel("thruster command [-1, 1]")
    b.set_ylim(-1.05, 1.05)
    b.grid(alpha=0.3)
    b.legend(fontsize=8, loc="best")
    fig.suptitle(title)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
