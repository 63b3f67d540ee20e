"""Conditions as data: YAML round trips, validation, registration, no torchrl below the builders."""

import subprocess
import sys

import pytest

from asvrl.spec.conditions import (
    CONDITIONS,
    NO_RATE_LIMIT,
    PAPER_CONDITIONS,
    Condition,
    DomainRandomizationConfig,
    LossOfEffectiveness,
    PerceptionSpec,
    load_conditions,
    register_condition,
    save_conditions,
)


def test_fourteen_paper_conditions_in_order_with_the_papers_values():
    assert PAPER_CONDITIONS == (
        "01-Ideal", "02-LocDelay", "03-NoRateLim", "04-LDandNRL", "05-ThrLoE10", "06-ThrLoE30", "07-ThrLoE50",
        "08-DynPert", "09-DynPertStr", "10-PNoise05px", "11-PNoise25px", "12-PNoise50px", "13-CombPert",
        "14-CombPertStr",
    )  # fmt: skip
    c = CONDITIONS
    assert {n for n in PAPER_CONDITIONS if c[n].policy == NO_RATE_LIMIT} == {"03-NoRateLim", "04-LDandNRL"}
    assert c["02-LocDelay"].delay_s == 0.1 and c["04-LDandNRL"].delay_s == 0.1
    assert [c[n].loe.alpha for n in ("05-ThrLoE10", "06-ThrLoE30", "07-ThrLoE50")] == [0.1, 0.3, 0.5]
    assert c["07-ThrLoE50"].loe.side == "right"
    assert c["09-DynPertStr"].dynamics == {"mass": 41.25, "cog": [None, -0.20], "quadratic_damping": [34.52, None, None]}
    assert [c[n].perception.radius_px for n in ("10-PNoise05px", "11-PNoise25px", "12-PNoise50px")] == [5, 25, 50]
    assert all(c[n].rate_limit == 1.0 for n in PAPER_CONDITIONS)  # the boat's MCU limits every trial
    assert c["train-norate"].rate_limit is None and c["train"].randomization == DomainRandomizationConfig()


@pytest.mark.parametrize("name", list(CONDITIONS))
def test_yaml_round_trip(name):
    cond = CONDITIONS[name]
    back = Condition.from_yaml(cond.to_yaml())
    assert back == cond


def test_yaml_file_registration_and_save(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text(
        "- name: my-crosswind\n  kind: transitions\n  dynamics: {external_wrench: [0.0, 2.0, 0.0], izz: 9.5}\n"
        "- name: my-blind\n  perception: {radius_px: 80, pitch_bias_deg: 2.0}\n  loe: {alpha: 0.2, side: left}\n"
    )
    try:
        a, b = load_conditions(path)
        assert CONDITIONS["my-crosswind"].dynamics["external_wrench"] == [0.0, 2.0, 0.0]
        assert b.perception == PerceptionSpec(radius_px=80.0, pitch_bias_deg=2.0)
        assert b.loe == LossOfEffectiveness(0.2, "left") and b.loe.factors == (0.2, 0.0)
        with pytest.raises(KeyError, match="already"):
            load_conditions(path)
        save_conditions(["my-crosswind", "my-blind"], tmp_path / "again.yaml")
        again = load_conditions(tmp_path / "again.yaml", overwrite=True)
        assert again == [a, b]
    finally:
        CONDITIONS.pop("my-crosswind", None)
        CONDITIONS.pop("my-blind", None)


@pytest.mark.parametrize(
    "data, error, match",
    [
        ({"name": "x", "delay_s": "0.1"}, TypeError, "delay_s: expected a number"),
        ({"name": "x", "rate_limit": float("nan")}, ValueError, "rate_limit must be finite"),
        ({"name": "x", "rate_limit": 0.0}, ValueError, "rate_limit must be > 0"),
        ({"name": "x", "dynamics": {"mass": -1.0}}, ValueError, "must be > 0"),
        ({"name": "x", "dynamics": {"quadratic_damping": [1.0, -2.0, None]}}, ValueError, ">= 0"),
        ({"name": "x", "dynamics": {"cog": [0.1]}}, ValueError, "2 entries"),
        ({"name": "x", "dynamics": {"inertia": 3.0}}, KeyError, "unknown dynamics override"),
        ({"name": "x", "dynamics": {"izz": float("inf")}}, ValueError, "finite"),
        ({"name": "x", "loe": {"alpha": 1.5}}, TypeError, "alpha must be in"),
        ({"name": "x", "policy": "mine"}, ValueError, "policy must be"),
        ({"name": "x", "perception": {"radius_px": -5.0}}, TypeError, "radius_px must be >= 0"),
        ({"name": "x", "colour": "red"}, KeyError, "unknown field"),
    ],
)
def test_bad_condition_data_is_a_clear_error(data, error, match):
    with pytest.raises(error, match=match):
        Condition.from_dict(data)


def test_register_rejects_duplicates_and_non_conditions():
    with pytest.raises(KeyError, match="already"):
        register_condition(Condition("01-Ideal"))
    with pytest.raises(TypeError, match="expected a Condition"):
        register_condition({"name": "x"})


def test_condition_data_imports_nothing_of_torch():
    code = "import sys, asvrl.spec.conditions; print(sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'torchrl')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_flow_conditions_follow_the_fourteen_with_their_flows():
    from asvrl.spec.conditions import FLOW_CONDITIONS, FlowSpec

    assert FLOW_CONDITIONS == ("15-Cur20Cross", "16-Cur30Cross", "17-Cur30Head", "18-Cur30Follow", "19-Wind5Cross",
                               "20-CurWind")  # fmt: skip
    assert list(CONDITIONS)[14:20] == list(FLOW_CONDITIONS)
    f = CONDITIONS["16-Cur30Cross"].flow
    assert f.current_vector() == pytest.approx((0.0, 0.3), abs=1e-12) and not f.has_wind
    assert CONDITIONS["17-Cur30Head"].flow.current_vector() == pytest.approx((-0.3, 0.0), abs=1e-12)
    assert CONDITIONS["19-Wind5Cross"].flow.wind_vector() == pytest.approx((0.0, 5.0), abs=1e-12)
    t = CONDITIONS["train-current"]
    assert t.flow.current_speed == (0.0, 0.4) and t.flow.current_direction_deg == (-180.0, 180.0)
    assert t.flow.wind_speed == (0.0, 6.0) and t.flow.goal_drift == 0.25 and t.rate_limit == 1.0
    assert t.task.first_approach and t.task.rewards.bearing_reference == "course"
    assert CONDITIONS["train-current-bow"].task.rewards.bearing_reference == "heading"
    assert t.randomization == DomainRandomizationConfig.authors_code()
    with pytest.raises(ValueError, match="fixed flow"):
        t.flow.current_vector()
    assert FlowSpec() == FlowSpec.steady() and not FlowSpec().has_current


@pytest.mark.parametrize("kwargs, match", [
    (dict(current_speed=(-0.1, 0.2)), "current_speed"),
    (dict(current_speed=(0.3, 0.2)), "current_speed"),
    (dict(wind_speed=(0.0,)), "wind_speed must be a"),
    (dict(wind_direction_deg=(0.0, float("inf"))), "finite"),
    (dict(current_std=-0.1), "std"),
    (dict(goal_drift=2.0), "goal_drift"),
])  # fmt: skip
def test_flow_spec_is_validated(kwargs, match):
    from asvrl.spec.conditions import FlowSpec

    with pytest.raises(ValueError, match=match):
        FlowSpec(**kwargs)


@pytest.mark.parametrize("dyn, match", [
    ({"mass": True}, "'mass' must be a number, got bool True"),  # before: a 1 kg boat in both stages
    ({"mass": "41.25"}, "'mass' must be a number, got str '41.25'"),  # before: coerced
    ({"cog": [None, "abc"]}, "'cog'\\[1\\] must be a number, got str 'abc'"),  # before: named no field
])  # fmt: skip
def test_dynamics_overrides_are_numbers_and_errors_name_the_field(dyn, match):
    with pytest.raises(ValueError, match=match):
        Condition("strict", dynamics=dyn)


@pytest.mark.parametrize("delay, match", [(0.15, "whole number of policy periods"), (1e9, "longer than the episode")])
def test_a_delay_is_whole_periods_and_bounded_in_both_stages(delay, match):
    # before: the twin ran 0.15 s as 0.2 s where stage 1 refused it; 1e9 s allocated 240 GB at reset
    with pytest.raises(ValueError, match=match):
        Condition("late", delay_s=delay)


def test_load_conditions_registers_all_or_nothing(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("- {name: atomic-a, delay_s: 0.1}\n- {name: atomic-b}\n- {name: atomic-a}\n")
    with pytest.raises(ValueError, match="appear twice: \\['atomic-a'\\]"):
        load_conditions(path)
    assert "atomic-a" not in CONDITIONS and "atomic-b" not in CONDITIONS  # before: the first stayed registered
    path.write_text("- {name: atomic-c}\n- {name: atomic-d, dynamics: {mass: true}}\n")
    with pytest.raises(ValueError, match=f"{path}: condition 'atomic-d'"):
        load_conditions(path)
    assert "atomic-c" not in CONDITIONS


def test_the_papers_conditions_cannot_be_replaced_even_with_overwrite():
    from dataclasses import replace

    with pytest.raises(KeyError, match="one of the library's own"):
        register_condition(replace(CONDITIONS["01-Ideal"], delay_s=0.1), overwrite=True)
    assert CONDITIONS["01-Ideal"].delay_s == 0.0
    mine = register_condition(Condition("mine-overwritable"))
    assert register_condition(replace(mine, delay_s=0.1), overwrite=True).delay_s == 0.1  # users' own: fine
