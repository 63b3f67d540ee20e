"""Train the capture policy with PPO (the paper's hyperparameters), export it, plot the curve.

Reads top to bottom: parse the config, train (one or several seeds), export ``policy.pt``,
evaluate the 15 paper goals in stage 1, write ``learning_curve.png`` and a summary.

    asvrl train                          # the paper run: 4096 envs x 200 iterations
    asvrl train --iterations 60          # shorter
    asvrl train --no-rate-limit          # the 03/04 policy
    asvrl train --dr paper --seeds 0 1 2 3 4              # the paper text's DR, five seeds
    asvrl train --current                # robust to current and wind (train-current)
    asvrl train --condition my-training  # any registered training condition
    asvrl train --out runs/ppo --resume  # continue exactly (a finished run is never replaced without --force)
    asvrl train --config runs/ppo/config.yaml --out runs/again   # reproduce a run

Every ``PPOConfig`` field is a flag (``--num-envs``, ``--lr``, ``--entropy-coef``, ...); with
``--config`` the file's PPO config and full condition are used and flags given explicitly override
PPO fields.
Run directory: ``config.yaml``, ``checkpoint.pt``, ``train_log.csv``, ``policy.pt``,
``learning_curve.png``, ``goals.csv``; with several seeds one subfolder each and ``summary.csv``.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import io
import json
import math
import statistics
import typing
from pathlib import Path

from asvrl.cli._common import add_out, add_progress, add_seeds, nonneg_int, start
from asvrl.spec.conditions import CONDITIONS, Condition
from asvrl.spec.io import atomic_write_text
from asvrl.training.config import PPOConfig


def _bool(text: str) -> bool:
    if text.lower() in ("1", "true", "yes", "on"):
        return True
    if text.lower() in ("0", "false", "no", "off"):
        return False
    raise argparse.ArgumentTypeError(f"expected true or false, got {text!r}")


def add_arguments(ap: argparse.ArgumentParser) -> None:
    hints = typing.get_type_hints(PPOConfig)
    for f in dataclasses.fields(PPOConfig):
        flag = "--" + f.name.replace("_", "-")
        if f.name in ("condition", "seed"):
            continue
        typ = hints[f.name]
        if typ is bool:
            ap.add_argument(flag, type=_bool, default=None, metavar="{true,false}")
        elif typing.get_origin(typ) is tuple:
            ap.add_argument(flag, type=int, nargs="+", default=None)
        elif f.name == "schedule":
            ap.add_argument(flag, choices=("adaptive", "fixed"), default=None)
        else:
            ap.add_argument(flag, type=typ, default=None)
    ap.add_argument("--config", help="a run's config.yaml: reproduce that run (PPO config and condition)")
    ap.add_argument("--preset", choices=("paper", "fast"), default=None,
                    help="paper (default: the paper's 4096 envs x 48 x 200) or fast (a solving policy in a fraction "
                         "of the time; asvrl.training.config.PRESETS); flags given override it")  # fmt: skip
    ap.add_argument("--seed", type=nonneg_int, default=None, help="one run with this seed (default 0)")
    add_seeds(ap, None, "one run per seed, each in OUT/seed<k>")
    ap.add_argument("--no-rate-limit", action="store_true", help="train without the actuator rate limiter")
    ap.add_argument("--dr", choices=("paper", "authors"), default=None,
                    help="domain randomization: authors (default: the authors' training code, behind every stored "
                         "result) or paper (the paper's text)")  # fmt: skip
    ap.add_argument("--current", action="store_true",
                    help="train in random water current and wind (the train-current condition: authors' DR + flow)")
    ap.add_argument("--condition", default=None, help="a registered training condition by name")
    add_out(ap, "runs/ppo")
    ap.add_argument("--resume", action="store_true", help="continue from OUT/checkpoint.pt")
    ap.add_argument("--force", action="store_true", help="replace the run already in OUT (without it, a run there is refused)")
    ap.add_argument("--tensorboard", action="store_true", help="also log to OUT/tb through torchrl")
    add_progress(ap)
    ap.add_argument("--eval-every", type=nonneg_int, default=10,
                    help="check the 15 paper goals every K iterations (not counted as training time; 0: off); the best "
                         "policy so far is kept as OUT/best_policy.pt (most goals reached, then the lowest mean NT, "
                         "then the smallest largest final distance)")  # fmt: skip
    ap.add_argument("--validate", metavar="SUITE", help="also check a validation suite every K iterations (its 'every'): "
                    "'default' (01-Ideal, loss of effectiveness, delay, currents in 8 directions; asvrl.training."
                    "validation.default_suite) or a suite YAML; logged per cell to OUT/validation.csv, the best "
                    "checkpoint by the suite kept as OUT/best_validated_policy.pt, its cost in the summary")
    ap.add_argument("--early-stop", type=nonneg_int, default=0, metavar="K",
                    help="stop once the last K checks all reach the 15 goals and none of them cut the best mean NT "
                         "by more than 1 %% (0: off; needs --eval-every)")


def parse(ap: argparse.ArgumentParser, args: argparse.Namespace) -> tuple[PPOConfig, Condition | None]:
    """The run's PPO config and condition from the flags (errors through ``ap.error``)."""
    from asvrl.training import load_run_config

    if args.seed is not None and args.seeds is not None:
        ap.error("give --seed (one run) or --seeds (several), not both")
    given = {f.name: getattr(args, f.name) for f in dataclasses.fields(PPOConfig)
             if f.name != "seed" and getattr(args, f.name, None) is not None}  # fmt: skip
    if "hidden" in given:
        given["hidden"] = tuple(given["hidden"])
    if args.config:
        base, cond = load_run_config(args.config)
        if args.no_rate_limit or args.dr or args.current or args.condition or args.preset:
            ap.error("--config fixes the run; drop --no-rate-limit / --dr / --current / --condition / --preset")
    else:
        if (args.current or args.condition) and (args.no_rate_limit or args.dr):
            ap.error("--current / --condition name the whole training condition; drop --no-rate-limit / --dr")
        if args.current and args.condition:
            ap.error("give --current or --condition, not both")
        dr = "-authors" if (args.dr or "authors") == "authors" else ""
        condition = args.condition or ("train-current" if args.current else
                                       "train" + dr + ("-norate" if args.no_rate_limit else ""))  # fmt: skip
        if condition not in CONDITIONS:
            ap.error(f"unknown condition {condition!r}; known: {sorted(CONDITIONS)}")
        from asvrl.training.config import preset

        base, cond = preset(args.preset or "paper", condition=condition), None
    try:
        cfg = dataclasses.replace(base, **given)
    except ValueError as e:
        ap.error(str(e))
    if args.seeds is None:
        args.seeds = [cfg.seed if args.seed is None else args.seed]
    if args.early_stop and not args.eval_every:
        ap.error("--early-stop needs the periodic check: give --eval-every K > 0")
    if cfg.device != "cpu":  # before any work: a CPU build of torch has no CUDA
        import torch

        if not torch.cuda.is_available():
            ap.error(f"--device {cfg.device}: this torch ({torch.__version__}) sees no CUDA device; use --device cpu")
        index = int(cfg.device.split(":")[1]) if ":" in cfg.device else 0
        if index >= torch.cuda.device_count():
            ap.error(f"--device {cfg.device}: torch sees {torch.cuda.device_count()} CUDA device(s)")
    _check_out(ap, args)
    return cfg, cond


#: what a run folder holds that a new run would replace
RUN_FILES = ("checkpoint.pt", "checkpoint.prev.pt", "policy.pt", "config.yaml", "train_log.csv")


def _check_out(ap, args) -> None:
    """--resume needs a run to continue; a run already there is never replaced without --force;
    several seeds never write into a single-seed run (nor one seed into a multi-seed folder)."""
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        ap.error(f"--out {out} is a file; give a folder for the run")
    dirs = [out] if len(args.seeds) == 1 else [out / f"seed{s}" for s in args.seeds]
    if args.resume and args.force:
        ap.error("give --resume (continue the run) or --force (replace it), not both")
    if args.resume:
        missing = [str(d / "checkpoint.pt") for d in dirs if not (d / "checkpoint.pt").is_file()]
        if missing:
            ap.error(f"--resume: nothing to continue, no {', '.join(missing)} (drop --resume to start a new run)")
        return
    if len(args.seeds) > 1 and (out / "checkpoint.pt").is_file():
        ap.error(f"{out} holds a single-seed run; give --out a new folder for {len(args.seeds)} seeds")
    if len(args.seeds) == 1 and any(out.glob("seed*/checkpoint.pt")):
        ap.error(f"{out} holds a multi-seed run (seed*/); give --out a new folder")
    held = [str(d / f) for d in dirs for f in RUN_FILES if (d / f).exists()]
    if held and not args.force:
        ap.error(f"{held[0]} exists: {out} holds a run; --resume continues it, --force replaces it, "
                 "or give --out a new folder")  # fmt: skip


def plot_curve(log: list[dict], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    it = [r["iteration"] for r in log]
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.6))
    a.plot(it, [r["mean_return"] for r in log])
    a.set_xlabel("iteration")
    a.set_ylabel("mean episode return")
    b.plot(it, [r.get("success_all", math.nan) for r in log], color="tab:green",
           label="every episode begun in a 60 s window (1-2 episode lengths back)")
    b.plot(it, [r["success_rate"] for r in log], color="tab:green", alpha=0.35, lw=0.8,
           label="only the episodes that ended in the iteration")
    b.legend(fontsize=7, loc="lower right")
    b.set_xlabel("iteration")
    b.set_ylabel("episode success rate")
    b.set_ylim(-0.02, 1.02)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def evaluate_goals(policy, out: Path, condition="01-Ideal", layout=None) -> dict:
    """The 15 paper goals in stage 1 without disturbances (01-Ideal; for a policy with range beams,
    :func:`_check_condition`'s open water): first-approach metrics."""
    from asvrl.evaluation import paper_goals, run_stage1

    goals = paper_goals()
    m = run_stage1(policy, condition, goals, layout=layout).metrics
    with open(out / "goals.csv", "w", newline="") as f:
        w = csv.writer(f)
        cols = ("NT", "NE", "NE_20Hz", "ER", "FD", "PD", "PD_path", "SR")  # both variants, each by its own name
        w.writerow(["goal_range", "goal_bearing_deg", *cols])
        for i in range(len(goals)):
            w.writerow([goals.ranges[i], goals.bearings_deg[i], *[f"{float(m[k][i]):.4f}" for k in cols]])
    return {"goals_reached": int((m["FD"] <= 0.15).sum()), "max_final_distance": float(m["FD"].max())}


def _strict(value):
    """JSON-safe: NaN and infinities become null (``summary.json`` is strict JSON)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _read_progress(path: Path) -> list[dict]:
    if not path.exists():
        return []
    rows = []
    for r in csv.DictReader(path.open()):
        try:
            rows.append({"iteration": int(r["iteration"]), "wall_s": float(r["wall_s"]),
                         "goals_reached": int(r["goals_reached"]), "max_final_distance": float(r["max_final_distance"]),
                         "mean_NT": float(r.get("mean_NT") or "nan"), "mean_ER": float(r.get("mean_ER") or "nan")})  # fmt: skip
        except (KeyError, TypeError, ValueError):
            continue
    return rows


#: the rule that picks the kept policy, in words (summary.json carries it)
BEST_RULE = ("most of the 15 paper goals reached (stage 1, 01-Ideal, FD <= 0.15 m), then the lowest mean NT (a policy "
             "that weaves or dawdles takes longer), then the smallest largest final distance")  # fmt: skip


def _score(row: dict) -> tuple[int, float, float]:
    """The periodic check's score (higher is better), as :data:`BEST_RULE` says."""
    nt = row.get("mean_NT", math.nan)
    return row["goals_reached"], -(nt if math.isfinite(nt) else math.inf), -row["max_final_distance"]


def _best(rows: list[dict]) -> dict | None:
    """The best check of ``rows`` (the earliest of equals), or None."""
    return max(rows, key=lambda r: (_score(r), -r["iteration"])) if rows else None


def _write_progress(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=["iteration", "wall_s", "goals_reached", "max_final_distance", "mean_NT", "mean_ER"])
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def _check_condition(condition) -> tuple:
    """What the periodic check runs the 15 paper goals in: 01-Ideal, or, for a policy that reads
    range beams, the same sensor in open water (an empty layout: every beam reads its maximum)."""
    from asvrl.spec.conditions import get_condition
    from asvrl.spec.obstacles import ObstacleLayout

    c = get_condition(condition)
    if c.ranges is None:
        return "01-Ideal", None
    task = dataclasses.replace(c.task, obstacles=None) if c.task is not None else None
    return Condition("01-Ideal+beams", description="01-Ideal with the policy's range beams", ranges=c.ranges,
                     task=task), ObstacleLayout(name="open water")  # fmt: skip


class _SuiteCheck:
    """The validation suite during training (``--validate``): a row per cell and check in
    ``validation.csv``, the best checkpoint by :data:`~asvrl.evaluation.validation.SCORE_RULE`."""

    def __init__(self, spec: str, condition, out: Path):
        from asvrl.evaluation.validation import ValidationSuite, default_suite
        from asvrl.spec.io import load_yaml

        self.suite = default_suite(condition) if spec == "default" else load_yaml(spec, ValidationSuite)
        self.out, self.rows, self.cost_s, self.best = out, [], 0.0, None

    def __call__(self, it: int, final: bool, actor) -> None:
        from asvrl.deploy import export_controller
        from asvrl.evaluation.validation import suite_score, validate

        if it % self.suite.every and not final:
            return
        rows, cost = validate(export_controller(actor, self.out / "policy_validate.pt"), self.suite)
        self.cost_s += cost
        self.rows += [{"iteration": it, **r} for r in rows]
        keys = list(dict.fromkeys(k for r in self.rows for k in r))
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=keys)
        w.writeheader()
        w.writerows(self.rows)
        atomic_write_text(self.out / "validation.csv", buf.getvalue())
        score = suite_score(rows)
        if self.best is None or score > self.best[1]:
            (self.out / "policy_validate.pt").replace(self.out / "best_validated_policy.pt")
            self.best = (it, score)
        (self.out / "policy_validate.pt").unlink(missing_ok=True)

    def summary(self, train_wall_s: float) -> dict:
        from asvrl.evaluation.validation import SCORE_RULE

        it, score = self.best if self.best else (None, (math.nan,) * 3)
        return {"validated_best_iteration": it, "validated_worst_cell_SR": score[0], "validated_mean_SR": score[1],
                "validation_s": round(self.cost_s, 1), "validation_cost_fraction": round(self.cost_s / train_wall_s, 3),
                "validation_rule": SCORE_RULE, "validation_cells": len(self.suite.cells)}  # fmt: skip


def run_one(cfg: PPOConfig, out: Path, args, condition: Condition | None = None) -> dict:
    from asvrl.deploy import export_controller
    from asvrl.evaluation import paper_goals, run_stage1
    from asvrl.training import train

    out.mkdir(parents=True, exist_ok=True)
    logger = None
    if args.tensorboard:
        import importlib.util

        if importlib.util.find_spec("tensorboard") is None:
            raise SystemExit("--tensorboard needs the tensorboard package: pip install -e '.[tensorboard]'")
        from torchrl.record.loggers import get_logger

        logger = get_logger("tensorboard", logger_name=str(out), experiment_name="tb")
    # goal checks of an interrupted run survive --resume (rows past the checkpoint are redone)
    progress_rows = _read_progress(out / "goal_progress.csv") if args.resume else []

    best = {"row": _best(progress_rows)}
    gain = [max((i for i, r in enumerate(progress_rows) if r is best["row"]), default=-1)]
    check_cond, check_layout = _check_condition(condition if condition is not None else cfg.condition)
    spec = getattr(args, "validate", None)
    suite = _SuiteCheck(spec, condition if condition is not None else cfg.condition, out) if spec else None

    def callback(it, row, actor):
        if logger is not None:
            for k, v in row.items():
                logger.log_scalar(k, v, step=it)
        if suite is not None:
            suite(it, it == cfg.iterations, actor)
        if args.eval_every and (it % args.eval_every == 0 or it == cfg.iterations):
            m = run_stage1(export_controller(actor, out / "policy_eval.pt"), check_cond, paper_goals(),
                           layout=check_layout).metrics  # fmt: skip
            progress_rows[:] = [r for r in progress_rows if r["iteration"] < it]
            check = {"iteration": it, "wall_s": round(row["wall_s"], 2), "goals_reached": int((m["FD"] <= 0.15).sum()),
                     "max_final_distance": float(m["FD"].max()), "mean_NT": float(m["NT"].double().mean()),
                     "mean_ER": float(m["ER"].double().nanmean())}  # fmt: skip
            progress_rows.append(check)
            _write_progress(out / "goal_progress.csv", progress_rows)
            old = best["row"]
            if old is None or _score(check) > _score(old):  # SB3's EvalCallback: keep the best
                (out / "policy_eval.pt").replace(out / "best_policy.pt")
                best["row"] = check
                # patience restarts on a real gain: a goal more, or mean NT down by more than 1 %
                if old is None or check["goals_reached"] > old["goals_reached"] or not check["mean_NT"] >= 0.99 * old["mean_NT"]:
                    gain[0] = len(progress_rows) - 1
            recent = progress_rows[-args.early_stop:] if args.early_stop else []
            if (args.early_stop and len(recent) == args.early_stop and all(r["goals_reached"] == 15 for r in recent)
                    and len(progress_rows) - 1 - gain[0] >= args.early_stop):  # fmt: skip
                return True  # every goal in the last K checks and no real gain in them: stop here

    res = train(cfg, run_dir=out, resume=args.resume, progress=not args.no_progress, callback=callback,
                condition=condition)  # fmt: skip
    stopped = res.log[-1]["iteration"] if res.log and res.log[-1]["iteration"] < cfg.iterations else None
    first_all = next((r for r in progress_rows if r["goals_reached"] == 15), None)
    (out / "policy_eval.pt").unlink(missing_ok=True)
    policy = export_controller(res.actor, out / "policy.pt")
    plot_curve(res.log, out / "learning_curve.png", f"PPO {cfg.condition}, seed {cfg.seed}")
    goals = evaluate_goals(policy, out, check_cond, check_layout)
    last = res.log[-1]
    summary = {
        "seed": cfg.seed, "wall_s": round(last["wall_s"], 1), "env_steps": int(last["env_steps"]),
        "env_steps_per_s": round(last["env_steps"] / last["wall_s"]), "final_return": last["mean_return"],
        "final_success": last.get("success_all", last["success_rate"]), **goals,
        "all_goals_first_iteration": first_all["iteration"] if first_all else None,
        "all_goals_first_wall_s": first_all["wall_s"] if first_all else None,
        "stopped_early_at": stopped,
        "best_iteration": best["row"]["iteration"] if best["row"] else None,
        "best_goals_reached": best["row"]["goals_reached"] if best["row"] else None,
        "best_max_final_distance": best["row"]["max_final_distance"] if best["row"] else None,
        "best_mean_NT": best["row"]["mean_NT"] if best["row"] else None,
        "best_rule": BEST_RULE,
        **(suite.summary(last["wall_s"]) if suite is not None else {}),
    }  # fmt: skip
    summary = {k: _strict(v) for k, v in summary.items()}
    text = json.dumps(summary, indent=2, allow_nan=False)
    atomic_write_text(out / "summary.json", text)
    print(json.dumps(summary, allow_nan=False))
    return summary


def run(args: argparse.Namespace, ap: argparse.ArgumentParser) -> None:
    cfg, cond = parse(ap, args)
    start(args)
    out = Path(args.out)
    if len(args.seeds) == 1:
        run_one(dataclasses.replace(cfg, seed=args.seeds[0]), out, args, cond)
        return
    rows = [run_one(dataclasses.replace(cfg, seed=s), out / f"seed{s}", args, cond) for s in args.seeds]
    with open(out / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
        for stat, fn in (("mean", statistics.mean), ("std", statistics.stdev)):
            w.writerow({k: (stat if k == "seed" else _stat(fn, [r[k] for r in rows])) for k in rows[0]})
    for k in ("final_return", "final_success", "goals_reached", "wall_s"):
        vals = [r[k] for r in rows if r[k] is not None]
        mean, std = _stat(statistics.mean, vals), _stat(statistics.stdev, vals)
        spread = f" +- {std}" if std is not None else f" (one seed of {len(rows)} has it)" if vals else ""
        print(f"{k}: {mean if mean is not None else 'none'}{spread}")


def _stat(fn, values: list):
    """``fn`` over the values that exist (a seed that never reached all goals has None there): the
    mean of one value is that value; a standard deviation needs two (else None, never the value)."""
    vals = [v for v in values if v is not None]
    if fn is statistics.stdev:
        return round(fn(vals), 4) if len(vals) >= 2 else None
    return round(fn(vals), 4) if vals else None
