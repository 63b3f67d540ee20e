"""Hardware in the loop under attack: the E2 Small mission undisturbed, then with an attacker on a
third socket (random datagrams, crafted STOPs, spoofed COMMANDs to both processes), side by side;
over this library's UDP link and over MAVLink (the twin as an ArduPilot autopilot: then also
full-astern overrides signed with another key under the companion's stream id and timestamps near
2^48, forged positions, 3-byte fragments, and the autopilot forwarding a ground station's
heartbeat and a second boat's telemetry every period).

    python recipes/hil_hostile.py --out docs/hil_hostile.json [--speedup 2 --hostile 100 --transports udp mavlink]

Writes the captures, capture times and each side's dropped-datagram counters of both runs, with
the commit and command that made them. The controller is the scripted heading controller (no
trained policy is needed to test the link).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/hil_hostile.json")
    ap.add_argument("--speedup", type=float, default=2.0)
    ap.add_argument("--hostile", type=int, default=100, help="N: 10 N random datagrams, N STOPs, N COMMANDs per side")
    ap.add_argument("--window", type=float, nargs=2, default=(1.0, 60.0), help="mission seconds of the attack")
    ap.add_argument("--transports", nargs="+", choices=("udp", "mavlink"), default=["udp", "mavlink"])
    args = ap.parse_args(argv)
    if args.speedup <= 0 or args.hostile < 0:
        ap.error("--speedup must be > 0 and --hostile >= 0")
    import torch

    from asvrl.deploy import export_bundle
    from asvrl.deploy.hil import HILFaults, run_hil
    from asvrl.testing.controllers import HeadingController

    torch.set_num_threads(1)
    work = Path(tempfile.mkdtemp(prefix="asvrl-hil-hostile-"))
    bundle = export_bundle(torch.jit.script(HeadingController()), work / "bundle")
    runs = {}
    for transport in args.transports:
        for kind, faults in (("undisturbed", HILFaults()), ("hostile", HILFaults(hostile=args.hostile, hostile_window=tuple(args.window)))):
            name = kind if transport == "udp" else f"{transport} {kind}"
            t0 = time.perf_counter()
            r = run_hil(bundle, work / name.replace(" ", "_"), faults, speedup=args.speedup, mission="E2-small", laps=2,
                        transport=transport)  # fmt: skip
            twin = json.loads((work / name.replace(" ", "_") / "twin_result.json").read_text())
            runs[name] = {"transport": transport, "captured": r.captured, "targets": r.targets, "time_s": round(r.time_s, 1),
                          "capture_times_s": [round(t, 2) for t in twin["capture_times"]], "hostile_sent_per_side": r.hostile_sent,
                          "hostile_mavlink_sent_per_side": r.hostile_mavlink_sent,
                          "forwarded_to_runtime": twin.get("mavlink", {}).get("forwarded", 0),
                          "dropped": r.dropped, "wall_s": round(time.perf_counter() - t0, 1)}  # fmt: skip
            print(name, json.dumps(runs[name]), flush=True)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    out = {"command": " ".join(["python", "recipes/hil_hostile.py", *(argv if argv is not None else sys.argv[1:])]),
           "commit": commit, "speedup": args.speedup, "hostile": args.hostile, "window_s": list(args.window),
           "transports": list(args.transports), "runs": runs}  # fmt: skip
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(out, indent=1) + "\n")
    return out


if __name__ == "__main__":
    main()
