"""What collection order alone can buy: greedy against a planned tour with full knowledge.

    python recipes/tour_bound.py --policy runs/sweep_results/trials/rate_limited-seed*/policy.pt \
        --seeds 0 1 2 3 4 --out runs/tour_bound

1. Fits the policies' time per leg on the twin (stage 2, 01-Ideal): from a steady 0.5 m/s, the
   time until the boat's centre is within 0.3 m of a goal at 2, 4 or 7 m and bearings from 0 to
   170 deg, least squares on ``t = d / v + beta |bearing| + c`` (per policy, and pooled).
2. For every target layout of E1 and the dense-cluster scenario (the mission seeds of ``--seeds``), with
   every bottle known from the start (an oracle no arbiter has): the order the greedy tracking
   arbiter's rule gives (the cheapest next bottle by distance + 1.5 m/rad x turn), the same rule
   with the fitted turn weight, and the tour :func:`asvrl.integration.tour.plan_tour` plans with
   the fitted weight (turns at every bottle; warm-started from the greedy order), each timed by
   the fitted model. The gain of the tour over greedy bounds what ordering can save when the
   arbiter knows everything; online, with bottles found as the boat goes, it can save less.

Writes ``fit.csv``, ``bound.csv``, ``report.md`` and ``config.yaml`` under ``--out``.
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

GOAL_RANGES = (2.0, 4.0, 7.0)
GOAL_BEARINGS = (0.0, 45.0, 90.0, 135.0, 170.0, -45.0, -90.0)


def fit_leg_times(policy_path: str) -> dict:
    """Least squares of the time to come within 0.3 m of each goal on d, |bearing| and 1."""
    import numpy as np
    import torch

    from asvrl.evaluation import run_stage2
    from asvrl.evaluation.goals import goal_set

    goals = goal_set(GOAL_RANGES, GOAL_BEARINGS)  # the grid, range-major
    res = run_stage2(torch.jit.load(policy_path), "01-Ideal", goals=goals, time_limit_s=60.0)
    if len(res.trials) != len(goals):
        raise RuntimeError(f"run_stage2 gave {len(res.trials)} trials for {len(goals)} goals")
    x, y = [], []
    for trial, d, b in zip(res.trials, goals.ranges, goals.bearings_deg):
        pose = np.asarray(trial["pose"]).reshape(-1, 3)
        hit = np.flatnonzero(np.hypot(*(pose[:, :2] - np.asarray(trial["goal"]).reshape(2)).T) <= 0.3)
        if len(hit):
            x.append([d, math.radians(abs(b)), 1.0])
            y.append(hit[0] * trial["dt"])
    x, y = np.asarray(x), np.asarray(y)
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)
    rms = float(np.sqrt(np.mean((x @ coef - y) ** 2)))
    return {"policy": policy_path, "legs": len(y), "of": len(goals), "s_per_m": float(coef[0]),
            "s_per_rad": float(coef[1]), "s_per_leg": float(coef[2]), "rms_s": rms}  # fmt: skip


def greedy_order(points, start, heading: float, turn_radius: float) -> list[int]:
    """The tracking arbiter's rule with every bottle known: the cheapest next one, repeatedly."""
    import numpy as np

    from asvrl.geometry import wrap_angle

    left, p, h, order = list(range(len(points))), np.asarray(start, float), heading, []
    while left:
        q = points[left]
        ang = np.arctan2(q[:, 1] - p[1], q[:, 0] - p[0])
        i = int(np.argmin(np.hypot(*(q - p).T) + turn_radius * np.abs(wrap_angle(ang - h))))
        h, p = float(ang[i]), q[i]
        order.append(left.pop(i))
    return order


def bound_rows(missions: list[tuple[int, object]], fit: dict) -> list[dict]:
    """One row per (seed, mission): the three orders' times under the fitted leg-time model."""
    from asvrl.integration.tour import TourCosts, plan_tour

    v, beta, c = 1.0 / fit["s_per_m"], fit["s_per_rad"], fit["s_per_leg"]
    rows = []
    for seed, m in missions:
        q, start, head = m.targets, m.start_pose[:2], m.start_pose[2]
        model, n = TourCosts(start, head, q, None, beta * v), len(q)  # metres: d + (beta v) |turn|

        def seconds(order, model=model, n=n):
            return model.cost(order) / v + c * n

        g15 = greedy_order(q, start, head, 1.5)
        gfit = greedy_order(q, start, head, beta * v)
        tour, _ = plan_tour(model, exact_max=0, initial=min((g15, gfit), key=seconds))
        t15, tfit, tt = seconds(g15), seconds(gfit), seconds(tour)
        rows.append({"mission": m.name, "seed": seed, "bottles": len(q), "greedy_s": round(t15, 1),
                     "greedy_fitted_turn_s": round(tfit, 1), "tour_s": round(tt, 1),
                     "gain_vs_greedy_pct": round(100 * (1 - tt / t15), 2),
                     "gain_vs_greedy_fitted_pct": round(100 * (1 - tt / tfit), 2)})  # fmt: skip
    return rows


def _write_csv(rows: list[dict], path: Path) -> None:
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def main(argv: list[str] | None = None) -> Path:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", nargs="+", required=True, help="TorchScript policy.pt files (one per training seed)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4], help="target layouts (mission seeds) of E1 and of the cluster scenario")
    ap.add_argument("--out", default="runs/tour_bound")
    args = ap.parse_args(argv)
    if min(args.seeds) < 0:
        ap.error("--seeds must be >= 0")
    for p in args.policy:
        if not Path(p).is_file():
            ap.error(f"policy not found: {p}")
    import statistics

    import torch

    from asvrl.integration.experiments import cluster_mission, e1_mission
    from asvrl.spec.io import save_yaml

    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fits = [fit_leg_times(p) for p in args.policy]
    pooled = {k: statistics.fmean(f[k] for f in fits) for k in ("s_per_m", "s_per_rad", "s_per_leg", "rms_s")}
    _write_csv(fits + [{"policy": "mean", "legs": sum(f["legs"] for f in fits), "of": sum(f["of"] for f in fits),
                        **pooled}], out / "fit.csv")  # fmt: skip
    missions = [(seed, make(seed)) for seed in args.seeds for make in (e1_mission, cluster_mission)]
    rows = bound_rows(missions, pooled)
    _write_csv(rows, out / "bound.csv")
    save_yaml({"policy": args.policy, "seeds": args.seeds, "goal_ranges": list(GOAL_RANGES),
               "goal_bearings_deg": list(GOAL_BEARINGS), "greedy_turn_radius": 1.5}, out / "config.yaml")  # fmt: skip
    lines = ["# What collection order alone can buy (every bottle known)", "",
             f"Leg-time model, mean of {len(fits)} policies: {pooled['s_per_m']:.3f} s/m "
             f"({1 / pooled['s_per_m']:.2f} m/s), {pooled['s_per_rad']:.2f} s/rad of bearing, {pooled['s_per_leg']:.2f} s "
             f"per leg (rms {pooled['rms_s']:.2f} s).", "",
             "| mission | seed | bottles | greedy [s] | greedy, fitted turn [s] | tour [s] | gain vs greedy | vs greedy, fitted |",
             "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    lines += [f"| {r['mission']} | {r['seed']} | {r['bottles']} | {r['greedy_s']:.0f} | {r['greedy_fitted_turn_s']:.0f} | "
              f"{r['tour_s']:.0f} | {r['gain_vs_greedy_pct']:.1f} % | {r['gain_vs_greedy_fitted_pct']:.1f} % |" for r in rows]  # fmt: skip
    (out / "report.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return out


if __name__ == "__main__":
    main()
