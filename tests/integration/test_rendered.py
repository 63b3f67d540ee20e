"""The rendered camera path: frames of bottles, the detector, projection with the pose at the image time."""

import cv2
import numpy as np
import pytest

pytest.importorskip("onnx")

from asvrl.integration.rendered import RenderedPerception, default_detector  # noqa: E402
from asvrl.perception import CameraModel, glare_suppressed  # noqa: E402
from asvrl.perception.render import WaterRenderer  # noqa: E402

CAM = CameraModel()


@pytest.fixture(scope="module")
def detector(tmp_path_factory):
    return default_detector(tmp_path_factory.mktemp("blob"))


def test_horizon_and_bottle_pixels_agree_with_opencv():
    r = WaterRenderer(CAM)
    rvec, tvec = np.asarray(CAM.rvec), np.asarray(CAM.tvec)
    far = cv2.projectPoints(np.array([[1e4, 0.0, 0.0], [1e4, 3e3, 0.0]]), rvec, tvec, CAM.K, None)[0].reshape(-1, 2)
    v0, slope = r.horizon()
    for u, v in far:
        assert v == pytest.approx(v0 + slope * u, abs=0.05)
    tg = np.array([[3.0, 0.4], [7.0, -1.0]])
    px, vis, rng = r.project((0.0, 0.0, 0.0), tg)
    ref = cv2.projectPoints(np.column_stack([tg, np.zeros(2)]), rvec, tvec, CAM.K, np.asarray(CAM.dist))[0].reshape(-1, 2)
    np.testing.assert_allclose(px, ref, atol=1e-6)
    np.testing.assert_allclose(rng, np.hypot(tg[:, 0], tg[:, 1]))


def test_bottles_stand_out_only_after_glare_suppression():
    raw, info = WaterRenderer(CAM, seed=1).render((0.0, 0.0, 0.0), [(4.0, 0.0)], headings=[np.pi / 2])
    u, v = np.round(info["pixels"][0]).astype(int)
    s0 = raw[0::2, 0::2].astype(float) + raw[0::2, 1::2] + raw[1::2, 0::2] + raw[1::2, 1::2]  # ~ 2 S0 per site
    gs = glare_suppressed(raw, "exact").astype(float).mean(2)
    bg_rows = slice(v + 40, v + 60)
    # in plain intensity the bottle is ~1.5x the glare; after suppression it is several times brighter
    assert s0[v, u] / s0[bg_rows, u].mean() < 2.5
    assert gs[v, u] / gs[bg_rows, u].mean() > 5.0


def test_rendered_detections_land_on_the_targets_with_the_pose_at_the_image_time(detector):
    perc = RenderedPerception(detector=detector, latency=0.25, seed=0)
    perc.reset(0.0)
    targets = np.array([[4.0, 0.5], [7.0, -1.0], [np.nan, np.nan]])  # a NaN target is not afloat
    eta = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    perc.observe(0.0, {"pose": np.zeros(3), "attitude": np.zeros(3)})
    assert perc.update(0.0, eta, targets, np.zeros(3)) == []  # taken now, available after the latency
    # the boat has moved on by the time the detections arrive: they stay where the image saw them
    perc.observe(0.3, {"pose": np.array([0.15, 0.0, 0.1]), "attitude": np.zeros(3)})
    dets = perc.update(0.3, eta, targets, np.array([0.15, 0.0, 0.1]))
    assert sorted(d.target for d in dets) == [0, 1]
    for d in dets:
        assert d.stamp == 0.0 and d.available == pytest.approx(0.25)
        err = np.hypot(*(np.asarray(d.world) - targets[d.target]))
        assert err < 0.05 * np.hypot(*targets[d.target]) + 0.05
    frames = perc.frame_log()
    assert [(f[1], f[3]) for f in frames] == [(0, 1.0), (1, 1.0)]
