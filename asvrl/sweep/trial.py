"""One sweep trial: train -> export -> evaluate, its artefacts written atomically."""

from __future__ import annotations

import json
import math
import os
import shutil
import socket
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import torch

from asvrl.sweep.grid import Trial

__all__ = ["run_trial", "evaluate_trial", "trial_done"]


def trial_done(out: Path, trial: Trial) -> bool:
    """A trial is complete when its folder holds a valid ``trial.json`` (written last, the folder
    moved in whole) naming this trial, beside its ``metrics.csv`` and ``policy.pt``."""
    folder = _trial_folder(out, trial)
    try:
        info = json.loads((folder / "trial.json").read_text())
    except (OSError, ValueError):
        return False
    return (isinstance(info, dict) and info.get("id") == trial.id and (folder / "metrics.csv").is_file()
            and (folder / "policy.pt").is_file())  # fmt: skip


def _trial_folder(out: Path, trial: Trial) -> Path:
    """``out/trials/<id>``, refused unless it resolves inside ``out/trials``."""
    root = (Path(out) / "trials").resolve()
    folder = (root / trial.id).resolve()
    if folder.parent != root:
        raise ValueError(f"trial id {trial.id!r} points outside {root}")
    return folder


def run_trial(trial: Trial, out: str | Path, after_training: Callable[[], None] | None = None) -> dict:
    """Runs ``trial`` and moves its folder into ``out/trials/<id>/`` in one rename.

    The folder holds ``config.yaml``, ``train_log.csv``, ``checkpoint.pt`` and ``policy.pt`` of the
    training run, ``metrics.csv`` (the evaluation rows, with ``variant`` and ``seed``) and
    ``trial.json`` (the trial, wall times, host and process). Returns ``trial.json``'s content.
    ``after_training`` runs between training and export (a test's fault injection goes there).
    """
    from asvrl.deploy import export_controller
    from asvrl.training import PPOConfig, train

    out = Path(out)
    final = _trial_folder(out, trial)
    (out / "trials").mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(dir=out / "trials", prefix=f".{trial.id}."))
    t0 = time.perf_counter()
    cfg = PPOConfig(condition=trial.train_condition, seed=trial.seed, **dict(trial.ppo))
    res = train(cfg, run_dir=work, progress=False)
    t_train = time.perf_counter() - t0
    if after_training is not None:
        after_training()
    export_controller(res.actor, work / "policy.pt")
    _evaluate(trial, work)
    info = {**trial.to_dict(), "train_s": round(t_train, 2), "eval_s": round(time.perf_counter() - t0 - t_train, 2),
            "host": socket.gethostname(), "pid": os.getpid(), "final_return": _finite_or_none(res.log[-1]["mean_return"])}  # fmt: skip
    (work / "trial.json").write_text(json.dumps(info, indent=2, allow_nan=False))
    if final.exists():  # a partial folder of an earlier, interrupted attempt
        shutil.rmtree(final)
    os.replace(work, final)
    return info


def _evaluate(trial: Trial, folder: Path) -> None:
    """The trial's evaluation from ``folder/policy.pt``, written to ``folder/metrics.csv``."""
    from asvrl.evaluation.ablation import run_ablation, write_metrics_csv

    policy = torch.jit.load(str(folder / "policy.pt"))
    torch.set_num_threads(1)  # single-boat evaluation: one thread is fastest
    rows = run_ablation({_policy_kind(trial): policy}, list(trial.conditions), _goals(trial), stages=trial.stages,
                        seed=trial.eval_seed, progress=False)  # fmt: skip
    for r in rows:
        r["variant"], r["seed"] = trial.variant, trial.seed
    tmp = folder / ".metrics.csv.tmp"
    write_metrics_csv(rows, tmp, extra=("variant", "seed"))
    os.replace(tmp, folder / "metrics.csv")


def evaluate_trial(trial: Trial, out: str | Path) -> dict:
    """Re-runs the evaluation of a complete trial from its stored ``policy.pt`` (after a change to
    the metrics, the twin or the conditions: no retraining) and rewrites its ``metrics.csv``;
    ``trial.json`` gains ``reevaluated_s``. Returns the updated ``trial.json``."""
    folder = Path(out) / "trials" / trial.id
    if not trial_done(out, trial):
        raise FileNotFoundError(f"trial {trial.id} is not complete under {out}")
    t0 = time.perf_counter()
    _evaluate(trial, folder)
    info = json.loads((folder / "trial.json").read_text())
    info["reevaluated_s"] = round(time.perf_counter() - t0, 2)
    tmp = folder / ".trial.json.tmp"
    tmp.write_text(json.dumps(info, indent=2, allow_nan=False))
    os.replace(tmp, folder / "trial.json")
    return info


def _policy_kind(trial: Trial) -> str:
    from asvrl.spec.conditions import get_condition

    return get_condition(trial.train_condition).policy


def _goals(trial: Trial):
    from asvrl.evaluation import GoalSet, paper_goals

    if trial.goals is None:
        return paper_goals()
    return GoalSet(tuple(g[0] for g in trial.goals), tuple(g[1] for g in trial.goals))


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None
