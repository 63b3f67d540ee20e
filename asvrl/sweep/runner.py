"""Running a sweep: on Ray when it is installed (a local cluster by default, or an existing one),
else sequentially in this process; the same outputs either way."""

from __future__ import annotations

import contextlib
import inspect
import json
import os
import shutil
import time
import traceback
import warnings
from collections.abc import Callable
from pathlib import Path

from tqdm.auto import tqdm

from asvrl.evaluation.ablation import PAPER_TABLE_PATH, load_paper_table
from asvrl.sweep.aggregate import aggregate, load_trial_rows, write_summary, write_sweep_report, write_trial_rows
from asvrl.sweep.grid import SweepConfig, Trial
from asvrl.sweep.trial import evaluate_trial, run_trial, trial_done

__all__ = ["run_sweep", "ray_available"]


def ray_available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _sequential(trials: list[Trial], out: Path, retries: int, bar, fn=run_trial) -> tuple[list[dict], dict[str, str]]:
    done, failed = [], {}
    for t in trials:
        bar.set_postfix(running=1, failed=len(failed), trial=t.id)
        for attempt in range(retries + 1):
            try:
                done.append(fn(t, out))
                break
            except Exception:  # noqa: BLE001 - reported below, never dropped
                if attempt == retries:
                    failed[t.id] = traceback.format_exc(limit=5)
        bar.update()
    return done, failed


def _on_ray(trials: list[Trial], out: Path, cfg: SweepConfig, address: str | None, bar,
            fn=run_trial) -> tuple[list[dict], dict[str, str]]:  # fmt: skip
    import ray

    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    opts = dict(num_cpus=cfg.threads, num_gpus=cfg.gpu_fraction, max_retries=cfg.max_retries, retry_exceptions=True)
    if not inspect.isfunction(fn):  # ray.remote takes functions only (not a functools.partial)
        fn = (lambda f: lambda trial, out: f(trial, out))(fn)
    task = ray.remote(fn).options(**opts)
    pending = {task.remote(t, str(out.resolve())): t for t in trials}
    done, failed = [], {}
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1, timeout=5.0)
        for ref in ready:
            t = pending.pop(ref)
            try:
                done.append(ray.get(ref))
            except Exception as e:  # noqa: BLE001 - after max_retries: reported, never dropped
                failed[t.id] = f"{type(e).__name__}: {e}"[:2000]
            bar.update()
        bar.set_postfix(running=min(len(pending), _slots(cfg)), failed=len(failed))
    return done, failed


def _slots(cfg: SweepConfig) -> int:
    import ray

    return max(1, int(ray.cluster_resources().get("CPU", 1) // cfg.threads))


def run_sweep(cfg: SweepConfig, out: str | Path, backend: str = "auto", address: str | None = None,
              progress: bool = True, reevaluate: bool = False, trial_fn: Callable | None = None) -> dict:  # fmt: skip
    """Runs every trial of ``cfg`` not yet complete under ``out/trials/``, then aggregates all.

    Args:
        backend: ``"ray"``, ``"sequential"`` or ``"auto"`` (Ray when installed).
        address: a Ray cluster to join (``"auto"``, ``"ray://host:10001"``); ``None`` starts a local one.
        reevaluate: instead, re-run the evaluation of every *complete* trial from its stored
            ``policy.pt`` (:func:`~asvrl.sweep.trial.evaluate_trial`; after a change to the metrics,
            the twin or the conditions), then aggregate; incomplete trials are left alone.
        trial_fn: ``(trial, out) -> trial.json dict`` run per trial instead of
            :func:`~asvrl.sweep.trial.run_trial` (a wrapped one with a hook, say).

    Folders left by attempts that died (``trials/.<id>.*``) are removed once every task has ended.
    Writes ``sweep.yaml``, ``summary.csv``, ``report.md`` and ``failed.json`` (trials that failed after
    ``max_retries`` retries, with their error). Returns ``{"done", "skipped", "failed", "wall_s"}``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with _lock(out):
        return _run_locked(cfg, out, backend, address, progress, reevaluate, trial_fn)


@contextlib.contextmanager
def _lock(out: Path):
    """``out/.sweep.lock`` holds the pid of the sweep running there; a second sweep on the same
    folder stops at once (a lock whose process is gone is taken over, with a warning)."""
    path = out / ".sweep.lock"
    for _ in range(2):
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            break
        except FileExistsError:
            try:
                pid = int(path.read_text().strip() or "0")
            except (OSError, ValueError):
                pid = 0
            if pid > 0 and _alive(pid):
                raise RuntimeError(f"another sweep (pid {pid}) is running in {out}: wait for it or use another --out") from None
            warnings.warn(f"{path}: stale lock of pid {pid} taken over", stacklevel=3)
            path.unlink(missing_ok=True)
    else:
        raise RuntimeError(f"could not lock {path}")
    with os.fdopen(fd, "w") as f:
        f.write(str(os.getpid()))
    try:
        yield
    finally:
        path.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _run_locked(cfg: SweepConfig, out: Path, backend: str, address, progress: bool, reevaluate: bool,
                trial_fn) -> dict:  # fmt: skip
    cfg.to_yaml(out / "sweep.yaml")
    trials = cfg.trials()
    todo = [t for t in trials if trial_done(out, t) == reevaluate]
    fn = trial_fn if trial_fn is not None else evaluate_trial if reevaluate else run_trial
    if backend == "auto":
        backend = "ray" if ray_available() else "sequential"
    if backend not in ("ray", "sequential"):
        raise ValueError(f"backend must be 'ray', 'sequential' or 'auto', got {backend!r}")
    t0 = time.perf_counter()
    bar = tqdm(total=len(todo), desc=f"sweep ({backend})", unit="trial", disable=not progress)
    if backend == "ray":
        done, failed = _on_ray(todo, out, cfg, address, bar, fn)
    else:
        done, failed = _sequential(todo, out, cfg.max_retries, bar, fn)
    bar.close()
    for stale in (out / "trials").glob(".*"):  # folders of attempts that died (every task has ended now)
        if stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)
    (out / "failed.json").write_text(json.dumps(failed, indent=2))
    rows = load_trial_rows(out)
    if rows:
        cells = aggregate(rows)
        write_summary(cells, out / "summary.csv")
        write_trial_rows(rows, out / "trial_rows.csv.gz")  # the summary, recomputable from one file
        what = "re-evaluated from their policy.pt" if reevaluate else "run"
        notes = [f"{len(trials)} trials ({len(trials) - len(todo)} skipped, {len(done)} {what}, "
                 f"{len(failed)} failed), {time.perf_counter() - t0:.0f} s on backend {backend}."]  # fmt: skip
        if failed:
            notes.append("Failed trials (not in the table): " + ", ".join(sorted(failed)))
        write_sweep_report(cells, out / "report.md", load_paper_table(PAPER_TABLE_PATH), notes)
    return {"done": [d["id"] for d in done], "skipped": [t.id for t in trials if t not in todo],
            "failed": failed, "wall_s": time.perf_counter() - t0}
