"""The validation suite as data: YAML round trip, generated cells, the score, a run on the classical controller."""

import math

import pytest

from asvrl.baselines import LOSCaptureController
from asvrl.evaluation.validation import (
    ValidationCell,
    ValidationSuite,
    default_suite,
    flow_cells,
    suite_score,
    validate,
)
from asvrl.spec import load_yaml, save_yaml


def test_a_suite_round_trips_and_refuses_bad_cells(tmp_path):
    suite = ValidationSuite(flow_cells(speeds=(0.3,), directions_deg=(45, 180), wind=4.0) +
                            [ValidationCell("ideal", "01-Ideal", (3.0, 6.0), (0.0, 15.0))], every=25)  # fmt: skip
    save_yaml(suite, tmp_path / "suite.yaml")
    back = load_yaml(tmp_path / "suite.yaml", ValidationSuite)
    assert back == suite and back.cells[0].condition.flow.current_direction_deg == (45.0, 45.0)
    assert back.cells[0].condition.flow.wind_speed == (4.0, 4.0)
    with pytest.raises(ValueError, match="give both ranges and bearings_deg"):
        ValidationCell("x", "01-Ideal", (3.0,), ())
    with pytest.raises(KeyError, match="no-such"):
        ValidationCell("x", "no-such")
    with pytest.raises(ValueError, match="cell names repeat"):
        ValidationSuite([ValidationCell("a"), ValidationCell("a")])
    with pytest.raises(ValueError, match="every must be an integer >= 1"):
        ValidationSuite([ValidationCell("a")], every=0)


def test_the_score_puts_the_worst_cell_first():
    a = [{"SR": 1.0, "mean_NT": 2.0}, {"SR": 0.6, "mean_NT": 2.0}]  # worst 0.6, mean 0.8
    b = [{"SR": 0.8, "mean_NT": 3.0}, {"SR": 0.7, "mean_NT": 3.0}]  # worst 0.7, mean 0.75: better, though its mean is lower
    c = [{"SR": 0.8, "mean_NT": 2.5}, {"SR": 0.7, "mean_NT": math.nan}]  # as b, faster
    assert suite_score(b) > suite_score(a) and suite_score(c) > suite_score(b)
    assert suite_score(a) == (0.6, 0.8, -2.0)


def test_the_default_suite_on_the_classical_controller():
    suite = default_suite("train")
    assert [c.name for c in suite.cells][:3] == ["ideal", "loss of effectiveness 30 %", "localization delay 0.1 s"]
    assert len(suite.cells) == 11 and suite.every == 100
    # the directions are relative to the start heading (every trial starts at heading 0)
    assert [c.condition.flow.current_direction_deg[0] for c in suite.cells[3:]] == [0, 45, 90, 135, 180, 225, 270, 315]
    rows, cost = validate(LOSCaptureController(), ValidationSuite(suite.cells[:2]))
    assert [r["cell"] for r in rows] == ["ideal", "loss of effectiveness 30 %"] and cost > 0
    assert rows[0]["goals_reached"] == 15 and rows[0]["SR"] == 1.0 and rows[0]["mean_NT"] > 0
    beams = default_suite("train-obstacles")
    assert beams.cells[0].layout == "open water" and beams.cells[0].condition.ranges.num_beams == 32
