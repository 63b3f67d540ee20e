"""RESULTS.md's sweep blocks beyond its report and gap table: the trials, the twin's field row and
what the five seeds show, all read from the sweep's data under docs/."""

from __future__ import annotations

import csv
import statistics
from pathlib import Path

from pipeline.common import _load, _paper, _rows

__all__ = ["sweep_trials", "field_row", "sweep_findings", "norate_reading"]


def sweep_trials(docs: Path) -> tuple[list[str], Path]:
    """Per policy over its seeds: the final training return, the trial's cost, and the 15 paper goals
    in 01-Ideal, stage 1 (first-approach FD <= 0.15 m), from the trials table and the per-goal rows."""
    import gzip
    import io
    import math

    trials = _rows(docs / "sweep_trials.csv")
    rows = list(csv.DictReader(io.StringIO(gzip.decompress((docs / "sweep_rows.csv.gz").read_bytes()).decode())))
    lines = ["| policy | seeds | final training return, mean ± std | training [s], mean (min–max) | evaluation [s], mean | "
             "01-Ideal stage 1: goals with FD ≤ 0.15 m, per seed | largest FD there [m] |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for variant in dict.fromkeys(t["variant"] for t in trials):
        ts = sorted((t for t in trials if t["variant"] == variant), key=lambda t: int(t["seed"]))
        ret, train = [float(t["final_return"]) for t in ts], [float(t["train_s"]) for t in ts]
        spread = f" ± {statistics.stdev(ret):.2f}" if len(ret) > 1 else " (one seed)"
        goals, worst = [], []
        for t in ts:
            fd = [float(r["FD"]) for r in rows if r["variant"] == variant and float(r["seed"]) == float(t["seed"])
                  and r["condition"] == "01-Ideal" and float(r["stage"]) == 1]  # fmt: skip
            if fd:
                goals.append(f"{sum(f <= 0.15 for f in fd)}/{len(fd)}")
                worst.append(max(fd))
        lines.append(f"| {variant} | {len(ts)} | {statistics.mean(ret):.2f}{spread} | {statistics.mean(train):.0f} "
                     f"({min(train):.0f}–{max(train):.0f}) | {statistics.mean(float(t['eval_s']) for t in ts):.0f} | "
                     f"{', '.join(goals) or '– (not evaluated there)'} | "
                     f"{f'{min(worst):.3f}–{max(worst):.3f}' if worst else '–'} |")  # fmt: skip
    prov_path = docs / "sweep_provenance.yaml"
    slowest = max(float(t["train_s"]) + float(t["eval_s"]) for t in trials)
    est = ", ".join(f"{k} nodes ≈ {math.ceil(len(trials) / (2 * k)) * slowest / 60:.0f} min" for k in (4, 8))
    wall = f"{float(_load(prov_path)['wall_s']) / 60:.0f} min here" if prov_path.exists() else "not recorded"
    lines += ["", f"{len(trials)} trials, one thread each, two at a time on this machine's local Ray cluster: the whole "
              f"section (trials, baseline, figures) took {wall}. On K nodes of two trial slots the trials need "
              f"⌈{len(trials)} / 2K⌉ rounds of the slowest trial ({slowest / 60:.1f} min here, training and "
              f"evaluation): {est} (an estimate from these trials, not measured)."]  # fmt: skip
    return lines, prov_path


def field_row(docs: Path) -> tuple[list[str], Path]:
    """The twin's 01-Ideal row (rate-limited policy) against the paper's field column, and stage 2
    against stage 1 in ER over the rate-limited conditions (``sweep_summary.csv``)."""
    import math

    cells = {(r["variant"], r["condition"], r["stage"], r["metric"]): r for r in _rows(docs / "sweep_summary.csv")}
    paper = _paper()["01-Ideal"]

    def cell(cond: str, stage: str, m: str) -> tuple[float, float]:
        r = cells["rate_limited", cond, stage, m]
        return float(r["mean"]), float(r["std"])

    lines = ["| metric | stage 2, mean ± std over seeds | paper field | difference | target |", "|---|---|---|---|---|"]
    # (metric, label, paper column, digits, target: relative band or absolute [rad])
    for m, label, col, dg, band in (("NT", "NT [s/m]", "field_NT", 2, 0.2), ("NE_20Hz", "NE₂₀ [1/m]", "field_NE", 2, 0.2),
                                     ("FD", "FD [m]", "field_FD", 3, 0.2), ("ER", "ER [rad]", "field_ER", 2, None),
                                     ("PD_path", "PD (path) [m]", "field_PD", 2, 0), ("SR", "SR", "field_SR", 2, 0)):  # fmt: skip
        mu, sd = cell("01-Ideal", "2", m)
        ref = float(paper[col])
        if band is None:  # ER: an absolute band
            diff, tgt = f"{mu - ref:+.2f} rad", f"±0.1 rad {'✔' if abs(mu - ref) <= 0.1 else '✗'}"
        else:
            rel = mu / ref - 1 if ref else math.nan
            diff = f"{100 * rel:+.0f} %" if ref else f"{mu - ref:+.2f}"
            tgt = f"±{100 * band:.0f} % {'✔' if abs(rel) <= band else '✗'}" if band else "–"
        lines.append(f"| {label} | {mu:.{dg}f} ± {sd:.{dg}f} | {ref:g} | {diff} | {tgt} |")
    conds = sorted({c for v, c, _, _ in cells if v == "rate_limited"})
    gaps = [abs(cell(c, "2", "ER")[0] - cell(c, "1", "ER")[0]) for c in conds]
    fd1, fd2 = cell("01-Ideal", "1", "FD")[0], cell("01-Ideal", "2", "FD")[0]
    lines += ["", f"Stage 2 against stage 1 in ER (the difference of the seed means): {min(gaps):.2f}–{max(gaps):.2f} "
              f"rad over the {len(conds)} rate-limited conditions (target ±0.15 {'✔' if max(gaps) <= 0.15 else '✗'}). "
              f"Measured at the interpolated crossing, the final distances in 01-Ideal are {100 * fd2:.1f} cm in stage 2 "
              f"and {100 * fd1:.1f} cm in stage 1."]  # fmt: skip
    return lines, docs / "sweep_provenance.yaml"


def sweep_findings(docs: Path) -> tuple[list[str], Path]:
    """What the five seeds show, in numbers read from ``sweep_summary.csv`` and the paper's table."""
    cells = {(r["variant"], r["condition"], r["stage"], r["metric"]): (float(r["mean"]), float(r["std"]))
             for r in _rows(docs / "sweep_summary.csv")}  # fmt: skip
    paper = _paper()
    rl = sorted({c for v, c, _, _ in cells if v == "rate_limited"})

    def m(c: str, st: str, k: str, v: str = "rate_limited") -> float:
        return cells[v, c, st, k][0]

    def pm(c: str, st: str, k: str, v: str) -> str:
        mu, sd = cells[v, c, st, k]
        return f"{mu:.2f} ± {sd:.2f}"

    def span(vals) -> str:
        return f"{min(vals):.2f}" if f"{min(vals):.2f}" == f"{max(vals):.2f}" else f"{min(vals):.2f}–{max(vals):.2f}"

    def arrow(conds, key, digits, paper_key) -> str:
        ours = " → ".join(f"{m(c, '1', key):.{digits}f}" for c in conds)
        theirs = " → ".join(f"{paper[c][paper_key]:.{digits}f}" for c in conds)
        return f"{ours} (the paper {theirs})"

    loe, noise = ("01-Ideal", "05-ThrLoE10", "06-ThrLoE30", "07-ThrLoE50"), ("10-PNoise05px", "11-PNoise25px", "12-PNoise50px")
    ne_gap = [m(c, "2", "NE_20Hz") - m(c, "1", "NE_20Hz") for c in rl]
    p_gap = {c: paper[c]["field_NE"] - paper[c]["sim_NE"] for c in rl}
    below = [c.split("-")[0] for c, g in p_gap.items() if g < 0]
    field_miss = [f"{paper[c]['field_SR']:.2f} in {c.split('-')[0]}" for c in rl if paper[c]["field_SR"] < 1]
    los = sorted({c for v, c, _, _ in cells if v == "los_baseline"})
    lines = [
        f"- **Stage 1 against the paper's simulation column**, the rate-limited policy: success {span([m(c, '1', 'SR') for c in rl])} "
        f"in the {len(rl)} conditions, NE₂₀ {m('01-Ideal', '1', 'NE_20Hz'):.2f} in 01-Ideal (the paper "
        f"{paper['01-Ideal']['sim_NE']:.2f}); energy with loss of effectiveness α = 0, 0.1, 0.3, 0.5: "
        f"{arrow(loe, 'NE_20Hz', 1, 'sim_NE')}; with the dynamics perturbations "
        f"{m('08-DynPert', '1', 'NE_20Hz'):.1f}, {m('09-DynPertStr', '1', 'NE_20Hz'):.1f} (the paper "
        f"{paper['08-DynPert']['sim_NE']:.1f}, {paper['09-DynPertStr']['sim_NE']:.1f}); excess rotation with perception "
        f"noise 5/25/50 px: {arrow(noise, 'ER', 2, 'sim_ER')}.",
        f"- **Stage 2 against the field column**: success {span([m(c, '2', 'SR') for c in rl])} for the rate-limited policy "
        f"(the field: 1.00{', except ' + ', '.join(field_miss) if field_miss else ''}), ER "
        f"{span([m(c, '2', 'ER') for c in rl])} (the field {span([paper[c]['field_ER'] for c in rl])}), NE₂₀ "
        f"{min(ne_gap):+.1f} to {max(ne_gap):+.1f} against stage 1 (the paper's field against its simulation: "
        f"{min(p_gap.values()):+.1f} to {max(p_gap.values()):+.1f}{', below it in ' + ', '.join(below) if below else ''}).",
        f"- **The classical baseline** uses NE₂₀ {m('01-Ideal', '1', 'NE_20Hz', 'los_baseline'):.1f} in 01-Ideal stage 1 "
        f"against the policy's {m('01-Ideal', '1', 'NE_20Hz'):.1f}; its G in ER is "
        f"{span([m(c, 'gap', 'ER', 'los_baseline') for c in los])} over the {len(los)} conditions (the policy's "
        f"{span([m(c, 'gap', 'ER') for c in rl])}). It has no integral action, so a lasting yaw disturbance becomes a "
        f"course offset: with loss of effectiveness its SR in stage 1 / 2 is {m('06-ThrLoE30', '1', 'SR', 'los_baseline'):.2f}"
        f" / {m('06-ThrLoE30', '2', 'SR', 'los_baseline'):.2f} (06) and {m('07-ThrLoE50', '1', 'SR', 'los_baseline'):.2f} / "
        f"{m('07-ThrLoE50', '2', 'SR', 'los_baseline'):.2f} (07), where the policy, which reads its own previous commands, "
        f"has {m('07-ThrLoE50', '1', 'SR'):.2f} / {m('07-ThrLoE50', '2', 'SR'):.2f} in 07.",
        f"- **The policy trained without the rate limiter, on the rate-limited boat**: 03 ER {pm('03-NoRateLim', '1', 'ER', 'no_rate_limit')}"
        f" / {pm('03-NoRateLim', '2', 'ER', 'no_rate_limit')} in stage 1 / 2, SR {m('03-NoRateLim', '1', 'SR', 'no_rate_limit'):.2f}"
        f" / {m('03-NoRateLim', '2', 'SR', 'no_rate_limit'):.2f}; 04 ER {pm('04-LDandNRL', '1', 'ER', 'no_rate_limit')} / "
        f"{pm('04-LDandNRL', '2', 'ER', 'no_rate_limit')}, SR {m('04-LDandNRL', '1', 'SR', 'no_rate_limit'):.2f} / "
        f"{m('04-LDandNRL', '2', 'SR', 'no_rate_limit'):.2f}; the paper's 03: ER {paper['03-NoRateLim']['sim_ER']:.2f} / "
        f"{paper['03-NoRateLim']['field_ER']:.2f}, SR {paper['03-NoRateLim']['sim_SR']:.2f} / "
        f"{paper['03-NoRateLim']['field_SR']:.2f}. It does not weave here; see the study below.",
    ]  # fmt: skip
    return lines, docs / "sweep_provenance.yaml"


def norate_reading(docs: Path) -> tuple[list[str], Path]:
    """What the 03/04 study shows, read from ``norate_study/rows.csv`` (and the sweep's 01-Ideal energy)."""
    rows = _rows(docs / "norate_study" / "rows.csv")

    def er(group: str, variant: str, cond: str, k: str = "ER") -> list[float]:
        return [float(r[k]) for r in rows if (r["group"], r["variant"], r["condition"]) == (group, variant, cond)]

    def mu(*a) -> float:
        return statistics.mean(er(*a))

    g, d, c3, c4 = "no_rate_limit", "stage 2 (default twin)", "03-NoRateLim", "04-LDandNRL"
    white, otter = "stage 2, white sensor noise (pre-issue-11 model)", "stage 2, Otter added mass"
    mcu, none_ = "stage 2, MCU ticks 25 ms after each command", "stage 2, no sensor errors"
    ramp = "stage 1, rate limit ramped per 0.02 s substep (authors' code)"
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    best = max((mu(gr, v, c), gr, v, c) for gr in ("no_rate_limit", "paper_dr") for v in variants for c in (c3, c4))
    s2 = [v for v in variants if v.startswith("stage 2")]
    less = sum(mu("paper_dr", v, c3) < mu(g, v, c3) for v in s2)
    spread = [statistics.stdev(er("paper_dr", v, c3)) / statistics.stdev(er(g, v, c3)) for v in s2]
    spread_txt = f"{min(spread):.1f}–{max(spread):.1f} × the authors'-code policies' over those variants"
    ne = [mu(gr, v, c3, "NE_20Hz") for gr in ("no_rate_limit", "paper_dr") for v in variants]
    ne_rl = float(next(r["mean"] for r in _rows(docs / "sweep_summary.csv") if (r["variant"], r["condition"], r["stage"],
                       r["metric"]) == ("rate_limited", "01-Ideal", "1", "NE_20Hz")))  # fmt: skip
    sd = lambda grp: f"{mu(grp, d, c3):.2f} ± {statistics.stdev(er(grp, d, c3)):.2f}"  # noqa: E731
    lines = [
        f"- **No candidate reproduces the paper's size within ±30 % (ER 1.5–2.9).** The largest mean ER of any variant "
        f"is {best[0]:.2f} ({best[1]}, {best[2]}, {best[3]}). The largest effects are the ones the consistent twin removed from its "
        f"defaults: white sensor noise takes the stage-2 ER from {mu(g, d, c3):.2f} to {mu(g, white, c3):.2f} (03, "
        f"no_rate_limit; SR in 04 {mu(g, white, c4, 'SR'):.2f}), the Otter added mass to {mu(g, otter, c3):.2f} (SR in 04 "
        f"{mu(g, otter, c4, 'SR'):.2f}). The MCU's tick phase gives {mu(g, mcu, c3):.2f}, the per-substep ramp of the "
        f"authors' training code moves stage 1 from {mu(g, 'stage 1', c3):.2f} to {mu(g, ramp, c3):.2f}, and without the "
        f"new model's sensor errors the twin gives {mu(g, none_, c3):.2f}.",
        f"- **The randomization**: the paper-text randomization (with observation and action noise) gives a lower 03 ER "
        f"than the authors'-code randomization in {less} of the {len(s2)} stage-2 variants (default twin: "
        f"{sd('paper_dr')} against {sd(g)}); its seed spread (std of ER in 03) is {spread_txt}.",
        f"- **The evidence for why it cannot be reproduced here**: the effect needs a policy that, without a rate limiter "
        f"in training, learned to command large, fast reversals; on the rate-limited boat those lag by up to 2 s and the "
        f"boat overshoots. Our policies, trained for 120 iterations, keep NE₂₀ in 03 at {min(ne):.0f}–{max(ne):.0f} "
        f"against the paper's {_paper()[c3]['sim_NE']:.1f} (the rate-limited policy commands {ne_rl:.1f} in 01-Ideal): "
        "they slam their commands less, so the limiter binds less often. Every evaluation-side variant that perturbs the boat more (noise, "
        "added mass) raises ER, but none can make a policy that does not slam its commands weave like one that does.",
    ]  # fmt: skip
    return lines, docs / "norate_study" / "provenance.yaml"
