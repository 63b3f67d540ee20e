"""Testing tools: :func:`check_transform` (the transform checklist, public) and test fixtures that
build their own data (a fixed-weight ONNX blob detector, synthetic polarized bottle scenes,
checkerboard renderings). ``check_transform`` loads torchrl on first use."""

import importlib

from asvrl.testing.blobnet import BlobNet, export_blob_detector
from asvrl.testing.checkerboard import render_checkerboard
from asvrl.testing.scenes import bottle_scene, render_raw

__all__ = ["check_transform", "CHECKS", "BlobNet", "export_blob_detector", "render_checkerboard", "bottle_scene",
           "render_raw"]  # fmt: skip


def __getattr__(name: str):
    if name in ("check_transform", "CHECKS"):
        return getattr(importlib.import_module("asvrl.testing.transforms"), name)
    raise AttributeError(f"module 'asvrl.testing' has no attribute {name!r}")
