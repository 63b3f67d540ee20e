"""A fixed-weight bright-blob detector with YOLO output layouts, exported to ONNX from torch.

No trained weights can be downloaded here, so the detector path (load -> preprocess -> infer ->
NMS) is exercised with this small network: on a stride-8 grid, each cell that is a local maximum
of image mass (intensity above a background floor) predicts a box centred on the intensity-weighted centroid of its 24 x 24 window.
It finds blobs brighter than the background and of up to ~8 px radius at the network input. It
is a stand-in for users' own PoTATO-trained YOLO weights, with the same output tensors.

Needs the ``onnx`` package for ``torch.onnx.export``.
"""

from __future__ import annotations

from pathlib import Path

import torch
import torch.nn.functional as F
from torch import nn

__all__ = ["BlobNet", "export_blob_detector"]


class BlobNet(nn.Module):
    """Input (1, 3, H, W) in [0, 1] -> (1, N, 5 + nc) (YOLOv5) or (1, 4 + nc, N) (YOLOv8)."""

    def __init__(self, width: int = 640, height: int = 640, layout: str = "yolov5", threshold: float = 2.0,
                 box: float = 16.0, nc: int = 1, floor: float = 0.1):  # fmt: skip
        super().__init__()
        if layout not in ("yolov5", "yolov8"):
            raise ValueError(f"layout must be 'yolov5' or 'yolov8', got {layout!r}")
        ys, xs = torch.meshgrid(torch.arange(height, dtype=torch.float32), torch.arange(width, dtype=torch.float32),
                                indexing="ij")  # fmt: skip
        self.register_buffer("xs", xs.view(1, 1, height, width))
        self.register_buffer("ys", ys.view(1, 1, height, width))
        self.layout, self.threshold, self.box, self.nc, self.floor = layout, threshold, box, nc, floor

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        i = F.relu(x.mean(1, keepdim=True) - self.floor)  # intensity above the background floor
        cell = F.avg_pool2d(i, 8) * 64.0  # mass per 8 x 8 cell
        peak = torch.sigmoid(4.0 * (cell - F.max_pool2d(cell, 3, 1, 1))) * 2.0  # 1 at local maxima
        obj = peak * torch.sigmoid(5.0 * (cell - self.threshold))
        sw = F.avg_pool2d(i, 24, 8, 8)
        cx = F.avg_pool2d(i * self.xs, 24, 8, 8) / (sw + 1e-6)
        cy = F.avg_pool2d(i * self.ys, 24, 8, 8) / (sw + 1e-6)
        wh = torch.full_like(cx, self.box)
        cls = torch.ones_like(cx).repeat(1, self.nc, 1, 1)
        if self.layout == "yolov5":
            out = torch.cat((cx, cy, wh, wh, obj, cls), 1)  # (1, 5 + nc, gh, gw)
            return out.flatten(2).transpose(1, 2)
        return torch.cat((cx, cy, wh, wh, obj * cls), 1).flatten(2)  # (1, 4 + nc, N)


def export_blob_detector(path: str | Path, input_size: int | tuple[int, int] = 640, layout: str = "yolov5",
                         **kw) -> Path:  # fmt: skip
    """Writes the :class:`BlobNet` ONNX file and returns its path."""
    w, h = (input_size, input_size) if isinstance(input_size, int) else input_size
    net = BlobNet(w, h, layout, **kw).eval()
    path = Path(path)
    torch.onnx.export(net, torch.zeros(1, 3, h, w), str(path), dynamo=False, opset_version=13,
                      input_names=["images"], output_names=["output"])  # fmt: skip
    return path
