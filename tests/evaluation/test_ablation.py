"""A small end-to-end ablation (2 conditions x 3 goals, both stages) with a scripted policy."""

import csv
import math

import pytest
import torch

from asvrl.envs.dynamics import steady_command
from asvrl.evaluation import goal_set, run_stage1, run_stage2, run_stage2_trial
from asvrl.evaluation.ablation import (
    METRIC_COLUMNS,
    PAPER_TABLE_PATH,
    load_paper_table,
    run_ablation,
    summarize,
    write_metrics_csv,
    write_report,
    write_summary_csv,
)
from asvrl.evaluation.plots import plot_metric_bars, plot_trajectories, plot_worst_commands


class LineOfSight(torch.nn.Module):
    """obs -> commands: forward thrust with cos(beta), differential with beta (a stand-in policy)."""

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        beta = torch.atan2(obs[..., 6], obs[..., 5])
        fwd = 0.45 + 0.2 * obs[..., 5].clamp(min=0.0)
        turn = 0.6 * torch.tanh(2.0 * beta)
        return torch.stack((fwd - turn, fwd + turn), -1).clamp(-1.0, 1.0)


def test_steady_command_holds_half_a_metre_per_second():
    c = steady_command(0.5)
    assert 0.4 < c < 0.5  # 2.16 N per thruster: between the table points 1.5 N (0.4) and 4.75 N (0.5)
    assert c == pytest.approx(0.4 + 0.1 * (17.257603 * 0.25 / 2 - 1.5) / 3.25)
    with pytest.raises(ValueError, match="outside the table"):
        steady_command(3.0)


def test_stage1_runner_first_approach():
    goals = goal_set((3.0,), (-30.0, 0.0, 30.0))
    res = run_stage1(torch.jit.script(LineOfSight()), "01-Ideal", goals)
    m = res.metrics
    assert m["crossed"].all() and (m["FD"] < 0.6).all()
    assert (m["NT"] > 1.0).all()  # 3 m at <= ~1 m/s


def test_stage2_trial_records():
    tr = run_stage2_trial(lambda o: LineOfSight()(torch.as_tensor(o)).numpy(), "07-ThrLoE50", 3.0, 0.0, seed=1)
    assert tr["pose"].shape[0] == 1 and tr["pose"].shape[-1] == 3
    # loss of effectiveness and the MCU's slew show in the applied commands
    c, a = tr["command"][0, :-1].double(), tr["applied_command"][0, :-1]
    assert (a[:, 1].abs() <= 0.5 * c[:, 1].abs().max() + 1e-9).all()
    assert (a[1:] - a[:-1]).abs().max() <= 0.1 + 1e-9  # 1.0 per second at 10 Hz
    assert (a[:, 0] - c[:, 0]).abs().max() > 0.01  # the left command is slewed, not copied


def test_small_ablation_writes_every_artifact(tmp_path):
    goals = goal_set((3.0,), (-15.0, 0.0, 15.0))
    pol = torch.jit.script(LineOfSight())
    rows = run_ablation({"rate_limited": pol}, ["01-Ideal", "07-ThrLoE50"], goals, stages=(1, 2), progress=False)
    assert len(rows) == 2 * 2 * 3
    summary = summarize(rows)
    write_metrics_csv(rows, tmp_path / "metrics.csv")
    write_summary_csv(summary, tmp_path / "summary.csv")
    paper = load_paper_table(PAPER_TABLE_PATH)
    write_report(summary, tmp_path / "report.md", paper)
    plot_trajectories(rows, tmp_path / "t1.png", 1)
    plot_metric_bars(summary, tmp_path / "m.png", paper)
    plot_worst_commands(rows, tmp_path / "w.png")
    with open(tmp_path / "metrics.csv") as f:
        reader = csv.DictReader(f)
        assert reader.fieldnames == METRIC_COLUMNS
        recs = list(reader)
    assert {r["stage"] for r in recs} == {"1", "2"} and len(recs) == 12
    assert list(summary[0])[:3] == ["experiment", "s1_NT", "s1_NE"]
    # the gap is the mean absolute difference over matched goals
    ids = [(r["goal_range"], r["goal_bearing_deg"]) for r in rows if r["stage"] == 1 and r["condition"] == "01-Ideal"]
    s1 = {(r["goal_range"], r["goal_bearing_deg"]): r["NT"] for r in rows if r["stage"] == 1 and r["condition"] == "01-Ideal"}
    s2 = {(r["goal_range"], r["goal_bearing_deg"]): r["NT"] for r in rows if r["stage"] == 2 and r["condition"] == "01-Ideal"}
    assert summary[0]["gap_NT"] == pytest.approx(sum(abs(s1[i] - s2[i]) for i in ids) / 3)
    # loss of effectiveness costs energy
    ne = {r["experiment"]: r["s1_NE"] for r in summary}
    assert ne["07-ThrLoE50"] > ne["01-Ideal"]
    text = (tmp_path / "report.md").read_text()
    assert "paper sim" in text and "Automatic reading" in text
    assert all((tmp_path / n).stat().st_size > 0 for n in ("t1.png", "m.png", "w.png"))
    assert not math.isnan(summary[1]["gap_FD"])


def test_both_runners_take_the_same_arguments_and_return_the_same_type():
    goals = goal_set((3.0,), (-30.0, 30.0))
    scripted = torch.jit.script(LineOfSight())

    def numpy_controller(obs):
        return LineOfSight()(torch.as_tensor(obs)).numpy()

    results = [run(c, "05-ThrLoE10", goals, 0) for run in (run_stage1, run_stage2) for c in (scripted, numpy_controller)]
    assert [r.stage for r in results] == [1, 1, 2, 2]
    assert all(r.condition == "05-ThrLoE10" and len(r) == 2 for r in results)
    assert all(set(r.trials[0]) >= {"pose", "goal", "command", "applied_command", "perceived_goal", "metrics"} for r in results)
    for a, b in ((results[0], results[1]), (results[2], results[3])):  # a NumPy callable runs the same trials
        torch.testing.assert_close(a.metrics["FD"], b.metrics["FD"], rtol=0, atol=1e-5)
    assert all(r.metrics["FD"].shape == (2,) for r in results)
