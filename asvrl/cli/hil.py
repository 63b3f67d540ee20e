"""Hardware-in-the-loop: the onboard runtime and the twin in two processes over loopback UDP.

    asvrl hil --policy runs/main/rate_limited/policy.pt --out runs/hil [--speedup 2]

Exports the deployment bundle from ``--policy``, then runs the 15-goal protocol and the Small E2
mission nominally, and the E2 mission once per fault: random pose drops (30 %), a 3 s burst of
dropped poses, detections delayed by 0.5 s, detections reordered, NaN poses, a frozen runtime
clock (3 s), and the runtime process killed and restarted 3 s later. Writes ``hil.csv`` and
``report.md`` (success, time, distance, commands outside [-1, 1], the largest command gap, the
runtime's rejections, the datagrams dropped unread by either side's verifier, and the boat's
thrust inside each fault's window: the expected outcome) and
the in-process references (the same policy on the same missions without the wire). The nominal
E2 mission also runs in real time (speed-up 1), where the command gaps are judged against the
MCU's 0.1 s timeout (at a speed-up, the wall-clock jitter of the processes is multiplied by it).
"""

from __future__ import annotations

import argparse
import csv
import re
from pathlib import Path

from asvrl.cli._common import add_out, add_progress, add_seed, add_threads, bounded_float, start
from asvrl.deploy.hil import HILFaults

#: (name, faults, window where zero thrust is expected or None, what should happen)
SCENARIOS = [
    ("nominal", HILFaults(), None, "all captured"),
    ("pose drops 30 %", HILFaults(pose_drop=0.3), None, "all captured; poses at most ~0.3 s apart"),
    ("pose burst 3 s at 30 s", HILFaults(pose_burst=(30.0, 3.0)), (32.2, 33.0),
     "zero thrust after 1 s without a pose, then resumes"),
    ("detections +0.5 s", HILFaults(detection_delay=0.5), None, "placed with the pose at the image time; all captured"),
    ("detections reordered", HILFaults(detection_reorder=True), None, "all captured"),
    ("NaN poses at 20, 20.1, 45 s", HILFaults(nan_poses=(20.0, 20.1, 45.0)), None, "rejected with a reason; all captured"),
    ("frozen clock 3 s at 40 s", HILFaults(frozen_clock=(40.0, 3.0)), (42.2, 43.0),
     "zero thrust once the poses run > 1 s ahead of the clock, then resumes"),
    ("runtime killed at 50 s, restarted 3 s later", HILFaults(kill_at=50.0, restart_after=3.0), (51.2, 53.0),
     "the MCU's timeout stops the thrusters; the mission resumes from the saved tour"),
]  # fmt: skip


def slug(name: str) -> str:
    """A scenario's name for the command line: no spaces, no ``%`` (``"pose drops 30 %"`` ->
    ``"pose-drops-30pct"``)."""
    return re.sub(r"[^a-z0-9.]+", "-", name.lower().replace("%", "pct")).strip("-")


#: every scenario ``asvrl hil --scenarios`` runs, by slug: (display name, what should happen)
SCENARIO_NAMES = {slug(n): (n, e) for n, e in [("goals (nominal)", "the 15 paper goals: the same success as in process"),
                                                ("nominal, real time", "all captured at 1 x; command gaps < 0.1 s"),
                                                *((n, e) for n, _, _, e in SCENARIOS)]}  # fmt: skip


def flag(row: dict, rows: list[dict]) -> str:
    """A warning for a run that did worse than the same mission in process with no fault injected
    (the machine could not keep up at this speed-up), or whose runtime saw stale poses without a
    fault that drops them; empty otherwise."""
    ref = next((r for r in rows if r["scenario"].startswith("in-process") and r["mission"] == row["mission"]), None)
    got = int(str(row.get("success", "0/1")).split("/")[0])
    faults_free = row["scenario"] in ("goals (nominal)", "nominal, real time")
    if ref is not None and faults_free and got < int(str(ref["success"]).split("/")[0]):
        return f"below the in-process {ref['success']}: too fast for this machine? try a lower --speedup"
    if faults_free and "pose # s old" in str(row.get("reasons", "")):
        return "stale poses without a fault: the runtime fell behind; try a lower --speedup"
    if row.get("dropped_unread"):  # no scenario here sends a hostile datagram: every one is honest
        return f"{row['dropped_unread']} honest datagrams dropped unread ({row['dropped_reasons']})"
    return ""


def _dropped(dropped: dict) -> dict:
    """The datagrams each side's verifier dropped unread: the total and ``side reason n`` for each."""
    counts = {f"{side} {why}": n for side, reasons in dropped.items() for why, n in reasons.items() if n}
    return {"dropped_unread": sum(counts.values()), "dropped_reasons": "; ".join(f"{k} {n}" for k, n in counts.items())}


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--policy", required=True, help="policy.pt or checkpoint.pt")
    add_out(ap, "runs/hil")
    ap.add_argument("--speedup", type=bounded_float(0.1, 100.0), default=2.0,
                    help="mission seconds per wall second (1: real time; on a busy 2-core machine 4 is too fast)")  # fmt: skip
    add_seed(ap, 0, " of the twin's weather and sensors")
    ap.add_argument("--scenarios", nargs="+", default=None, metavar="SCENARIO",
                    help="which scenarios (default: all; `asvrl list scenarios` names them), or 'goals'")
    ap.add_argument("--transport", choices=("udp", "mavlink"), default="udp",
                    help="udp: this library's messages; mavlink: the twin speaks as an ArduPilot Rover autopilot")  # fmt: skip
    add_threads(ap, 1)
    add_progress(ap)


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> None:
    if not Path(args.policy).is_file():
        ap.error(f"policy not found: {args.policy}")
    if not args.speedup > 0:
        ap.error("--speedup must be > 0")
    by_slug = {**{k: v[0] for k, v in SCENARIO_NAMES.items()}, **{v[0]: v[0] for v in SCENARIO_NAMES.values()}}
    unknown = [n for n in (args.scenarios or []) if n not in by_slug and n != "goals"]
    if unknown:
        ap.error(f"unknown scenario(s) {unknown}; known: {sorted(SCENARIO_NAMES)} or 'goals' (`asvrl list scenarios`)")
    if args.scenarios:  # slugs and display names alike; the runs keep their display names
        args.scenarios = [by_slug.get(n, n) for n in args.scenarios]
    start(args)

    from asvrl.deploy import export_bundle
    from asvrl.deploy.contract import timing_summary
    from asvrl.deploy.hil import max_thrust, run_hil
    from asvrl.envs.twin import TwinConfig, WeatherConfig, as_controller
    from asvrl.evaluation import run_stage2
    from asvrl.integration import NearestEligibleArbiter, run_mission
    from asvrl.integration.experiments import e2_mission

    out = Path(args.out)
    bundle = export_bundle(args.policy, out / "bundle")
    rows = []
    from asvrl.deploy.export import policy_module

    policy = policy_module(args.policy)  # a policy.pt or a checkpoint.pt, the same loader as the bundle's
    if policy is not None:  # the in-process references
        ref = run_stage2(policy, "01-Ideal", base_config=TwinConfig(weather=WeatherConfig(enabled=False)), seed=args.seed)
        rows.append({"scenario": "in-process: 15 goals (stage 2, calm)", "mission": "goals",
                     "success": f"{int(ref.metrics['SR'].sum())}/15"})  # fmt: skip
        rm = run_mission(as_controller(policy), e2_mission("small"), NearestEligibleArbiter(), seed=args.seed)
        rows.append({"scenario": "in-process: E2 Small", "mission": "E2-small", "success": f"{rm.captured}/5",
                     "time_s": round(rm.time_s, 1), "distance_m": round(rm.distance_m, 1)})  # fmt: skip
    todo = [("goals (nominal)", HILFaults(), None, "same success as in process", "goals", args.speedup),
            ("nominal, real time", HILFaults(), None, "all captured; command gaps < 0.1 s", "E2-small", 1.0)]
    todo += [(n, f, w, e, "E2-small", args.speedup) for n, f, w, e in SCENARIOS]
    if args.scenarios:
        todo = [s for s in todo if s[0] in args.scenarios or (s[4] == "goals" and "goals" in args.scenarios)]
    from tqdm.auto import tqdm

    bar = tqdm(todo, desc="hil", unit="scenario", disable=args.no_progress, dynamic_ncols=True)
    for name, faults, window, expect, mission, speed in bar:
        bar.set_postfix_str(slug(name))
        r = run_hil(bundle, out / "runs" / slug(name), faults, speedup=speed, transport=args.transport,
                    seed=args.seed, mission=mission)  # fmt: skip
        reasons = sorted({re.sub(r"-?\d+(\.\d+)?", "#", why.split(" (")[0]) for _, why in r.rejections})
        row = {"scenario": name, "mission": mission, "speedup": speed, "success": f"{r.captured}/{r.targets}", "time_s": round(r.time_s, 1),
               "distance_m": round(r.distance_m, 1), "commands": r.commands, "outside_[-1,1]": r.out_of_range,
               "max_gap_s": round(r.max_command_gap_s, 3), "gap_p99_s": round(r.command_gap_p99_s, 3),
               "gaps_over_0.1s": r.gaps_over_mcu_timeout,
               "rejections": len(r.rejections), "reasons": "; ".join(reasons), "expected": expect,
               "wall_s": round(r.wall_s, 1), **_dropped(r.dropped)}  # fmt: skip
        row.update(timing_summary(r.timing))  # the bundle's timing contract against what was measured
        if window is not None:
            row["max_thrust_in_window"] = round(max_thrust(r, *window), 3)
            row["window_s"] = f"{window[0]}-{window[1]}"
        if mission == "goals":
            row["final_distances"] = " ".join(f"{x:.3f}" if x == x else "miss" for x in r.final_distance)
        row["flag"] = flag(row, rows)
        rows.append(row)
        bar.write(str(row))
    _write_outputs(out, args, rows)
    print(f"report: {out / 'report.md'}")


def _write_outputs(out: Path, args: argparse.Namespace, rows: list[dict]) -> None:
    """``hil.csv`` (every column of every run) and ``report.md`` (the runs and the timing contract)."""
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with (out / "hil.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    cols = ["scenario", "speedup", "success", "time_s", "distance_m", "outside_[-1,1]", "max_gap_s", "gap_p99_s",
            "gaps_over_0.1s", "rejections", "dropped_unread",
            "max_thrust_in_window", "expected", "flag"]  # fmt: skip
    link = ("MAVLink 2, signed: the twin as an ArduPilot Rover autopilot" if args.transport == "mavlink"
            else "this library's signed UDP datagrams")  # fmt: skip
    lines = ["# Hardware in the loop", "", f"Speed-up {args.speedup} x; transport {args.transport} ({link}); "
             f"policy `{args.policy}`.", "",
             "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]  # fmt: skip
    lines += ["| " + " | ".join(str(r.get(c, "")) for c in cols) + " |" for r in rows]
    tcols = ["scenario", "declared_period_s", "tick_period_p99_s", "declared_max_pose_age_s", "pose_age_p99_s",
             "pose_age_max_s", "declared_detection_latency_s", "detection_age_p99_s", "violations_tick_period",
             "violations_pose_age", "violations_detection_latency", "violations_actuator_slew"]  # fmt: skip
    timed = [r for r in rows if "declared_period_s" in r]
    if timed:
        lines += ["", "## Timing: the bundle's contract (declared) against measured, mission seconds", "",
                  "| " + " | ".join(tcols) + " |", "|" + "---|" * len(tcols)]  # fmt: skip
        lines += ["| " + " | ".join(str(r.get(c, "")) for c in tcols) + " |" for r in timed]
    (out / "report.md").write_text("\n".join(lines) + "\n")
