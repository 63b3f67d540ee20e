"""The flow study's grid and its aggregation over seeds (hand-computed)."""

import pytest

from asvrl.evaluation.flow import FLOW_METRICS, aggregate, flow_grid, jobs_for, run_flow_jobs


def test_grid_cells_are_steady_currents_toward_their_direction():
    grid = flow_grid((0.1, 0.3), (0, 90, 450))
    assert [c.name for c in grid] == ["cur0.10@000", "cur0.10@090", "cur0.10@090", "cur0.30@000", "cur0.30@090",
                                      "cur0.30@090"]  # fmt: skip
    assert grid[4].flow.current_vector() == pytest.approx((0.0, 0.3), abs=1e-12)
    assert grid[0].rate_limit == 1.0 and not grid[0].flow.has_wind
    with pytest.raises(ValueError, match="speeds must be >= 0"):
        flow_grid((-0.1,), (0,))


def test_aggregate_mean_std_min_max_over_seeds():
    rows = []
    for seed, sr in enumerate((1.0, 0.8, 0.6)):
        r = {"group": "g", "seed": seed, "stage": 1, "condition": "c", "current_speed": 0.2, "current_toward_deg": 90.0,
             "wind_speed": 0.0, "wind_toward_deg": 0.0, "FD_max": 0.1 * seed}  # fmt: skip
        r.update({m: sr for m in FLOW_METRICS})
        rows.append(r)
    (s,) = aggregate(rows)
    assert s["seeds"] == 3 and s["SR_mean"] == pytest.approx(0.8) and s["SR_std"] == pytest.approx(0.2)
    assert s["SR_min"] == 0.6 and s["SR_max"] == 1.0 and s["FD_max_max"] == pytest.approx(0.2)
    # a seed whose goals were all never crossed has no ER (NaN): the others' statistics, not a crash
    rows[1]["ER"] = float("nan")
    (s,) = aggregate(rows)
    assert s["ER_mean"] == pytest.approx(0.8) and s["ER_std"] == pytest.approx(2**0.5 * 0.2) and s["ER_min"] == 0.6
    for r in rows:
        r["ER"] = float("nan")
    (s,) = aggregate(rows)
    assert all(s[f"ER_{k}"] != s[f"ER_{k}"] for k in ("mean", "std", "min", "max"))  # NaN: nowhere defined
    assert s["SR_mean"] == pytest.approx(0.8)


def test_jobs_are_checked_before_running(tmp_path):
    jobs = jobs_for({"g": [str(tmp_path / "nope.pt")]}, ["01-Ideal"], stages=(1,))
    with pytest.raises(FileNotFoundError, match="nope.pt"):
        run_flow_jobs(jobs, progress=False)
    with pytest.raises(ValueError, match="workers"):
        run_flow_jobs(jobs, workers=0)
