"""Tables and figures of search-and-capture runs, beside the paper's integration table."""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from pathlib import Path

import numpy as np

from asvrl.integration.mission import FAILURE_MODES

__all__ = ["PAPER_INTEGRATION_PATH", "load_paper_integration", "summarize_runs", "write_runs_csv", "runs_table", "speed_table",
           "plot_perception", "perception_stats"]  # fmt: skip

PAPER_INTEGRATION_PATH = Path(__file__).with_name("data") / "paper_integration_runs.csv"

_NUM = ("bottles", "captured_autonomous", "captured_manual", "time_autonomous_s", "total_distance_m", *FAILURE_MODES,
        "replans", "replan_ms_mean", "replan_ms_max", "wall_s")  # fmt: skip


def load_paper_integration() -> list[dict]:
    """The paper's run-level integration table (``table-integration-runs.csv``)."""
    with PAPER_INTEGRATION_PATH.open() as f:
        return list(csv.DictReader(f))


def write_runs_csv(rows: list[dict], path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    return path


def summarize_runs(rows: list[dict]) -> list[dict]:
    """Per (group, arbiter): the number of runs and mean / std (over seeds) of each number."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        groups[(r["group"], r["arbiter"], r["perception"])].append(r)
    out = []
    for (g, a, p), rs in groups.items():
        s = {"group": g, "arbiter": a, "perception": p, "runs": len(rs)}
        for k in _NUM:
            vals = np.array([float(r[k]) for r in rs if r.get(k) not in (None, "")], dtype=float)
            if len(vals):
                s[k] = float(vals.mean())
                s[k + "_std"] = float(vals.std(ddof=1)) if len(vals) > 1 else 0.0
        out.append(s)
    return out


def _paper_ref(group: str) -> str:
    """The paper's figures for the experiment a group name belongs to."""
    exp, _, area = group.partition("-")
    grid = area.capitalize() if area else "Large"
    rows = [r for r in load_paper_integration() if r["group"].startswith(exp) and r["grid"] == grid]
    if not rows:
        return "–"
    parts = []
    for typ in ("Gazebo", "Field"):
        sel = [r for r in rows if r["type"] == typ]
        if sel:
            b = sum(int(r["bottles"]) for r in sel)
            c = sum(int(r["captured_autonomous"]) for r in sel)
            t = np.mean([float(r["time_autonomous_s"]) for r in sel])
            d = np.mean([float(r["total_distance_m"]) for r in sel])
            parts.append(f"{typ}: {c}/{b}, {t:.0f} s, {d:.0f} m" + (f" ({len(sel)} runs)" if len(sel) > 1 else ""))
    return "; ".join(parts)


def runs_table(summary: list[dict]) -> str:
    """A markdown table: captures, time, distance and failure modes (mean ± std over seeds)."""

    def ms(s, k, fmt):
        if k not in s:
            return "–"
        m, sd = s[k], s.get(k + "_std", 0.0)
        return f"{m:{fmt}}" if s["runs"] == 1 else f"{m:{fmt}} ± {sd:{fmt}}"

    head = ("| experiment | arbiter | perception | runs | captured / bottles | time [s] | distance [m] | goal switches "
            "| lost at FOV edge | left eligible region | left area | never captured | near misses | paper |")  # fmt: skip
    lines = [head, "|" + "---|" * 14]
    for s in summary:
        lines.append(
            f"| {s['group']} | {s['arbiter']} | {s['perception']} | {s['runs']} | "
            f"{ms(s, 'captured_autonomous', '.1f')} / {s['bottles']:.0f} | {ms(s, 'time_autonomous_s', '.0f')} | "
            f"{ms(s, 'total_distance_m', '.0f')} | " + " | ".join(ms(s, k, ".1f") for k in FAILURE_MODES) +
            f" | {_paper_ref(s['group'])} |"
        )  # fmt: skip
    return "\n".join(lines)


def speed_table(summary: list[dict]) -> str:
    """A markdown table of the runs' wall time and the planner's time per re-plan (where it plans)."""

    def ms(s, k, fmt):
        return "–" if k not in s else f"{s[k]:{fmt}} ± {s.get(k + '_std', 0.0):{fmt}}"

    lines = ["| experiment | arbiter | runs | mission time [s] | wall time [s] | re-plans | ms per re-plan (mean) | ms per re-plan (largest) |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for s in summary:
        lines.append(f"| {s['group']} | {s['arbiter']} | {s['runs']} | {ms(s, 'time_autonomous_s', '.0f')} | "
                     f"{ms(s, 'wall_s', '.1f')} | {ms(s, 'replans', '.0f')} | {ms(s, 'replan_ms_mean', '.2f')} | "
                     f"{ms(s, 'replan_ms_max', '.1f')} |")  # fmt: skip
    return "\n".join(lines)


def perception_stats(results, bins=(0, 2, 4, 6, 8, 10, 12, 15)) -> list[dict]:
    """Detection rate (per target inside the image) and projection error against range bins."""
    frames = np.concatenate([r.frames for r in results if len(r.frames)] or [np.zeros((0, 4))])
    dets = np.concatenate([r.detections for r in results if len(r.detections)] or [np.zeros((0, 6))])
    out = []
    for lo, hi in zip(bins[:-1], bins[1:]):
        f = frames[(frames[:, 2] >= lo) & (frames[:, 2] < hi)]
        d = dets[(dets[:, 1] >= 0) & (dets[:, 2] >= lo) & (dets[:, 2] < hi)]
        out.append({"range_m": f"{lo}-{hi}", "frames": len(f), "detection_rate": float(f[:, 3].mean()) if len(f) else math.nan,
                    "detections": len(d), "error_median_m": float(np.median(d[:, 3])) if len(d) else math.nan,
                    "error_p90_m": float(np.quantile(d[:, 3], 0.9)) if len(d) else math.nan})  # fmt: skip
    out.append({"range_m": "false detections", "frames": 0, "detection_rate": math.nan,
                "detections": int((dets[:, 1] < 0).sum()), "error_median_m": math.nan, "error_p90_m": math.nan})  # fmt: skip
    return out


def plot_perception(stats: list[dict], path: str | Path) -> Path:
    """Detection rate and projection error against range."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [s for s in stats if s["range_m"] != "false detections"]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.2))
    ax[0].bar(x, [s["detection_rate"] for s in rows], color="tab:blue")
    ax[0].set_ylabel("detection rate")
    ax[0].set_ylim(0, 1.05)
    ax[1].plot(x, [s["error_median_m"] for s in rows], "o-", label="median")
    ax[1].plot(x, [s["error_p90_m"] for s in rows], "s--", label="90th percentile")
    ax[1].set_ylabel("projection error [m]")
    ax[1].legend(fontsize=8)
    for a in ax:
        a.set_xticks(x, [s["range_m"] for s in rows], fontsize=8)
        a.set_xlabel("range [m]")
        a.grid(alpha=0.3)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
