"""Calibration on synthetic views rendered through a known camera."""

import numpy as np
import pytest

from asvrl.perception import CameraModel
from asvrl.perception.calibration import calibrate_extrinsics, calibrate_intrinsics
from asvrl.testing import render_checkerboard


def test_intrinsics_from_rendered_checkerboards(tmp_path):
    truth = CameraModel(fx=400.0, fy=399.6, cx=241.3, cy=199.2, width=480, height=400)
    rng = np.random.default_rng(3)
    views = []
    sq = 0.04
    for _ in range(8):  # strongly tilted views of a centred 9 x 6 board, 0.45-0.7 m away
        rv = (rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-0.3, 0.3))
        tv = (-4.5 * sq + rng.uniform(-0.06, 0.06), -3 * sq + rng.uniform(-0.05, 0.05), rng.uniform(0.45, 0.7))
        views.append(render_checkerboard(truth, rv, tv, (9, 6), sq, supersample=2))
    res = calibrate_intrinsics(views, (9, 6), sq)
    cam = res.camera
    assert res.views_used >= 6 and res.rms_px < 0.3
    assert cam.fx == pytest.approx(truth.fx, rel=0.005) and cam.fy == pytest.approx(truth.fy, rel=0.005)
    assert cam.cx == pytest.approx(truth.cx, abs=1.0) and cam.cy == pytest.approx(truth.cy, abs=1.0)
    assert cam.dist[0] == pytest.approx(truth.dist[0], abs=0.005)
    # the recovered model reprojects like the true one over the image (what matters downstream)
    pts = np.column_stack((np.linspace(1, 8, 40), np.linspace(-1.5, 1.5, 40), np.zeros(40)))
    a, va = truth.project_np(pts)
    b, vb = cam.project_np(pts)
    assert np.abs(a - b)[va & vb].max() < 0.5
    cam.to_yaml(tmp_path / "ost.yaml", tmp_path / "pose.yaml")
    assert CameraModel.from_yaml(tmp_path / "ost.yaml", tmp_path / "pose.yaml") == cam
    with pytest.raises(ValueError, match="at least 3"):
        calibrate_intrinsics(views[:2], (9, 6), sq)


def test_extrinsics_from_fiducials():
    truth = CameraModel()
    rng = np.random.default_rng(1)
    pts = np.column_stack((rng.uniform(1.5, 6, 12), rng.uniform(-1.5, 1.5, 12), rng.uniform(0, 0.3, 12)))
    px, vis = truth.project_np(pts)
    assert vis.all()
    start = truth.with_extrinsics((1.5, -1.5, 0.9), (0.0, 0.5, 0.1))  # a rough initial guess is not needed
    est = calibrate_extrinsics(start, pts, px + rng.normal(0, 0.2, px.shape))
    np.testing.assert_allclose(est.center, truth.center, atol=0.01)
    np.testing.assert_allclose(est.rvec, truth.rvec, atol=0.005)
    with pytest.raises(ValueError, match="matched points"):
        calibrate_extrinsics(truth, pts[:3], px[:3])
