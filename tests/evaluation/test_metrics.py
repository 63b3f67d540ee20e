"""Every metric on hand-built trajectories with known answers."""

import math

import pytest
import torch

from asvrl.evaluation import episode_metrics, first_crossing, paper_goals, sim_to_real_gap


def traj(xy, psi, goal, cmd=None, dt=0.1):
    xy = torch.tensor(xy, dtype=torch.float64).unsqueeze(0)
    t = xy.shape[1]
    pose = torch.cat((xy, torch.tensor(psi, dtype=torch.float64).view(1, t, 1)), -1)
    cmd = torch.full((1, t, 2), 0.5, dtype=torch.float64) if cmd is None else torch.tensor(cmd).unsqueeze(0)
    return {"pose": pose, "goal": torch.tensor([goal], dtype=torch.float64), "command": cmd, "dt": dt}


def test_straight_line():
    xs = [0.5 * i for i in range(9)]  # 0 .. 4 m, goal at 3 m: crossing at sample 6 (x = 3.0)
    m = episode_metrics(traj([[x, 0.0] for x in xs], [0.0] * 9, [3.0, 0.0]))
    assert m["steps"].item() == 7 and m["crossed"].item()
    assert m["NT"].item() == pytest.approx(6 * 0.1 / 3.0)
    # the commands sent at samples 0..5, before the line (not the one sent after the crossing)
    assert m["NE"].item() == pytest.approx(6 * 1.0 / 3.0)
    assert m["NE_20Hz"].item() == pytest.approx(2 * 6 / 3.0)
    assert m["PD_path"].item() == pytest.approx(0.0)
    # the same commands at 20 Hz are already the authors' stream; at 5 Hz each counts four ticks
    for dt, factor in ((0.05, 1.0), (0.2, 4.0)):
        md = episode_metrics(traj([[x, 0.0] for x in xs], [0.0] * 9, [3.0, 0.0], dt=dt))
        assert md["NE_20Hz"].item() == pytest.approx(factor * md["NE"].item())
    assert m["ER"].item() == pytest.approx(0.0)
    assert m["FD"].item() == pytest.approx(0.0)
    assert m["PD"].item() == pytest.approx(0.0)
    assert m["SR"].item() == 1.0


def test_detour_path_deviation_and_rotation():
    # out to the side and back: distance 3 -> 3.16 -> 2.12 -> 0 ; heading +1.0, -0.8, -0.7
    xy = [[0.0, 0.0], [0.0, 1.0], [1.5, 1.5], [3.0, 0.0]]
    psi = [0.0, 1.0, 0.2, -0.5]
    m = episode_metrics(traj(xy, psi, [3.0, 0.0]))
    d = [3.0, math.hypot(3, 1), math.hypot(1.5, 1.5), 0.0]
    expected_pd = sum(abs(d[i] - d[i - 1]) for i in range(1, 4)) + d[-1] - d[0]
    assert m["PD"].item() == pytest.approx(expected_pd)
    assert m["PD"].item() > 0
    assert m["PD"].item() == pytest.approx(2 * (math.hypot(3, 1) - 3.0))  # the excursion, out and back
    assert m["ER"].item() == pytest.approx(1.0 + 0.8 + 0.7 - 0.0)
    # excess path length: 1 + |(1.5, 0.5)| + |(1.5, -1.5)| travelled for 3 m of approach
    assert m["PD_path"].item() == pytest.approx(1.0 + math.hypot(1.5, 0.5) + math.hypot(1.5, 1.5) - 3.0)


def test_pass_that_misses():
    xy = [[0.0, 0.0], [1.5, 0.4], [3.2, 0.4]]
    m = episode_metrics(traj(xy, [0.0] * 3, [3.0, 0.0]))
    assert m["crossed"].item() and m["steps"].item() == 3
    # crossing interpolated between (1.5, 0.4) and (3.2, 0.4): at (3.0, 0.4), not the sample past it
    assert m["FD"].item() == pytest.approx(0.4)
    assert m["SR"].item() == 0.0
    assert episode_metrics(traj(xy, [0.0] * 3, [3.0, 0.0]), success_radius=0.5)["SR"].item() == 1.0


def test_wrapped_heading():
    xy = [[0.0, 0.0], [-1.0, 0.0], [-2.0, 0.0], [-3.0, 0.0]]
    psi = [3.1, -3.1, 3.1, -3.1]  # each step crosses +-pi: |wrapped difference| = 2 pi - 6.2
    m = episode_metrics(traj(xy, psi, [-3.0, 0.0]))
    step = 2 * math.pi - 6.2
    delta1 = abs(math.atan2(math.sin(math.pi - 3.1), math.cos(math.pi - 3.1)))
    assert m["ER"].item() == pytest.approx(3 * step - delta1, abs=1e-9)


def test_never_crosses_is_a_failure_not_dropped():
    xy = [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]
    m = episode_metrics(traj(xy, [0.0] * 3, [3.0, 0.0]))
    assert not m["crossed"].item() and m["SR"].item() == 0.0
    assert m["steps"].item() == 3 and m["FD"].item() == pytest.approx(2.0)
    assert m["NE"].item() == pytest.approx(3 * 1.0 / 3.0)  # every command of the record
    assert m["NT"].item() == pytest.approx(2 * 0.1 / 3.0)
    assert math.isnan(m["ER"].item())  # before: 0 - |delta_1| could go negative and was averaged in
    # a boat that turned away and never reached the line: its ER would have been -0.5 (0.5 of
    # rotation less its 1.0 rad initial bearing); a summary leaves it out and keeps the crossing one
    from asvrl.evaluation.ablation import summarize

    rows = [{"condition": "c", "stage": 1, "goal_range": 3.0, "goal_bearing_deg": b, "ER": er, "SR": sr,
             **{k: 0.0 for k in ("NT", "NE", "FD", "PD", "NE_20Hz", "PD_path")}}
            for b, er, sr in ((0.0, 0.3, 1.0), (30.0, math.nan, 0.0))]  # fmt: skip
    s = summarize(rows)[0]
    assert s["s1_ER"] == pytest.approx(0.3) and s["s1_SR"] == pytest.approx(0.5)


def test_first_crossing_truncation_ignores_what_follows():
    xy = [[0.0, 0.0], [2.0, 0.0], [3.0, 0.05], [5.0, 3.0], [0.0, 0.0]]
    m = episode_metrics(traj(xy, [0.0, 0.0, 0.0, 1.0, 2.0], [3.0, 0.0]))
    assert m["steps"].item() == 3 and m["ER"].item() == pytest.approx(0.0)
    idx, crossed = first_crossing(torch.tensor([xy]), torch.zeros(1, 2), torch.tensor([[3.0, 0.0]]))
    assert idx.item() == 2 and crossed.item()


def test_batched_trials_of_different_lengths():
    a = traj([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0]], [0.0] * 4, [3.0, 0.0])
    b = traj([[0.0, 0.0], [1.5, 0.0], [3.0, 0.0], [4.0, 0.0]], [0.0] * 4, [1.5, 0.0])
    both = {k: torch.cat((a[k], b[k])) if k != "dt" else a[k] for k in a}
    m = episode_metrics(both)
    assert m["steps"].tolist() == [4, 2]
    assert m["NT"].tolist() == pytest.approx([0.3 / 3.0, 0.1 / 1.5])


def test_gap():
    a = {"NT": torch.tensor([1.0, 2.0]), "FD": torch.tensor([0.1, 0.3])}
    b = {"NT": torch.tensor([1.5, 1.0]), "FD": torch.tensor([0.1, 0.1])}
    assert sim_to_real_gap(a, b, metrics=("NT", "FD")) == pytest.approx({"NT": 0.75, "FD": 0.1})
    with pytest.raises(ValueError, match="unmatched"):
        sim_to_real_gap(a, {"NT": torch.tensor([1.0]), "FD": torch.tensor([1.0])}, metrics=("NT",))


def test_paper_goals():
    g = paper_goals()
    assert len(g) == 15
    pos = g.positions()
    assert torch.linalg.norm(pos, dim=-1).tolist() == pytest.approx([3.0] * 5 + [6.0] * 5 + [9.0] * 5, abs=1e-5)
    assert math.degrees(math.atan2(pos[0, 1], pos[0, 0])) == pytest.approx(-30.0, abs=1e-4)


def test_interpolated_crossing_closed_form():
    # s_1 = -1.5, s_2 = +1.5 along the 3 m axis: the line is crossed half way, at (3.0, 0.2)
    xy = [[0.0, 0.0], [2.5, 0.1], [3.5, 0.3]]
    psi = [0.0, 0.0, 0.4]
    m = episode_metrics(traj(xy, psi, [3.0, 0.0]))
    assert m["FD"].item() == pytest.approx(0.2)  # the sample past the line is 0.583 m away
    assert m["NT"].item() == pytest.approx(1.5 * 0.1 / 3.0)
    assert m["ER"].item() == pytest.approx(0.2)  # half of the last step's 0.4 rad
    assert m["NE"].item() == pytest.approx(2 * 1.0 / 3.0)  # commands at samples 0 and 1
    d1, d_star = math.hypot(2.5, 0.1), 0.2
    assert m["PD"].item() == pytest.approx((3.0 - d1) + abs(d_star - d1) + d_star - 3.0)
    path = math.hypot(2.5, 0.1) + 0.5 * math.hypot(1.0, 0.2)
    assert m["PD_path"].item() == pytest.approx(path - (3.0 - 0.2))


@pytest.mark.parametrize("lateral, success", [(0.149, 1.0), (0.151, 0.0)])
def test_success_is_decided_at_the_crossing_point(lateral, success):
    # a pass moving toward the axis: the sample after the line is nearer (0.06 m) than the
    # crossing itself; success is judged where the line is crossed
    xy = [[0.0, 0.0], [2.9, lateral], [3.1, lateral - 0.1]]
    m = episode_metrics(traj(xy, [0.0] * 3, [3.0, 0.0]))
    assert m["FD"].item() == pytest.approx(math.hypot(0.0, lateral - 0.05))
    xy = [[0.0, 0.0], [2.9, lateral], [3.1, lateral]]
    m = episode_metrics(traj(xy, [0.0] * 3, [3.0, 0.0]))
    assert m["FD"].item() == pytest.approx(lateral)
    assert m["SR"].item() == success


def test_both_stages_sum_the_same_commands():
    """Stage 1 records the command sent after the crossing sample, stage 2 records 0 there: NE
    must not see the difference."""
    xy = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.5, 0.0]]
    c1 = [[0.5, 0.5], [0.6, 0.4], [0.3, 0.7], [0.9, 0.9]]
    c2 = [[0.5, 0.5], [0.6, 0.4], [0.3, 0.7], [0.0, 0.0]]
    a = episode_metrics(traj(xy, [0.0] * 4, [3.0, 0.0], cmd=c1))
    b = episode_metrics(traj(xy, [0.0] * 4, [3.0, 0.0], cmd=c2))
    assert a["NE"].item() == b["NE"].item() == pytest.approx(3.0 / 3.0)


def test_one_mapping_sets_our_columns_beside_the_papers():
    """The paper's NE counts the authors' 20 Hz command stream and its PD reads as the excess path
    length: every table, figure and print uses these columns for them (reference/evaluation.md)."""
    from asvrl.cli.report import OURS
    from asvrl.evaluation.metrics import PAPER_COLUMNS

    assert PAPER_COLUMNS == {"NT": "NT", "NE": "NE_20Hz", "ER": "ER", "FD": "FD", "PD": "PD_path", "SR": "SR"}
    assert OURS is PAPER_COLUMNS


def test_the_ablation_report_compares_the_papers_pd_with_the_excess_path(tmp_path):
    from asvrl.evaluation.ablation import write_report

    row = {"experiment": "01-Ideal"}
    for pre in ("s1", "s2", "gap"):
        row.update({f"{pre}_{k}": v for k, v in (("NT", 1.1), ("NE", 16.3), ("NE_20Hz", 32.6), ("ER", 0.2), ("FD", 0.05),
                                                  ("PD", 0.0), ("PD_path", 0.31), ("SR", 1.0))})  # fmt: skip
    paper = {"01-Ideal": {f"{p}_{m}": 1.0 for p in ("sim", "field", "gap") for m in ("NT", "NE", "ER", "FD", "PD", "SR")}}
    write_report([row], tmp_path / "r.md", paper)
    ours = next(ln for ln in (tmp_path / "r.md").read_text().splitlines() if "| ours s1 |" in ln)
    cells = [c.strip() for c in ours.split("|")[3:9]]  # NT, NE, ER, FD, PD, SR as the paper names them
    assert float(cells[1]) == 32.6 and float(cells[4]) == 0.31  # NE_20Hz and PD_path, never NE (16.3) or PD (0)


def test_obstacle_metrics_end_at_the_capture_and_fail_a_collision():
    import torch

    from asvrl.evaluation.metrics import episode_metrics

    # straight along x at 0.5 m/s to a bottle at 3 m (dt 0.1 s): the bottle enters the net (its front edge
    # 0.65 m ahead of the origin, reference: the Kingfisher's net opening) when the origin is at 2.35 m
    T = 80
    x = torch.arange(T, dtype=torch.float64) * 0.05
    pose = torch.stack((x, torch.zeros(T), torch.zeros(T)), -1).unsqueeze(0).repeat(3, 1, 1)
    traj = {"pose": pose, "goal": torch.tensor([[3.0, 0.0]] * 3, dtype=torch.float64),
            "command": torch.zeros(3, T, 2, dtype=torch.float64), "dt": 0.1}
    clear = torch.full((3, T), 2.0, dtype=torch.float64)
    clear[1, 40:] = -0.1  # contact after the capture (origin 2.0 m + ... sample 47 nets): still a capture
    clear[2, 20:30] = -0.05  # contact on the way (sample 20, origin at 1.0 m): a collision, no capture
    m = episode_metrics({**traj, "clearance": clear})
    first_net = int(((3.0 - x) <= 0.65).nonzero()[0])  # hand: 3.0 - 0.05 k <= 0.65 -> k = 47
    assert first_net == 47
    clear[1, 40:] = 2.0
    clear[1, 48:] = -0.1
    m = episode_metrics({**traj, "clearance": clear})
    assert m["captured"].tolist() == [1.0, 1.0, 0.0] and m["collision"].tolist() == [0.0, 0.0, 1.0]
    assert m["SR"][2] == 0 and m["min_clearance"].tolist() == pytest.approx([2.0, 2.0, -0.05])
    assert "collision" not in episode_metrics(traj)  # no clearance, no obstacle metrics: the paper's six
