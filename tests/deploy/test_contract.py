"""The timing contract: declared in the bundle, refused at start when the host cannot meet it,
counted at run time."""

import numpy as np
import pytest
import torch
import yaml

from asvrl.deploy import BundleError, OnboardController, export_bundle, load_bundle
from asvrl.deploy.contract import PAPER_DETECTION_LATENCY_S, TimingContract, TimingMonitor
from asvrl.spec.conditions import get_condition
from asvrl.spec.io import to_dict
from asvrl.testing.controllers import HeadingController


def test_the_paper_timing_and_what_a_training_condition_declares():
    c = TimingContract()
    assert (c.control_period_s, c.max_pose_age_s, c.pose_delay_s, c.actuator_slew_per_s) == (0.1, 1.0, 0.0, 1.0)
    assert PAPER_DETECTION_LATENCY_S == pytest.approx(0.016 + 0.180 + 0.0114 + 0.0425 + 0.00023)
    assert TimingContract.from_condition(get_condition("train-authors-norate")).actuator_slew_per_s is None
    assert TimingContract.from_condition(get_condition("02-LocDelay")).pose_delay_s == pytest.approx(0.1)


def test_the_manifest_declares_it_and_a_hostile_one_is_refused(tmp_path, heading_bundle_dir):
    _, manifest = load_bundle(heading_bundle_dir)
    assert TimingContract.from_dict(manifest["timing"]) == TimingContract()
    cfg = {"condition": to_dict(get_condition("train-authors-norate"))}
    b = export_bundle(torch.jit.script(HeadingController()), tmp_path / "norate", training_config=cfg)
    assert load_bundle(b)[1]["timing"]["actuator_slew_per_s"] is None
    m = yaml.safe_load((b / "manifest.yaml").read_text())
    for bad, why in (({"control_period_s": -0.1}, "control_period_s must be a positive number"),
                     ({"tick_hz": 10}, r"unknown key\(s\) \['tick_hz'\]")):  # fmt: skip
        m["timing"] = {**TimingContract().to_dict(), **bad}
        (b / "manifest.yaml").write_text(yaml.safe_dump(m))
        with pytest.raises(BundleError, match=why):
            load_bundle(b)


def test_a_host_that_cannot_meet_the_contract_is_refused(heading_bundle_dir):
    wps = [(5.0, 0.0)]
    OnboardController(heading_bundle_dir, wps, control_period=0.1, pose_rate_hz=10.0)  # the contract's own
    OnboardController(heading_bundle_dir, wps, control_period=0.104)  # within 5 % of the trained period
    for kw, why in (({"control_period": 0.2}, "the control loop runs every 0.2 s; the policy was trained at 0.1 s"),
                    ({"control_period": 0.15}, "the control loop runs every 0.15 s"),  # 50 % slow
                    ({"control_period": 0.05}, "the control loop runs every 0.05 s"),  # 50 % fast
                    ({"control_period": 0.106}, "the control loop runs every 0.106 s"),
                    ({"pose_timeout": 2.0}, "poses up to 2.0 s old would be acted on; the policy allows 1.0 s"),
                    ({"pose_rate_hz": 0.5}, "poses every 2 s cannot be younger than 1.0 s")):  # fmt: skip
        with pytest.raises(ValueError, match=why):
            OnboardController(heading_bundle_dir, wps, **kw)


def test_the_monitor_counts_what_breaks_the_contract_by_hand():
    m = TimingMonitor(TimingContract())
    for t in (0.0, 0.1, 0.2, 0.36, 0.4, 0.5):  # one late tick (0.16 s) and one early (0.04 s)
        m.tick(t)
    for age in (0.05, 0.9, 1.2):
        m.pose_age(age)
    for age in (0.25, 0.34, 0.36):  # 0.25 + one period = 0.35 s allowed
        m.detection(age)
    for step in ((0.1, 0.0), (0.0, -0.1), (0.2, 0.0)):  # 1 /s allowed: 0.1 per 0.1 s
        m.command(np.array(step))
    assert m.violations == {"tick_period": 2, "pose_age": 1, "detection_latency": 1, "actuator_slew": 1}
    rep = m.report()
    assert rep["tick_period_s"]["max"] == pytest.approx(0.16) and rep["pose_age_s"]["max"] == 1.2


def test_the_runtime_measures_its_ticks_poses_and_detections(heading_bundle_dir):
    now = [0.0]
    rt = OnboardController(heading_bundle_dir, [(8.0, 0.0)], clock=lambda: now[0])
    for k in range(30):
        now[0] = 0.1 * k
        rt.on_pose(now[0] - 0.05, (0.1 * k, 0.0, 0.0), (0.5, 0.0, 0.0))
        if k == 10:
            rt.on_detections(now[0] - 0.6, [[614.0, 300.0]])  # 0.6 s after its image: late
        rt.tick()
    rep = rt.timing.report()
    assert rep["tick_period_s"]["n"] == 29 and rep["tick_period_s"]["max"] == pytest.approx(0.1)
    assert rep["pose_age_s"]["max"] == pytest.approx(0.05)
    assert rt.timing.violations["detection_latency"] == 1 and rt.timing.violations["pose_age"] == 0
