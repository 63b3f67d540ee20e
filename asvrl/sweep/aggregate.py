"""Aggregation of a sweep's trials: per condition, stage and metric the mean, std and 95 % interval
over seeds, the seed spread of the sim-to-real gap, and a report beside the paper's table."""

from __future__ import annotations

import csv
import math
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from scipy import stats

from asvrl.spec.conditions import CONDITIONS

__all__ = ["SUMMARY_METRICS", "load_trial_rows", "write_trial_rows", "read_trial_rows", "aggregate", "write_summary",
           "write_sweep_report"]  # fmt: skip

#: the metrics aggregated (NE at the paper's 20 Hz rate)
SUMMARY_METRICS = ("NT", "NE_20Hz", "ER", "FD", "PD", "PD_path", "SR")


def load_trial_rows(out: str | Path) -> list[dict]:
    """Every row of every complete trial's ``metrics.csv`` under ``out/trials``."""
    rows = []
    for path in sorted(Path(out).glob("trials/*/metrics.csv")):
        if not (path.parent / "trial.json").exists():
            continue
        with path.open(newline="") as f:
            rows += [_parse_row(r, f"{path}: data row {i + 1}") for i, r in enumerate(csv.DictReader(f))]
    return rows


def _parse_row(r: dict, where: str) -> dict:
    try:
        return {k: (v if k in ("condition", "variant") else float(v)) for k, v in r.items()}
    except (TypeError, ValueError) as e:  # a truncated or edited file: say which
        raise ValueError(f"{where}: {e}") from e


def write_trial_rows(rows: list[dict], path: str | Path) -> Path:
    """Every per-goal row of every trial in one CSV (gzip-compressed when ``path`` ends in ``.gz``,
    written with a fixed timestamp so the same rows give the same bytes): with it, the summary can
    be recomputed from the file alone (:func:`read_trial_rows`, then :func:`aggregate`)."""
    import gzip
    import io

    path = Path(path)
    if not rows:
        raise ValueError("no trial rows to write")
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    w.writeheader()
    w.writerows({k: (repr(v) if isinstance(v, float) else v) for k, v in r.items()} for r in rows)
    data = buf.getvalue().encode()
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(gzip.compress(data, mtime=0) if path.suffix == ".gz" else data)
    return path


def read_trial_rows(path: str | Path) -> list[dict]:
    """The rows :func:`write_trial_rows` wrote (numbers as floats; a bad cell names its row)."""
    import gzip
    import io

    path = Path(path)
    raw = path.read_bytes()
    text = gzip.decompress(raw).decode() if path.suffix == ".gz" else raw.decode()
    return [_parse_row(r, f"{path}: data row {i + 1}") for i, r in enumerate(csv.DictReader(io.StringIO(text)))]


def _defined_mean(values) -> float:
    """A seed's mean over its trials where the metric is defined (ER is NaN for a trial that never
    crossed; it is a failure in SR and stays out of ER's mean)."""
    v = np.asarray(values, dtype=float)
    return float(v[np.isfinite(v)].mean()) if np.isfinite(v).any() else math.nan


def _cell(values: Sequence[float]) -> dict[str, float]:
    v = np.asarray(values, dtype=float)
    n = len(v)
    std = float(v.std(ddof=1)) if n > 1 else math.nan
    half = float(stats.t.ppf(0.975, n - 1) * std / math.sqrt(n)) if n > 1 else math.nan
    return {"n_seeds": n, "mean": float(v.mean()), "std": std, "ci95": half}


def aggregate(rows: list[dict], metrics: Sequence[str] = SUMMARY_METRICS) -> list[dict]:
    """One record per (variant, condition, stage, metric): ``stage`` is 1, 2 or ``"gap"`` (per seed
    the mean over matched goals of |stage 1 - stage 2|, as :func:`asvrl.evaluation.ablation.summarize`)."""
    per_seed: dict[tuple, list[float]] = defaultdict(list)  # (variant, cond, stage, metric, seed) -> goal values
    pairs: dict[tuple, dict] = defaultdict(dict)  # (variant, cond, metric, seed) -> goal -> {stage: value}
    for r in rows:
        v, c, st, s, g = r.get("variant", ""), r["condition"], int(r["stage"]), int(r["seed"]), (r["goal_range"], r["goal_bearing_deg"])
        for m in metrics:
            per_seed[(v, c, st, m, s)].append(r[m])
            pairs[(v, c, m, s)].setdefault(g, {})[st] = r[m]
    order = {c: i for i, c in enumerate(CONDITIONS)}  # the paper's order, then registration order
    cells = sorted(dict.fromkeys((r.get("variant", ""), r["condition"]) for r in rows),
                   key=lambda vc: (order.get(vc[1], len(order)), vc[0]))  # fmt: skip
    seeds = sorted({int(r["seed"]) for r in rows})
    out = []
    for v, c in cells:
        for stage in (1, 2, "gap"):
            for m in metrics:
                if stage == "gap":
                    vals = [_defined_mean([abs(x[1] - x[2]) for x in pairs[(v, c, m, s)].values()]) for s in seeds
                            if pairs.get((v, c, m, s)) and all(1 in x and 2 in x for x in pairs[(v, c, m, s)].values())]  # fmt: skip
                else:
                    vals = [_defined_mean(per_seed[(v, c, stage, m, s)]) for s in seeds if (v, c, stage, m, s) in per_seed]
                vals = [x for x in vals if math.isfinite(x)]  # a seed whose trials all left ER undefined
                if vals:
                    out.append({"variant": v, "condition": c, "stage": stage, "metric": m, **_cell(vals)})
    return out


def write_summary(cells: list[dict], path: str | Path) -> None:
    """``summary.csv``: variant, condition, stage, metric, n_seeds, mean, std, ci95 (half-width)."""
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=["variant", "condition", "stage", "metric", "n_seeds", "mean", "std", "ci95"])
        w.writeheader()
        for c in cells:
            w.writerow({k: (f"{v:.5f}" if isinstance(v, float) else v) for k, v in c.items()})


def _pm(cell: dict | None) -> str:
    if cell is None:
        return "–"
    return f"{cell['mean']:.2f} ± {cell['std']:.2f}" if not math.isnan(cell["std"]) else f"{cell['mean']:.2f}"


def write_sweep_report(cells: list[dict], path: str | Path, paper: dict | None = None, notes: Sequence[str] = ()) -> None:
    """Markdown: per condition the stage-1, stage-2 and gap mean ± std over seeds, beside the paper."""
    idx = {(c["variant"], c["condition"], c["stage"], c["metric"]): c for c in cells}
    conds = list(dict.fromkeys((c["variant"], c["condition"]) for c in cells))
    shared = {c for _, c in conds if sum(1 for _, cc in conds if cc == c) > 1}  # conditions several variants ran
    n = max((c["n_seeds"] for c in cells), default=0)
    ms = ("NT", "NE_20Hz", "ER", "FD", "PD_path", "SR")
    lines = [f"# Sweep: mean ± std over {n} seeds", "",
             "| condition (policy) | stage | " + " | ".join("NE₂₀" if m == "NE_20Hz" else m for m in ms) + " | paper (sim / field / gap) NE, ER, SR |",
             "|---|---|" + "---|" * (len(ms) + 1)]  # fmt: skip
    header = {"NE_20Hz": "NE₂₀", "PD_path": "PD (path)"}
    lines[2] = "| condition (policy) | stage | " + " | ".join(header.get(m, m) for m in ms) + " | paper (sim / field / gap) NE, ER, SR |"
    present = {c["stage"] for c in cells}
    for v, c in conds:
        p = paper.get(c) if paper else None
        for stage, label in ((1, "s1"), (2, "s2"), ("gap", "G")):
            if stage not in present:
                continue
            ref = ""
            if p is not None:
                key = {1: "sim", 2: "field", "gap": "gap"}[stage]
                ref = f"{p[f'{key}_NE']:.1f} / {p[f'{key}_ER']:.2f} / {p[f'{key}_SR']:.2f}"
            first = stage == min(present, key=lambda s: {1: 0, 2: 1, "gap": 2}[s])
            name = f"{c} ({v})" if c in shared else c
            lines.append(f"| {name if first else ''} | {label} | " + " | ".join(_pm(idx.get((v, c, stage, m))) for m in ms)
                         + f" | {ref} |")  # fmt: skip
    lines += ["", "s1: stage 1 (`ASVEnv`), s2: stage 2 (the twin with simulated perception); G: per seed the mean over",
              "matched goals of |s1 - s2|, then mean ± std over seeds (the paper's gap is |sim - field| of its",
              "condition means, so it is smaller by construction where trials scatter). NE₂₀: the 20 Hz equivalent",
              "of the policy's command sum (the paper's rate). PD (path): the excess path length, set beside the",
              "paper's PD (its formula, `PD` in summary.csv, is zero for a monotone approach; its printed values are not).",
              "", *notes]  # fmt: skip
    Path(path).write_text("\n".join(lines) + "\n")
