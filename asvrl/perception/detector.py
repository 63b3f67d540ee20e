"""ONNX object detector (YOLOv5 or YOLOv8 output layout) through OpenCV's DNN module.

Users bring their own weights (the paper: YOLOv5-m trained on PoTATO, one class, bottles, exported
to ONNX at 640). Preprocessing is a plain resize (as on the boat) or a letterbox; boxes go through
``cv2.dnn.NMSBoxes`` as (x, y, w, h) with the top-left corner (the public code passed corner
boxes, which merges the wrong boxes) and are mapped back to image pixels with the half-pixel
convention of ``cv2.resize``, so centroids stay sub-pixel accurate.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from asvrl.perception.detection import Detection

__all__ = ["OnnxDetector"]


class OnnxDetector:
    """Loads an ONNX detector and turns images into :class:`Detection` s.

    Args:
        path: the ``.onnx`` file.
        input_size: network input (w, h) or a side length.
        conf: score threshold (YOLOv5: objectness x class score; YOLOv8: class score).
        iou: NMS IoU threshold.
        layout: ``"yolov5"`` ((1, N, 5 + nc)), ``"yolov8"`` ((1, 4 + nc, N)) or ``"auto"``.
        preprocess: ``"resize"`` or ``"letterbox"``.
        swap_rb: feed RGB to the network from BGR images.
        pad_value: letterbox border grey level (YOLO: 114).
    """

    def __init__(self, path: str | Path, input_size: int | tuple[int, int] = 640, conf: float = 0.6, iou: float = 0.4,
                 layout: str = "auto", preprocess: str = "resize", swap_rb: bool = True, pad_value: int = 114):  # fmt: skip
        if not Path(path).is_file():
            raise FileNotFoundError(f"ONNX model not found: {path}")
        if layout not in ("auto", "yolov5", "yolov8"):
            raise ValueError(f"layout must be 'auto', 'yolov5' or 'yolov8', got {layout!r}")
        if preprocess not in ("resize", "letterbox"):
            raise ValueError(f"preprocess must be 'resize' or 'letterbox', got {preprocess!r}")
        if not (0 <= conf <= 1 and 0 <= iou <= 1):
            raise ValueError("conf and iou must be in [0, 1]")
        try:
            self.net = cv2.dnn.readNetFromONNX(str(path))
        except cv2.error as e:
            raise ValueError(f"cannot parse the ONNX model {path}: {str(e).strip().splitlines()[-1]}") from e
        self.path = Path(path)
        self.size = (input_size, input_size) if isinstance(input_size, int) else tuple(input_size)
        self.conf, self.iou, self.mode, self.swap_rb = conf, iou, preprocess, swap_rb
        self.pad_value = pad_value
        self.layout, self.output_shape = self._check_layout(layout)

    def _check_layout(self, layout: str) -> tuple[str, tuple[int, ...]]:
        """Runs the model once on a blank input and checks its output against the YOLO layouts:
        yolov5 ``(1, N, 5 + nc)``, yolov8 ``(1, 4 + nc, N)``; returns the layout and the shape."""
        w, h = self.size
        try:
            self.net.setInput(np.zeros((1, 3, h, w), np.float32))
            out = np.asarray(self.net.forward())
        except cv2.error as e:
            raise ValueError(f"ONNX model {self.path} does not run on a (1, 3, {h}, {w}) input: "
                             f"{str(e).strip().splitlines()[-1]}") from e  # fmt: skip
        shape = out.shape
        if out.ndim not in (2, 3) or (out.ndim == 3 and shape[0] != 1):
            raise ValueError(f"ONNX model {self.path}: output {shape} is not a YOLO layout (1, N, 5 + nc) or (1, 4 + nc, N)")
        rows, cols = shape[-2:]
        if layout == "auto":
            layout = "yolov8" if rows < cols else "yolov5"
        if (layout == "yolov5" and cols < 5) or (layout == "yolov8" and rows < 5):
            raise ValueError(f"ONNX model {self.path}: output {shape} does not fit the {layout} layout "
                             f"({'(1, N, 5 + nc)' if layout == 'yolov5' else '(1, 4 + nc, N)'})")  # fmt: skip
        return layout, shape
    # ------------------------------------------------------------------ stages
    def preprocess(self, image: np.ndarray) -> tuple[np.ndarray, tuple[float, float, float, float]]:
        """Image -> (blob [1, 3, h, w] float32 in [0, 1], (sx, sy, pad_x, pad_y)) with
        input = (image + 0.5) * s - 0.5 + pad per axis."""
        image = np.asarray(image)
        if image.size == 0 or image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] != 3):
            raise ValueError(f"image must be a non-empty [H, W] or [H, W, 3] array, got shape {image.shape}")
        if image.dtype not in (np.uint8, np.uint16):
            raise ValueError(f"image must be uint8 or uint16, got {image.dtype}")
        if image.ndim == 2:
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        h0, w0 = image.shape[:2]
        w, h = self.size
        if self.mode == "resize":
            resized, geo = cv2.resize(image, (w, h), interpolation=cv2.INTER_LINEAR), (w / w0, h / h0, 0.0, 0.0)
        else:
            r = min(w / w0, h / h0)
            nw, nh = round(w0 * r), round(h0 * r)
            px, py = (w - nw) // 2, (h - nh) // 2
            canvas = np.full((h, w, 3), self.pad_value, dtype=image.dtype)
            canvas[py : py + nh, px : px + nw] = cv2.resize(image, (nw, nh), interpolation=cv2.INTER_LINEAR)
            resized, geo = canvas, (nw / w0, nh / h0, float(px), float(py))
        scale = 1.0 / (65535.0 if image.dtype == np.uint16 else 255.0)
        blob = cv2.dnn.blobFromImage(resized, scalefactor=scale, swapRB=self.swap_rb)
        return blob, geo

    def infer(self, blob: np.ndarray) -> np.ndarray:
        self.net.setInput(blob)
        return self.net.forward()

    def postprocess(self, out: np.ndarray, geo, stamp: float = 0.0) -> list[Detection]:
        """Raw network output -> NMS'd detections in image pixels."""
        out = np.asarray(out)
        narrow = out.ndim not in (2, 3) or (out.shape[-1] if self.layout == "yolov5" else out.shape[-2]) < 5
        if narrow:
            raise ValueError(f"{getattr(self, 'path', 'detector')}: output {out.shape} does not fit the {self.layout} layout")
        if out.ndim == 3:
            out = out[0]
        layout = self.layout
        rows = out.T if layout == "yolov8" else out
        if layout == "yolov5":
            cls = rows[:, 5:] if rows.shape[1] > 5 else np.ones((len(rows), 1), rows.dtype)
            scores_all = rows[:, 4:5] * cls
        else:
            scores_all = rows[:, 4:]
        class_id = scores_all.argmax(1)
        scores = scores_all[np.arange(len(rows)), class_id]
        keep = scores >= self.conf
        boxes, scores, class_id = rows[keep, :4], scores[keep], class_id[keep]
        if len(boxes) == 0:
            return []
        xywh = np.column_stack((boxes[:, 0] - boxes[:, 2] / 2, boxes[:, 1] - boxes[:, 3] / 2, boxes[:, 2], boxes[:, 3]))
        idx = cv2.dnn.NMSBoxes(xywh.tolist(), scores.astype(float).tolist(), self.conf, self.iou)
        sx, sy, px, py = geo
        dets = []
        for i in np.asarray(idx).reshape(-1):
            cx, cy, bw, bh = boxes[i]
            u = (cx - px + 0.5) / sx - 0.5
            v = (cy - py + 0.5) / sy - 0.5
            w_, h_ = bw / sx, bh / sy
            dets.append(Detection(pixel=(float(u), float(v)), score=float(scores[i]), stamp=stamp,
                                  box=(float(u - w_ / 2), float(v - h_ / 2), float(w_), float(h_)),
                                  class_id=int(class_id[i])))  # fmt: skip
        return sorted(dets, key=lambda d: -d.score)

    def __call__(self, image: np.ndarray, stamp: float = 0.0) -> list[Detection]:
        blob, geo = self.preprocess(image)
        return self.postprocess(self.infer(blob), geo, stamp)
