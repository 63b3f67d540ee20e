"""Identification from logs: exact recovery on stage-1 logs, tolerances on the independent twin,
the MCU emulation against the twin's MCU, the CSV format and the YAML round trip."""

import math
from dataclasses import replace

import numpy as np
import pytest
import torch

from asvrl.envs import ASVEnv, TaskParams, VesselParams
from asvrl.envs.twin import KingfisherTwin, MCUConfig, TwinConfig
from asvrl.sysid import (
    ManoeuvreLog,
    identify,
    prediction_error,
    random_commands,
    read_log_csv,
    simulate_twin_log,
    vessel_values,
    write_log_csv,
)
from asvrl.sysid.fit import applied_commands

#: a boat that is not the nominal Kingfisher: every fitted parameter moved
TRUE = replace(VesselParams(), linear_damping=(2.0, 99.99, 99.99, 13.0, 13.0, 7.0),
               quadratic_damping=(21.0, 99.99, 10.0, 5.0, 5.0, 14.0), thrust_gain=(0.92, 1.04),
               cog=(0.0, 0.03, 0.0))  # fmt: skip
EXCITED = ("d_lin_u", "d_lin_r", "d_quad_u", "d_quad_r", "gain_left", "gain_right", "cog_y")


def stage1_log(vessel: VesselParams, seconds: float, seed: int) -> ManoeuvreLog:
    """A noise-free log of ASVEnv itself (the goal far away, no time limit)."""
    cmds = random_commands(seconds, 0.1, np.random.default_rng(seed))
    env = ASVEnv(num_envs=1, seed=0, vessel=vessel, task=TaskParams(episode_length_s=10 * seconds))
    env.set_reset_state(pose=torch.zeros(1, 3), velocity=torch.zeros(1, 3), goal=torch.tensor([[1e4, 0.0]]))
    td = env.reset()
    t, pose, vel = [], [], []
    for k, c in enumerate(cmds):
        s = env.state()
        t.append(0.1 * k)
        pose.append(s["eta"][0].tolist())
        vel.append(s["nu"][0].tolist())
        td["action"] = torch.tensor(c, dtype=torch.float32).view(1, 2)
        td = env.step(td)["next"]
    pose = np.array(pose)
    pose[:, 2] = np.unwrap(pose[:, 2])
    return ManoeuvreLog(t=np.array(t), command=cmds, pose=pose, velocity=np.array(vel))


def test_recovers_stage1_parameters_exactly():
    logs = [stage1_log(TRUE, 40.0, s) for s in range(2)]
    res = identify(logs, fit=EXCITED)
    truth = vessel_values(TRUE)
    for n in EXCITED:
        assert res.values[n] == pytest.approx(truth[n], rel=2e-3, abs=2e-4), n
    assert max(res.rms_after[:2]) < 1e-4  # float32 logs against a float64 model
    assert all(np.isfinite(res.std[n]) and res.std[n] > 0 for n in EXCITED)


@pytest.mark.slow
def test_twin_planar_reference_within_tolerance_and_prediction_error_cut():
    """The twin's own RK4 model (planar, no MCU, no noise): surge and yaw damping and the thrust
    gains within 5 % (stage 1's semi-implicit Euler at 0.02 s responds a little faster than the
    continuous model, which the fit absorbs as ~2.5 % weaker forces), the CG within 5 mm; the
    refitted stage 1 predicts the twin at least 3x better than the nominal parameters."""
    cfg = TwinConfig.planar_reference(vessel=TRUE)
    logs = [simulate_twin_log(cfg, 20.0, seed=s) for s in range(2)]  # 20 s each: every parameter within 3.3 %
    res = identify(logs, fit=EXCITED)
    truth = vessel_values(TRUE)
    for n in ("d_quad_u", "d_quad_r", "gain_left", "gain_right"):
        assert res.values[n] == pytest.approx(truth[n], rel=0.05), n
    assert res.values["d_lin_r"] == pytest.approx(truth["d_lin_r"], rel=0.10)
    assert res.values["cog_y"] == pytest.approx(truth["cog_y"], abs=0.005)
    held_out = [simulate_twin_log(cfg, 12.0, seed=9)]  # the shortest log a 10 s window fits
    before = prediction_error(VesselParams(), held_out)["position_rms"]
    after = prediction_error(res.vessel, held_out)["position_rms"]
    assert after * 3 < before


def test_mcu_emulation_matches_the_twin_mcu():
    """applied_commands at 20 Hz ticks, 1/s slew, from rest equals the twin's MCU output."""
    cfg = replace(TwinConfig.planar_reference(), mcu=MCUConfig(tick_hz=20.0, slew_per_s=1.0))
    cmds = random_commands(20.0, 0.1, np.random.default_rng(3))
    twin = KingfisherTwin(cfg)
    twin.reset()
    got = []
    for c in cmds:
        twin.step(c)
        got.append(twin.mcu_output.copy())  # the output after the row's last tick
    ours = applied_commands(cmds, 0.1, 5, slew_rate=1.0, tick_hz=20.0)
    np.testing.assert_allclose(ours[:, -1], np.array(got), atol=1e-12)
    # without a slew: the command itself, held over the row's substeps
    np.testing.assert_array_equal(applied_commands(cmds, 0.1, 5)[:, 3], cmds)


def test_csv_round_trip_and_errors(tmp_path):
    log = simulate_twin_log(TwinConfig(), 5.0, seed=1)
    p = tmp_path / "log.csv"
    write_log_csv(log, p)
    back = read_log_csv(p)
    np.testing.assert_allclose(back.pose, log.pose, atol=1e-6)
    np.testing.assert_allclose(back.command, log.command, atol=1e-6)
    assert back.dt == pytest.approx(0.1)
    text = p.read_text().splitlines()
    (tmp_path / "missing.csv").write_text("\n".join(line.rsplit(",", 1)[0] for line in text))
    with pytest.raises(ValueError, match="missing column"):
        read_log_csv(tmp_path / "missing.csv")
    bad = text[:3] + [text[3].replace(text[3].split(",")[1], "nan", 1)] + text[4:]
    (tmp_path / "nan.csv").write_text("\n".join(bad))
    with pytest.raises(ValueError, match="not finite"):
        read_log_csv(tmp_path / "nan.csv")
    with pytest.raises(ValueError, match=r"\[-1, 1\]"):
        ManoeuvreLog(t=[0, 0.1], command=[[0, 0], [1.5, 0]], pose=np.zeros((2, 3)), velocity=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="constant step"):
        ManoeuvreLog(t=[0, 0.1, 0.3], command=np.zeros((3, 2)), pose=np.zeros((3, 3)), velocity=np.zeros((3, 3)))


def test_identify_rejects_degenerate_or_unknown_parameters():
    log = simulate_twin_log(TwinConfig(), 10.0, seed=0)
    with pytest.raises(ValueError, match="scale every force"):
        identify([log], fit=("mass", "gain_left", "gain_right"))
    with pytest.raises(KeyError, match="unknown"):
        identify([log], fit=("draught",))
    with pytest.raises(ValueError, match="period"):
        identify([log], physics_dt=0.01)


def test_vessel_yaml_round_trip_and_type_check(tmp_path):
    p = tmp_path / "vessel.yaml"
    TRUE.to_yaml(p)
    assert VesselParams.from_yaml(p) == TRUE
    p.write_text(p.read_text().replace("mass: 35.0", "mass: heavy"))
    with pytest.raises(TypeError, match="mass"):
        VesselParams.from_yaml(p)
    p.write_text("!!python/object/apply:os.system ['echo pwned']\n")
    with pytest.raises(Exception, match="could not determine a constructor|ConstructorError"):
        VesselParams.from_yaml(p)
    assert math.isclose(VesselParams().thrust_gain[0], 1.0)


@pytest.mark.parametrize("kw", [{"slew_rate": -1.0}, {"slew_rate": 0.0}, {"slew_rate": float("nan")},
                                {"tick_hz": -20.0}, {"tick_hz": float("inf")}, {"tick_hz": True}])  # fmt: skip
def test_identify_refuses_a_non_positive_or_non_finite_mcu_model(kw):
    # before: tick_hz < 0 looped for ever, slew_rate = -1 turned a 1.0 command into -0.5 and fitted a zero gain
    log = simulate_twin_log(duration_s=5.0, seed=0)
    with pytest.raises(ValueError, match=f"identify: {next(iter(kw))} must be None or a positive finite number"):
        identify([log], **kw)


def test_a_spreadsheet_header_with_a_byte_order_mark_and_spaces_is_read(tmp_path):
    path = tmp_path / "log.csv"
    write_log_csv(simulate_twin_log(duration_s=3.0, seed=0), path)
    lines = path.read_text().splitlines()
    (tmp_path / "excel.csv").write_text("\ufeff" + ", ".join(lines[0].split(",")) + "\n" + "\n".join(lines[1:]) + "\n",
                                        encoding="utf-8")  # fmt: skip
    a, b = read_log_csv(path), read_log_csv(tmp_path / "excel.csv")  # before: "missing column(s) ['t']"
    np.testing.assert_array_equal(a.pose, b.pose)


def test_a_log_without_manoeuvres_warns_that_nothing_is_determined():
    from asvrl.sysid import ManoeuvreLog

    n = 60
    still = ManoeuvreLog(t=np.arange(n) * 0.1, command=np.zeros((n, 2)), pose=np.zeros((n, 3)), velocity=np.zeros((n, 3)))
    with pytest.warns(UserWarning, match="not determined by these logs"):
        fit = identify([still], fit=("d_quad_u", "gain_left"))
    assert all(math.isnan(v) for v in fit.std.values())  # before: NaN (or 0) without a word


def _weak_reverse_right(v: VesselParams, factor: float) -> VesselParams:
    """``v`` with the right thruster's reverse thrust scaled by ``factor`` (its own table)."""
    t = np.asarray(v.thrusters.table)
    right = tuple(float(x) for x in np.where(np.linspace(-1, 1, len(t)) < 0, t * factor, t))
    return replace(v, thrusters=replace(v.thrusters, table_right=right))


def test_each_thruster_its_own_table_in_both_stages_and_the_gym_path():
    from asvrl.envs import dynamics as fd
    from asvrl.spec.vessel import ThrusterParams

    boat = _weak_reverse_right(VesselParams(), 0.5)
    cmd = torch.tensor([[-0.8, -0.8], [0.7, 0.7], [-0.6, 0.9]], dtype=torch.float64)
    table = torch.tensor(boat.thrusters.table_array())
    assert tuple(table.shape) == (2, 21)
    # by hand from the table: -0.8 is grid point 2 (-4 N), 0.7 grid point 17 (16 N)
    # -0.6 is grid point 4 (-2 N); 0.9 is grid point 19 (19.5 N); the right side's reverse is halved
    want = torch.tensor([[-4.0, -2.0], [16.0, 16.0], [-2.0, 19.5]], dtype=torch.float64)
    torch.testing.assert_close(fd.thrust_from_command(cmd, table.double()), want)
    twin = KingfisherTwin(TwinConfig(vessel=boat))
    np.testing.assert_allclose(twin.thrust_from_command(cmd.numpy()), want.numpy())
    with pytest.raises(ValueError, match="table_right needs the 21 points"):
        ThrusterParams(table_right=(0.0, 1.0))
    with pytest.raises(ValueError, match="non-decreasing"):
        ThrusterParams(table_right=tuple(reversed(boat.thrusters.table)))
    # the gymnasium env's plain-Python path and the torch stack agree on the asymmetric boat
    from asvrl.gym_envs import CaptureGymEnv

    plain = CaptureGymEnv("03-NoRateLim", vessel=boat)
    plain.reset(seed=0)
    assert plain.scalar and [plain._core._thrust(-0.8, s) for s in (0, 1)] == [-4.0, -2.0]
    # a YAML round trip keeps the right table
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as d:
        boat.to_yaml(Path(d) / "v.yaml")
        assert VesselParams.from_yaml(Path(d) / "v.yaml").thrusters.table_right == boat.thrusters.table_right


def test_each_thrusters_reverse_thrust_is_identified_apart():
    truth = _weak_reverse_right(TRUE, 0.6)
    logs = [stage1_log(truth, 40.0, s) for s in range(2)]
    fit = ("d_quad_u", "d_quad_r", "gain_left", "gain_right", "rev_left", "rev_right")
    res = identify(logs, prior=TRUE, fit=fit)  # the prior: one shared table (the right's reverse unknown)
    assert res.values["rev_left"] == pytest.approx(1.0, abs=0.02)
    assert res.values["rev_right"] == pytest.approx(0.6, abs=0.02)
    np.testing.assert_allclose(res.vessel.thrusters.table_right, truth.thrusters.table_right, atol=0.1)
    np.testing.assert_allclose(res.vessel.thrusters.table, truth.thrusters.table, atol=0.1)


def test_the_fit_never_leaves_what_a_boat_can_be():
    """Damping, thrust gains and both reverse-thrust factors stay >= 0, mass and inertia > 0,
    whatever the search point (a negative reverse factor would push ahead when commanded astern)."""
    import torch

    from asvrl.sysid.fit import PARAMETERS, bounded_values, vessel_values

    base = vessel_values(VesselParams())
    fit = tuple(PARAMETERS)
    scale = dict.fromkeys(fit, 1.0)
    vals = bounded_values(torch.full((len(fit),), -5.0, dtype=torch.float64), fit, scale, base)
    for n in ("d_lin_u", "d_lin_v", "d_lin_r", "d_quad_u", "d_quad_v", "d_quad_r", "gain_left", "gain_right", "rev_left", "rev_right"):
        assert float(vals[n]) == 0.0, n
    assert float(vals["mass"]) > 0 and float(vals["izz"]) > 0
    assert float(vals["cog_x"]) == -5.0  # a signed parameter is left as it is
