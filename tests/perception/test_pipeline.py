"""The raw-image pipeline end to end, with latency and pitch compensation."""

import math
import warnings

import numpy as np
import pytest
import torch

pytest.importorskip("onnx")

from asvrl.perception import CameraModel, OnnxDetector  # noqa: E402
from asvrl.perception.blobnet import export_blob_detector  # noqa: E402
from asvrl.perception.pipeline import PerceptionPipeline, PoseHistory, to_body  # noqa: E402
from asvrl.perception.projection import perceive_targets  # noqa: E402
from asvrl.testing.scenes import bottle_scene  # noqa: E402

CAM = CameraModel()


@pytest.fixture(scope="module")
def detector(tmp_path_factory):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return OnnxDetector(export_blob_detector(tmp_path_factory.mktemp("m") / "b.onnx"))


def frame(targets_world, pose, attitude=(0.0, 0.0)):
    """Render the raw frame a boat at ``pose`` with hull ``attitude`` sees of world targets."""
    k = len(targets_world)
    hull = torch.tensor([[0.0, attitude[0], attitude[1]]] * k, dtype=torch.float64)
    _, vis, px = perceive_targets(CAM, torch.tensor([pose] * k, dtype=torch.float64),
                                  torch.tensor(targets_world, dtype=torch.float64), hull=hull)  # fmt: skip
    assert vis.all()
    return bottle_scene(px.numpy().tolist())


def nearest_err(dets, targets):
    w = np.array([d.world for d in dets])
    return [np.linalg.norm(w - t, axis=1).min() for t in targets]


def test_world_positions_from_raw_frames(detector):
    pose_img = (2.0, 1.0, 0.4)
    targets = [(2.0 + 3 * math.cos(0.4), 1.0 + 3 * math.sin(0.4)), (6.0, 4.0)]
    hist = PoseHistory()
    hist.add(10.0, pose_img)
    hist.add(10.3, (2.5, 1.2, 0.6))  # the boat moved and turned while the image was processed
    pipe = PerceptionPipeline(detector, CAM)
    dets = pipe.process(frame(targets, pose_img), 10.0, hist)
    assert len(dets) == 2 and all(d.stamp == 10.0 for d in dets)
    assert max(nearest_err(dets, targets)) < 0.05
    assert set(pipe.timings) == {"extraction", "preprocess", "detection", "projection", "total"}
    # latency compensation: placing with the latest pose instead of the image's is worse
    late = PoseHistory()
    late.add(10.0, (2.5, 1.2, 0.6))
    assert max(nearest_err(pipe.project(dets, 10.0, late), targets)) > 0.5
    # and re-expressing in the body frame at control time uses the latest pose
    now = hist.latest()[1]
    body = to_body(dets[0].world, now)
    c, s = math.cos(now[2]), math.sin(now[2])
    np.testing.assert_allclose([now[0] + c * body[0] - s * body[1], now[1] + s * body[0] + c * body[1]], dets[0].world)


def test_pitch_compensation_removes_the_attitude_error(detector):
    pose = (0.0, 0.0, 0.0)
    targets = [(4.0, 0.5), (7.0, -1.0)]
    att = (0.01, math.radians(2.0))  # a bow-down trim, e.g. a load in the bow
    raw = frame(targets, pose, att)
    hist = PoseHistory()
    hist.add(0.0, pose, att)
    fixed = nearest_err(PerceptionPipeline(detector, CAM).process(raw, 0.0, hist), targets)
    comp = nearest_err(PerceptionPipeline(detector, CAM, pitch_compensation=True).process(raw, 0.0, hist), targets)
    assert min(fixed) > 0.5 and max(comp) < 0.1


def test_pose_history_interpolation_and_errors():
    h = PoseHistory(horizon_s=1.0)
    h.add(0.0, (0.0, 0.0, 3.1))
    h.add(1.0, (1.0, 2.0, -3.1))  # across +-pi: the short way
    np.testing.assert_allclose(h.at(0.5)[:2], [0.5, 1.0])
    assert abs(abs(h.at(0.5)[2]) - math.pi) < 1e-9
    with pytest.raises(LookupError):
        h.at(2.0)
    with pytest.raises(ValueError, match="older"):
        h.add(0.5, (0, 0, 0))
