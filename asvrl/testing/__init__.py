"""Testing tools: :func:`check_transform` (the transform checklist, public) and test fixtures that
build their own data (synthetic polarized bottle scenes, checkerboard renderings, a hand-written
heading controller). ``check_transform`` loads torchrl on first use. Production code never imports
this package (the stand-in blob detector is :mod:`asvrl.perception.blobnet`)."""

import importlib

from asvrl.testing.checkerboard import render_checkerboard
from asvrl.testing.scenes import bottle_scene, render_raw

__all__ = ["check_transform", "CHECKS", "render_checkerboard", "bottle_scene", "render_raw"]


def __getattr__(name: str):
    if name in ("check_transform", "CHECKS"):
        return getattr(importlib.import_module("asvrl.testing.transforms"), name)
    raise AttributeError(f"module 'asvrl.testing' has no attribute {name!r}")
