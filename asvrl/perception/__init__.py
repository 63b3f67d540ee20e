"""Perception: camera model and water-plane projection, polarimetric extraction, the ONNX detector
and the simulated perception (no RL here). Names load on first use (:mod:`asvrl._lazy`)."""

from asvrl._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    "CameraModel": "camera", "AUTHORS_CALIBRATION": "camera", "Detection": "detection", "OnnxDetector": "detector",
    "SimulatedPerception": "simulated", "glare_suppressed": "polarimetric",
})  # fmt: skip
