"""RESULTS.md's tables: one renderer per generated block, each from the data files under docs/.

Each takes the docs folder and returns the block's lines and the provenance file of the section
that made the data; ``recipes/results.py`` renders them (provenance line, staleness) and checks them.
"""

from __future__ import annotations

import statistics
from pathlib import Path

from pipeline.common import _load, _paper, _rows  # noqa: F401
from pipeline.sweep import field_row, norate_reading, sweep_findings, sweep_trials


# ---------------------------------------------------------------------------------------- sections
def gym_single_env(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "benchmarks" / "gym_single_env.csv")
    lines = ["| condition | path | steps/s | × a plain NumPy loop |", "|---|---|---|---|"]
    lines += [f"| {r['condition']} | {r['path']} | {int(r['steps_per_s']):,} | {float(r['ratio']):.2f} |" for r in rows]
    worst = min(rows, key=lambda r: float(r["ratio"]))
    lines += ["", f"The plain NumPy loop (the bare model, no disturbance) ran {int(rows[0]['numpy_steps_per_s']):,} steps/s "
              f"in the same run; the slowest condition is {worst['condition']} at {float(worst['ratio']):.2f} ×."]  # fmt: skip
    return lines, docs / "benchmarks" / "gym_single_env.provenance.yaml"


def env_throughput(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "benchmarks" / "env_throughput.csv")
    regimes = list(dict.fromkeys(r["actions"] for r in rows))
    by = {(r["actions"], r["variant"]): r for r in rows}
    # the targets of the project's performance notes (x the raw loop, N = 4096, 2 threads)
    targets = {"ASVEnv, native auto-reset": 0.85, "train stack, native auto-reset": 0.7,
               "ASVEnv(compile_step=True)": 2.0, "train stack, compiled step": 0.7}  # fmt: skip
    head = " | ".join(f"{a}: steps/s | {a}: × raw" for a in regimes)
    lines = [f"| variant | {head} | target |", "|---|" + "---|---|" * len(regimes) + "---|"]
    for v in dict.fromkeys(r["variant"] for r in rows):
        cells = " | ".join(f"{int(by[a, v]['steps_per_s']):,} | {float(by[a, v]['x_raw']):.2f}" for a in regimes)
        tgt = targets.get(v)
        mark = "" if tgt is None else f"≥ {tgt:g} × " + ("✔" if all(float(by[a, v]["x_raw"]) >= tgt for a in regimes)
                                                         else "✗")  # fmt: skip
        lines.append(f"| {v} | {cells} | {mark} |")
    vec = [float(by[a, "gymnasium make_vec (01-Ideal)"]["x_raw"]) / float(by[a, "torchrl stack (01-Ideal)"]["x_raw"])
           for a in regimes]  # fmt: skip
    resets = ", ".join(f"{a} {float(by[a, 'train stack, native auto-reset']['resets_per_step']):.1f}" for a in regimes)
    r0 = rows[0]
    lines += ["", f"N = {r0['num_envs']}, {r0['threads']} threads, the best of {r0['blocks']} interleaved blocks of 20 "
              f"steps, one run. `make_vec` against the torchrl stack it wraps: "
              + ", ".join(f"{a} {x:.2f} ×" for a, x in zip(regimes, vec)) + " (target ≥ 0.5 ×). Envs reset per step "
              f"in the training stack: {resets}."]  # fmt: skip
    return lines, docs / "benchmarks" / "env_throughput.provenance.yaml"


def performance(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "benchmarks" / "performance.csv")
    lines = ["| what | measured | in the same run | target | met |", "|---|---|---|---|---|"]
    for r in rows:
        met = {"yes": "✔", "no": "✗"}.get(r["met"], "")
        lines.append(f"| {r['what']} | {r['measured']} {r['unit']} | {r['same_run']} | {r['target']} | {met} |")
    return lines, docs / "benchmarks" / "performance.provenance.yaml"


def paper_run(docs: Path) -> tuple[list[str], Path]:
    import json

    d = docs / "paper_run"
    sm = json.loads((d / "summary.json").read_text())
    log = _rows(d / "train_log.csv")
    collect = statistics.median(float(r["collect_s"]) for r in log)
    update = statistics.median(float(r["update_s"]) for r in log)
    first = sm["all_goals_first_iteration"]
    when = f"iteration **{first}**, {sm['all_goals_first_wall_s']:.0f} s of training" if first else "not within the run"
    lines = ["| figure | value |", "|---|---|",
             f"| training, {len(log)} iterations, {sm['env_steps'] / 1e6:.1f} M env steps | **{sm['wall_s']:.1f} s "
             f"({sm['wall_s'] / 60:.1f} min), {sm['env_steps_per_s'] / 1e3:.1f} k env-steps/s** on this 2-core CPU; the "
             "paper: ~10 min on an RTX 3080 |",
             f"| per iteration (median) | collection {collect:.2f} s + update {update:.2f} s "
             f"({100 * update / (collect + update):.0f} %) |",
             f"| all 15 paper goals first reached (stage 1, first-approach FD ≤ 0.15 m, checked every 10 iterations) | {when} |",
             f"| final policy on the 15 goals | {sm['goals_reached']}/15, largest final distance "
             f"{sm['max_final_distance']:.3f} m |",
             f"| final episode success / return | {sm['final_success']:.2f} / {sm['final_return']:.2f} |"]  # fmt: skip
    return lines, d / "provenance.yaml"


def stage_gap(docs: Path) -> tuple[list[str], Path]:
    steps = _rows(docs / "step_responses.csv")
    models = list(dict.fromkeys(r["model"] for r in steps))
    lines = ["| step | " + " | ".join(models) + " |", "|---|" + "---|" * len(models)]
    by = {(r["step"], r["model"]): r for r in steps}
    for step in dict.fromkeys(r["step"] for r in steps):
        unit = "m/s" if step.startswith("surge") else "rad/s"
        lines.append(f"| {step}: steady {unit} / time to 63 % | " + " | ".join(
            f"{float(by[step, m]['steady']):.3f} / {float(by[step, m]['t63_s']):.1f} s" for m in models) + " |")  # fmt: skip
    yaw = [k for k in dict.fromkeys(r["step"] for r in steps) if k.startswith("yaw")][0]
    ref, otter = by[yaw, models[0]], by[yaw, models[-1]]
    lines += ["", f"In the yaw step the last column turns {100 * (float(otter['steady']) / float(ref['steady']) - 1):.0f} % "
              f"faster in steady state than stage 1 and takes {float(otter['t63_s']) / float(ref['t63_s']):.1f} × as long "
              "to 63 %. The same random command sequence, each twin configuration against stage 1:", "",
              "| twin configuration | largest position difference to stage 1, mean (min–max over seeds) | path |",
              "|---|---|---|"]  # fmt: skip
    lines += [f"| {r['twin']} | {float(r['max_diff_mean_m']):.3f} m ({float(r['max_diff_min_m']):.3f}–"
              f"{float(r['max_diff_max_m']):.3f}) | {float(r['path_m']):.1f} m |" for r in _rows(docs / "stage_gap.csv")]  # fmt: skip
    return lines, docs / "stage_gap.provenance.yaml"


def train_vs_rsl_rl(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "rsl_bench" / "summary.csv")
    lines = ["| run | s / iteration, median from iteration 3 | collection | update | mean over every iteration | "
             "all 15 goals first at | speed against rsl_rl |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        lines.append(f"| {r['library']} | {float(r['median_s_per_iteration']):.3f} | {float(r['median_collect_s']):.3f} | "
                     f"{float(r['median_update_s']):.3f} | {float(r['s_per_iteration']):.3f} | "
                     f"{('iteration ' + r['first_iteration_all_15']) if r['first_iteration_all_15'] else 'not within the run'} | "
                     f"**{float(r['speed_vs_rsl_rl']):.2f} ×** |")  # fmt: skip
    ab = docs / "rsl_bench" / "update_ab.csv"
    if ab.exists():
        ab_rows = _rows(ab)
        lines += ["", f"The update alone, the runs interleaved ({ab_rows[0]['rounds']} rounds after one of warm-up, "
                  "each on a rollout of the same stack):", "",
                  "| run | update [s], median | fastest | speed against rsl_rl |", "|---|---|---|---|"]  # fmt: skip
        lines += [f"| {r['run']} | {float(r['median_update_s']):.3f} | {float(r['min_update_s']):.3f} | "
                  f"**{float(r['speed_vs_rsl_rl']):.2f} ×** |" for r in ab_rows]  # fmt: skip
    return lines, docs / "rsl_bench" / "provenance.yaml"


def time_to_policy(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "time_to_policy" / "runs.csv")
    groups = list(dict.fromkeys((r["trainer"], r["config"]) for r in rows))
    lines = ["| trainer | configuration | seeds at 15/15 | time to 15/15 [s], median (min–max) | env steps to 15/15, "
             "median | s per iteration | final stage 1 NT / NE₂₀ / ER / SR | final stage 2 NT / NE₂₀ / ER / SR | "
             "worst seed: highest ER, stage 1 / 2 | worst seed: lowest SR, stage 1 / 2 |",
             "|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for trainer, config in groups:
        rs = [r for r in rows if (r["trainer"], r["config"]) == (trainer, config)]
        solved = [r for r in rs if r["solve_train_s"]]
        t = [float(r["solve_train_s"]) for r in solved]
        steps = [int(r["solve_env_steps"]) for r in solved]

        def m(k: str, rs=rs) -> str:
            return f"{statistics.mean(float(r[k]) for r in rs):.2f}"

        def worst(k: str, pick, rs=rs) -> str:  # the seed at the extreme of k, and its value
            r = pick(rs, key=lambda r: float(r[k]))
            return f"{float(r[k]):.2f} (seed {r['seed']})"

        timing = f"{statistics.median(t):.1f} ({min(t):.1f}–{max(t):.1f})" if t else "never"
        lines.append(f"| {trainer} | {config} | {len(solved)} of {len(rs)} | {timing} | "
                     f"{f'{statistics.median(steps) / 1e6:.2f} M' if steps else '–'} | {m('s_per_iteration')} | "
                     f"{m('s1_NT')} / {m('s1_NE_20Hz')} / {m('s1_ER')} / {m('s1_SR')} | "
                     f"{m('s2_NT')} / {m('s2_NE_20Hz')} / {m('s2_ER')} / {m('s2_SR')} | "
                     f"{worst('s1_ER', max)} / {worst('s2_ER', max)} | {worst('s1_SR', min)} / {worst('s2_SR', min)} |")  # fmt: skip
    return lines, docs / "time_to_policy" / "provenance.yaml"


def time_to_policy_findings(docs: Path) -> tuple[list[str], Path]:
    """The clip's effect (iterations and seconds to 15/15) and the fast preset against its targets."""
    rows = _rows(docs / "time_to_policy" / "runs.csv")

    def solved(config: str, trainer: str = "asvrl", key: str = "solve_train_s") -> list[float]:
        return [float(r[key]) for r in rows if r["config"] == config and r["trainer"] == trainer and r[key]]

    med = lambda v: statistics.median(v)  # noqa: E731
    lines = []
    if solved("paper-per-network") and solved("paper", "rsl_rl"):
        lines.append(f"- With `grad_clip=\"per_network\"` asvrl reaches all 15 goals at a median of "
                     f"{med(solved('paper-per-network', key='solve_iteration')):.0f} iterations against rsl_rl's "
                     f"{med(solved('paper', 'rsl_rl', 'solve_iteration')):.0f}, in {med(solved('paper-per-network')):.1f} s "
                     f"of training against {med(solved('paper', 'rsl_rl')):.1f} s (medians, five seeds each); with the "
                     f"joint clip it takes {med(solved('paper', key='solve_iteration')):.0f} iterations and "
                     f"{med(solved('paper')):.1f} s.")  # fmt: skip
    fast = [r for r in rows if r["config"] == "fast"]
    if fast and solved("fast"):
        t = med(solved("fast"))
        moon = "met" if t <= 30 else f"missed by {t - 30:.1f} s"
        lines.append(f"- **The fast preset** reaches 15/15 in a median of {t:.1f} s: the ≤ 60 s target is "
                     f"{'met' if t <= 60 else 'missed'}, the ≤ 30 s moonshot {moon}.")  # fmt: skip
        ref = {r["metric"]: float(r["mean"]) for r in _rows(docs / "sweep_summary.csv")
               if r["variant"] == "rate_limited" and r["condition"] == "01-Ideal" and r["stage"] == "1"}  # fmt: skip
        parts = []
        for m, unit in (("NT", " s"), ("NE_20Hz", ""), ("ER", " rad"), ("SR", "")):
            ours = statistics.fmean(float(r[f"s1_{m}"]) for r in fast)
            ok = abs(ours / ref[m] - 1) <= 0.10
            text = f"{m.replace('_20Hz', '₂₀')} {ours:.2f} against {ref[m]:.2f}{unit}: {'within' if ok else '**not** within'} 10 %"
            if not ok:
                worst = max(fast, key=lambda r: abs(float(r[f"s1_{m}"]) - ref[m]))
                rest = [float(r[f"s1_{m}"]) for r in fast if r is not worst]
                text += f" (seed {worst['seed']} at {float(worst[f's1_{m}']):.2f}, the others {min(rest):.2f}–{max(rest):.2f})"
            parts.append(text)
        lines.append("- Its final stage-1 01-Ideal metrics against the paper configuration's five-seed means from the "
                     "sweep: " + "; ".join(parts) + ".")  # fmt: skip
    return lines, docs / "time_to_policy" / "provenance.yaml"


def sb3_ppo(docs: Path) -> tuple[list[str], Path]:
    import json

    rows = _rows(docs / "sb3_ppo" / "progress.csv")
    s = json.loads((docs / "sb3_ppo" / "summary.json").read_text())
    lines = ["| env steps | training time [s] | success, episodes ended in training | success, 100 evaluation episodes |",
             "|---|---|---|---|"]  # fmt: skip
    lines += [f"| {int(r['env_steps']):,} | {float(r['train_s']):.0f} | {float(r['training_success']):.2f} | "
              f"{float(r['eval_success']):.2f} |" for r in rows]  # fmt: skip
    m = s["stage1_01_ideal"]
    lines += ["", f"One seed ({s['seed']}), {s['num_envs']} envs, condition `{s['condition']}`. The final model through "
              f"`SB3Controller` on the 15 paper goals in stage 1: {s['paper_goals_stage1']}/15, NT {m['NT']:.2f}, "
              f"NE₂₀ {m['NE_20Hz']:.1f}, ER {m['ER']:.2f}, SR {m['SR']:.2f}."]  # fmt: skip
    return lines, docs / "sb3_ppo" / "provenance.yaml"


def norate_trainer(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "norate_trainer" / "rows.csv")
    lines = ["| trainer | seed | condition | stage | ER | NE₂₀ | SR | mean \\|command\\| | limiter binds |",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in rows:
        for cond in ("03", "04"):
            for s in (1, 2):
                k = f"{cond}_s{s}"
                lines.append(f"| {r['trainer']} | {r['seed']} | {cond} | {s} | {float(r[k + '_ER']):.2f} | "
                             f"{float(r[k + '_NE20']):.1f} | {float(r[k + '_SR']):.2f} | {float(r[k + '_mean_abs_command']):.2f} | "
                             f"{float(r[k + '_limiter_binds']):.2f} |")  # fmt: skip
    return lines, docs / "norate_trainer" / "provenance.yaml"


def _seeds_cell(vals: list[float], digits: int = 2) -> str:
    """Mean and, for a few seeds, each seed's value: ``0.34 (0.53, 0.15)``."""
    m = statistics.mean(vals)
    return f"{m:.{digits}f} ({', '.join(f'{v:.{digits}f}' for v in vals)})" if len(vals) > 1 else f"{m:.{digits}f}"


#: the norate screen's columns: (CSV key, header, digits)
_SCREEN_COLS = (("03_s1_ER", "03 s1 ER", 2), ("03_s1_NE20", "03 s1 NE₂₀", 1), ("03_s1_SR", "03 s1 SR", 2),
                ("03_s2_ER", "03 s2 ER", 2), ("03_s2_SR", "03 s2 SR", 2), ("04_s1_ER", "04 s1 ER", 2),
                ("04_s2_SR", "04 s2 SR", 2), ("03_s1_mean_abs_command", "03 s1 mean \\|command\\|", 2),
                ("03_s1_limiter_binds", "03 s1 limiter binds", 2))  # fmt: skip


def norate_screen(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "norate_screen" / "rows.csv")
    lines = ["| candidate | seeds | " + " | ".join(h for _, h, _ in _SCREEN_COLS) + " |",
             "|---|---|" + "---|" * len(_SCREEN_COLS)]  # fmt: skip
    for cand in dict.fromkeys(r["candidate"] for r in rows):
        rs = sorted((r for r in rows if r["candidate"] == cand), key=lambda r: int(r["seed"]))  # parallel jobs finish in any order
        cells = [_seeds_cell([float(r[k]) for r in rs], d) for k, _, d in _SCREEN_COLS]
        lines.append(f"| {cand} | {', '.join(r['seed'] for r in rs)} | " + " | ".join(cells) + " |")
    from asvrl.evaluation.ablation import PAPER_TABLE_PATH, load_paper_table

    p = load_paper_table(PAPER_TABLE_PATH)
    paper = "; ".join(f"{c[:2]} ER {p[c]['sim_ER']:.2f} / {p[c]['field_ER']:.2f}, NE {p[c]['sim_NE']:.1f} / "
                      f"{p[c]['field_NE']:.1f}, SR {p[c]['sim_SR']:.2f} / {p[c]['field_SR']:.2f}"
                      for c in ("03-NoRateLim", "04-LDandNRL"))  # fmt: skip
    lines += ["", f"Each cell: the mean over the seeds, then each seed's value in brackets. The paper (sim / field): {paper}."]
    return lines, docs / "norate_screen" / "provenance.yaml"


def gap_direction(docs: Path) -> tuple[list[str], Path]:
    from asvrl.evaluation.ablation import PAPER_TABLE_PATH, load_paper_table

    paper = load_paper_table(PAPER_TABLE_PATH)
    rows = [r for f in ("rate_limited", "no_rate_limit") for r in _rows(docs / "gap_direction" / f / "rows.csv")]
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    conds = sorted(dict.fromkeys(r["condition"] for r in rows))
    er = {(c, v): statistics.mean(float(r["ER"]) for r in rows if r["condition"] == c and r["variant"] == v)
          for c in conds for v in variants}  # fmt: skip
    lines = ["| condition (policies) | " + " | ".join(variants) + " | paper sim / field |",
             "|---|" + "---|" * (len(variants) + 1)]  # fmt: skip
    for c in conds:
        n = len({r["policy"] for r in rows if r["condition"] == c})
        lines.append(f"| {c} ({n}) | " + " | ".join(f"{er[c, v]:.2f}" for v in variants)
                     + f" | {paper[c]['sim_ER']:.2f} / {paper[c]['field_ER']:.2f} |")  # fmt: skip
    def below(a: dict[str, float], b: dict[str, float]) -> str:
        """In how many conditions ``a`` < ``b``, and by at most how much."""
        d = [b[c] - a[c] for c in conds if a[c] < b[c]]
        return f"{len(d)} of {len(conds)}" + (f" (by at most {max(d):.2f} rad)" if d else "")

    col = {v: {c: er[c, v] for c in conds} for v in variants}
    lines += ["", f"Mean ER over the policies. Below {variants[0]} in: "
              + "; ".join(f"{v}: {below(col[v], col[variants[0]])}" for v in variants[1:])
              + ". The paper's field ER is below its simulation in "
              + below({c: paper[c]["field_ER"] for c in conds}, {c: paper[c]["sim_ER"] for c in conds}) + "."]  # fmt: skip
    return lines, docs / "gap_direction" / "provenance.yaml"


def _first_table(path: Path) -> list[str]:
    """The first Markdown table of ``path`` (its header, rule and rows)."""
    lines, started = [], False
    for line in path.read_text().splitlines():
        if line.startswith("|"):
            lines.append(line)
            started = True
        elif started:
            break
    if not lines:
        raise ValueError(f"{path} holds no Markdown table")
    return lines


def _table_section(*parts: str, provenance: str):
    """A section whose block is the table a recipe wrote to ``docs/<parts>``."""

    def fn(docs: Path) -> tuple[list[str], Path]:
        return _first_table(docs.joinpath(*parts)), docs / provenance

    fn.__name__ = "table of docs/" + "/".join(parts)
    return fn


def gym_ppo(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "gym_ppo" / "train_log.csv")
    sr = [float(r["success_rate"]) for r in rows]  # NaN (no episode ended) counts as below
    first = next((i for i in range(len(sr)) if all(x >= 0.9 for x in sr[i:])), None)
    end = rows[-1]
    held = ("never held to the end" if first is None else
            f"≥ 0.9 from iteration {rows[first]['iteration']} on ({float(rows[first]['env_steps']) / 1e6:.1f} M steps, "
            f"{float(rows[first]['wall_s']):.0f} s)")  # fmt: skip
    lines = [f"One seed, {len(rows)} iterations ({float(end['env_steps']) / 1e6:.1f} M env steps, "
             f"{float(end['wall_s']):.0f} s on this 2-core CPU): the training success rate (of the episodes that "
             f"ended in an iteration) is {held}, and {statistics.mean(sr[-10:]):.2f} over the last 10 iterations."]  # fmt: skip
    return lines, docs / "gym_ppo" / "provenance.yaml"


def twin_sensitivity(docs: Path) -> tuple[list[str], Path]:
    """The twin study's table and its reading: ER and energy of each twin variant against the default twin."""
    rows = [r for r in _rows(docs / "twin_sensitivity" / "rows.csv") if r["condition"] == "01-Ideal"]

    def mean(variant: str, k: str) -> float:
        return statistics.mean(float(r[k]) for r in rows if r["variant"] == variant)

    d, n = mean("stage 2 (default twin)", "ER"), mean("stage 2, no sensor errors", "ER")
    fast = mean("stage 2, position error at 1.5 rad/s (velocity error 0.03 m/s)", "ER")
    white = mean("stage 2, white sensor noise (pre-issue-11 model)", "ER")
    otter = mean("stage 2, Otter added mass", "ER")
    energy = mean("stage 2, Otter added mass", "NE_20Hz") / mean("stage 2 (default twin)", "NE_20Hz") - 1
    verdict = "the navigation-filter errors barely move the policy" if abs(d - n) <= 0.05 else "the sensor errors matter"
    lines = _first_table(docs / "twin_sensitivity" / "table.md") + [
        "", f"The default twin's ER ({d:.2f}) is within {abs(d - n):.2f} of the twin without sensor errors ({n:.2f}): "
        f"{verdict}. The datasheet velocity accuracy as a fast process (1.5 rad/s: 0.03 m/s velocity error) or as white "
        f"noise gives ER {fast:.2f} and {white:.2f} ({fast / d:.1f} × and {white / d:.1f} × the default), and the Otter "
        f"added mass {otter:.2f} ({otter / d:.1f} ×, with {100 * energy:.0f} % more energy)."]  # fmt: skip
    return lines, docs / "twin_sensitivity" / "provenance.yaml"


def tour_bound(docs: Path) -> tuple[list[str], Path]:
    """The bound's table, its leg-time model and the tour's gain per mission (``tour_bound/``)."""
    fit = next(r for r in _rows(docs / "tour_bound" / "fit.csv") if r["policy"] == "mean")
    fits = [r for r in _rows(docs / "tour_bound" / "fit.csv") if r["policy"] != "mean"]
    bound = _rows(docs / "tour_bound" / "bound.csv")
    gain = {m: [float(r["gain_vs_greedy_pct"]) for r in bound if r["mission"] == m] for m in dict.fromkeys(r["mission"] for r in bound)}
    per_m, per_rad, per_leg = float(fit["s_per_m"]), float(fit["s_per_rad"]), float(fit["s_per_leg"])
    lines = [f"The leg-time model of {len(fits)} {'policy' if len(fits) == 1 else 'policies'} (fitted on the twin from "
             f"{fit['legs']} of {fit['of']} goal legs): {per_m:.3f} s/m ({1 / per_m:.2f} m/s), {per_rad:.2f} s per radian of "
             f"bearing and {per_leg:.2f} s per leg (rms {float(fit['rms_s']):.2f} s). Every target layout is timed under "
             "that model with the three orders; all orders know every bottle from the start.", "",
             *_first_table(docs / "tour_bound" / "report.md"), "",
             "The planned tour against the greedy order: " + ", ".join(
                 f"{min(v):.0f}–{max(v):.0f} % less time in {m} ({len(v)} layouts)" for m, v in gain.items()) + "."]  # fmt: skip
    return lines, docs / "tour_bound" / "provenance.yaml"


def norate_long(docs: Path) -> tuple[list[str], Path]:
    """The 300-iteration no-rate-limit policy's table and its command energy and rotation in 03."""
    rows = [r for r in _rows(docs / "norate_long_study" / "rows.csv") if r["condition"] == "03-NoRateLim"]
    ne, er = [float(r["NE_20Hz"]) for r in rows], [float(r["ER"]) for r in rows]
    p = _paper()["03-NoRateLim"]
    lines = [*_first_table(docs / "norate_long_study" / "table.md"), "",
             f"In 03 over these evaluations it commands NE₂₀ {min(ne):.1f}–{max(ne):.1f} (the paper's policy: "
             f"{p['sim_NE']:.1f}) and turns ER {min(er):.2f}–{max(er):.2f} rad (the paper: {p['sim_ER']:.2f} in simulation, "
             f"{p['field_ER']:.2f} in the field)."]  # fmt: skip
    return lines, docs / "norate_long_study" / "provenance.yaml"


SECTIONS = {"gym-single-env": gym_single_env, "gym-ppo": gym_ppo, "env-throughput": env_throughput, "paper-run": paper_run, "stage-gap": stage_gap,
            "performance": performance, "time-to-policy": time_to_policy, "time-to-policy-findings": time_to_policy_findings, "train-vs-rsl-rl": train_vs_rsl_rl,
            "sb3-ppo": sb3_ppo,
            "norate-trainer": norate_trainer, "norate-screen": norate_screen, "gap-direction": gap_direction,
            "sweep": _table_section("sweep_report.md", provenance="sweep_provenance.yaml"),
            "sweep-trials": sweep_trials, "field-row": field_row, "sweep-findings": sweep_findings, "norate-reading": norate_reading,
            "gap-table": _table_section("gap_table.md", provenance="sweep_provenance.yaml"),
            "norate-study": _table_section("norate_study", "table.md", provenance="norate_study/provenance.yaml"),
            "norate-long": norate_long,
            "twin-sensitivity": twin_sensitivity,
            "tour-bound": tour_bound}
