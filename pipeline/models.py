"""RESULTS.md's model blocks: system identification (``docs/sysid``, ``docs/sysid_weather``) and the
camera's ground projection (``docs/projection``)."""

from __future__ import annotations

import math
import statistics
from pathlib import Path

from pipeline.common import _rows

#: the table's order: the excited parameters first, sway (barely excited by fixed thrusters) last
SYSID_NAMES = {"d_lin_u": "D_l,u", "d_lin_r": "D_l,r", "d_quad_u": "D_q,u", "d_quad_r": "D_q,r", "gain_left": "thrust gain left",
               "gain_right": "thrust gain right", "cog_y": "CG y", "d_lin_v": "D_l,v", "d_quad_v": "D_q,v"}  # fmt: skip
EXCITED = ("d_lin_u", "d_lin_r", "d_quad_u", "d_quad_r", "gain_left", "gain_right", "cog_y")
#: ground error of ±10 px straight ahead with the Kingfisher's camera, from the project's perception notes
PROJECTION_REFERENCE = {2.0: "0.10", 6.0: "0.88", 9.0: "2.1", 14.0: "5.9"}


def _params(docs: Path, folder: str) -> dict[str, dict]:
    return {r["parameter"]: r for r in _rows(docs / folder / "sysid_parameters.csv")}


def _err(r: dict) -> str:
    """The fit's error: in mm for the CG, else in % of the true value."""
    if r["parameter"] == "cog_y":
        v = f"{1000 * (float(r['fit_mean']) - float(r['true'])):+.1f} mm"
    else:
        v = f"{float(r['error_pct']):+.1f} %"
    return v.replace("-", "−")


def _num(v: str) -> str:
    return f"{float(v):.4g}"


def sysid_parameters(docs: Path) -> tuple[list[str], Path]:
    calm, wx = _params(docs, "sysid"), _params(docs, "sysid_weather")
    lines = ["| parameter | nominal | true | fitted (mean ± spread over the log sets) | Gauss–Newton std | error | with weather |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for k, name in SYSID_NAMES.items():
        r = calm[k]
        unit = " m" if k == "cog_y" else ""
        lines.append(f"| {name} | {_num(r['nominal'])}{unit} | {_num(r['true'])}{unit} | {_num(r['fit_mean'])} ± "
                     f"{_num(r['fit_spread_std'])}{unit} | {_num(r['gauss_newton_std_mean'])} | {_err(r)} | {_err(wx[k])} |")  # fmt: skip
    return lines, docs / "sysid" / "provenance.yaml"


def _prediction(docs: Path, folder: str) -> dict[str, dict]:
    return {r["parameters"]: {k: float(v) for k, v in r.items() if k != "parameters"}
            for r in _rows(docs / folder / "sysid_prediction_error.csv")}  # fmt: skip


def sysid_prediction(docs: Path) -> tuple[list[str], Path]:
    calm, wx = _prediction(docs, "sysid"), _prediction(docs, "sysid_weather")
    names = {"nominal": "nominal Kingfisher", "identified": "identified", "true": "the true parameters"}
    lines = ["| stage-1 parameters | position RMS over 10 s [m] | mean error after 10 s [m] | heading RMS [rad] | "
             "with weather: position RMS [m] |", "|---|---|---|---|---|"]  # fmt: skip
    for k, name in names.items():
        c, w = calm[k], wx[k]
        pos, pos_w = f"{c['position_rms_mean']:.3f}", f"{w['position_rms_mean']:.3f}"
        if k == "identified":
            pos = f"**{pos}** ({calm['nominal']['position_rms_mean'] / c['position_rms_mean']:.0f} × smaller)"
            pos_w = f"**{pos_w}** ({wx['nominal']['position_rms_mean'] / w['position_rms_mean']:.1f} ×)"
        lines.append(f"| {name} | {pos} | {c['final_position_mean_mean']:.3f} | {c['heading_rms_mean']:.3f} | {pos_w} |")
    return lines, docs / "sysid" / "provenance.yaml"


def sysid_findings(docs: Path) -> tuple[list[str], Path]:
    calm, wx = _params(docs, "sysid"), _params(docs, "sysid_weather")
    forces = ("d_lin_r", "d_quad_u", "d_quad_r", "gain_left", "gain_right")
    worst = max(abs(float(p[k]["error_pct"])) for p in (calm, wx) for k in forces)
    cg = [abs(1000 * (float(p["cog_y"]["fit_mean"]) - float(p["cog_y"]["true"]))) for p in (calm, wx)]
    dlu = max(abs(float(p["d_lin_u"]["fit_mean"]) - float(p["d_lin_u"]["true"])) for p in (calm, wx))
    biased = sum(float(calm[k]["error_pct"]) < 0 for k in forces)
    pred = _prediction(docs, "sysid")
    sway = 100 * float(calm["d_quad_v"]["fit_spread_std"]) / float(calm["d_quad_v"]["fit_mean"])
    ratios = [float(calm[k]["fit_spread_std"]) / float(calm[k]["gauss_newton_std_mean"]) for k in EXCITED]
    lines = [f"- **The linear yaw damping, the quadratic surge and yaw damping and both thrust gains are recovered within "
             f"{worst:.1f} %**, the CG's lateral offset within {max(cg):.1f} mm and D_l,u (a small term) within "
             f"{dlu:.2f} N s/m, in calm water and with current and wind. The tests' stated tolerances: on stage-1 logs "
             "every excited parameter to 0.2 % (exact model); on the twin's planar RK4 model 5 % (10 % for D_l,r) and "
             "5 mm for the CG.",
             f"- {biased} of those {len(forces)} come out below the truth, a small common bias: stage 1's semi-implicit "
             "Euler at 0.02 s responds slightly faster than the continuous model the twin integrates with RK4, and the "
             "fit absorbs that. It is why the identified stage 1 predicts the twin *better* than stage 1 with the true "
             f"parameters ({pred['identified']['position_rms_mean']:.3f} m against {pred['true']['position_rms_mean']:.3f} m).",
             f"- **Sway is barely excited** by two fixed thrusters (no lateral force): D_q,v scatters by ±{sway:.0f} % "
             "between log sets. Fit it only from logs with strong turns, or keep the prior.",
             f"- The Gauss–Newton std is {min(ratios):.0f}–{max(ratios):.0f} × smaller than the spread between log sets "
             "(excited parameters): the residuals inside a window are correlated (sensor errors, model mismatch), which "
             "that formula ignores. Treat it as a lower bound; the spread over independent logs is the honest figure."]  # fmt: skip
    return lines, docs / "sysid" / "provenance.yaml"


def projection(docs: Path) -> tuple[list[str], Path]:
    grid = {float(r["range_m"]): r for r in _rows(docs / "projection" / "projection_error.csv")}
    twin = _rows(docs / "projection" / "projection_error_twin.csv")
    at = list(PROJECTION_REFERENCE)
    ours = " / ".join(f"{float(grid[r]['pixel_10px']):.2f}" for r in at)
    cols = [k for k in twin[0] if k.startswith(("fixed", "compensated"))]
    finite = {k: [float(r[k]) for r in twin if math.isfinite(float(r[k]))] for k in cols}  # NaN: the ray misses the water
    mean = {k: statistics.fmean(v) for k, v in finite.items()}
    missed = {k: len(twin) - len(v) for k, v in finite.items() if len(v) < len(twin)}
    p6 = grid[6.0]
    lines = ["| figure | value |", "|---|---|",
             f"| ground error for 10 px at {' / '.join(f'{r:g}' for r in at)} m (range from the camera) | {ours} m "
             f"(reference {' / '.join(PROJECTION_REFERENCE.values())}) |",
             f"| 2° hull pitch at 6 m, fixed calibration vs compensated (IMU 0.1° error) | {float(p6['pitch_+2deg']):.2f} m vs "
             f"{float(p6['pitch_+2deg_compensated']):.2f} m |",
             "| twin run with a bow load: mean error at 3 / 6 / 9 m | fixed "
             + " / ".join(f"{mean[f'fixed_{r}m']:.2g}" for r in (3, 6, 9)) + " m, compensated "
             + " / ".join(f"{mean[f'compensated_{r}m']:.2g}" for r in (3, 6, 9)) + " m |"]  # fmt: skip
    if missed:
        lines += ["", "In the twin run, " + "; ".join(f"`{k}` had no ground point in {n} of {len(twin)} frames (the ray "
                                                     "above the horizon), left out of its mean" for k, n in missed.items()) + "."]  # fmt: skip
    return lines, docs / "projection" / "provenance.yaml"


def metric_corrections(docs: Path) -> tuple[list[str], Path]:
    """The issue-11 comparison table and its two figures: the old NE bias and the largest FD change."""
    table = [ln for ln in (docs / "metric_corrections" / "table.md").read_text().splitlines() if ln.startswith("|")]
    cells = [[c.strip() for c in ln.strip("|").split("|")] for ln in table[2:]]
    bias = [float(c[2].split("(")[1].split("%")[0]) for c in cells if c[0] == "1"]
    fd = max(float(c[3].split(",")[1]) for c in cells)
    span = f"{min(bias):+.1f} %" if min(bias) == max(bias) else f"{min(bias):+.1f} to {max(bias):+.1f} %"
    lines = [*table, "", f"The old stage-1 NE was biased by {span} (stage 2 recorded no "
             f"command after the crossing); the largest FD change over these trials is {100 * fd:.1f} cm."]  # fmt: skip
    return lines, docs / "metric_corrections" / "provenance.yaml"


def pd_path(docs: Path) -> tuple[list[str], Path]:
    """PD_path of the sweep's policies in stage 1 against the paper's simulated PD, per condition
    (the rate-limited variant; 03 and 04 the no-rate-limit one)."""
    from pipeline.common import _paper

    paper = _paper()
    ours = {}
    for r in _rows(docs / "sweep_summary.csv"):
        if r["metric"] == "PD_path" and r["stage"] == "1":
            if r["variant"] == "rate_limited" or (r["variant"] == "no_rate_limit" and r["condition"][:2] in ("03", "04")):
                ours[r["condition"]] = float(r["mean"])
    pairs = [(v, paper[c]["sim_PD"]) for c, v in ours.items() if c in paper]
    below = sum(a < b for a, b in pairs)
    lines = [f"With the sweep's five-seed policies PD_path is {min(a for a, _ in pairs):.3f}–{max(a for a, _ in pairs):.3f} m "
             f"in stage 1 against the paper's PD of {min(b for _, b in pairs):.2f}–{max(b for _, b in pairs):.2f} m, below "
             f"the paper in {below} of {len(pairs)} conditions (rate-limited policies; 03 and 04 the no-rate-limit ones)."]  # fmt: skip
    return lines, docs / "sweep_provenance.yaml"


MODEL_SECTIONS = {"metric-corrections": metric_corrections, "pd-path": pd_path, "sysid-parameters": sysid_parameters, "sysid-prediction": sysid_prediction,
                  "sysid-findings": sysid_findings, "projection": projection}  # fmt: skip
