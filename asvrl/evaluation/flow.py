"""Capture in water current and wind: a speed x direction grid of steady currents in both stages,
the per-seed aggregation, and the polar plot of success and final distance.

A grid cell is an unregistered :class:`~asvrl.spec.conditions.Condition` with a steady
:class:`~asvrl.spec.conditions.FlowSpec` (the rate-limited boat otherwise ideal), so both stage runners
read the same data. Directions are where the water flows toward, relative to the trials' start
heading (0: with the boat, 90: to its port side, 180: against it).
"""

from __future__ import annotations

import math
import os
import statistics
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import lru_cache
from multiprocessing import get_context
from pathlib import Path

from tqdm.auto import tqdm

from asvrl.spec.conditions import Condition, FlowSpec, get_condition

__all__ = ["FLOW_METRICS", "TWIN_VARIANTS", "FlowJob", "flow_grid", "jobs_for", "run_flow_jobs", "aggregate", "plot_flow_polar"]

#: the per-condition means a job returns (NE is the 20 Hz equivalent, as in the ablation)
FLOW_METRICS = ("NT", "NE_20Hz", "ER", "FD", "PD", "SR")


def flow_grid(speeds: Sequence[float] = (0.1, 0.2, 0.3), directions_deg: Sequence[float] = tuple(range(0, 360, 45)),
              wind: float = 0.0, wind_toward_deg: float = 0.0) -> list[Condition]:  # fmt: skip
    """One steady-current condition per (speed, direction), named ``cur0.30@090``."""
    out = []
    for s in speeds:
        for d in directions_deg:
            if not (math.isfinite(s) and s >= 0 and math.isfinite(d)):
                raise ValueError(f"grid speeds must be >= 0 and directions finite, got {s}, {d}")
            out.append(Condition(f"cur{s:.2f}@{d % 360:03.0f}", "environment", f"steady {s} m/s current toward {d} deg",
                                 flow=FlowSpec.steady(s, float(d), wind, wind_toward_deg)))  # fmt: skip
    return out


#: the stage-2 twin variants a study can run: the default twin (no added mass: the identified
#: damping already holds the boat's hydrodynamics), and the twin with Fossen's Otter added mass
TWIN_VARIANTS = ("full", "otter-added-mass")


@dataclass(frozen=True)
class FlowJob:
    """One (policy, stage, condition) evaluation on the 15 paper goals (``twin``: the stage-2 variant)."""

    group: str
    seed: int
    policy: str
    stage: int
    condition: Condition
    twin: str = "full"

    @property
    def stage_label(self) -> str:
        """``"1"``, ``"2"`` or ``"2, otter-added-mass"``."""
        return str(self.stage) if self.stage == 1 or self.twin == "full" else f"2, {self.twin}"


@lru_cache(maxsize=16)
def _load(path: str):
    import torch

    return torch.jit.load(path)


def _mean(values: list[float]) -> float:
    """The mean over the finite values (NaN when none is)."""
    v = [x for x in values if math.isfinite(x)]
    return statistics.fmean(v) if v else math.nan


def _run(job: FlowJob) -> dict:
    from asvrl.evaluation.stage1 import run_stage1
    from asvrl.evaluation.stage2 import run_stage2

    if job.stage == 1:
        m = run_stage1(_load(job.policy), job.condition).metrics
    else:
        from asvrl.envs.twin import TwinConfig

        base = TwinConfig(added_mass=True) if job.twin == "otter-added-mass" else None
        m = run_stage2(_load(job.policy), job.condition, base_config=base).metrics
    c = job.condition
    f = c.flow or FlowSpec()
    row = {"group": job.group, "seed": job.seed, "stage": job.stage_label, "condition": c.name,
           "current_speed": f.current_speed[0], "current_toward_deg": f.current_direction_deg[0],
           "wind_speed": f.wind_speed[0], "wind_toward_deg": f.wind_direction_deg[0]}  # fmt: skip
    # ER is NaN for a goal that was never crossed (a failure in SR): the mean over the goals that were,
    # as the ablation's (NaN when none was)
    row.update({k: _mean(m[k].float().tolist()) for k in FLOW_METRICS})
    row["FD_max"] = float(m["FD"].max())
    return row


def _init_worker() -> None:
    import torch

    torch.set_num_threads(1)


def run_flow_jobs(jobs: Sequence[FlowJob], workers: int = 1, progress: bool = True) -> list[dict]:
    """Runs the jobs (in ``workers`` processes when > 1) with a progress bar; rows in job order."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    for j in jobs:
        if j.stage not in (1, 2):
            raise ValueError(f"stage must be 1 or 2, got {j.stage}")
        if j.twin not in TWIN_VARIANTS:
            raise ValueError(f"twin must be one of {TWIN_VARIANTS}, got {j.twin!r}")
        if not os.path.exists(j.policy):
            raise FileNotFoundError(f"policy {j.policy} of group {j.group!r} does not exist")
    bar = tqdm(total=len(jobs), desc="flow study", disable=not progress)
    rows: list[dict] = []
    if workers == 1:
        for j in jobs:
            rows.append(_run(j))
            bar.update()
    else:
        with ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=_init_worker) as ex:
            for row in ex.map(_run, jobs, chunksize=4):
                rows.append(row)
                bar.update()
    bar.close()
    return rows


def aggregate(rows: Sequence[dict], keys: Sequence[str] = ("group", "stage", "condition")) -> list[dict]:
    """Mean, std, min and max over seeds of every metric, per ``keys``, in first-seen order; over the
    seeds where the metric is defined (ER: some goal crossed), NaN where none is."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    out = []
    for key, rs in groups.items():
        row = dict(zip(keys, key))
        for k in ("current_speed", "current_toward_deg", "wind_speed", "wind_toward_deg"):
            row[k] = rs[0][k]
        row["seeds"] = len(rs)
        for m in (*FLOW_METRICS, "FD_max"):
            vals = [r[m] for r in rs if math.isfinite(r[m])]  # a seed whose goals all left ER undefined: none
            row[f"{m}_mean"] = statistics.fmean(vals) if vals else math.nan
            row[f"{m}_std"] = statistics.stdev(vals) if len(vals) > 1 else (0.0 if vals else math.nan)
            row[f"{m}_min"] = min(vals) if vals else math.nan
            row[f"{m}_max"] = max(vals) if vals else math.nan
        out.append(row)
    return out


def plot_flow_polar(summary: Sequence[dict], path: str | Path, groups: Sequence[str] | None = None,
                    colors: Sequence[str] = ("tab:red", "tab:blue", "tab:green", "tab:purple")) -> None:  # fmt: skip
    """SR and mean FD against current direction (angle) for each speed (line style) and policy group
    (colour), one column per stage label; the band is the min-max over seeds."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    grid = [r for r in summary if r["condition"].startswith("cur")]
    groups = list(groups or dict.fromkeys(r["group"] for r in grid))
    stages = sorted({r["stage"] for r in grid})
    speeds = sorted({r["current_speed"] for r in grid})
    styles = ["-", "--", ":", "-."]
    fig, axes = plt.subplots(2, len(stages), subplot_kw={"projection": "polar"}, figsize=(5.2 * len(stages), 10),
                             squeeze=False)  # fmt: skip
    for col, stage in enumerate(stages):
        for row_i, (metric, label) in enumerate((("SR", "success rate"), ("FD", "mean final distance [m]"))):
            ax = axes[row_i][col]
            for gi, g in enumerate(groups):
                for si, s in enumerate(speeds):
                    rs = sorted((r for r in grid if r["group"] == g and r["stage"] == stage and r["current_speed"] == s),
                                key=lambda r: r["current_toward_deg"])  # fmt: skip
                    if not rs:
                        continue
                    th = np.radians([r["current_toward_deg"] for r in rs] + [rs[0]["current_toward_deg"]])
                    mean = [r[f"{metric}_mean"] for r in rs] + [rs[0][f"{metric}_mean"]]
                    lo = [r[f"{metric}_min"] for r in rs] + [rs[0][f"{metric}_min"]]
                    hi = [r[f"{metric}_max"] for r in rs] + [rs[0][f"{metric}_max"]]
                    c = colors[gi % len(colors)]
                    ax.plot(th, mean, styles[si % len(styles)], color=c, label=f"{g}, {s:.2f} m/s")
                    ax.fill_between(th, lo, hi, color=c, alpha=0.08)
            if metric == "SR":
                ax.set_ylim(0, 1.05)
            ax.set_theta_zero_location("N")  # the start heading points up
            ax.set_title(f"stage {stage}: {label}", pad=14)
    axes[0][0].legend(loc="upper left", bbox_to_anchor=(-0.25, 1.18), fontsize=8)
    fig.text(0.5, 0.01, "angle: direction the current flows toward, relative to the start heading (up); "
             "counter-clockwise = to port", ha="center", fontsize=9)  # fmt: skip
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def jobs_for(groups: dict[str, Sequence[str]], conditions: Sequence[Condition | str], stages: Sequence[int] = (1, 2),
             twins: Sequence[str] = ("full",)) -> list[FlowJob]:  # fmt: skip
    """Every (group, seed, stage, condition) job; ``groups`` maps a label to its policy files (one per
    seed); stage 2 runs once per twin variant of ``twins``."""
    conds = [get_condition(c) for c in conditions]
    variants = [(1, "full")] * (1 in stages) + [(2, t) for t in twins] * (2 in stages)
    return [FlowJob(g, i, str(p), s, c, t) for g, paths in groups.items() for i, p in enumerate(paths)
            for s, t in variants for c in conds]  # fmt: skip
