"""The detection record shared by the detector, the simulated perception and the pipeline."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Detection"]


@dataclass(frozen=True)
class Detection:
    """One detected object.

    Attributes:
        pixel: centroid (u, v) in the image the detector was given [px] (sub-pixel).
        score: confidence. stamp: image time [s]. box: (x, y, w, h) top-left and size [px].
        class_id: detector class. world: water-plane position (x, y) in the world [m], once projected.
        target: index of the programmed target (simulation ground truth; -1 otherwise).
        available: when the pipeline delivered it [s] (``None``: not tracked).
    """

    pixel: tuple[float, float]
    score: float = 1.0
    stamp: float = 0.0
    box: tuple[float, float, float, float] | None = None
    class_id: int = 0
    world: tuple[float, float] | None = None
    target: int = -1
    available: float | None = None
