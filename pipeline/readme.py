"""The README's results bullets, rendered from the same data files as RESULTS.md's tables.

Each function takes the docs folder and returns the bullet's lines and the provenance file of the
section that made its data; ``recipes/results.py`` renders them into the README's generated blocks
(with a short provenance tag) and checks them like RESULTS.md's.
"""

from __future__ import annotations

import statistics
from pathlib import Path

from pipeline.common import ROOT, _paper, _rows
from pipeline.flow import readme_flow
from pipeline.obstacles import readme_obstacles

__all__ = ["README_SECTIONS"]


def _summary(docs: Path) -> dict[tuple[str, str, str, str], float]:
    """``(variant, condition, stage, metric) -> mean over seeds`` of ``sweep_summary.csv``."""
    return {(r["variant"], r["condition"], r["stage"], r["metric"]): float(r["mean"])
            for r in _rows(docs / "sweep_summary.csv")}  # fmt: skip


def _span(vals) -> str:
    lo, hi = min(vals), max(vals)
    return f"{lo:.2f}" if f"{lo:.2f}" == f"{hi:.2f}" else f"{lo:.2f}–{hi:.2f}"


def ablation(docs: Path) -> tuple[list[str], Path]:
    s, paper = _summary(docs), _paper()
    rl = sorted({c for v, c, _, _ in s if v == "rate_limited"})
    sr1, sr2 = ([s["rate_limited", c, st, "SR"] for c in rl] for st in ("1", "2"))
    er_gap = [abs(s["rate_limited", c, "2", "ER"] - s["rate_limited", c, "1", "ER"]) for c in rl]

    def pct(ours: float, theirs: float) -> str:
        return f"{100 * abs(ours / theirs - 1):.0f} %"

    i1, i2 = ("rate_limited", "01-Ideal", "1"), ("rate_limited", "01-Ideal", "2")
    nt, ne = s[(*i2, "NT")], s[(*i2, "NE_20Hz")]
    lines = [
        f"- The 14-condition ablation over **five seeds** per policy, both stages, with corrected metrics. Stage 1 "
        f"against the paper's simulation column: success {_span(sr1)} in the {len(rl)} rate-limited conditions; NE₂₀ "
        f"{s[(*i1, 'NE_20Hz')]:.2f} in 01-Ideal against the paper's {paper['01-Ideal']['sim_NE']:.2f}, "
        f"{s[(*i1, 'NE_20Hz')]:.1f} → {s['rate_limited', '07-ThrLoE50', '1', 'NE_20Hz']:.1f} with loss of "
        f"effectiveness α = 0 → 0.5 (the paper {paper['01-Ideal']['sim_NE']:.1f} → {paper['07-ThrLoE50']['sim_NE']:.1f}). "
        f"Stage 2 against the field column: in 01-Ideal NT {nt:.2f} s against {paper['01-Ideal']['field_NT']:.2f} "
        f"({pct(nt, paper['01-Ideal']['field_NT'])} off), NE₂₀ {ne:.1f} against {paper['01-Ideal']['field_NE']:.1f} "
        f"({pct(ne, paper['01-Ideal']['field_NE'])} off), ER {s[(*i2, 'ER')]:.2f} rad against "
        f"{paper['01-Ideal']['field_ER']:.2f}; success {_span(sr2)}; stage 2's ER within {max(er_gap):.2f} rad of "
        f"stage 1's in each rate-limited condition.",
        f"- The policy trained without the rate limiter, on the rate-limited boat (03-NoRateLim), turns ER "
        f"{s['no_rate_limit', '03-NoRateLim', '1', 'ER']:.2f} rad in stage 1 and "
        f"{s['no_rate_limit', '03-NoRateLim', '2', 'ER']:.2f} in stage 2, against the paper's "
        f"{paper['03-NoRateLim']['sim_ER']:.2f} and {paper['03-NoRateLim']['field_ER']:.2f}: it does not weave here.",
    ]  # fmt: skip
    lines.append(_baseline(s))
    return lines, docs / "sweep_provenance.yaml"


def _baseline(s: dict) -> str:
    conds = sorted({c for v, c, _, _ in s if v == "los_baseline"})
    full = [c for c in conds if all(s["los_baseline", c, st, "SR"] == 1.0 for st in ("1", "2"))]
    missed = [c for c in conds if c not in full]
    ne = s["los_baseline", "01-Ideal", "1", "NE_20Hz"], s["rate_limited", "01-Ideal", "1", "NE_20Hz"]
    worst = min(missed, key=lambda c: s["los_baseline", c, "1", "SR"]) if missed else None
    tail = (f"; it has no integral action, and misses goals in {', '.join(missed)} (worst {worst}: SR "
            f"{s['los_baseline', worst, '1', 'SR']:.2f} in stage 1)") if missed else ""
    return (f"- A classical LOS baseline (no training) captures every paper goal in both stages in {len(full)} of "
            f"{len(conds)} conditions, with NE₂₀ {ne[0]:.1f} against the policy's {ne[1]:.1f} in 01-Ideal{tail}.")


def sysid(docs: Path) -> tuple[list[str], Path]:
    p = {r["parameter"]: r for r in _rows(docs / "sysid" / "sysid_parameters.csv")}
    main = ("d_quad_u", "d_quad_r", "gain_left", "gain_right")
    worst = max(abs(float(p[k]["error_pct"])) for k in main)
    cg_mm = 1000 * abs(float(p["cog_y"]["fit_mean"]) - float(p["cog_y"]["true"]))

    def cut(folder: str) -> tuple[float, float, float]:
        e = {r["parameters"]: float(r["position_rms_mean"]) for r in _rows(docs / folder / "sysid_prediction_error.csv")}
        return e["nominal"], e["identified"], e["nominal"] / e["identified"]

    n, i, x = cut("sysid")
    xw = cut("sysid_weather")[2]
    lines = [f"- System identification (beyond the paper) recovers the quadratic surge and yaw damping and both thrust "
             f"gains of a perturbed boat from twin logs within {worst:.1f} % and the CG's lateral offset within "
             f"{cg_mm:.1f} mm, and cuts stage 1's position prediction error against the twin {x:.0f} × ({n:.2f} → "
             f"{i:.3f} m RMS; {xw:.1f} × with current and wind)."]  # fmt: skip
    return lines, docs / "sysid" / "provenance.yaml"


def pitch(docs: Path) -> tuple[list[str], Path]:
    r = next(r for r in _rows(docs / "projection" / "projection_error.csv") if float(r["range_m"]) == 6.0)
    lines = [f"- Pitch compensation from the IMU attitude (beyond the paper) cuts the ground error of a 2° hull pitch "
             f"at 6 m from {float(r['pitch_+2deg']):.1f} m to {float(r['pitch_+2deg_compensated']):.2f} m."]  # fmt: skip
    return lines, docs / "projection" / "provenance.yaml"


def gym(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "benchmarks" / "gym_single_env.csv")
    plain = [float(r["ratio"]) for r in rows if r["path"] == "plain Python"]
    torch_only = [r["condition"] for r in rows if r["path"] != "plain Python"]
    lines = [f"- The single gymnasium env runs {len(plain)} of the {len(rows)} registered conditions in plain Python "
             f"(the rest, {', '.join(torch_only) or 'none'}, through the torch stack) at {_span(plain)} × a plain NumPy "
             f"loop of the bare model (`docs/benchmarks/gym_single_env.csv`), the same run key for key as the torch stack."]  # fmt: skip
    return lines, docs / "benchmarks" / "gym_single_env.provenance.yaml"


def time_to_policy(docs: Path) -> tuple[list[str], Path]:
    rows = _rows(docs / "time_to_policy" / "runs.csv")

    def group(trainer: str, config: str) -> tuple[int, int, list[float]]:
        rs = [r for r in rows if (r["trainer"], r["config"]) == (trainer, config)]
        t = [float(r["solve_train_s"]) for r in rs if r["solve_train_s"]]
        return len(t), len(rs), t

    def med(t: list[float]) -> str:
        return f"{statistics.median(t):.1f} s" if t else "never"

    nf, mf, tf = group("asvrl", "fast")
    np_, _, tp = group("asvrl", "paper-per-network")
    nj, _, tj = group("asvrl", "paper")
    nr, _, tr = group("rsl_rl", "paper")
    ahead = "ahead of" if tp and tr and statistics.median(tp) < statistics.median(tr) else "behind"
    lines = [f"- Time to a solving policy (five seeds each, `docs/time_to_policy/`): `asvrl train --preset fast` "
             f"reaches all 15 paper goals in {nf} of {mf} seeds, after a median {med(tf)} of training "
             f"({min(tf):.1f}–{max(tf):.1f} s) on this 2-core CPU. With the paper configuration and rsl_rl 5.5's "
             f"per-network gradient clip (`PPOConfig(grad_clip=\"per_network\")`), asvrl is {ahead} rsl_rl on the same "
             f"stack: {med(tp)} ({np_} seeds) against {med(tr)} ({nr} seeds). With the joint clip of the paper's rsl_rl "
             f"(the default) it takes {med(tj)} ({nj} seeds)."]  # fmt: skip
    return lines, docs / "time_to_policy" / "provenance.yaml"


def rsl_bench(docs: Path) -> tuple[list[str], Path]:
    it = {r["library"]: float(r["speed_vs_rsl_rl"]) for r in _rows(docs / "rsl_bench" / "summary.csv")}
    ab = {r["run"]: float(r["speed_vs_rsl_rl"]) for r in _rows(docs / "rsl_bench" / "update_ab.csv")}
    key = "asvrl backward=tall-reorder"
    lines = [f"- Per iteration against rsl_rl (paper configuration, one seed, `docs/rsl_bench/`): the update runs "
             f"{ab[key]:.2f} × rsl_rl's when the two are interleaved, and an iteration {it[key]:.2f} × in one "
             f"30-iteration run."]  # fmt: skip
    return lines, docs / "rsl_bench" / "provenance.yaml"


def paper_run(docs: Path) -> tuple[list[str], Path]:
    import json

    sm = json.loads((docs / "paper_run" / "summary.json").read_text())
    first = sm["all_goals_first_iteration"]
    lines = [f"- The paper's PPO run (4096 envs × 48 × 200 = {sm['env_steps'] / 1e6:.1f} M steps, one seed) trains in "
             f"{sm['wall_s'] / 60:.1f} min on this 2-core CPU (the paper: ~10 min on an RTX 3080); its policy reaches "
             f"{sm['goals_reached']} of the 15 paper goals (largest final distance {sm['max_final_distance']:.3f} m)"
             + (f", all first after {first} iterations." if first else ".")]  # fmt: skip
    return lines, docs / "paper_run" / "provenance.yaml"


def twin(docs: Path) -> tuple[list[str], Path]:
    rows = [r for r in _rows(docs / "twin_sensitivity" / "rows.csv") if r["condition"] == "01-Ideal"]

    def er(variant: str) -> list[float]:
        return [float(r["ER"]) for r in rows if r["variant"] == variant]

    d = er("stage 2 (default twin)")
    white, otter = (statistics.mean(er(v)) for v in ("stage 2, white sensor noise (pre-issue-11 model)",
                                                      "stage 2, Otter added mass"))  # fmt: skip
    lines = ["- The twin is consistent with the identified boat (no added mass on top of damping identified without it; "
             "navigation-filter sensor errors): its steady speed, steady turn rate and step responses match stage 1's "
             f"(`RESULTS.md`), and its 01-Ideal ER for the rate-limited policies ({len(d)} seeds) is "
             f"{statistics.mean(d):.2f} ± {statistics.stdev(d):.2f} rad against the field's "
             f"{_paper()['01-Ideal']['field_ER']:.2f} ({white:.2f} with the previous sensor model, {otter:.2f} with the "
             "Otter added mass)."]  # fmt: skip
    return lines, docs / "twin_sensitivity" / "provenance.yaml"


def sac(docs: Path) -> tuple[list[str], Path]:
    """Search and capture: μ against the paper's Gazebo runs, the tracker against μ, the tour
    against the tracker (``search_and_capture/summary.csv``)."""
    by = {(r["group"], r["arbiter"]): {k: (v if k in ("group", "arbiter", "perception") else float(v or "nan"))
                                       for k, v in r.items()} for r in _rows(docs / "search_and_capture" / "summary.csv")}
    gz = {(r["group"].split("-")[0], r["grid"]): r for r in _rows(ROOT / "asvrl" / "integration" / "data" /
                                                                  "paper_integration_runs.csv") if r["type"] == "Gazebo"}
    groups = list(dict.fromkeys(g for g, _ in by))
    e1 = by["E1", "paper"]
    dev = [100 * abs(by[f"E2-{a.lower()}", "paper"][k] / float(gz["E2", a][g]) - 1)
           for a in ("Small", "Large") for k, g in (("time_autonomous_s", "time_autonomous_s"),
                                                     ("total_distance_m", "total_distance_m"))]  # fmt: skip
    fewer = [g for g in groups if by[g, "tracking"]["captured_autonomous"] < by[g, "paper"]["captured_autonomous"]]
    saved = [100 * (1 - by[g, "tracking"]["time_autonomous_s"] / by[g, "paper"]["time_autonomous_s"]) for g in groups]
    drift = by.get(("drift", "tracking")), by.get(("drift", "paper"))
    drift_txt = (f"; drift: {drift[0]['captured_autonomous']:.1f} of {drift[0]['bottles']:.0f} against "
                 f"{drift[1]['captured_autonomous']:.1f}") if all(drift) else ""  # fmt: skip
    catches = "at least as many as μ in every experiment" if not fewer else f"fewer than μ in {', '.join(fewer)}"
    tour = " and ".join(f"{by[g, 'tour']['time_autonomous_s'] / by[g, 'tracking']['time_autonomous_s']:.2f} × in {g}"
                        for g in ("E1", "cluster") if (g, "tour") in by)  # fmt: skip
    lines = [f"- Search and capture on the twin over **{by['E2-small', 'paper']['runs']:.0f} policies** (training seeds): "
             f"with the paper's arbiter μ, E1 catches {e1['captured_autonomous']:.0f} of {e1['bottles']:.0f} bottles in "
             f"{e1['time_autonomous_s']:.0f} ± {e1['time_autonomous_s_std']:.0f} s (the paper's Gazebo: "
             f"{float(gz['E1', 'Large']['time_autonomous_s']):.0f} s), and E2 lands within {max(dev):.0f} % of the "
             f"paper's Gazebo time and distance in both areas. The tracking arbiter catches {catches} (E3 with rendered "
             f"frames included{drift_txt}), in {min(saved):.0f}–{max(saved):.0f} % less time. The tour arbiter (a "
             f"planned collection order) takes the tracker's mean time × {tour.replace(' × in', ' in')}."]  # fmt: skip
    return lines, docs / "search_and_capture" / "provenance.yaml"


README_SECTIONS = {"readme-paper-run": paper_run, "readme-ablation": ablation, "readme-twin": twin, "readme-sysid": sysid, "readme-pitch": pitch, "readme-gym": gym,
                   "readme-time-to-policy": time_to_policy, "readme-rsl-bench": rsl_bench, "readme-sac": sac,
                   "readme-flow": readme_flow, "readme-obstacles": readme_obstacles}  # fmt: skip
