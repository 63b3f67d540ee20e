"""RESULTS.md's obstacle block: the obstacle-aware policy against the classical baseline on held-out
layouts, per seed (``obstacles/rows.csv``, written by ``recipes/obstacle_study.py``)."""

from __future__ import annotations

import json
from pathlib import Path

from pipeline.common import _rows

#: the issue's targets, stage 1 (per seed): captures and collisions on the held-out layouts, bottles by a wall
TARGET_SR, TARGET_COLLISION, TARGET_NEAR_WALL = 0.95, 0.01, 0.9


def _f(r: dict, k: str) -> float:
    return float(r[k]) if r.get(k) not in (None, "") else float("nan")


def _cell(vals: list[float], worst, digits: int = 3) -> str:
    """mean (worst seed) over the seeds ("–" where there is nothing to measure: no obstacle, no clearance)."""
    vals = [v for v in vals if v == v]
    if not vals:
        return "–"
    mean = sum(vals) / len(vals)
    return f"{mean:.{digits}f}" if len(vals) == 1 else f"{mean:.{digits}f} (worst {worst(vals):.{digits}f})"


def obstacles(docs: Path) -> tuple[list[str], Path]:
    """Held-out layouts per controller and condition; the policy per seed against the targets; the open-water check."""
    rows = _rows(docs / "obstacles" / "rows.csv")
    cfg = json.loads((docs / "obstacles" / "config.json").read_text())
    seeds = sorted({int(r["seed"]) for r in rows if r["controller"] == "policy"})
    pol = [r for r in rows if r["controller"] == "policy"]
    n_lay = next(int(r["trials"]) for r in rows if r["set"] == "layouts")
    lines = [f"Stage 1, {cfg['layouts']} held-out layouts × the 15 paper goals ({n_lay} trials per cell; layout seed "
             f"{cfg['layout_seed']}); the policy: `train-obstacles`, `--preset fast`, {cfg['iterations']} iterations, "
             f"{len(seeds)} seeds (mean, and the worst seed); the classical controllers are deterministic (one run). "
             "*captured*: the bottle entered the net before the first crossing without touching anything; *SR*: the "
             "paper's (within 0.15 m at the crossing, no collision).", "",
             "| controller | trial set | captured | SR | collision rate | min clearance [m] | NT [s/m] |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    ctrls = [c for c in dict.fromkeys(r["controller"] for r in rows) if c != "plain policy"]

    def line(ctrl: str, cond: str, subset: str, label: str) -> None:
        rs = [r for r in rows if r["controller"] == ctrl and r["condition"] == cond and r["set"] == subset]
        if rs:
            lines.append(f"| {ctrl} | {label} | {_cell([_f(r, 'captured') for r in rs], min)} | "
                         f"{_cell([_f(r, 'SR') for r in rs], min)} | {_cell([_f(r, 'collision') for r in rs], max)} | "
                         f"{_cell([_f(r, 'min_clearance') for r in rs], min, 2)} | {_cell([_f(r, 'NT') for r in rs], max, 2)} |")  # fmt: skip

    for ctrl in ctrls:
        for subset, label in (("layouts", "held-out layouts"), ("near-wall", "bottle <= 1.5 m from the quay"),
                              ("open water", "open water")):  # fmt: skip
            line(ctrl, "O1-Beams", subset, label)
    lines += ["", "The range sensor's disturbances (held-out layouts):", "",
              "| controller | condition | captured | SR | collision rate | min clearance [m] | NT [s/m] |",
              "|---|---|---|---|---|---|---|"]  # fmt: skip
    for ctrl in ctrls[:2]:
        for cond in dict.fromkeys(r["condition"] for r in rows if r["controller"] == ctrl and r["condition"] != "O1-Beams"):
            line(ctrl, cond, "layouts", cond)
    # per seed, against the targets
    lines += ["", "| seed | captured (O1, layouts) | collision rate | captured by a wall (<= 1.5 m) | open water: paper SR, "
              "NT against the plain policy | meets the targets |", "|---|---|---|---|---|---|"]  # fmt: skip
    met = 0
    for s in seeds:
        get = lambda c, st, who="policy", s=s: next((r for r in rows if r["controller"] == who and int(r["seed"]) == s  # noqa: E731
                                                 and r["condition"] == c and r["set"] == st), None)  # fmt: skip
        lay, wall, water, plain = get("O1-Beams", "layouts"), get("O1-Beams", "near-wall"), get("O1-Beams", "open water"), \
            get("01-Ideal", "open water", "plain policy")  # fmt: skip
        ratio = _f(water, "NT") / _f(plain, "NT") if water and plain else float("nan")
        ok = (_f(lay, "captured") >= TARGET_SR and _f(lay, "collision") <= TARGET_COLLISION
              and _f(wall, "captured") >= TARGET_NEAR_WALL and _f(water, "SR") == 1.0 and ratio <= 1.1)  # fmt: skip
        met += ok
        lines.append(f"| {s} | {_f(lay, 'captured'):.3f} | {_f(lay, 'collision'):.3f} | {_f(wall, 'captured'):.3f} | "
                     f"{_f(water, 'SR'):.2f}, {ratio:.2f} × | {'yes' if ok else 'no'} |")
    best_classical = min((r for r in rows if r["controller"] == "LOS + gap filter" and r["condition"] == "O1-Beams"
                          and r["set"] == "layouts"), key=lambda r: _f(r, "collision"))  # fmt: skip
    mean = lambda k: sum(_f(r, k) for r in pol if r["condition"] == "O1-Beams" and r["set"] == "layouts") / len(seeds)  # noqa: E731
    lines += ["", f"{met} of {len(seeds)} seeds meet the targets (captured ≥ {TARGET_SR}, collisions ≤ "
              f"{TARGET_COLLISION:.0%}, ≥ {TARGET_NEAR_WALL} captured by a wall, the 15 open-water goals with NT within "
              f"10 % of the plain policy's). Against the gap-filter baseline on the same trials (O1): collisions "
              f"{mean('collision'):.3f} against {_f(best_classical, 'collision'):.3f}, NT {mean('NT'):.2f} against "
              f"{_f(best_classical, 'NT'):.2f} s/m."]  # fmt: skip
    return lines, docs / "obstacles" / "provenance.yaml"


def obstacles_stage2(docs: Path) -> tuple[list[str], Path]:
    """Both stages on the same drawn layouts: per controller and stage, the seeds' mean and worst."""
    rows = _rows(docs / "obstacles_stage2" / "rows.csv")
    n = int(rows[0]["trials"])
    seeds = sorted({int(r["seed"]) for r in rows if r["controller"] == "policy"})
    lines = [f"The same {n} trials in both stages (a layout drawn per trial around its goal, O1-Beams): stage 1's "
             "batched env with its beams, stage 2's twin with its own hull collision check and its own lidar (360 "
             "beams at 10 Hz, 2 cm noise, 1 % dropouts, 50 ms latency) read through the boat's scan-to-beams path. "
             f"The policy: {len(seeds)} seed{'s' if len(seeds) != 1 else ''} (mean, and the worst seed).", "",
             "| controller | stage | captured | SR | collision rate | min clearance [m] | NT [s/m] |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for ctrl in dict.fromkeys(r["controller"] for r in rows):
        for stage in ("1", "2"):
            rs = [r for r in rows if r["controller"] == ctrl and r["stage"] == stage]
            lines.append(f"| {ctrl} | {stage} | {_cell([_f(r, 'captured') for r in rs], min)} | "
                         f"{_cell([_f(r, 'SR') for r in rs], min)} | {_cell([_f(r, 'collision') for r in rs], max)} | "
                         f"{_cell([_f(r, 'min_clearance') for r in rs], min, 2)} | {_cell([_f(r, 'NT') for r in rs], max, 2)} |")  # fmt: skip
    gap = [abs(_f(a, "captured") - _f(b, "captured")) for s in seeds
           for a in rows if a["controller"] == "policy" and int(a["seed"]) == s and a["stage"] == "1"
           for b in rows if b["controller"] == "policy" and int(b["seed"]) == s and b["stage"] == "2"]  # fmt: skip
    if gap:
        lines += ["", f"The stage gap in captures, per seed: {', '.join(f'{g:.3f}' for g in gap)} (largest {max(gap):.3f})."]
    return lines, docs / "obstacles_stage2" / "provenance.yaml"


def readme_obstacles(docs: Path) -> tuple[list[str], Path]:
    """The README's bullet: the policy against the classical baseline on the held-out layouts (O1)."""
    rows = _rows(docs / "obstacles" / "rows.csv")
    pol = [r for r in rows if r["controller"] == "policy" and r["condition"] == "O1-Beams" and r["set"] == "layouts"]
    gap = next(r for r in rows if r["controller"] == "LOS + gap filter" and r["condition"] == "O1-Beams" and r["set"] == "layouts")
    cap, col = [_f(r, "captured") for r in pol], [_f(r, "collision") for r in pol]
    met = sum(c >= TARGET_SR and k <= TARGET_COLLISION for c, k in zip(cap, col))
    lines = [f"- Obstacles (beyond the paper, stage 1): on {int(gap['trials'])} held-out trials (random quays, buoys and "
             f"moored boats around the 15 paper goals) the obstacle-aware policy ({len(pol)} seeds, 32 range beams) nets "
             f"{sum(cap) / len(cap):.2f} of the bottles (worst seed {min(cap):.2f}) with a collision rate of "
             f"{sum(col) / len(col):.3f} (worst {max(col):.3f}), against the line-of-sight baseline with a gap filter on "
             f"the same beams: {_f(gap, 'captured'):.2f} and {_f(gap, 'collision'):.3f}; {met} of {len(pol)} seeds meet "
             f"the targets (≥ {TARGET_SR} netted, ≤ {TARGET_COLLISION:.0%} collisions)."]  # fmt: skip
    return lines, docs / "obstacles" / "provenance.yaml"


OBSTACLE_SECTIONS = {"obstacles": obstacles, "obstacles-stage2": obstacles_stage2}
