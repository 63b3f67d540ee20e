"""The recipes validate their flags, and a run's config.yaml reproduces it."""

import csv
import json
from pathlib import Path

import pytest

from tests.conftest import run_recipe


def _run(*args, cwd):
    """The recipe in this process (argparse, exit status and output as from a subprocess)."""
    return run_recipe(*args, cwd=cwd)


def test_bad_flags_are_named(tmp_path):
    for args, msg in (
        (("train_ppo.py", "--compile", "maybe"), "expected true or false, got 'maybe'"),
        (("train_ppo.py", "--gamma", "1.5"), "gamma must be in (0, 1]"),
        (("train_ppo.py", "--schedule", "cosine"), "invalid choice: 'cosine'"),
        (("train_ppo.py", "--seeds", "-1"), "expected an integer >= 0"),
        (("ablation.py", "--policy", "p.pt", "--conditions", "04-LDandNRL"), "give it with --policy-norate"),
        (("ablation.py", "--policy", "p.pt", "--conditions", "99-Nope"), "unknown condition(s) ['99-Nope']"),
        (("ablation.py", "--policy", "p.pt", "--stages", "3"), "invalid choice: 3"),
        (("identify.py", "log.csv", "--tick-hz", "-20"), "argument --tick-hz: expected a finite number > 0, got -20"),
        (("identify.py", "log.csv", "--slew-rate", "nan"), "argument --slew-rate: expected a finite number, got nan"),
    ):
        out = _run(*args, cwd=tmp_path)
        assert out.returncode == 2 and msg in out.stderr, (args, out.stderr[-500:])


def test_config_yaml_reproduces_the_run_and_the_summary_is_strict_json(tmp_path):
    small = ["--num-envs", "64", "--iterations", "2", "--steps-per-env", "8", "--minibatches", "2", "--compile", "false",
             "--eval-every", "0", "--no-progress"]  # fmt: skip
    a = _run("train_ppo.py", *small, "--dr", "authors", "--out", "a", cwd=tmp_path)
    assert a.returncode == 0, a.stderr[-2000:]
    b = _run("train_ppo.py", "--config", "a/config.yaml", "--out", "b", "--no-progress", "--eval-every", "0", cwd=tmp_path)
    assert b.returncode == 0, b.stderr[-2000:]
    assert (tmp_path / "a" / "config.yaml").read_text() == (tmp_path / "b" / "config.yaml").read_text()
    logs = [list(csv.DictReader(open(tmp_path / d / "train_log.csv"))) for d in ("a", "b")]
    assert [r["mean_step_reward"] for r in logs[0]] == [r["mean_step_reward"] for r in logs[1]]
    summary = (tmp_path / "a" / "summary.json").read_text()
    json.loads(summary, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))  # no NaN tokens
    assert "NaN" not in summary
    # issue 30, item 7: several seeds never write into this single-seed run; --resume needs a run
    two = _run("train_ppo.py", *small, "--seeds", "0", "1", "--out", "a", cwd=tmp_path)
    assert two.returncode == 2 and "a holds a single-seed run; give --out a new folder for 2 seeds" in two.stderr
    fresh = _run("train_ppo.py", *small, "--out", "new", "--resume", cwd=tmp_path)
    assert fresh.returncode == 2 and "--resume: nothing to continue, no new/checkpoint.pt" in fresh.stderr
    assert "Traceback" not in fresh.stderr


def test_a_standard_deviation_needs_two_seeds():
    import statistics

    from asvrl.cli import train as train_ppo
    assert train_ppo._stat(statistics.stdev, [-19.1]) is None  # before: -19.1, the value itself
    assert train_ppo._stat(statistics.mean, [-19.1, None]) == -19.1
    assert train_ppo._stat(statistics.stdev, [1.0, 3.0]) == pytest.approx(1.4142, abs=1e-4)
    assert train_ppo._stat(statistics.mean, [None]) is None


@pytest.mark.slow
def test_search_and_capture_recipe_writes_the_tables_and_figures(tmp_path):
    import torch

    from asvrl.testing.controllers import HeadingController

    torch.jit.script(HeadingController()).save(str(tmp_path / "ctrl.pt"))
    bad = _run("search_and_capture.py", "--policy", "missing.pt", cwd=tmp_path)
    assert bad.returncode == 2 and "policy not found: missing.pt" in bad.stderr
    out = _run("search_and_capture.py", "--policy", "ctrl.pt", "--experiment", "E2", "--area", "small",
               "--arbiter", "paper", "tracking", "tour", "--out", "sc", "--no-progress", cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    rows = list(csv.DictReader(open(tmp_path / "sc" / "runs.csv")))
    assert [r["arbiter"] for r in rows] == ["paper", "tracking", "tour"] and {r["group"] for r in rows} == {"E2-small"}
    for col in ("bottles", "captured_autonomous", "captured_manual", "time_autonomous_s", "total_distance_m",
                "goal_switches", "lost_at_fov_edge", "left_eligible_region", "never_captured", "near_misses", "seed"):  # fmt: skip
        assert col in rows[0]
    assert rows[0]["replans"] == "" and int(rows[2]["replans"]) > 0 and float(rows[2]["replan_ms_mean"]) > 0
    assert all(int(r["bottles"]) == 5 for r in rows)
    report = (tmp_path / "sc" / "report.md").read_text()
    assert "Gazebo: 5/5, 140 s, 73 m" in report  # the paper's figures beside ours
    assert (tmp_path / "sc" / "trajectories_E2-small.png").stat().st_size > 10_000
    assert (tmp_path / "sc" / "config.yaml").is_file() and len(list((tmp_path / "sc" / "events").glob("*.json"))) == 3
    # stored runs re-rendered without running anything: the same summary
    again = _run("search_and_capture.py", "--render", "sc/runs.csv", "--out", "rendered", cwd=tmp_path)
    assert again.returncode == 0, again.stderr[-2000:]
    assert (tmp_path / "rendered" / "summary.csv").read_text() == (tmp_path / "sc" / "summary.csv").read_text()
    table = (tmp_path / "rendered" / "table.md").read_text()
    assert "near misses" in table and "ms per re-plan" in table and "| E2-small | tour | 1 |" in table


@pytest.mark.slow
def test_flow_study_recipe_runs_both_stages_and_writes_the_polar_plot(tmp_path):
    import torch

    from asvrl.testing.controllers import HeadingController

    torch.jit.script(HeadingController()).save(str(tmp_path / "ctrl.pt"))
    bad = _run("flow_study.py", "--group", "x", "missing.pt", cwd=tmp_path)
    assert bad.returncode == 2 and "policy not found: missing.pt" in bad.stderr
    # one policy (the stage-2 twin runs 15 goals per job: ~5 s each); the spread over seeds is
    # tests/evaluation/test_flow.py's by-hand aggregate
    out = _run("flow_study.py", "--group", "hand", "ctrl.pt", "--named", "01-Ideal", "--speeds", "0.3",
               "--directions", "90", "--stages", "1", "2", "--workers", "1", "--out", "fs", "--no-progress", cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    rows = list(csv.DictReader(open(tmp_path / "fs" / "rows.csv")))
    assert len(rows) == 2 * 2  # two stages x (01-Ideal + one grid cell)
    assert {r["condition"] for r in rows} == {"01-Ideal", "cur0.30@090"} and {r["stage"] for r in rows} == {"1", "2"}
    summary = list(csv.DictReader(open(tmp_path / "fs" / "summary.csv")))
    assert all(r["seeds"] == "1" for r in summary) and len(summary) == 4
    # the side current costs the heading controller goals in both stages (it does not correct for drift)
    sr = {(r["stage"], r["condition"]): float(r["SR_mean"]) for r in summary}
    assert sr[("1", "01-Ideal")] == sr[("2", "01-Ideal")] == 1.0 and max(sr[("1", "cur0.30@090")], sr[("2", "cur0.30@090")]) < 0.5
    assert (tmp_path / "fs" / "flow_polar.png").stat().st_size > 20_000
    assert "| 01-Ideal | 2 | hand |" in (tmp_path / "fs" / "report.md").read_text()  # stage 2's row


def test_identify_recipe_writes_a_loadable_vessel_and_its_report(tmp_path):
    import yaml

    from asvrl.envs import VesselParams

    out = _run("identify.py", "--demo", str(tmp_path / "logs"), "--demo-logs", "1", "--demo-seconds", "30",
               "--out", str(tmp_path / "vessel.yaml"), "--fit", "d_quad_u", "d_quad_r", "gain_left", "gain_right",
               cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    v = VesselParams.from_yaml(tmp_path / "vessel.yaml")
    report = yaml.safe_load((tmp_path / "vessel.identification.yaml").read_text())
    assert report["parameters"]["gain_left"]["fit"] == v.thrust_gain[0]
    assert report["settings"]["slew_rate"] == 1.0 and report["settings"]["tick_hz"] == 20.0
    # the demo twin is the nominal boat: the fitted gains are near 1
    assert abs(v.thrust_gain[0] - 1.0) < 0.1 and abs(v.thrust_gain[1] - 1.0) < 0.1
    with open(tmp_path / "logs" / "twin_log_0.csv") as f:
        assert next(csv.reader(f)) == ["t", "cmd_left", "cmd_right", "x", "y", "psi", "u", "v", "r"]
    bad = _run("identify.py", "--out", str(tmp_path / "x.yaml"), cwd=tmp_path)
    assert bad.returncode == 2 and "give at least one log" in bad.stderr


def test_baseline_ablation_recipe_rows_and_summary(tmp_path):
    out = _run("baseline_ablation.py", "--out", str(tmp_path / "bl"), "--seeds", "0", "--conditions", "01-Ideal",
               cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    rows = list(csv.DictReader(open(tmp_path / "bl" / "metrics.csv")))
    assert len(rows) == 30 and {r["variant"] for r in rows} == {"los_baseline"}  # 15 goals x 2 stages
    assert all(float(r["SR"]) == 1.0 for r in rows if r["stage"] == "1")  # it captures every paper goal
    summary = {(r["stage"], r["metric"]): r for r in csv.DictReader(open(tmp_path / "bl" / "summary.csv"))}
    assert float(summary[("1", "SR")]["mean"]) == 1.0


@pytest.mark.slow
def test_twin_study_recipe_tables_per_group_and_variant(tmp_path):
    import torch

    from asvrl.baselines import LOSCaptureController

    p = tmp_path / "los.pt"
    torch.jit.save(torch.jit.script(LOSCaptureController()), str(p))
    out = _run("twin_study.py", "--group", "los", str(p), str(p), "--conditions", "01-Ideal", "--variants",
               "stage 1, rate limit ramped per 0.02 s substep (authors' code)", "stage 2, no sensor errors",
               "--workers", "1", "--out", str(tmp_path / "study"), cwd=tmp_path)  # fmt: skip
    assert out.returncode == 0, out.stderr[-2000:]
    rows = list(csv.DictReader(open(tmp_path / "study" / "rows.csv")))
    assert len(rows) == 4 and {r["variant"] for r in rows} == {
        "stage 1, rate limit ramped per 0.02 s substep (authors' code)", "stage 2, no sensor errors"}
    table = (tmp_path / "study" / "table.md").read_text()
    assert "| los (2) | stage 2, no sensor errors | 01-Ideal |" in table and "± 0.00" in table  # same policy twice


def test_tour_bound_orders_and_times_by_hand(tmp_path):
    import math
    import sys

    import numpy as np

    sys.path.insert(0, "recipes")
    try:
        import tour_bound
    finally:
        sys.path.remove("recipes")
    from asvrl.integration.experiments import cluster_mission

    # a row ahead and one bottle just behind the start: greedy takes the row first, the one behind last
    pts = np.array([[2.0, 0.0], [4.0, 0.0], [6.0, 0.0], [-0.5, 0.0]])
    assert tour_bound.greedy_order(pts, (0.0, 0.0), 0.0, 1.5) == [0, 1, 2, 3]
    assert tour_bound.greedy_order(pts, (0.0, 0.0), 0.0, 0.0) == [3, 0, 1, 2]  # no turn cost: nearest first
    fit = {"s_per_m": 1.25, "s_per_rad": 4.0, "s_per_leg": 1.0}
    rows = tour_bound.bound_rows([(0, cluster_mission(0))], fit)
    r = rows[0]
    assert r["tour_s"] <= min(r["greedy_s"], r["greedy_fitted_turn_s"]) + 1e-9 and r["bottles"] == len(cluster_mission(0).targets)
    # the model by hand for the row: legs 2 + 2 + 2 + 6.5 m at 0.8 m/s, one 180 deg turn (4 s/rad), 1 s per leg
    from asvrl.integration.tour import TourCosts

    m = TourCosts((0.0, 0.0), 0.0, pts, None, 4.0 / 1.25)
    assert m.cost([0, 1, 2, 3]) / 0.8 + 4 == pytest.approx(12.5 / 0.8 + 4 * math.pi + 4)
    bad = _run("tour_bound.py", "--policy", "missing.pt", cwd=tmp_path)
    assert bad.returncode == 2 and "policy not found: missing.pt" in bad.stderr


def test_no_recipe_writes_into_docs_by_default():
    """Issue 30, item 8: a recipe run without --out never overwrites a shipped result under docs/."""
    import ast
    from pathlib import Path

    bad = []
    root = Path(__file__).resolve().parents[1]
    for path in sorted([*(root / "recipes").glob("*.py"), *(root / "asvrl" / "cli").glob("*.py")]):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "add_argument":
                for kw in node.keywords:
                    if kw.arg == "default" and "docs/" in ast.unparse(kw.value):
                        bad.append(f"{path.name}: {ast.unparse(node.args[0]) if node.args else '?'} = {ast.unparse(kw.value)}")
    assert not bad, bad


def test_float64_observations_a_detached_bundle_command_and_at_bound_parameters(tmp_path):
    """Issue 30, items 10 and 11: policy.pt takes float64 as controller.pt does; controller.pt's
    command carries no autograd graph; identify.py prints 'at bound', not 'nan'."""
    import math
    from types import SimpleNamespace

    import torch

    from asvrl.deploy import export_bundle, export_controller, load_bundle
    from asvrl.training import GaussianActor

    torch.manual_seed(0)
    actor = GaussianActor()
    policy = export_controller(actor, tmp_path / "policy.pt")
    obs = torch.randn(5, 8, dtype=torch.float64)
    torch.testing.assert_close(policy(obs), policy(obs.float()))
    mods, _ = load_bundle(export_bundle(actor, tmp_path / "b"))
    z = torch.zeros(1, 3)
    out = mods["controller"](z, z, torch.ones(1, 2), torch.zeros(1, 2))
    assert out.grad_fn is None and not out.requires_grad
    from asvrl.cli import identify
    res = SimpleNamespace(at_bound=["d_lin_v"], std={"d_lin_v": math.nan, "d_quad_u": 0.25})
    assert identify.format_std(res, "d_lin_v") == "at bound" and identify.format_std(res, "d_quad_u").strip() == "0.2500"


def test_a_hil_run_below_its_in_process_reference_is_flagged():
    """Issue 30, item 9: at too high a speed-up on a busy machine a fault-free HIL run catches less
    than the same mission in process; the report says so instead of listing it silently."""

    from asvrl.cli import hil
    ref = [{"scenario": "in-process: 15 goals (stage 2, calm)", "mission": "goals", "success": "15/15"}]
    slow = {"scenario": "goals (nominal)", "mission": "goals", "success": "8/15", "reasons": "pose # s old"}
    assert "below the in-process 15/15" in hil.flag(slow, ref)
    fine = {**slow, "success": "15/15", "reasons": ""}
    assert hil.flag(fine, ref) == ""
    behind = {**fine, "reasons": "pose # s old"}
    assert "stale poses without a fault" in hil.flag(behind, ref)
    faulted = {"scenario": "a pose burst", "mission": "E2-small", "success": "4/5", "reasons": "pose # s old"}
    assert hil.flag(faulted, ref) == ""  # stale poses are what that fault is for
    dropped = {"runtime": {"bad_tag": 0, "replayed": 3}, "twin": {"replayed": 0}}
    assert hil._dropped(dropped) == {"dropped_unread": 3, "dropped_reasons": "runtime replayed 3"}
    assert hil.flag({**faulted, **hil._dropped(dropped)}, ref) == "3 honest datagrams dropped unread (runtime replayed 3)"


def test_norate_screen_resumes_in_its_work_folder_and_exports_rows_with_their_policies(tmp_path):
    import sys

    sys.path.insert(0, "recipes")
    try:
        import norate_screen as ns
    finally:
        sys.path.remove("recipes")
    work, out = tmp_path / "work", tmp_path / "docs"
    (work / "policies").mkdir(parents=True)
    rows = [{"candidate": "baseline", "seed": 0, "03_s1_ER": 0.3}, {"candidate": "old-thrust", "seed": 1, "03_s1_ER": 0.9}]
    for i, r in enumerate(rows):
        (work / "policies" / f"{r['candidate']}-seed{r['seed']}.pt").write_bytes(bytes([i]) * 10)
        ns._merge(work / "rows.csv", r)
    (work / "policies" / "stray-seed9.pt").write_bytes(b"x")  # no row: not exported
    _, done = ns._done(work / "rows.csv")
    assert done == {("baseline", 0), ("old-thrust", 1)}  # what a rerun skips
    ns._export(work, out)
    assert (out / "rows.csv").read_text() == (work / "rows.csv").read_text()
    assert sorted(p.name for p in (out / "policies").iterdir()) == ["baseline-seed0.pt", "old-thrust-seed1.pt"]
    assert (out / "policies" / "old-thrust-seed1.pt").read_bytes() == b"\x01" * 10


def test_two_norate_screens_share_a_work_folder_each_job_once(tmp_path):
    """Two real processes on one work folder (the regeneration runs one per core): every job is
    trained once, by whichever claimed it; a dead process's claim is taken over; none is left."""
    import subprocess
    import sys

    work = tmp_path / "work"
    (work / "claims").mkdir(parents=True)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (work / "claims" / "b-seed0").write_text(str(dead.pid))  # a killed screen's claim
    script = (
        "import os, sys, time; sys.path.insert(0, 'recipes'); import norate_screen as ns\n"
        "from pathlib import Path\n"
        "def train(name, seed):\n"
        "    time.sleep(0.3)\n"
        "    return {'candidate': name, 'seed': seed, 'by': os.getpid()}\n"
        f"ns.run_jobs([(n, s) for n in 'abc' for s in (0, 1)], Path({str(work / 'rows.csv')!r}), train, poll_s=0.1)\n"
    )
    procs = [subprocess.Popen([sys.executable, "-c", script]) for _ in range(2)]
    assert [p.wait(timeout=60) for p in procs] == [0, 0]
    import csv

    with (work / "rows.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert sorted((r["candidate"], int(r["seed"])) for r in rows) == [(n, s) for n in "abc" for s in (0, 1)]
    assert not list((work / "claims").iterdir())
    assert {int(r["by"]) for r in rows} <= {p.pid for p in procs}


def test_norate_screen_helpers_run_the_same_jobs_in_the_same_work_folder(tmp_path):
    import sys

    sys.path.insert(0, "recipes")
    try:
        import norate_screen as ns
    finally:
        sys.path.remove("recipes")
    import argparse

    args = argparse.Namespace(candidates=["baseline", "old-thrust"], seeds=[0, 1], threads=1, out=str(tmp_path / "docs"),
                              work=str(tmp_path / "work"), processes=3)  # fmt: skip
    cmds = ns.helper_commands(args)
    assert len(cmds) == 2 and cmds[0] == cmds[1] and cmds[0][0] == sys.executable
    assert cmds[0][1:] == [str(Path(ns.__file__).resolve()), "--candidates", "baseline", "old-thrust", "--seeds", "0", "1",
                           "--threads", "1", "--out", str(tmp_path / "docs"), "--processes", "1", "--no-export",
                           "--work", str(tmp_path / "work")]  # fmt: skip
    with pytest.raises(SystemExit):
        ns.main(["--processes", "2"])  # no --work: refused
