"""OnnxDetector through the real load -> preprocess -> infer -> NMS path on a torch-exported model."""

import warnings

import cv2
import numpy as np
import pytest

pytest.importorskip("onnx")

from asvrl.perception import OnnxDetector  # noqa: E402
from asvrl.perception.blobnet import export_blob_detector  # noqa: E402


def scene(centres, h=1024, w=1224, sigma=2.5):
    yy, xx = np.mgrid[0:h, 0:w]
    img = np.zeros((h, w))
    for cx, cy in centres:
        img += np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * sigma**2))
    return cv2.cvtColor(np.clip(img * 255, 0, 255).astype(np.uint8), cv2.COLOR_GRAY2BGR)


CENTRES = [(300.3, 400.7), (340.6, 400.2), (800.25, 200.8), (1000.9, 900.4), (100.5, 80.5)]


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    d = tmp_path_factory.mktemp("onnx")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {lay: export_blob_detector(d / f"{lay}.onnx", layout=lay) for lay in ("yolov5", "yolov8")}


def _match(dets, centres):
    got = np.array([d.pixel for d in dets])
    assert len(got) == len(centres), got
    for c in centres:
        assert np.linalg.norm(got - c, axis=1).min() < 0.5


@pytest.mark.parametrize("layout", ["yolov5", "yolov8"])
def test_blob_centroids_within_half_a_pixel(models, layout):
    det = OnnxDetector(models[layout], input_size=640, conf=0.6, iou=0.4, layout="auto")
    dets = det(scene(CENTRES), stamp=12.5)
    _match(dets, CENTRES)  # includes the two objects 40 px apart, which must not merge
    assert all(d.stamp == 12.5 and d.score >= 0.6 for d in dets)
    x, y, w, h = dets[0].box
    assert w > 0 and h > 0 and abs(x + w / 2 - dets[0].pixel[0]) < 1e-4


def test_letterbox_preprocessing(models):
    det = OnnxDetector(models["yolov5"], preprocess="letterbox", pad_value=0)
    _match(det(scene(CENTRES)), CENTRES)


def test_nms_uses_xywh_boxes():
    """Two overlapping boxes of one object merge; distant ones do not (corner boxes would fail)."""
    det = OnnxDetector.__new__(OnnxDetector)
    det.conf, det.iou, det.layout = 0.5, 0.4, "yolov5"
    rows = np.array([[100, 100, 20, 20, 0.9, 1.0], [102, 101, 20, 20, 0.8, 1.0], [300, 100, 20, 20, 0.7, 1.0]])
    dets = det.postprocess(rows[None], (1.0, 1.0, 0.0, 0.0))
    assert len(dets) == 2 and dets[0].score == pytest.approx(0.9)


def test_empty_image_and_bad_path(models):
    det = OnnxDetector(models["yolov5"])
    assert det(np.zeros((1024, 1224, 3), np.uint8)) == []
    with pytest.raises(FileNotFoundError):
        OnnxDetector("/nonexistent.onnx")


def test_model_output_layout_is_validated_and_parse_errors_name_the_file(tmp_path):
    import torch

    class Wrong(torch.nn.Module):  # (1, 3, 2): too narrow for yolov5 (5 + nc) and yolov8 (4 + nc) rows
        def forward(self, x):
            return x.mean((2, 3)).view(1, 3, 1).expand(1, 3, 2).contiguous()

    path = tmp_path / "wrong.onnx"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(Wrong(), torch.zeros(1, 3, 64, 64), str(path), dynamo=False)
    with pytest.raises(ValueError, match=r"wrong\.onnx: output \(1, 3, 2\) does not fit the yolov5 layout"):
        OnnxDetector(path, input_size=64)
    bad = tmp_path / "garbage.onnx"
    bad.write_bytes(b"this is not a protobuf")
    with pytest.raises(ValueError, match=r"cannot parse the ONNX model .*garbage\.onnx"):
        OnnxDetector(bad)


def test_bad_images_are_value_errors(models):
    det = OnnxDetector(models["yolov5"], input_size=640)
    with pytest.raises(ValueError, match="non-empty"):
        det(np.zeros((0, 10, 3), np.uint8))
    with pytest.raises(ValueError, match="uint8 or uint16"):
        det(np.zeros((32, 32, 3), np.float64))
