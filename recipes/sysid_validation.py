"""Validation of ``asvrl.sysid`` on logs of the stage-2 twin, a boat that is not the nominal one.

The twin (6-DOF, MCU at 20 Hz, Gauss-Markov sensor errors, optionally weather) runs a perturbed
Kingfisher (``TRUE`` below: every fitted parameter moved) under random manoeuvres. For each of
``--sets`` independent sets of ``--logs`` logs the recipe identifies the parameters (slew 1/s,
20 Hz ticks, as the boat's MCU), then compares on held-out logs the open-loop prediction error
(10 s windows from the measured state) of stage 1 with the nominal, the fitted and the true
parameters. It writes a table of true vs fitted values (mean and spread over the sets, beside
the mean Gauss-Newton std), the errors, and a figure of one held-out trajectory.

    python recipes/sysid_validation.py --out docs/sysid [--sets 5] [--logs 3] [--seconds 120] [--weather]
"""

from __future__ import annotations

import argparse
import csv
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from asvrl.envs import VesselParams
from asvrl.envs.twin import TwinConfig, WeatherConfig
from asvrl.sysid import identify, prediction_error, simulate_twin_log, vessel_values
from asvrl.sysid.fit import _windows, simulate_windows

TRUE = replace(VesselParams(), linear_damping=(2.0, 99.99, 99.99, 13.0, 13.0, 7.0),
               quadratic_damping=(21.0, 99.99, 10.0, 5.0, 5.0, 14.0), thrust_gain=(0.92, 1.04),
               cog=(0.0, 0.03, 0.0))  # fmt: skip
MCU = {"slew_rate": 1.0, "tick_hz": 20.0}


def _figure(cfg: TwinConfig, fitted: VesselParams, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log = simulate_twin_log(cfg, 30.0, seed=999)
    x0, cmds, target = _windows([log], len(log) - 1, len(log), decimation=5, **MCU)
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.plot(target[0, :, 0], target[0, :, 1], "k-", lw=2, label="twin (measured)")
    for v, name, style in ((VesselParams(), "stage 1, nominal", "r--"), (fitted, "stage 1, identified", "b-")):
        vals = {k: torch.tensor(float(x), dtype=torch.float64) for k, x in vessel_values(v).items()}
        with torch.no_grad():
            p = simulate_windows(vals, x0, cmds, v, 0.02, 5)[0]
        ax.plot(p[:, 0], p[:, 1], style, label=name)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("30 s of random manoeuvres, open loop from the same start")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/sysid_validation", help="the shipped results: --out docs/sysid")
    ap.add_argument("--sets", type=int, default=5)
    ap.add_argument("--logs", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=120.0)
    ap.add_argument("--weather", action="store_true", help="current and wind on (default calm)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = TwinConfig(vessel=TRUE, weather=WeatherConfig(enabled=args.weather))
    truth, nominal = vessel_values(TRUE), vessel_values(VesselParams())
    fits, errors = [], []
    held_out = [simulate_twin_log(cfg, args.seconds, seed=10_000 + i) for i in range(2)]
    for s in tqdm(range(args.sets), desc="identification sets"):
        logs = [simulate_twin_log(cfg, args.seconds, seed=100 * s + i) for i in range(args.logs)]
        res = identify(logs, **MCU)
        fits.append(res)
        errors.append({name: prediction_error(v, held_out, **MCU) for name, v in
                       (("nominal", VesselParams()), ("identified", res.vessel), ("true", TRUE))})  # fmt: skip
    names = list(fits[0].values)
    with open(out / "sysid_parameters.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["parameter", "nominal", "true", "fit_mean", "fit_spread_std", "gauss_newton_std_mean", "error_pct"])
        for n in names:
            v = np.array([r.values[n] for r in fits])
            gn = np.nanmean([r.std[n] for r in fits])
            err = 100 * (v.mean() - truth[n]) / truth[n] if truth[n] else float("nan")
            w.writerow([n, f"{nominal[n]:.4f}", f"{truth[n]:.4f}", f"{v.mean():.4f}", f"{v.std(ddof=1) if len(v) > 1 else 0:.4f}",
                        f"{gn:.4f}", f"{err:+.1f}"])  # fmt: skip
    with open(out / "sysid_prediction_error.csv", "w", newline="") as f:
        w = csv.writer(f)
        keys = list(errors[0]["nominal"])
        w.writerow(["parameters", *[f"{k}_mean" for k in keys], *[f"{k}_std" for k in keys]])
        for name in ("nominal", "identified", "true"):
            a = np.array([[e[name][k] for k in keys] for e in errors])
            w.writerow([name, *[f"{x:.4f}" for x in a.mean(0)], *[f"{x:.4f}" for x in a.std(0, ddof=1 if len(a) > 1 else 0)]])
    _figure(cfg, fits[0].vessel, out / "sysid_trajectory.png")
    fits[0].vessel.to_yaml(out / "identified_vessel.yaml")
    for p in ("sysid_parameters.csv", "sysid_prediction_error.csv"):
        print(f"--- {p}\n{(out / p).read_text()}")


if __name__ == "__main__":
    main()
