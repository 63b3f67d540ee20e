"""The main job's report: one page a researcher reads first (``REPORT.md`` and ``REPORT.html``).

A headline (what reproduces and what does not, with the numbers), the paper-vs-ours table of
both stages with every cell marked within or outside :data:`TOLERANCE`, the figures embedded
(the comparison with the paper, the trajectories, the learning curves), the training and
mission results, and the provenance (commit, versions, machine, wall time). Everything is read
from the files the job wrote; nothing is typed in. The HTML is the same page with the figures
inline (base64), so it opens alone in a browser.
"""

from __future__ import annotations

import base64
import csv
import json
import math
import os
import platform
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

from asvrl.spec.task import PAPER_COLUMNS

#: a cell is within tolerance when |ours - paper| <= max(relative * |paper|, absolute floor)
TOLERANCE = {"NT": (0.20, 0.10), "NE": (0.20, 2.0), "ER": (0.20, 0.10), "FD": (0.20, 0.02), "PD": (0.20, 0.05),
             "SR": (0.20, 0.05)}  # fmt: skip
#: which of our columns stands for the paper's metric (NE at the authors' 20 Hz; PD as the excess path length)
OURS = PAPER_COLUMNS
#: the paper's central robustness finding: ER of the policy trained without the rate limiter (03)
WEAVING_ER = 1.5

VERSIONS = ("asvrl", "torch", "torchrl", "tensordict", "numpy", "gymnasium", "opencv-python-headless")


def within(metric: str, ours: float, paper: float) -> bool:
    rel, floor = TOLERANCE[metric]
    return math.isfinite(ours) and abs(ours - paper) <= max(rel * abs(paper), floor)


def _read_csv(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _f(x) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def _num(x: float, fmt: str = ".2f") -> str:
    return "–" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


#: the metrics where more is better (every other one of the paper's: less is better)
HIGHER_IS_BETTER = {"SR"}


def mark(metric: str, ours: float, paper: float, ok: bool) -> str:
    """A cell's mark: ✓ within tolerance, else ✗ and whether ours is better or worse than the
    paper's (lower NT, NE, ER, FD, PD and higher SR are better)."""
    if ok:
        return "✓"
    better = ours > paper if metric in HIGHER_IS_BETTER else ours < paper
    return "✗ better" if better else "✗ worse"


def compact_table(summary: list[dict], paper: dict, stage: int) -> tuple[list[str], dict[str, int]]:
    """Markdown rows, one per condition: ours (paper) and a mark per metric; and the counts of
    cells within tolerance per metric (and ``"all"``)."""
    col = "sim" if stage == 1 else "field"
    lines = [f"| condition | {' | '.join(TOLERANCE)} |", "|---|" + "---|" * len(TOLERANCE)]
    counts = {k: 0 for k in (*TOLERANCE, "all", "cells")}
    for row in summary:
        ref = paper.get(row["experiment"])
        cells = []
        for m in TOLERANCE:
            ours = _f(row.get(f"s{stage}_{OURS[m]}"))
            if ref is None or not math.isfinite(ours):
                cells.append(_num(ours))
                continue
            ok = within(m, ours, ref[f"{col}_{m}"])
            counts[m] += ok
            counts["all"] += ok
            counts["cells"] += 1
            cells.append(f"{_num(ours)} ({_num(ref[f'{col}_{m}'])}) {mark(m, ours, ref[f'{col}_{m}'], ok)}")
        lines.append(f"| {row['experiment']} | {' | '.join(cells)} |")
    return lines, counts


def library_versions(names=VERSIONS) -> dict[str, str]:
    """The installed versions of ``names`` (those not installed are left out)."""
    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def machine() -> dict:
    """Cores, the CPU model (``/proc/cpuinfo`` where there is one) and the platform."""
    cpu = platform.processor() or platform.machine()
    try:
        cpu = next(ln.split(":", 1)[1].strip() for ln in Path("/proc/cpuinfo").read_text().splitlines()
                   if ln.startswith("model name"))  # fmt: skip
    except (OSError, StopIteration):
        pass
    return {"cores": os.cpu_count(), "cpu": cpu, "platform": platform.platform()}


def provenance(started: str, wall: dict[str, float], command: str) -> list[str]:
    root = Path(__file__).resolve().parents[2]
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, check=True).stdout.strip()  # fmt: skip
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
        commit += " (uncommitted changes)" if dirty else " (clean tree)"
    except (OSError, subprocess.CalledProcessError):
        commit = "not a git checkout (an installed package)"
    versions = ", ".join(f"{k} {v}" for k, v in library_versions().items())
    m = machine()
    stages = ", ".join(f"{k} {v:.0f} s" for k, v in wall.items())
    return [f"- Command: `{command}`; started {started}", f"- Commit: {commit}",
            f"- Versions: Python {platform.python_version()}, {versions}",
            f"- Machine: {m['cores']} cores, {m['cpu']}, {m['platform']}",
            f"- Wall time: {sum(wall.values()):.0f} s in all ({stages})"]  # fmt: skip


def _training(out: Path, name: str) -> dict:
    s = json.loads((out / name / "summary.json").read_text())
    log = _read_csv(out / name / "train_log.csv")
    s["success_all"] = _f(log[-1].get("success_all")) if log else math.nan
    return s


def _paper_mission(group: str) -> dict | None:
    """The paper's Gazebo run of an E2 area (``E2-small`` / ``E2-large``), from its shipped table."""
    from asvrl.integration.report import load_paper_integration

    if not group.startswith("E2-"):
        return None
    grid = group.split("-", 1)[1].capitalize()
    return next((r for r in load_paper_integration() if r["group"] == "E2-Sim-to-Real" and r["type"] == "Gazebo"
                 and r["grid"] == grid), None)  # fmt: skip


def headline(summary: list[dict], paper: dict, counts: dict[int, dict], train: dict[str, dict],
             missions: list[dict]) -> list[str]:
    by = {r["experiment"]: r for r in summary}
    lines = []
    for stage, col in ((1, "simulation"), (2, "field")):
        c = counts[stage]
        if c["cells"]:
            per = ", ".join(f"{m} {c[m]}" for m in TOLERANCE)
            lines.append(f"- **Stage {stage} against the paper's {col} column**: {c['all']} of {c['cells']} cells "
                         f"within tolerance ({per} of {c['cells'] // len(TOLERANCE)} conditions).")  # fmt: skip
    ideal, ref = by.get("01-Ideal"), paper.get("01-Ideal")
    if ideal and ref:
        for stage, col in ((1, "sim"), (2, "field")):
            if math.isfinite(_f(ideal.get(f"s{stage}_NT"))):
                lines.append(f"- 01-Ideal, stage {stage}: NT {_num(_f(ideal[f's{stage}_NT']))} s (paper {ref[f'{col}_NT']}), "
                             f"NE₂₀ {_num(_f(ideal[f's{stage}_NE_20Hz']))} ({ref[f'{col}_NE']}), "
                             f"ER {_num(_f(ideal[f's{stage}_ER']))} ({ref[f'{col}_ER']}), "
                             f"SR {_num(_f(ideal[f's{stage}_SR']))} ({ref[f'{col}_SR']}).")  # fmt: skip
    nr, ref3 = by.get("03-NoRateLim"), paper.get("03-NoRateLim")
    if nr and ref3:
        er1, er2 = _f(nr.get("s1_ER")), _f(nr.get("s2_ER"))
        woven = er1 >= WEAVING_ER and (not math.isfinite(er2) or er2 >= WEAVING_ER)
        solved = ideal is not None and _f(ideal.get("s1_SR")) >= 0.9  # the rate-limited policy solves the task
        verdict = ("**not judged** (the rate-limited policy does not solve the task yet: 01-Ideal SR "
                   f"{_num(_f(ideal.get('s1_SR')) if ideal else math.nan)}; a policy that has not learned weaves anyway)"
                   if not solved else "**reproduced**" if woven else "**not reproduced**")  # fmt: skip
        lines.append(f"- The paper's central finding, a policy trained without the rate limiter weaving on the "
                     f"rate-limited boat (03-NoRateLim ER {ref3['sim_ER']} sim / {ref3['field_ER']} field), is {verdict} "
                     f"here: ER {_num(er1)} (stage 1) / {_num(er2)} (stage 2), NE₂₀ {_num(_f(nr.get('s1_NE_20Hz')), '.1f')} "
                     f"against the paper's {ref3['sim_NE']}. RESULTS.md has the five-seed figures and the candidate "
                     "causes measured so far.")  # fmt: skip
    loe = [c for c in ("01-Ideal", "05-ThrLoE10", "06-ThrLoE30", "07-ThrLoE50") if c in by and c in paper]
    if len(loe) > 1:
        ours = " → ".join(_num(_f(by[c]["s1_NE_20Hz"]), ".1f") for c in loe)
        theirs = " → ".join(f"{paper[c]['sim_NE']:.1f}" for c in loe)
        lines.append(f"- Loss of effectiveness ({', '.join(loe)}): stage-1 NE₂₀ {ours} (paper {theirs}).")
    for m in missions:
        ref = _paper_mission(m["group"])
        theirs = "" if ref is None else (f" (the paper's Gazebo: {ref['captured_autonomous']}/{ref['bottles']}, "
                                         f"{float(ref['time_autonomous_s']):.0f} s, {float(ref['total_distance_m']):.0f} m)")  # fmt: skip
        lines.append(f"- Search and capture, {m['group']} with the {m['arbiter']} arbiter: {_num(_f(m['captured_autonomous']), '.0f')}"
                     f"/{_num(_f(m['bottles']), '.0f')} bottles in {_num(_f(m['time_autonomous_s']), '.0f')} s, "
                     f"{_num(_f(m['total_distance_m']), '.0f')} m{theirs}.")  # fmt: skip
    for name, s in train.items():
        first = s.get("all_goals_first_iteration")
        lines.append(f"- Policy `{name}`: {s['goals_reached']}/15 paper goals in stage 1"
                     + (f" (all 15 first at iteration {first})" if first else "")
                     + f", episode success {_num(s['success_all'], '.2f')} over every episode at the end, "
                     f"{s['wall_s']:.0f} s of training.")  # fmt: skip
    return lines


def _figures(out: Path, figures: list[tuple[str, str]]) -> list[str]:
    """Image lines for the figures the job wrote (a stage it skipped has none)."""
    return [line for alt, rel in figures if (out / rel).is_file() for line in (f"![{alt}]({rel})", "")]


def _bundle(bundle: Path) -> list[str]:
    if not (bundle / "manifest.yaml").is_file():
        return ["No deployment bundle was exported."]
    from asvrl.spec.io import load_yaml

    man = load_yaml(bundle / "manifest.yaml")
    files = ", ".join(f"`{k}` (SHA-256 {v[:12]}…)" for k, v in man["files"].items())
    cond = (man.get("training_config") or {}).get("condition", {})
    trained = cond.get("name", "?") if isinstance(cond, dict) else cond
    return [f"`{bundle}`: {files} and `manifest.yaml` (trained under `{trained}`; its timing contract inside). "
            f"Run it in the loop with `asvrl hil --policy {bundle.parent / 'policy.pt'}`."]


def write_main_report(out: Path, settings: str, command: str, started: str, wall: dict[str, float]) -> tuple[Path, Path]:
    """``OUT/REPORT.md`` and ``OUT/REPORT.html`` from the main job's outputs under ``out``."""
    from asvrl.evaluation.ablation import PAPER_TABLE_PATH, load_paper_table

    out = Path(out)
    paper = load_paper_table(PAPER_TABLE_PATH)
    summary = _read_csv(out / "ablation" / "summary.csv")
    train = {n: _training(out, n) for n in ("rate_limited", "no_rate_limit") if (out / n / "summary.json").is_file()}
    missions = _read_csv(out / "search_and_capture" / "summary.csv") if (out / "search_and_capture" / "summary.csv").is_file() else []
    tables, counts = {}, {}
    for stage in (1, 2):
        tables[stage], counts[stage] = compact_table(summary, paper, stage)
    tol = "; ".join(f"{m} ±{int(r * 100)} % or {a:g}" for m, (r, a) in TOLERANCE.items())
    md = ["# asvrl: the main job", "", settings, "", "## Headline", "",
          *headline(summary, paper, counts, train, missions), "",
          "## The paper and ours, condition by condition", "",
          f"Each cell: ours (the paper's) and ✓ within tolerance ({tol}, whichever is larger), or ✗ and whether ours is "
          f"better or worse than the paper's (lower NT, NE, ER, FD, PD, higher SR). NE is the "
          "20 Hz equivalent of the authors' command stream; PD is the excess path length (`PD_path`), the "
          "variant the paper's values are compared with (the paper's own formula, zero for any monotone "
          "approach, is `PD` in `ablation/metrics.csv`). Means over the 15 paper goals.", "",
          *[line for stage, title in ((1, "### Stage 1 (batched env) against the paper's simulation"),
                                      (2, "### Stage 2 (the twin) against the paper's field runs"))
            if counts[stage]["cells"] for line in (title, "", *tables[stage], "")],
          *_figures(out, [("ours against the paper's simulation and field, per condition", "ablation/metrics.png"),
                          ("trajectories, stage 1", "ablation/trajectories_stage1.png"),
                          ("trajectories, stage 2", "ablation/trajectories_stage2.png"),
                          ("the trials with the largest ER: commands", "ablation/worst_commands.png")]),
          "## Training", ""]  # fmt: skip
    for name, s in train.items():
        md += [f"- `{name}`: {s['env_steps']:,} env steps in {s['wall_s']:.0f} s ({s['env_steps_per_s']:,} steps/s), "
               f"final return {_num(s['final_return'])}, {s['goals_reached']}/15 paper goals (largest final distance "
               f"{_num(s['max_final_distance'], '.3f')} m)", "", *_figures(out, [(f"learning curve, {name}", f"{name}/learning_curve.png")])]  # fmt: skip
    if (out / "search_and_capture" / "report.md").is_file():
        sac = (out / "search_and_capture" / "report.md").read_text().replace("](", "](search_and_capture/")
        md += ["## Search and capture (E2, Small area, on the twin)", "", sac.split("\n", 2)[2].strip(), ""]
    md += ["## Deployment", "", *_bundle(out / "export" / "bundle"), "", "## Provenance", "", *provenance(started, wall, command), "",
           "The full ablation (one row per trial and the per-condition table with the matched gap): "
           "[`ablation/report.md`](ablation/report.md), `ablation/metrics.csv`.", ""]  # fmt: skip
    md_path = out / "REPORT.md"
    md_path.write_text("\n".join(md))
    html_path = out / "REPORT.html"
    html_path.write_text(to_html("\n".join(md), out))
    return md_path, html_path


def to_html(markdown_text: str, base: Path) -> str:
    """The Markdown as one standalone HTML page: Python-Markdown with tables, every local PNG inline."""
    import markdown

    body = markdown.markdown(markdown_text, extensions=["tables"])

    def inline(m: re.Match) -> str:
        path = base / m.group(1)
        if not path.is_file():
            raise FileNotFoundError(f"the report links a figure that does not exist: {path}")
        return f'src="data:image/png;base64,{base64.b64encode(path.read_bytes()).decode()}"'

    body = re.sub(r'src="([^":]+\.png)"', inline, body)
    # the marks in colour: within tolerance green, outside it blue when better than the paper, red when worse
    body = (body.replace("✗ better", '<span class="better">✗ better</span>').replace("✗ worse", '<span class="worse">✗ worse</span>')
            .replace("✓", '<span class="ok">✓</span>'))  # fmt: skip
    style = ("body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.45}"
             "table{border-collapse:collapse;font-size:0.85em}td,th{border:1px solid #ccc;padding:2px 6px}"
             "img{max-width:100%}code{background:#f3f3f3;padding:0 3px}"
             ".ok{color:#1a7f37;font-weight:600}.better{color:#0550ae;font-weight:600}.worse{color:#cf222e;font-weight:600}")  # fmt: skip
    return (f"<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>asvrl: the main job</title>"
            f"<style>{style}</style></head><body>\n{body}\n</body></html>\n")  # fmt: skip


if __name__ == "__main__":  # re-render a finished run's report: python -m asvrl.cli.report runs/main
    write_main_report(Path(sys.argv[1]), "(re-rendered)", "python -m asvrl.cli.report " + sys.argv[1],
                      "(unknown)", {})  # fmt: skip
