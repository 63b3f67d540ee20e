"""RESULTS.md's deployment blocks: hardware in the loop (``hil/seed<k>/hil.csv``, one per policy),
its timing against the bundle's declared contract, and the link under attack (``hil_hostile.json``)."""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

from pipeline.common import _rows


def _hil_runs(docs: Path) -> list[list[dict]]:
    runs = [_rows(p) for p in sorted((docs / "hil").glob("seed*/hil.csv"))]
    if not runs:
        raise FileNotFoundError(2, "no HIL runs", str(docs / "hil" / "seed0" / "hil.csv"))
    return runs


def _col(rs: list[dict], k: str) -> list[float]:
    """The finite values of column ``k`` (a run without detections has no detection age)."""
    return [v for r in rs if r.get(k) not in (None, "") and math.isfinite(v := float(r[k]))]


def hil(docs: Path) -> tuple[list[str], Path]:
    """Per scenario over the policies (one ``hil/seed<k>/hil.csv`` each): success, time, the worst
    command gap and fault-window thrust, the rejections."""
    runs = _hil_runs(docs)
    lines = [f"| scenario | speed-up | success, each of the {len(runs)} policies | mission time [s], mean ± std | "
             "commands outside [−1, 1] | largest command gap [s] | gap p99, largest [s] | gaps over 0.1 s, total | "
             "rejections, total | datagrams dropped unread, total | largest thrust in the fault window | expected |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip

    for scen in dict.fromkeys(r["scenario"] for run in runs for r in run):
        rs = [r for run in runs for r in run if r["scenario"] == scen]
        t = _col(rs, "time_s")
        tm = "" if not t else f"{statistics.mean(t):.1f} ± {statistics.stdev(t):.1f}" if len(t) > 1 else f"{t[0]:.1f}"

        def mx(k: str, digits: int = 3, rs=rs) -> str:
            v = _col(rs, k)
            return f"{max(v):.{digits}f}" if v else ""

        def tot(k: str, rs=rs) -> str:
            v = _col(rs, k)
            return f"{sum(v):.0f}" if v else ""

        lines.append(f"| {scen} | {rs[0].get('speedup', '')} | {', '.join(r['success'] for r in rs)} | {tm} | "
                     f"{tot('outside_[-1,1]')} | {mx('max_gap_s')} | {mx('gap_p99_s')} | {tot('gaps_over_0.1s')} | "
                     f"{tot('rejections')} | {tot('dropped_unread')} | {mx('max_thrust_in_window')} | {rs[0].get('expected', '')} |")  # fmt: skip
    return lines, docs / "hil" / "provenance.yaml"



def hil_timing(docs: Path) -> tuple[list[str], Path]:
    """Per HIL scenario over the policies: the worst 99th percentiles the runtime measured (mission
    seconds) against the bundle's declared timing contract, and every breach counted."""
    runs = _hil_runs(docs)
    timed = [r for run in runs for r in run if r.get("declared_period_s")]
    d = timed[0]
    lines = ["| scenario | tick period p99 [s] | pose age p99 [s] | detection age p99 [s] | command slew p99 [1/s] | "
             "breaches: tick period, pose age, detection latency, command step > slew |", "|---|---|---|---|---|---|",
             f"| *declared (the bundle's manifest)* | {float(d['declared_period_s']):g} | ≤ {float(d['declared_max_pose_age_s']):g} | "
             f"≤ {float(d['declared_detection_latency_s']):.2f} | {float(d['declared_slew_per_s']):g} |  |"]  # fmt: skip
    for scen in dict.fromkeys(r["scenario"] for r in timed):
        rs = [r for r in timed if r["scenario"] == scen]

        def mx(k: str, rs=rs) -> str:
            v = _col(rs, k)
            return f"{max(v):.3f}" if v else "none arrived"

        def tot(k: str, rs=rs) -> str:
            return f"{sum(_col(rs, k)):.0f}"

        lines.append(f"| {scen} | {mx('tick_period_p99_s')} | {mx('pose_age_p99_s')} | {mx('detection_age_p99_s')} | "
                     f"{mx('command_slew_p99_per_s')} | {tot('violations_tick_period')}, {tot('violations_pose_age')}, "
                     f"{tot('violations_detection_latency')}, {tot('violations_actuator_slew')} |")  # fmt: skip
    return lines, docs / "hil" / "provenance.yaml"


def hil_hostile(docs: Path) -> tuple[list[str], Path]:
    """The E2 Small mission undisturbed and under attack, over each transport: captures, times,
    what each side dropped (over MAVLink, the library's link of the camera and the MAVLink link)."""
    data = json.loads((docs / "hil_hostile.json").read_text())
    lines = ["| run | captured | mission time [s] | hostile datagrams sent to each side | dropped at the twin | "
             "dropped at the runtime |", "|---|---|---|---|---|---|"]  # fmt: skip
    runs = data["runs"]
    for name, r in runs.items():
        drop = {side: ", ".join(f"{'MAVLink ' if s_.endswith('_mavlink') else ''}{why} {n}" for s_ in (side, f"{side}_mavlink")
                                for why, n in r["dropped"].get(s_, {}).items() if n) or "0" for side in ("twin", "runtime")}  # fmt: skip
        sent = f"{r['hostile_sent_per_side']}"
        if r.get("hostile_mavlink_sent_per_side"):
            sent += f" + {r['hostile_mavlink_sent_per_side']} MAVLink"
        if r.get("forwarded_to_runtime"):
            sent += f" (+ {r['forwarded_to_runtime']} forwarded by the autopilot to the runtime)"
        lines.append(f"| {name} | {r['captured']}/{r['targets']} | {r['time_s']:g} | {sent} | {drop['twin']} | {drop['runtime']} |")
    lines.append("")
    for quiet_name, hostile_name, what in (("undisturbed", "hostile", "UDP"), ("mavlink undisturbed", "mavlink hostile", "MAVLink")):
        if quiet_name not in runs or hostile_name not in runs:
            continue
        quiet, hostile = runs[quiet_name], runs[hostile_name]
        same = quiet["capture_times_s"] == hostile["capture_times_s"]
        d = hostile["dropped"]
        sent = hostile["hostile_sent_per_side"] + hostile.get("hostile_mavlink_sent_per_side", 0)
        at_twin = sum(d["twin"].values()) + sum(d.get("twin_mavlink", {}).values())
        at_runtime = sum(d["runtime"].values()) + sum(d.get("runtime_mavlink", {}).values())
        dropped_all = at_twin == sent and at_runtime == sent + hostile.get("forwarded_to_runtime", 0)
        extra = (" plus, over MAVLink, forged signed overrides and positions, 3-byte fragments and the autopilot's "
                 "forwarded ground-station heartbeats and second-boat telemetry") if what == "MAVLink" else ""  # fmt: skip
        lines.append(f"Over {what}, under attack ({10 * data['hostile']} random datagrams, {data['hostile']} crafted "
                     f"STOPs and {data['hostile']} spoofed COMMANDs per side{extra}, {data['window_s'][0]:g}–"
                     f"{data['window_s'][1]:g} mission-s, speed-up {data['speedup']:g}) every hostile datagram was "
                     f"{'dropped and counted' if dropped_all else 'NOT all dropped'}, and the capture times are "
                     f"{'identical to the undisturbed run' if same else 'not those of the undisturbed run'}: "
                     f"{', '.join(f'{t:g}' for t in hostile['capture_times_s'])} s"
                     + ("." if same else f" (undisturbed: {', '.join(f'{t:g}' for t in quiet['capture_times_s'])} s).")
                     + "\n")  # fmt: skip
    return lines[:-1] + [lines[-1].rstrip("\n")], docs / "hil_hostile.provenance.yaml"


DEPLOY_SECTIONS = {"hil": hil, "hil-timing": hil_timing, "hil-hostile": hil_hostile}
