"""Perception: camera model and water-plane projection (no RL here)."""

from asvrl.perception.camera import AUTHORS_CALIBRATION, CameraModel
from asvrl.perception.simulated import Detection, SimulatedPerception

__all__ = ["CameraModel", "AUTHORS_CALIBRATION", "Detection", "SimulatedPerception"]
