"""The one stage-2 loop: its order of hooks, its end reasons, and the non-finite command rule."""

import numpy as np

from asvrl.envs.twin import KingfisherTwin, TwinConfig, WeatherConfig, run_episode


def _twin():
    return KingfisherTwin(TwinConfig(weather=WeatherConfig(enabled=False), seed=0))


def test_a_non_finite_controller_output_is_zero_thrust_and_counted():
    # before (run_mission): +inf was clipped to full thrust
    rec = run_episode(_twin(), lambda obs: np.array([np.inf, np.nan]), lambda t, m: (5.0, 0.0), 20)
    assert rec.nonfinite_commands == 20 and np.all(rec.array("command") == 0.0)
    assert np.all(rec.array("applied") == 0.0) and rec.end == "time_limit"


def test_hooks_run_in_order_and_each_can_end_the_episode():
    calls = []
    rec = run_episode(_twin(), lambda obs: np.array([0.3, 0.3]), lambda t, m: calls.append("goal") or (5.0, 0.0), 50,
                      before=lambda k, t: calls.append("before") or ("stop-before" if k == 3 else None),
                      after=lambda k, cmd: calls.append("after"))  # fmt: skip
    assert rec.end == "stop-before" and len(rec) == 3 and len(rec.command) == 3
    assert calls[:3] == ["before", "goal", "after"] and calls[-1] == "before"
    rec = run_episode(_twin(), lambda obs: np.array([0.3, 0.3]), lambda t, m: None, 50)
    assert rec.end == "no_goal" and len(rec) == 0
    rec = run_episode(_twin(), lambda obs: np.array([0.3, 0.3]), lambda t, m: (5.0, 0.0), 50,
                      stop=lambda k, r: "far" if k == 5 else None)  # fmt: skip
    assert rec.end == "far" and len(rec) == 6 and np.all(rec.array("command")[-1] == 0.0)  # zero padding at the end


def test_steps_and_the_final_sample():
    with_final = run_episode(_twin(), lambda obs: np.zeros(2), lambda t, m: (5.0, 0.0), 10)
    without = run_episode(_twin(), lambda obs: np.zeros(2), lambda t, m: (5.0, 0.0), 10, record_final=False)
    assert len(with_final) == 11 and len(without) == 10 and len(without.command) == 10
    assert abs(with_final.samples["t"][-1] - 1.0) < 1e-9  # 10 periods of 0.1 s
