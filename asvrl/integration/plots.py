"""Mission figures: the trajectory over the area, like the paper's integration plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_mission", "plot_missions"]


def _draw(ax, result, mission, title: str | None = None) -> None:
    x0, y0, x1, y1 = mission.area
    ax.add_patch(__import__("matplotlib.patches", fromlist=["Rectangle"]).Rectangle(
        (x0, y0), x1 - x0, y1 - y0, fill=False, ls="--", lw=0.8, color="0.5"))  # fmt: skip
    w = mission.waypoints
    ax.plot(w[:, 0], w[:, 1], ":", color="0.6", lw=0.8)
    ax.scatter(w[:, 0], w[:, 1], marker="s", s=14, color="0.45", label="waypoints", zorder=3)
    p = result.pose
    if len(p):
        ax.plot(p[:, 0], p[:, 1], "-", color="tab:blue", lw=1.0, label="boat")
        ax.plot(p[0, 0], p[0, 1], "o", color="tab:blue", ms=5)
    det = result.goal[result.source != "waypoint"] if len(result.source) else np.zeros((0, 2))
    if len(det):
        ax.scatter(det[:, 0], det[:, 1], s=2, color="tab:orange", alpha=0.4, label="target goals", zorder=2)
    for i, path in enumerate(result.target_paths):
        if not len(path):
            continue
        caught = np.isfinite(result.capture_times[i])
        if len(path) > 1:
            ax.plot(path[:, 0], path[:, 1], "-", color="tab:green" if caught else "tab:red", lw=0.8, alpha=0.7)
        ax.scatter(*path[-1], marker="o" if caught else "x", s=22, color="tab:green" if caught else "tab:red",
                   zorder=4)  # fmt: skip
    ax.scatter([], [], marker="o", s=22, color="tab:green", label="captured")
    ax.scatter([], [], marker="x", s=22, color="tab:red", label="not captured")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.set_title(title or f"{result.mission} / {result.arbiter}: {result.captured}/{result.targets_total}, "
                 f"{result.time_s:.0f} s, {result.distance_m:.0f} m", fontsize=9)  # fmt: skip


def plot_mission(result, mission, path: str | Path) -> Path:
    """One mission's trajectory PNG."""
    return plot_missions([(result, mission)], path)


def plot_missions(pairs, path: str | Path, ncols: int | None = None) -> Path:
    """Several (result, mission) pairs side by side in one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(pairs)
    ncols = ncols or n
    nrows = (n + ncols - 1) // ncols
    fig, axes = plt.subplots(nrows, ncols, figsize=(5.0 * ncols, 3.6 * nrows), squeeze=False)
    for ax, (res, mis) in zip(axes.flat, pairs):
        _draw(ax, res, mis)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
