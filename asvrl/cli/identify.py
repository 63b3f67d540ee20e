"""Identify a vessel's ``VesselParams`` from manoeuvre logs: CSV (format in ``asvrl.sysid.logs``),
ROS 1 bags (``.bag``) or ROS 2 bags (a bag directory, sqlite3 or MCAP; needs ``asvrl[ros]``).

    asvrl identify log1.csv [log2.csv ...] --out vessel.yaml [--slew-rate 1.0 --tick-hz 20]
        [--fit d_lin_u d_quad_u ...] [--prior prior.yaml] [--window 30] [--stride 10]
    asvrl identify field_run_1 field_run_2.bag --odom-topic /local_odom \
        --drive-topic /control_agent/cmd_drive --out vessel.yaml

A bag's ``nav_msgs/Odometry`` and drive command (``heron_msgs/Drive``: left, right) are sampled
at the control period (``--period``, default the drive commands' median interval); an ArduPilot
Rover's DataFlash ``.bin`` (needs ``asvrl[mavlink]``) gives its EKF state (``XKF1``), gyro
(``IMU``) and skid-steer outputs (``RCOU`` C1 / C3), turned from NED into this library's frames.

Writes ``vessel.yaml`` (load it with ``VesselParams.from_yaml``) and, beside it,
``vessel.identification.yaml``: the fitted values with their Gauss-Newton standard deviations,
the prior, the per-channel RMS prediction error before and after, and the settings used.

The actuator between the logged commands and the thrusters: a CSV or bag log records the
commands the Kingfisher's MCU received, and that MCU slews them (1 /s at 20 Hz:
``asvrl.spec.twin.MCUConfig``), so that is the default for them; a DataFlash log records RCOU,
what the autopilot sent to the thrusters, so its default is no slew. ``--slew-rate`` and
``--tick-hz`` set another MCU, ``--no-slew`` none; logs of both kinds together need one of them.
The model used is printed and saved with the settings.

``--demo DIR`` first writes ``--demo-logs`` logs of ``--demo-seconds`` each (3 x 120 s) of the
stage-2 twin (random manoeuvres, sensor errors on) into DIR and identifies from them, so the
command runs with nothing to bring.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from asvrl.cli._common import add_threads, positive_float, positive_int, start
from asvrl.sysid.names import DEFAULT_FIT, PARAMETERS


def format_std(res, name: str) -> str:
    """A parameter's standard deviation for the table; ``at bound`` where the fit left it at its
    bound (its std is undefined there; before, the table printed ``nan``)."""
    return "at bound" if name in res.at_bound else f"{res.std[name]:8.4f}"


def _read_any(path: Path, args):
    """A CSV log, a DataFlash .bin (pymavlink) or a ROS bag (rosbags), by its name."""
    if path.suffix.lower() == ".csv":
        from asvrl.sysid import read_log_csv

        return read_log_csv(path)
    if path.suffix.lower() == ".bin":
        from asvrl.logs import read_dataflash

        return read_dataflash(path, period=args.period)
    from asvrl.logs import BagTopics, read_bag

    return read_bag(path, BagTopics(odometry=args.odom_topic, drive=args.drive_topic), period=args.period)


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("logs", nargs="*",
                    help="CSV logs, ROS 1 bags (.bag), ROS 2 bag directories / .mcap files or ArduPilot DataFlash .bin")  # fmt: skip
    ap.add_argument("--odom-topic", default="/local_odom", help="nav_msgs/Odometry topic of a bag")
    ap.add_argument("--drive-topic", default="/control_agent/cmd_drive",
                    help="drive command topic of a bag (heron_msgs/Drive: left, right)")  # fmt: skip
    ap.add_argument("--period", type=positive_float, default=None,
                    help="a bag's control period [s] (default: the median interval of its drive commands)")  # fmt: skip
    ap.add_argument("--out", default="runs/vessel.yaml", help="identified VesselParams (YAML; default runs/vessel.yaml)")
    ap.add_argument("--fit", nargs="+", default=list(DEFAULT_FIT), choices=PARAMETERS, metavar="NAME",
                    help=f"parameters to fit (of {', '.join(PARAMETERS)})")  # fmt: skip
    ap.add_argument("--prior", help="starting VesselParams YAML (default: the nominal Kingfisher)")
    ap.add_argument("--slew-rate", type=positive_float, default=None,
                    help="the MCU's slew [1/s] between logged commands and thrusters (Kingfisher: 1.0)")  # fmt: skip
    ap.add_argument("--tick-hz", type=positive_float, default=None, help="the MCU's tick rate [Hz] (Kingfisher: 20)")
    ap.add_argument("--no-slew", action="store_true", help="the logs hold what the thrusters ran on: no MCU between")
    ap.add_argument("--window", type=positive_int, default=30, help="window length [rows]")
    ap.add_argument("--stride", type=positive_int, default=10, help="rows between window starts")
    ap.add_argument("--demo", metavar="DIR", help="write twin logs into DIR and identify from them")
    ap.add_argument("--demo-logs", type=positive_int, default=3)
    ap.add_argument("--demo-seconds", type=positive_float, default=120.0)
    add_threads(ap, 1)


def _actuator(ap: argparse.ArgumentParser, args: argparse.Namespace, paths: list[Path]) -> str:
    """Sets ``args.slew_rate`` / ``args.tick_hz`` from the flags or the logs' declared actuator
    (see the module) and says which, in words."""
    from asvrl.spec.twin import MCUConfig

    if args.no_slew and (args.slew_rate is not None or args.tick_hz is not None):
        ap.error("give --no-slew or --slew-rate / --tick-hz, not both")
    if args.no_slew:
        args.slew_rate = args.tick_hz = None
        return "none (--no-slew): the logged commands are what the thrusters ran on"
    if args.slew_rate is not None:
        ticks = f"{args.tick_hz:g} Hz" if args.tick_hz else "one tick per log row"
        return f"an MCU slewing {args.slew_rate:g} /s at {ticks} (--slew-rate, --tick-hz)"
    kinds = {"dataflash" if p.suffix == ".bin" else "kingfisher" for p in paths}
    if len(kinds) > 1:
        ap.error("the logs are DataFlash (thruster outputs, no slew) and CSV / bags (the Kingfisher MCU's input): "
                 "give --slew-rate and --tick-hz, or --no-slew, for all of them")  # fmt: skip
    if kinds == {"dataflash"}:
        args.tick_hz = None
        return "none: a DataFlash log's RCOU is what the autopilot sent to the thrusters (--slew-rate to add an MCU)"
    mcu = MCUConfig()
    args.slew_rate, args.tick_hz = mcu.slew_per_s, args.tick_hz or mcu.tick_hz
    return (f"the Kingfisher MCU, slewing {mcu.slew_per_s:g} /s at {args.tick_hz:g} Hz (asvrl.spec.twin.MCUConfig; "
            "--slew-rate / --tick-hz for another, --no-slew for none)")


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> Path:
    start(args)
    from asvrl.spec import VesselParams
    from asvrl.spec.io import save_yaml
    from asvrl.sysid import identify, simulate_twin_log, write_log_csv

    prior = VesselParams.from_yaml(args.prior) if args.prior else VesselParams()  # read before anything is written
    if args.out and Path(args.out).is_dir():
        ap.error(f"--out {args.out} is a folder; give the VesselParams YAML file to write")
    paths = [Path(p) for p in args.logs]
    if args.demo:
        d = Path(args.demo)
        d.mkdir(parents=True, exist_ok=True)
        for s in range(args.demo_logs):
            write_log_csv(simulate_twin_log(duration_s=args.demo_seconds, seed=s), d / f"twin_log_{s}.csv")
            paths.append(d / f"twin_log_{s}.csv")
    if not paths:
        ap.error("give at least one log (or --demo DIR)")
    actuator = _actuator(ap, args, paths)
    print(f"actuator model: {actuator}", flush=True)
    for flag, value in (("--slew-rate", args.slew_rate), ("--tick-hz", args.tick_hz)):
        if value is not None and not (math.isfinite(value) and value > 0):
            ap.error(f"{flag} must be a positive number, got {value}")  # before: -20 looped for ever
    try:
        logs = [_read_any(p, args) for p in paths]
    except (ValueError, OSError) as e:  # a log is outside input: its problem is named, not traced back
        ap.error(str(e))
    res = identify(logs, prior=prior, fit=args.fit, window_steps=args.window, stride=args.stride,
                   slew_rate=args.slew_rate, tick_hz=args.tick_hz)  # fmt: skip
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    res.vessel.to_yaml(out)
    report = {
        "logs": [str(p) for p in paths], "windows": res.windows, "lbfgs_evaluations": res.iterations,
        "parameters": {n: {"prior": res.prior[n], "fit": res.values[n], "std": res.std[n]} for n in res.values},
        "rms_before": dict(zip(("x", "y", "psi", "u", "v", "r"), res.rms_before)),
        "rms_after": dict(zip(("x", "y", "psi", "u", "v", "r"), res.rms_after)),
        "settings": res.config, "actuator": actuator,
    }  # fmt: skip
    save_yaml(report, out.with_suffix(".identification.yaml"))
    print(f"{'parameter':12s} {'prior':>9s} {'fit':>9s} {'std':>8s}")
    for n in res.values:
        print(f"{n:12s} {res.prior[n]:9.4f} {res.values[n]:9.4f} {format_std(res, n):>8s}")
    print("RMS prediction error (x, y, psi, u, v, r): before", [f"{x:.4f}" for x in res.rms_before],
          "after", [f"{x:.4f}" for x in res.rms_after])  # fmt: skip
    print(f"wrote {out} and {out.with_suffix('.identification.yaml')}")
    return out
