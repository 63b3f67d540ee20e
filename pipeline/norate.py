"""RESULTS.md's readings of the 03/04 follow-up studies, computed from their data: the trainer
(``docs/norate_trainer``), the authors' training as it ran (``docs/norate_screen``) and the
direction of the sim-to-real ER gap (``docs/gap_direction``)."""

from __future__ import annotations

import statistics
from pathlib import Path

from pipeline.common import _paper, _rows

QUIET = ("rescale", "cog-walk", "heading", "speed-min-0")  # the candidates the screen expects to change little
ALL_OFF = "stage 2, calm water, MCU at 10 Hz, no sensor errors"
MCU_ONLY = "stage 2, MCU ticking at 10 Hz with the commands (stage 1's limiter)"


def _f(rows: list[dict], key: str) -> list[float]:
    return [float(r[key]) for r in rows]


def _span(v: list[float], d: int = 2, pct: bool = False) -> str:
    """``min–max`` (one value when they round alike); ``pct``: fractions as percent."""
    if pct:
        a, b = f"{100 * min(v):.0f}", f"{100 * max(v):.0f}"
        return f"{a} %" if a == b else f"{a}–{b} %"
    a, b = f"{min(v):.{d}f}", f"{max(v):.{d}f}"
    return a if a == b else f"{a}–{b}"


def norate_trainer_reading(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "norate_trainer" / "rows.csv")
    by = {t: [r for r in rows if r["trainer"] == t] for t in ("rsl_rl", "asvrl")}
    er = {t: _f(rs, "03_s1_ER") for t, rs in by.items()}
    sweep = {r["metric"]: r for r in _rows(docs / "sweep_summary.csv")
             if r["variant"] == "no_rate_limit" and r["condition"] == "03-NoRateLim" and r["stage"] == "1"}  # fmt: skip
    spread = float(sweep["ER"]["std"])
    diff = statistics.fmean(er["rsl_rl"]) - statistics.fmean(er["asvrl"])
    more = "more" if diff > 0 else "less"
    verdict = "within" if abs(diff) <= spread else "beyond"
    seeds = ", ".join(r["seed"] for r in by["asvrl"])
    lines = [f"rsl_rl's no-rate-limit policies turn {more} on the rate-limited boat (03, stage 1: ER "
             f"{' and '.join(f'{x:.2f}' for x in er['rsl_rl'])} against asvrl's {' and '.join(f'{x:.2f}' for x in er['asvrl'])} "
             f"on seeds {seeds}; the limiter binds on {_span(_f(by['rsl_rl'], '03_s1_limiter_binds'), pct=True)} of "
             f"thruster-steps against {_span(_f(by['asvrl'], '03_s1_limiter_binds'), pct=True)}), against the paper's "
             f"{_paper()['03-NoRateLim']['sim_ER']:.2f}; both trainers send a mean |command| of "
             f"{_span(_f(rows, '03_s1_mean_abs_command'))}. The trainer moves the mean ER by {abs(diff):.2f} rad, {verdict} "
             f"the sweep's five-seed spread of asvrl's no-rate-limit policies ({float(sweep['ER']['mean']):.2f} ± "
             f"{spread:.2f}). {len(by['asvrl'])} seeds per trainer."]  # fmt: skip
    return lines, docs / "norate_trainer" / "provenance.yaml"


def norate_screen_reading(docs: Path) -> tuple[list[str], Path]:
    rows = sorted(_rows(docs / "norate_screen" / "rows.csv"), key=lambda r: int(r["seed"]))  # jobs finish in any order
    by = {}
    for r in rows:
        by.setdefault(r["candidate"], []).append(r)
    base = by["baseline"]
    lo, hi = min(_f(base, "03_s1_ER")), max(_f(base, "03_s1_ER"))
    lines = []
    quiet = [c for c in QUIET if c in by]
    if quiet:
        q = [r for c in quiet for r in by[c]]
        inside = [c for c in quiet if lo <= statistics.fmean(_f(by[c], "03_s1_ER")) <= hi]
        head = ("**change nothing beyond the seed spread**" if len(inside) == len(quiet)
                else f"stay within the baseline's seeds in {len(inside)} of {len(quiet)} cases")  # fmt: skip
        out = [c for c in quiet if c not in inside]
        if out:
            less = all(statistics.fmean(_f(by[c], "03_s1_ER")) < lo for c in out)
            head += (" (" + " and ".join(f"`{c}` {statistics.fmean(_f(by[c], '03_s1_ER')):.2f}" for c in out)
                     + (" turn less than either baseline seed; none turns more)" if less else " outside them)"))
        lines.append(f"- `{'`, `'.join(quiet)}` {head}: 03 stage-1 ER {_span([statistics.fmean(_f(by[c], '03_s1_ER')) for c in quiet])} "
                     f"(candidate means; the baseline's seeds: {', '.join(f'{x:.2f}' for x in _f(base, '03_s1_ER'))}), NE₂₀ "
                     f"{_span([statistics.fmean(_f(by[c], '03_s1_NE20')) for c in quiet], 1)}, SR {_span(_f(q, '03_s1_SR'))}, the "
                     f"limiter binding on {_span([statistics.fmean(_f(by[c], '03_s1_limiter_binds')) for c in quiet], pct=True)} of "
                     f"thruster-steps (baseline {_span(_f(base, '03_s1_limiter_binds'), pct=True)}).")  # fmt: skip
    if "200-its" in by:
        pairs = [(b, l) for b in base for l in by["200-its"] if b["seed"] == l["seed"]]
        lines.append("- The paper's 200 iterations against 120 on the same seeds, 03 stage 1: ER "
                     + " and ".join(f"{float(b['03_s1_ER']):.2f} → {float(l['03_s1_ER']):.2f}" for b, l in pairs) + ", NE₂₀ "
                     + " and ".join(f"{float(b['03_s1_NE20']):.1f} → {float(l['03_s1_NE20']):.1f}" for b, l in pairs) + ".")  # fmt: skip
    if "old-thrust" in by:
        o = by["old-thrust"]
        paper_ne = _paper()["03-NoRateLim"]["sim_NE"]
        lines.append(f"- **The older thrust lookup** ({len(o)} seeds; command −1 read as full forward thrust in training): on "
                     f"the boat with the correct table SR {statistics.fmean(_f(o, '03_s1_SR')):.2f} in stage 1 and "
                     f"{statistics.fmean(_f(o, '03_s2_SR')):.2f} in stage 2, ER {_span(_f(o, '03_s1_ER'))} (mean "
                     f"{statistics.fmean(_f(o, '03_s1_ER')):.2f}), NE₂₀ {_span(_f(o, '03_s1_NE20'), 0)} (the paper's "
                     f"{paper_ne:.1f}), the limiter binding on {100 * statistics.fmean(_f(o, '03_s1_limiter_binds')):.0f} % of "
                     "thruster-steps."  # fmt: skip
                     + (" A negative ER: on average the boat rotated less than its initial bearing to the goal, so it did not turn to face its goals."
                        if min(_f(o, "03_s1_ER")) < 0 else "")  # fmt: skip
                     + (f" The combination (`as-ran`): SR {_span(_f(by['as-ran'], '03_s1_SR'))}." if "as-ran" in by else ""))
    return lines, docs / "norate_screen" / "provenance.yaml"


def gap_direction_reading(docs: Path) -> tuple[list[str], Path]:
    rows = [r for f in ("rate_limited", "no_rate_limit") for r in _rows(docs / "gap_direction" / f / "rows.csv")]
    conds = sorted(dict.fromkeys(r["condition"] for r in rows))
    er = {}
    for r in rows:
        er.setdefault((r["condition"], r["variant"]), []).append(float(r["ER"]))
    m = {k: statistics.fmean(v) for k, v in er.items()}
    paper = _paper()
    above = sum(m[c, "stage 2 (default twin)"] > m[c, "stage 1"] for c in conds)
    mcu = sum(m[c, MCU_ONLY] > m[c, "stage 1"] for c in conds)
    off = {c: m[c, ALL_OFF] - m[c, "stage 1"] for c in conds}
    outside = [abs(off[c]) for c in conds if c[:2] not in ("03", "04")]
    below = [c for c in conds if off[c] < -0.02]
    field_below = [c for c in conds if paper[c]["field_ER"] < paper[c]["sim_ER"]]
    gaps = sorted(paper[c]["sim_ER"] - paper[c]["field_ER"] for c in field_below)
    lines = [f"- The paper's field ER is below its simulation ER in {len(field_below)} of {len(conds)} conditions "
             f"(by {gaps[0]:.2f}–{gaps[-1]:.2f} rad); ours, stage 2 against stage 1, is above in {above} of {len(conds)}.",
             f"- With the MCU ticking at 10 Hz with the commands (the stage-1 limiter's timing), stage 2 stays above stage 1 "
             f"in {mcu} of {len(conds)} conditions"
             + (": the MCU's 20 Hz ticking is not what sets the direction." if mcu == above
                else f", against {above} with the default twin: the MCU's ticking moves the direction in "
                     f"{abs(above - mcu)} of them."),
             f"- Without weather, MCU timing and sensor errors, stage 2 lands within {max(outside):.2f} rad of stage 1 "
             f"outside 03/04, and more than 0.02 rad below it in {len(below)} of {len(conds)} conditions"
             + (f" ({', '.join(below)})" if below else "") + "."]  # fmt: skip
    lines += _gap_parts(rows, conds, m)
    return lines, docs / "gap_direction" / "provenance.yaml"


def _gap_parts(rows: list[dict], conds: list[str], m: dict) -> list[str]:
    """How much each part of the twin adds, taken out one at a time, and how evenly the policies share it."""
    default, calm, both = "stage 2 (default twin)", "stage 2, calm water (no weather)", "stage 2, calm water, MCU at 10 Hz"
    total = statistics.fmean(m[c, default] - m[c, "stage 1"] for c in conds)
    pairs = {"the weather": (default, calm), "the MCU's 20 Hz ticking": (default, MCU_ONLY),
             "the sensor errors (weather and MCU already out)": (both, ALL_OFF)}  # fmt: skip
    parts = {k: statistics.fmean(m[c, a] - m[c, b] for c in conds) for k, (a, b) in pairs.items()
             if all((c, a) in m and (c, b) in m for c in conds)}  # fmt: skip
    ranked = sorted(parts.items(), key=lambda kv: -kv[1])
    n_rl = sum(c[:2] not in ("03", "04") for c in conds)
    gap = {}
    for r in rows:
        if r["variant"] in (default, "stage 1") and r["condition"][:2] not in ("03", "04"):
            gap.setdefault(r["policy"], []).append(float(r["ER"]) * (1 if r["variant"] == default else -1))
    # each policy's sum of (+stage 2, -stage 1) over its conditions, over their number: its mean difference
    per = {Path(p).parent.name if Path(p).name == "policy.pt" else Path(p).stem: sum(v) / n_rl for p, v in gap.items()}
    return [f"- Stage 2's mean ER above stage 1 over the {len(conds)} conditions: {total:.2f} rad. Taken out one at a time, "
            "largest first: " + ", ".join(f"{k} {v:.2f}" for k, v in ranked) + ".",
            f"- Per rate-limited policy (stage 2 minus stage 1, mean over its {n_rl} conditions): " + ", ".join(f"{k} {v:.2f}" for k, v in per.items()) + " rad."]  # fmt: skip


NORATE_SECTIONS = {"norate-trainer-reading": norate_trainer_reading, "norate-screen-reading": norate_screen_reading,
                   "gap-direction-reading": gap_direction_reading}  # fmt: skip
