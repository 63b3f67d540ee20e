"""A grid of train -> export -> evaluate trials, on Ray (a local cluster by default) or sequentially.

    asvrl sweep --out runs/sweep                         # 5 seeds x 2 policies x 14 conditions x 2 stages
    asvrl sweep --seeds 0 1 2 --iterations 60 --conditions 01-Ideal 03-NoRateLim
    asvrl sweep --config my_sweep.yaml --address auto    # join a running Ray cluster
    asvrl sweep --out runs/sweep                         # re-run: completed trials are skipped

Writes ``OUT/trials/<variant>-seed<k>/`` (each trial's run directory, ``policy.pt``, ``metrics.csv``),
``OUT/summary.csv`` (mean, std and 95 % interval over seeds per condition, stage and metric),
``OUT/report.md`` (beside the paper's table), ``OUT/sweep.yaml`` (re-runnable) and ``OUT/failed.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

from asvrl.cli._common import add_out, add_progress, add_seeds, bounded_float, nonneg_int, positive_int
from asvrl.spec.conditions import CONDITIONS


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--config", help="a SweepConfig YAML (e.g. a previous OUT/sweep.yaml)")
    add_out(ap, "runs/sweep")
    add_seeds(ap, None, "training seeds (default: the config's, 0 1 2 3 4)")
    ap.add_argument("--conditions", nargs="+", choices=list(CONDITIONS), metavar="CONDITION")
    ap.add_argument("--stages", type=int, nargs="+", choices=(1, 2))
    ap.add_argument("--iterations", type=positive_int, help="PPO iterations of every trial")
    ap.add_argument("--num-envs", type=positive_int, help="PPO envs of every trial")
    ap.add_argument("--threads", type=positive_int, help="CPU threads per trial (its Ray resource request)")
    ap.add_argument("--gpu-fraction", type=bounded_float(0.0, 1.0), help="GPU share per trial on a cluster with GPUs")
    ap.add_argument("--max-retries", type=nonneg_int)
    ap.add_argument("--backend", choices=("auto", "ray", "sequential"), default="auto")
    ap.add_argument("--address", help="Ray cluster address ('auto' joins a running one); default: start a local one")
    add_progress(ap)
    ap.add_argument("--reevaluate", action="store_true",
                    help="re-run the evaluation of the complete trials from their policy.pt (no training), then aggregate")  # fmt: skip


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> None:
    from asvrl.sweep import SweepConfig, run_sweep

    cfg = SweepConfig.from_yaml(args.config) if args.config else SweepConfig()
    ppo = dict(cfg.ppo)
    if args.iterations is not None:
        ppo["iterations"] = args.iterations
    if args.num_envs is not None:
        ppo["num_envs"] = args.num_envs
    changes = {k: v for k, v in (("seeds", args.seeds), ("conditions", args.conditions), ("stages", args.stages),
                                 ("threads", args.threads), ("gpu_fraction", args.gpu_fraction),
                                 ("max_retries", args.max_retries)) if v is not None}  # fmt: skip
    try:
        cfg = dataclasses.replace(cfg, ppo=ppo, **changes)
    except (ValueError, KeyError) as e:
        ap.error(str(e))
    result = run_sweep(cfg, args.out, backend=args.backend, address=args.address, progress=not args.no_progress,
                       reevaluate=args.reevaluate)
    print(json.dumps({k: (v if k != "failed" else sorted(v)) for k, v in result.items()}, indent=1))
    if result["failed"]:
        raise SystemExit(f"{len(result['failed'])} trial(s) failed after retries: see {args.out}/failed.json")
