"""The performance table of RESULTS.md in one run: every target of the project's performance notes
that has no section of its own (env throughput, time to a policy and the per-iteration race with
rsl_rl have theirs), each beside its baseline measured in the same run where one exists.

Rows: the deployed policy's latency, the onboard runtime's tick, the stage-2 twin's speed, each
transform's cost, the polarimetric extraction (exact and fast) and the projection of 100
detections, the whole 14-condition ablation (both stages, both policies) and E1's wall time per
arbiter. The ablation and E1 use trained policies (``--policy``, ``--norate-policy``).

    python benchmarks/performance_table.py --policy runs/sweep_results/trials/rate_limited-seed0/policy.pt \\
        --norate-policy runs/sweep_results/trials/no_rate_limit-seed0/policy.pt --csv docs/benchmarks/performance.csv
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import torch

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE.parent / "recipes")]

import bundle_latency  # noqa: E402
import perception_benchmark  # noqa: E402
import policy_latency  # noqa: E402
import transform_cost  # noqa: E402
import twin_speed  # noqa: E402

#: the transforms the performance notes bound (<= 15 % of the base step each)
BOUNDED = ("ActuatorRateLimit", "ThrusterLoE(0.3)", "LocalizationDelay(0.1)", "DomainRandomization")


def _row(what: str, measured: float, unit: str, digits: int, target: float | None = None, at_most: bool = True,
         same_run: str = "") -> dict:  # fmt: skip
    met = "" if target is None else ("yes" if (measured <= target if at_most else measured >= target) else "no")
    tgt = "" if target is None else f"{'≤' if at_most else '≥'} {target:g} {unit}".rstrip()
    return {"what": what, "measured": round(measured, digits), "unit": unit, "same_run": same_run, "target": tgt, "met": met}


def deploy_rows(iters: int, twin_seconds: float, policy) -> list[dict]:
    m = policy_latency.measure(iters)
    t = bundle_latency.ticks(policy)
    full = twin_speed.speed(twin_speed.TwinConfig(), twin_seconds)
    return [
        _row("TorchScript policy.pt, one observation, one thread", m["torchscript_us"], "µs", 1, 15.0,
             same_run=f"the bare scripted MLP {m['bare_us']:.1f} µs, the eager network {m['eager_us']:.1f} µs"),
        _row("onboard runtime tick (arbiter.pt + controller.pt), one thread", t["runtime_tick_ms"], "ms", 3, 1.0,
             same_run=f"the library's tick {t['library_tick_ms']:.3f} ms"),
        _row("the bundle's perception.pt: glare suppression of a 2448 × 2048 frame (torch, CPU)", t["bundle_glare_ms"],
             "ms", 1, same_run=f"the library's OpenCV path: fast {t['library_glare_fast_ms']:.1f} ms, exact "
             f"{t['library_glare_exact_ms']:.1f} ms"),
        _row("the bundle's perception.pt: projection of 10 detections (with roll and pitch)", t["bundle_projection10_ms"],
             "ms", 3, same_run=f"the library's backproject_np {t['library_projection10_ms']:.3f} ms"),
        _row("stage-2 twin, one boat (6-DOF, RK4 100 Hz, MCU, weather, sensors)", full, "× real time", 0, 50.0,
             at_most=False, same_run=f"a 25-minute mission in {1500 / full:.1f} s"),
    ]  # fmt: skip


def env_rows(num_envs: int, steps_per_env: int) -> list[dict]:
    m = transform_cost.measure(num_envs, steps_per_env, threads=2)
    b, f = m["base"], m["floor"]
    rows = [_row(f"{name} at N = {num_envs}, share of the base step", 100 * (t - f) / b, "%", 1,
                 15.0 if name in BOUNDED else None, same_run=f"{1e6 * (t - f):.0f} µs on a {1e6 * b:.0f} µs base step")
            for name, t in m["transforms"].items()]  # fmt: skip
    t = m["stacks"]["train"]
    rows.append(_row(f'"train" stack at N = {num_envs}', num_envs / t / 1e6, "M env-steps/s", 2,
                     same_run=f"{b / t:.2f} × the base env"))  # fmt: skip
    return rows


def perception_rows(frames: int) -> list[dict]:
    rows = []
    for mode, target in (("exact", 20.0), ("fast", 8.0)):
        stats, proj100, _ = perception_benchmark.measure(frames, mode)
        ext, total = stats["extraction"], stats["total"]
        rows.append(_row(f"polarimetric extraction, 2448 × 2048 raw frame, {mode} mode (mean of {frames})", ext[0], "ms",
                         1, target, same_run=f"fastest {ext[2]:.1f} ms; whole frame {total[0]:.1f} ms "
                         f"(the paper's Jetson Xavier: 180 / 248 ms)"))  # fmt: skip
    rows.append(_row("projection of 100 detections to the water plane (NumPy/OpenCV)", proj100, "ms", 3, 0.1))
    return rows


def trained_rows(policy_path: str, norate_path: str) -> list[dict]:
    from asvrl.envs.twin import torchscript_controller
    from asvrl.evaluation.ablation import run_ablation
    from asvrl.integration import NearestEligibleArbiter, TourArbiter, TrackingArbiter, run_mission
    from asvrl.integration.experiments import e1_mission
    from asvrl.spec.conditions import PAPER_CONDITIONS

    torch.set_num_threads(2)
    policies = {"rate_limited": torch.jit.load(policy_path), "no_rate_limit": torch.jit.load(norate_path)}
    t = time.perf_counter()
    run_ablation(policies, PAPER_CONDITIONS, progress=False)
    rows = [_row("ablation: 14 conditions × 15 goals × 2 stages, two threads", time.perf_counter() - t, "s", 0, 180.0)]
    torch.set_num_threads(1)
    ctrl = torchscript_controller(policies["rate_limited"])
    walls = {}
    for make in (NearestEligibleArbiter, TrackingArbiter, TourArbiter):
        r = run_mission(ctrl, e1_mission(0), make(loop=True), perception="simulated")
        walls[r.arbiter] = r.wall_s
        rows.append(_row(f"E1 (100 bottles), {r.arbiter} arbiter, simulated perception, one thread", r.wall_s, "s", 1,
                         60.0, same_run=f"{r.captured}/{r.targets_total} caught in {r.time_s:.0f} s of mission, "
                         f"{r.wall_s / walls['paper']:.2f} × the paper arbiter's wall"))  # fmt: skip
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", required=True, help="the rate-limited policy.pt (ablation, E1, runtime tick)")
    ap.add_argument("--norate-policy", required=True, help="the no-rate-limit policy.pt (the ablation's 03 and 04)")
    ap.add_argument("--csv", required=True, help="where the table's rows go")
    ap.add_argument("--iters", type=int, default=20000, help="policy calls for the latency")
    ap.add_argument("--twin-seconds", type=float, default=300.0, help="simulated seconds for the twin's speed")
    ap.add_argument("--num-envs", type=int, default=4096)
    ap.add_argument("--steps-per-env", type=int, default=300, help="steps per transform (blocks of 20)")
    ap.add_argument("--frames", type=int, default=300, help="raw frames per perception mode")
    ap.add_argument("--no-trained", action="store_true", help="skip the ablation and E1 rows")
    args = ap.parse_args()
    for p in (args.policy, args.norate_policy):
        if not Path(p).is_file():
            ap.error(f"policy not found: {p}")
    rows = deploy_rows(args.iters, args.twin_seconds, torch.jit.load(args.policy))
    rows += env_rows(args.num_envs, args.steps_per_env)
    rows += perception_rows(args.frames)
    if not args.no_trained:
        rows += trained_rows(args.policy, args.norate_policy)
    Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
    with open(args.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    for r in rows:
        print(f"{r['what']}: {r['measured']} {r['unit']} ({r['same_run']}) target {r['target'] or '-'} {r['met']}")


if __name__ == "__main__":
    main()
