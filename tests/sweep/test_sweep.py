"""A real local Ray cluster (two workers) runs a tiny grid; retries, resume and aggregation."""

import csv
import json
import os
from functools import partial

import numpy as np
import pytest

from asvrl.sweep import SweepConfig, TrainVariant, run_sweep, run_trial
from tests.sweep import faults

ray = pytest.importorskip("ray")


def tiny(**kw) -> SweepConfig:
    base = dict(seeds=[0, 1], variants=[TrainVariant("rate_limited", "train-authors")],
                ppo={"num_envs": 64, "iterations": 2, "steps_per_env": 8, "minibatches": 2, "epochs": 1, "compile": False},
                conditions=["01-Ideal", "05-ThrLoE10"], stages=[1, 2], goals=[[1.5, 0.0], [2.0, 5.0]], threads=1,
                max_retries=2)  # fmt: skip
    base.update(kw)
    return SweepConfig(**base)


@pytest.fixture(scope="module")
def cluster():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _summary(path):
    return {(r["condition"], r["stage"], r["metric"]): r for r in csv.DictReader(open(path)) if r["variant"] == "rate_limited"}


@pytest.mark.slow
def test_ray_sweep_retries_a_killed_trial_aggregates_and_resumes(tmp_path, cluster):
    import cloudpickle

    marker = tmp_path / "killed-once"
    cloudpickle.register_pickle_by_value(faults)  # the workers need not import the tests
    # the first trial to finish training SIGKILLs its worker
    killing = partial(run_trial, after_training=partial(faults.die_once, str(marker)))
    out = tmp_path / "sweep"
    res = run_sweep(tiny(), out, backend="ray", progress=False, trial_fn=killing)
    assert marker.exists() and not res["failed"], res["failed"]
    assert not list((out / "trials").glob(".*"))  # the killed attempt's partial folder is cleaned up
    assert sorted(res["done"]) == ["rate_limited-seed0", "rate_limited-seed1"]
    infos = [json.loads((out / "trials" / i / "trial.json").read_text()) for i in res["done"]]
    pids = {i["pid"] for i in infos}
    # worker processes, never the driver nor the killed one (two trials may share one worker: Ray reuses them)
    assert os.getpid() not in pids and int(marker.read_text()) not in pids and len(infos) == 2
    # the summary against a hand computation from the trials' rows
    rows = [r for i in res["done"] for r in csv.DictReader(open(out / "trials" / i / "metrics.csv"))]
    summary = _summary(out / "summary.csv")
    for cond, stage, metric in (("01-Ideal", "1", "NT"), ("05-ThrLoE10", "2", "ER"), ("01-Ideal", "2", "NE_20Hz")):
        per_seed = [np.mean([float(r[metric]) for r in rows if r["condition"] == cond and r["stage"] == stage
                             and r["seed"] == s]) for s in ("0", "1")]  # fmt: skip
        cell = summary[(cond, stage, metric)]
        assert float(cell["mean"]) == pytest.approx(np.mean(per_seed), abs=1e-4)
        assert float(cell["std"]) == pytest.approx(np.std(per_seed, ddof=1), abs=1e-4)
        assert float(cell["ci95"]) == pytest.approx(12.7062 * np.std(per_seed, ddof=1) / np.sqrt(2), abs=1e-3)
    gap = [np.mean([abs(float(a["FD"]) - float(b["FD"])) for a in rows for b in rows
                    if a["seed"] == b["seed"] == s and a["condition"] == b["condition"] == "01-Ideal"
                    and a["stage"] == "1" and b["stage"] == "2" and a["goal_range"] == b["goal_range"]])
           for s in ("0", "1")]  # fmt: skip
    assert float(summary[("01-Ideal", "gap", "FD")]["mean"]) == pytest.approx(np.mean(gap), abs=1e-4)
    assert "mean ± std over 2 seeds" in (out / "report.md").read_text()
    # the summary recomputed from the one compressed file of every trial's rows
    from asvrl.sweep import aggregate, read_trial_rows, write_summary

    write_summary(aggregate(read_trial_rows(out / "trial_rows.csv.gz")), tmp_path / "again.csv")
    assert (tmp_path / "again.csv").read_bytes() == (out / "summary.csv").read_bytes()
    # the sequential backend gives the same outputs (seed 0, in this process)
    seq = run_sweep(tiny(seeds=[0]), tmp_path / "seq", backend="sequential", progress=False)
    assert seq["done"] == ["rate_limited-seed0"]
    read = lambda d: (d / "trials" / "rate_limited-seed0" / "metrics.csv").read_text()  # noqa: E731
    assert read(tmp_path / "seq") == read(out)
    # a re-run skips the completed trials
    stamps = {i: (out / "trials" / i / "trial.json").stat().st_mtime_ns for i in res["done"]}
    again = run_sweep(tiny(), out, backend="ray", progress=False)
    assert again["done"] == [] and sorted(again["skipped"]) == sorted(res["done"])
    assert stamps == {i: (out / "trials" / i / "trial.json").stat().st_mtime_ns for i in res["done"]}


def test_reevaluate_rewrites_metrics_from_the_stored_policy(tmp_path, cluster):
    """A finished trial re-evaluated (no training) reproduces its metrics.csv exactly; a stale
    one (here: a tampered value) is overwritten; incomplete trials are not touched."""
    out = tmp_path / "sweep"
    run_sweep(tiny(seeds=[5]), out, backend="sequential", progress=False)
    path = out / "trials" / "rate_limited-seed5" / "metrics.csv"
    original = path.read_text()
    lines = original.splitlines()
    lines[1] = lines[1].replace(lines[1].split(",")[4], "99.0", 1)
    path.write_text("\n".join(lines) + "\n")
    weights = (out / "trials" / "rate_limited-seed5" / "policy.pt").stat().st_mtime_ns
    res = run_sweep(tiny(seeds=[5, 6]), out, backend="sequential", progress=False, reevaluate=True)
    assert res["done"] == ["rate_limited-seed5"] and res["skipped"] == ["rate_limited-seed6"]
    assert path.read_text() == original
    assert (out / "trials" / "rate_limited-seed5" / "policy.pt").stat().st_mtime_ns == weights
    assert "reevaluated_s" in json.loads((out / "trials" / "rate_limited-seed5" / "trial.json").read_text())
    assert not (out / "trials" / "rate_limited-seed6").exists()


def test_a_trial_that_keeps_failing_is_reported_not_dropped(tmp_path, cluster):
    cfg = tiny(seeds=[0], ppo={"num_envs": 64, "iterations": 2, "steps_per_env": 8, "minibatches": 3}, max_retries=1)
    res = run_sweep(cfg, tmp_path, backend="sequential", progress=False)  # 64 x 8 is not divisible by 3
    assert list(res["failed"]) == ["rate_limited-seed0"] and "divisible" in res["failed"]["rate_limited-seed0"]
    assert json.loads((tmp_path / "failed.json").read_text()) == res["failed"]


def test_config_validation_and_yaml_round_trip(tmp_path):
    cfg = tiny()
    cfg.to_yaml(tmp_path / "s.yaml")
    assert SweepConfig.from_yaml(tmp_path / "s.yaml") == cfg
    with pytest.raises(ValueError, match="need a 'no_rate_limit'"):
        tiny(conditions=["03-NoRateLim"])
    with pytest.raises(KeyError, match="unknown condition"):
        tiny(conditions=["99-Nope"])
    with pytest.raises(ValueError, match="seeds must be distinct"):
        tiny(seeds=[1, 1])
    assert [t.id for t in SweepConfig(seeds=[0, 1]).trials()] == [
        "rate_limited-seed0", "rate_limited-seed1", "no_rate_limit-seed0", "no_rate_limit-seed1"]  # fmt: skip


@pytest.mark.parametrize("name", ["./../../victim", "a/b", "..", ".hidden", "", "x" * 101])
def test_a_variant_name_cannot_point_outside_the_output_folder(name):
    with pytest.raises(ValueError, match="TrainVariant name"):
        TrainVariant(name, "train")


def test_a_second_sweep_on_the_same_folder_stops_and_a_stale_lock_is_taken_over(tmp_path):
    import subprocess
    import sys

    (tmp_path / ".sweep.lock").write_text(str(os.getpid()))  # a live sweep holds the folder
    with pytest.raises(RuntimeError, match=f"another sweep \\(pid {os.getpid()}\\) is running"):
        run_sweep(tiny(), tmp_path, backend="sequential", progress=False, reevaluate=True)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (tmp_path / ".sweep.lock").write_text(dead.stdout.strip())
    with pytest.warns(UserWarning, match="stale lock"):
        run_sweep(tiny(), tmp_path, backend="sequential", progress=False, reevaluate=True)
    assert not (tmp_path / ".sweep.lock").exists()


def test_a_corrupt_trial_json_does_not_count_as_done(tmp_path):
    from asvrl.sweep import trial_done

    trial = tiny().trials()[0]
    folder = tmp_path / "trials" / trial.id
    folder.mkdir(parents=True)
    for name in ("metrics.csv", "policy.pt"):
        (folder / name).write_text("x")
    (folder / "trial.json").write_text('{"id": "' + trial.id)  # truncated
    assert not trial_done(tmp_path, trial)
    (folder / "trial.json").write_text(json.dumps({"id": "another-seed0"}))
    assert not trial_done(tmp_path, trial)
    (folder / "trial.json").write_text(json.dumps({"id": trial.id}))
    assert trial_done(tmp_path, trial)


@pytest.mark.parametrize("goals", [[[3.0]], [[0.0, 10.0]], [[3.0, float("nan")]], [["3", 0.0]]])
def test_bad_goals_fail_at_configuration_not_after_training(goals):
    with pytest.raises(ValueError, match="goals\\[0\\] must be"):
        tiny(goals=goals)


def test_a_corrupt_metrics_csv_names_its_file(tmp_path):
    from asvrl.sweep import load_trial_rows

    folder = tmp_path / "trials" / "rate_limited-seed0"
    folder.mkdir(parents=True)
    (folder / "trial.json").write_text("{}")
    (folder / "metrics.csv").write_text("stage,condition,NT\n1,01-Ideal,1.5\n1,01-Ideal,1.\n2,01-Id")
    with pytest.raises(ValueError, match=r"rate_limited-seed0/metrics.csv: data row 3"):
        load_trial_rows(tmp_path)
