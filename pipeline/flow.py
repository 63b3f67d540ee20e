"""RESULTS.md's water-current-and-wind blocks, from the flow section's data: the training summary
(``docs/flow/training/summary.csv``) and every evaluation (``docs/flow/rows.csv``: one row per
group, seed, stage and condition)."""

from __future__ import annotations

import statistics
from pathlib import Path

from pipeline.common import _rows

PROV = ("flow", "provenance.yaml")
LEARNED_SR = 0.9  # the recipe's criterion: stage-1 01-Ideal SR >= 0.9


def _eval_rows(docs: Path, study: str = "flow") -> list[dict]:
    num = ("NT", "NE_20Hz", "ER", "FD", "PD", "SR", "current_speed", "current_toward_deg", "wind_speed", "wind_toward_deg")
    return [{k: (float(v) if k in num else v) for k, v in r.items()} for r in _rows(docs / study / "rows.csv")]


def learned(rows: list[dict]) -> dict[str, list[str]]:
    """Per group, the seeds whose policy learned the task (stage-1 01-Ideal SR >= 0.9)."""
    out: dict[str, list[str]] = {}
    for r in rows:
        if r["condition"] == "01-Ideal" and r["stage"] == "1":
            out.setdefault(r["group"], [])
            if r["SR"] >= LEARNED_SR:
                out[r["group"]].append(r["seed"])
    return out


def _cell(rows: list[dict], seeds: dict[str, list[str]], group: str, stage: str, cond: str, m: str = "SR") -> list[float]:
    return [r[m] for r in rows if r["group"] == group and r["stage"] == stage and r["condition"] == cond
            and r["seed"] in seeds[group]]  # fmt: skip


def every_seed(rows: list[dict]) -> dict[str, list[str]]:
    """Per group, every seed it has (the tables average over all of them: a filter of the seeds
    that learned may not hide one that fails a table's own target)."""
    out: dict[str, list[str]] = {}
    for r in rows:
        out.setdefault(r["group"], [])
        if r["seed"] not in out[r["group"]]:
            out[r["group"]].append(r["seed"])
    return out


def _by_seed(rows: list[dict], group: str, stage: str, cond: str, m: str = "SR") -> dict[str, float]:
    return {r["seed"]: r[m] for r in rows if r["group"] == group and r["stage"] == stage and r["condition"] == cond}


def _pm_worst(by_seed: dict[str, float], d: int = 2) -> str:
    """mean ± std over the seeds and the worst seed (the lowest value), e.g. ``0.94 ± 0.08 (seed 0: 0.80)``."""
    if not by_seed:
        return "–"
    worst = min(by_seed, key=by_seed.get)
    out = _pm(list(by_seed.values()), d)
    return out if len(by_seed) == 1 else f"{out} (seed {worst}: {by_seed[worst]:.{d}f})"


def _pm(vals: list[float], d: int = 2) -> str:
    if not vals:
        return "–"
    sd = statistics.stdev(vals) if len(vals) > 1 else 0.0
    return f"{statistics.fmean(vals):.{d}f} ± {sd:.{d}f}"


def _columns(rows: list[dict]) -> tuple[list[str], list[str]]:
    return list(dict.fromkeys(r["group"] for r in rows)), list(dict.fromkeys(r["stage"] for r in rows))


def _seeds_line(rows: list[dict], seeds: dict[str, list[str]]) -> str:
    total = {g: sorted({r["seed"] for r in rows if r["group"] == g}) for g in seeds}
    missing = {g: [s for s in total[g] if s not in seeds[g]] for g in seeds}
    parts = [f"{g}: {len(seeds[g])} of {len(total[g])}" + (f" (seed {', '.join(missing[g])} did not)" if missing[g] else "")
             for g in seeds]  # fmt: skip
    return ("Seeds that learned the task (stage-1 01-Ideal SR ≥ 0.9): " + "; ".join(parts) + ". The tables average over "
            "every seed and name the worst one.")  # fmt: skip


def flow_training(docs: Path) -> tuple[list[str], Path]:
    train = [r for r in _rows(docs / "flow" / "training" / "summary.csv") if r["seed"].isdigit()]  # not its mean / std rows
    lines = ["| seed | training wall [s] | env steps/s | final training success | paper goals reached | all 15 first at iteration |",
             "|---|---|---|---|---|---|"]  # fmt: skip
    lines += [f"| {r['seed']} | {float(r['wall_s']):.0f} | {int(float(r['env_steps_per_s'])):,} | "
              f"{float(r['final_success']):.2f} | {r['goals_reached']} / 15 | {r['all_goals_first_iteration'] or '–'} |"
              for r in train]  # fmt: skip
    return lines, docs / "flow" / "training" / "provenance.yaml"


def flow_named(docs: Path) -> tuple[list[str], Path]:
    rows = _eval_rows(docs)
    seeds = learned(rows)
    note = _seeds_line(rows, seeds)
    groups, stages = _columns(rows)
    named = [c for c in dict.fromkeys(r["condition"] for r in rows) if not c.startswith("cur")]
    head = [f"stage {s} {g}" for s in stages for g in groups]
    lines = ["| condition | current | wind | " + " | ".join(head) + " |", "|---|---|---|" + "---|" * len(head)]
    for c in named:
        r0 = next(r for r in rows if r["condition"] == c)
        cur = f"{r0['current_speed']:.1f} m/s toward {r0['current_toward_deg']:.0f}°" if r0["current_speed"] else "–"
        wind = f"{r0['wind_speed']:.0f} m/s toward {r0['wind_toward_deg']:.0f}°" if r0["wind_speed"] else "–"
        lines.append(f"| {c} | {cur} | {wind} | " + " | ".join(_pm_worst(_by_seed(rows, g, s, c)) for s in stages for g in groups) + " |")
    return [note, "", "Success rate, mean ± std over every seed and (in brackets) the worst seed (directions: where the "
            "water or air flows toward, relative to the start heading; 90° = to port):", "", *lines], docs.joinpath(*PROV)


def _grid(rows: list[dict], seeds: dict, group: str, stage: str, speed: float) -> tuple[float, float, float] | None:
    """Mean SR over directions, the worst direction's seed mean and its direction, at ``speed``."""
    per_dir = {}
    for r in rows:
        if (r["condition"].startswith("cur") and r["group"] == group and r["stage"] == stage and r["current_speed"] == speed
                and r["seed"] in seeds[group]):  # fmt: skip
            per_dir.setdefault(r["current_toward_deg"], []).append(r["SR"])
    if not per_dir:
        return None
    means = {d: statistics.fmean(v) for d, v in per_dir.items()}
    worst = min(means, key=means.get)
    return statistics.fmean(means.values()), means[worst], worst


def _seed_grid(rows: list[dict], group: str, stage: str, speed: float) -> tuple[str, float] | None:
    """The seed whose mean SR over the directions at ``speed`` is lowest, and that mean."""
    per: dict[str, list[float]] = {}
    for r in rows:
        if r["condition"].startswith("cur") and r["group"] == group and r["stage"] == stage and r["current_speed"] == speed:
            per.setdefault(r["seed"], []).append(r["SR"])
    if not per:
        return None
    means = {k: statistics.fmean(v) for k, v in per.items()}
    worst = min(means, key=means.get)
    return worst, means[worst]


def flow_grid(docs: Path) -> tuple[list[str], Path]:
    rows = _eval_rows(docs)
    seeds = every_seed(rows)
    groups, stages = _columns(rows)
    speeds = sorted({r["current_speed"] for r in rows if r["condition"].startswith("cur")})
    ndir = len({r["current_toward_deg"] for r in rows if r["condition"].startswith("cur")})
    head = [f"stage {s} {g}" for s in stages for g in groups]
    lines = [f"Steady currents, {ndir} directions per speed: mean SR over directions and every seed (the worst direction's "
             "seed mean, at its direction; the worst seed's own mean over directions):", "",
             "| speed | " + " | ".join(head) + " |", "|---|" + "---|" * len(head)]  # fmt: skip
    for sp in speeds:
        cells = []
        for s in stages:
            for g in groups:
                v, w = _grid(rows, seeds, g, s, sp), _seed_grid(rows, g, s, sp)
                cells.append("–" if v is None else f"{v[0]:.2f} ({v[1]:.2f} at {v[2]:.0f}°; seed {w[0]}: {w[1]:.2f})")
        lines.append(f"| {sp:.2f} m/s | " + " | ".join(cells) + " |")
    return lines, docs.joinpath(*PROV)


def flow_findings(docs: Path, robust: str = "robust", ref: str = "paper", target: float = 0.9) -> tuple[list[str], Path]:
    """The target (the robust policy at SR >= 0.9 in every grid cell up to 0.3 m/s, both stages) and
    01-Ideal against the paper policy (relative difference of the seed means)."""
    rows = _eval_rows(docs)
    seeds = every_seed(rows)
    _, stages = _columns(rows)
    lines = []
    for s in stages:
        cells: dict[tuple, list[float]] = {}
        per_seed: dict[str, list[tuple[float, float, float]]] = {}
        for r in rows:
            if r["condition"].startswith("cur") and r["group"] == robust and r["stage"] == s and r["current_speed"] <= 0.3 + 1e-9:
                cells.setdefault((r["current_speed"], r["current_toward_deg"]), []).append(r["SR"])
                per_seed.setdefault(r["seed"], []).append((r["SR"], r["current_speed"], r["current_toward_deg"]))
        low = sorted((statistics.fmean(v), sp, d) for (sp, d), v in cells.items() if v and statistics.fmean(v) < target)
        verdict = ("**met** by the seed means" if not low else f"**not met** by the seed means in {len(low)} of {len(cells)} "
                   f"cells (lowest {low[0][0]:.2f} at {low[0][1]:.2f} m/s toward {low[0][2]:.0f}°)")  # fmt: skip
        failing = {k: sorted(v) for k, v in per_seed.items() if min(v)[0] < target}
        each = (f"every one of {len(per_seed)} seeds meets it" if not failing else
                f"{len(per_seed) - len(failing)} of {len(per_seed)} seeds meet it; " + "; ".join(
                    f"seed {k}: {sum(x[0] < target for x in v)} of {len(v)} cells below (lowest {v[0][0]:.2f} at "
                    f"{v[0][1]:.2f} m/s toward {v[0][2]:.0f}°)" for k, v in sorted(failing.items())))  # fmt: skip
        lines.append(f"- Stage {s}: the {robust} policy at SR ≥ {target} in every steady current of the grid up to 0.3 m/s: "
                     f"{verdict}; per seed, {each}.")  # fmt: skip
    metrics = ("NT", "NE_20Hz", "ER", "FD", "PD", "SR")
    for s in stages:
        diffs = []
        for m in metrics:
            a, b = _cell(rows, seeds, robust, s, "01-Ideal", m), _cell(rows, seeds, ref, s, "01-Ideal", m)
            if a and b and statistics.fmean(b):
                pct = f"{100 * (statistics.fmean(a) / statistics.fmean(b) - 1):+.0f} %".replace("-", "−")
                diffs.append(f"{m.replace('_20Hz', '')} {pct}")
        lines.append(f"- 01-Ideal, stage {s}, {robust} against {ref} (relative difference of the seed means): " + ", ".join(diffs) + ".")
    return lines, docs.joinpath(*PROV)


def readme_flow(docs: Path) -> tuple[list[str], Path]:
    """The README's bullet: the current-trained policy against the paper policy over the grid."""
    rows = _eval_rows(docs)
    seeds = learned(rows)
    _, stages = _columns(rows)
    top = max(r["current_speed"] for r in rows if r["condition"].startswith("cur"))
    cells = {(g, s): _grid(rows, every_seed(rows), g, s, top) for g in ("robust", "paper") for s in stages}
    worst = {s: _seed_grid(rows, "robust", s, top) for s in stages}
    n = len({r["seed"] for r in rows if r["group"] == "robust"})
    ndir = len({r["current_toward_deg"] for r in rows if r["condition"].startswith("cur")})
    per = "; ".join(f"stage {s}: {cells['robust', s][0]:.2f} (worst direction {cells['robust', s][1]:.2f}; worst seed, "
                    f"seed {worst[s][0]}, {worst[s][1]:.2f}) against the paper policy's {cells['paper', s][0]:.2f}"
                    for s in stages)  # fmt: skip
    lines = [f"- Water current and wind (beyond the paper): policies trained in random currents and winds (`train-current`, "
             f"{len(seeds['robust'])} of {n} seeds learned the task) catch, in steady currents of {top:.1f} m/s from {ndir} "
             f"directions, a mean share of the 15 paper goals of {per}."]  # fmt: skip
    return lines, docs.joinpath(*PROV)


ABLATION = {"bow": "flow, first-approach episodes, the paper's bearing rewards (from the bow): `train-current-bow`",
            "bow+los": "the same + the line-of-sight features (`--features los`, the observation extension)",
            "course": "bearing rewards from the course over ground: `train-current` (the flow section's seed 0)"}  # fmt: skip


def flow_ablation(docs: Path) -> tuple[list[str], Path]:
    """Stage 1, one seed each: the mean SR over directions per speed (the worst direction at the top speed)."""
    rows = _eval_rows(docs, "flow_ablation")
    groups = list(dict.fromkeys(r["group"] for r in rows))
    everyone = {g: sorted({r["seed"] for r in rows if r["group"] == g}) for g in groups}
    speeds = sorted({r["current_speed"] for r in rows if r["condition"].startswith("cur")})
    lines = [f"| training (one seed each) | mean SR over directions at {' / '.join(f'{s:g}' for s in speeds)} m/s "
             f"(worst direction at {speeds[-1]:g}) | 01-Ideal SR |", "|---|---|---|"]  # fmt: skip
    for g in groups:
        cells = [_grid(rows, everyone, g, "1", sp) for sp in speeds]
        ideal = _cell(rows, everyone, g, "1", "01-Ideal")
        lines.append(f"| {ABLATION.get(g, g)} | " + " / ".join(f"{c[0]:.2f}" for c in cells)
                     + f" ({cells[-1][1]:.2f}) | {_pm(ideal) if len(ideal) > 1 else f'{ideal[0]:.2f}'} |")  # fmt: skip
    return lines, docs / "flow_ablation" / "provenance.yaml"


def flow_cost(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "benchmarks" / "flow_step.csv")
    r0 = rows[0]
    lines = [f"N = {r0['num_envs']}, {r0['threads']} threads, best of {r0['repeats']} per row, one run:", "",
             "| row | steps/s | × its reference |", "|---|---|---|"]  # fmt: skip
    lines += [f"| {r['row']} | {int(r['steps_per_s']) / 1e6:.2f} M | {float(r['ratio']):.2f} × ({r['reference']}) |" for r in rows]
    return lines, docs / "benchmarks" / "flow_step.provenance.yaml"


FLOW_SECTIONS = {"flow-cost": flow_cost, "flow-ablation": flow_ablation, "flow-training": flow_training, "flow-named": flow_named, "flow-grid": flow_grid, "flow-findings": flow_findings}
