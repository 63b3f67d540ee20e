"""Perception: camera model and water-plane projection (no RL here)."""

from asvrl.perception.camera import AUTHORS_CALIBRATION, CameraModel
from asvrl.perception.detection import Detection
from asvrl.perception.detector import OnnxDetector
from asvrl.perception.polarimetric import glare_suppressed
from asvrl.perception.simulated import SimulatedPerception

__all__ = ["CameraModel", "AUTHORS_CALIBRATION", "Detection", "OnnxDetector", "SimulatedPerception", "glare_suppressed"]
