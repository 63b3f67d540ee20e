"""Search and capture on the twin: the paper's integration experiments, the arbiters side by side.

    asvrl mission --policy runs/main/rate_limited/policy.pt \
        --experiment E2 --arbiter paper tracking tour --out runs/search_and_capture

Experiments: ``E1`` (100 random targets in Large, calm), ``E2`` (5 programmed targets in Small and
in Large, simulated perception), ``E3`` (rendered camera frames through extraction, the ONNX
detector and projection; up to 5 drifting bottles at a time, redeployed after capture), ``drift``
(several bottles in view at once, drifting across the lanes), ``cluster`` (3-5 dense clusters of
8 bottles in Large, calm). Arbiters: ``paper`` (the paper's mu), ``tracking`` (greedy over the
tracker's confirmed tracks), ``tour`` (a re-planned tour over them). Writes ``runs.csv`` (the paper's
integration-table columns plus the arbiter, seed and failure modes), ``summary.csv``,
``report.md`` (mean ± std over seeds beside the paper's figures), ``config.yaml``, one trajectory
PNG per experiment and area (seed 0, the arbiters side by side), ``events/*.json`` (each run's
event log) and, for rendered perception, ``perception.csv`` / ``perception.png`` (detection rate
and projection error against range).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from asvrl.cli._common import add_out, add_progress, add_seeds, add_threads, start

#: the experiments of :data:`asvrl.integration.experiments.EXPERIMENTS` (a test holds them equal;
#: named here so that ``--help`` imports nothing heavy)
EXPERIMENT_NAMES = ("E1", "E2", "E3", "drift", "cluster")
ARBITERS = ("paper", "tracking", "tour")


def make_arbiter(name: str, loop: bool):
    from asvrl.integration import NearestEligibleArbiter, TourArbiter, TrackingArbiter

    if name == "paper":
        return NearestEligibleArbiter(loop=loop)
    if name == "tracking":
        return TrackingArbiter(loop=loop)
    if name == "tour":
        return TourArbiter(loop=loop)
    raise ValueError(f"arbiter must be one of {ARBITERS}, got {name!r}")


def _render(csvs: list[str], out: Path) -> Path:
    """The summary and the table of stored runs (the tables of RESULTS.md come from here)."""
    import csv

    from asvrl.integration.report import runs_table, speed_table, summarize_runs, write_runs_csv

    rows = [r for p in csvs for r in csv.DictReader(open(p, newline=""))]
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize_runs(rows)
    write_runs_csv(summary, out / "summary.csv")
    text = runs_table(summary) + "\n\n" + speed_table(summary) + "\n"
    (out / "table.md").write_text(text)
    print(text)
    return out


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--policy", nargs="+",
                    help="TorchScript policy.pt file(s) (observation [8] -> command [2]); several: one per training seed")  # fmt: skip
    ap.add_argument("--render", nargs="+", metavar="RUNS_CSV",
                    help="no missions: merge these runs.csv files and write OUT/summary.csv and OUT/table.md")  # fmt: skip
    ap.add_argument("--experiment", nargs="+", choices=EXPERIMENT_NAMES, default=["E2"])
    ap.add_argument("--arbiter", nargs="+", choices=ARBITERS, default=["paper", "tracking"])
    ap.add_argument("--area", choices=("small", "large"), default=None, help="one area (default: both)")
    add_seeds(ap, [0], "mission seeds (weather, sensors, perception, E1/E3 layouts; default 0)")
    ap.add_argument("--perception", choices=("simulated", "rendered"), default=None,
                    help="default: rendered for E3, simulated otherwise")  # fmt: skip
    add_out(ap, "runs/search_and_capture")
    add_threads(ap, 1)
    add_progress(ap)


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> Path:
    if args.render:
        return _render(args.render, Path(args.out))
    if not args.policy:
        ap.error("give --policy (or --render runs.csv ...)")
    paths = [Path(p) for p in args.policy]
    for p in paths:
        if not p.is_file():
            ap.error(f"policy not found: {p} (train one first: asvrl train, or make demo)")
    start(args)
    from tqdm.auto import tqdm

    from asvrl.deploy.export import load_policy
    from asvrl.envs.twin import as_controller
    from asvrl.integration import run_mission
    from asvrl.integration.experiments import experiment_missions
    from asvrl.integration.plots import plot_missions
    from asvrl.integration.report import perception_stats, plot_perception, runs_table, summarize_runs, write_runs_csv
    from asvrl.spec.io import save_yaml

    ctrls = [as_controller(load_policy(p)) for p in paths]
    out = Path(args.out)
    (out / "events").mkdir(parents=True, exist_ok=True)
    jobs = []
    for exp in args.experiment:
        for seed in args.seeds:
            for mission in experiment_missions(exp, args.area, seed):
                perc = args.perception or ("rendered" if exp == "E3" else "simulated")
                for pi in range(len(paths)):
                    for arb in args.arbiter:
                        jobs.append((exp, seed, mission, perc, arb, pi))
    save_yaml({"policy": [str(p) for p in paths], "experiments": args.experiment, "arbiters": args.arbiter,
               "area": args.area, "seeds": args.seeds, "perception": args.perception,
               "arbiter_params": {a: make_arbiter(a, False).params() for a in args.arbiter},
               "missions": sorted({j[2].name for j in jobs})}, out / "config.yaml")  # fmt: skip
    rows, results, figures = [], {}, []
    t0 = time.perf_counter()
    bar = tqdm(jobs, desc="missions", unit="run", disable=args.no_progress)
    for _exp, seed, mission, perc, arb, pi in bar:
        bar.set_postfix_str(f"{mission.name} {arb} policy {pi} seed {seed}")
        arbiter = make_arbiter(arb, mission.stop_when_all_captured)
        res = run_mission(ctrls[pi], mission, arbiter, perception=perc, seed=seed)
        rows.append({**res.row(), "policy": str(paths[pi]), "seed": seed, "wall_s": round(res.wall_s, 1)})
        results.setdefault((mission.name, seed, pi), []).append((res, mission))
        (out / "events" / f"{mission.name}_{arb}_p{pi}_s{seed}.json").write_text(json.dumps(res.events, default=float))
        if args.no_progress:
            print(f"{mission.name} {arb} policy {pi} seed {seed}: {res.captured}/{res.targets_total} in "
                  f"{res.time_s:.0f} s, {res.distance_m:.0f} m ({res.wall_s:.1f} s wall)", flush=True)  # fmt: skip
    write_runs_csv(rows, out / "runs.csv")
    summary = summarize_runs(rows)
    write_runs_csv(summary, out / "summary.csv")
    for (name, seed, pi), pairs in results.items():
        if seed == args.seeds[0] and pi == 0:
            figures.append(plot_missions(pairs, out / f"trajectories_{name}.png"))
    pol = ", ".join(f"`{p}`" for p in paths)
    lines = ["# Search and capture", "", f"Policies {pol}; mission seeds {', '.join(map(str, args.seeds))}; {len(rows)} runs in "
             f"{time.perf_counter() - t0:.0f} s of wall time. Means ± std over every policy and mission seed "
             "(runs). Figures: the first policy, the first seed.", "", runs_table(summary), ""]  # fmt: skip
    rendered = [r for pairs in results.values() for r, _ in pairs if r.perception.startswith("RP")]
    if rendered:
        stats = perception_stats(rendered)
        write_runs_csv(stats, out / "perception.csv")
        plot_perception(stats, out / "perception.png")
        lines += ["## Perception in the loop (rendered frames)", "", "| range [m] | images with the target in view "
                  "| detection rate | detections | median error [m] | 90th percentile [m] |", "|---|---|---|---|---|---|"]  # fmt: skip
        lines += [f"| {s['range_m']} | {s['frames']} | {s['detection_rate']:.2f} | {s['detections']} | "
                  f"{s['error_median_m']:.2f} | {s['error_p90_m']:.2f} |" for s in stats]  # fmt: skip
        lines += ["", "![perception](perception.png)", ""]
    lines += [f"![{f.stem}]({f.name})" for f in figures]
    (out / "report.md").write_text("\n".join(lines) + "\n")
    print(f"report: {out / 'report.md'}")
    return out
