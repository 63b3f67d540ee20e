"""Test fixtures that build their own data: a fixed-weight ONNX blob detector, synthetic polarized
bottle scenes, checkerboard renderings. (The public transform checklist joins them later.)"""

from asvrl.testing.blobnet import BlobNet, export_blob_detector
from asvrl.testing.checkerboard import render_checkerboard
from asvrl.testing.scenes import bottle_scene, render_raw

__all__ = ["BlobNet", "export_blob_detector", "render_checkerboard", "bottle_scene", "render_raw"]
