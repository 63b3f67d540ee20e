"""Coverage waypoints: the boustrophedon ("lawnmower") tour of a rectangular search area."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["lawnmower", "next_waypoint"]


def next_waypoint(k: int, lap: int, n_waypoints: int, laps: int, loop: bool) -> tuple[int, int]:
    """The tour after waypoint ``k`` of lap ``lap`` is visited: ``(k + 1, lap)``, or the first waypoint
    of the next lap after the last one when another lap is due (``lap + 1 < laps``) or the tour
    loops for ever; ``k == n_waypoints`` means the tour is over. Plain ints: the paper's mu, the
    tracking arbiter and the bundle's TorchScript arbiter all step their tour with it."""
    k += 1
    if k >= n_waypoints and (loop or lap + 1 < laps):
        return 0, lap + 1
    return k, lap


def lawnmower(width: float, length: float, spacing: float = 5.0, origin=(0.0, 0.0), heading: float = 0.0) -> np.ndarray:
    """Waypoints ``[K, 2]`` (world x, y) covering a ``length`` x ``width`` rectangle.

    Lanes run along the area's length (the ``heading`` direction, from ``origin``), one every
    ``spacing`` across its width, visited back and forth; each lane holds a waypoint every
    ``spacing`` including both ends. The grid therefore has ``(ceil(width / spacing) + 1) x
    (ceil(length / spacing) + 1)`` nodes: Small 5 x 10 m -> 2 x 3 = 6 waypoints, Large 15 x 30 m ->
    4 x 7 = 28 (the authors' ``grid_large.yaml`` lists these 28; the paper's text says 24, which no
    5 m grid of a 15 x 30 m area gives). The lane order starts at ``origin`` and steps to the left of
    ``heading`` (positive y for ``heading = 0``).

    Raises ``ValueError`` for non-positive or non-finite sizes and spacing.
    """
    for name, val in (("width", width), ("length", length), ("spacing", spacing), ("heading", heading)):
        if not math.isfinite(val):
            raise ValueError(f"lawnmower: {name} must be finite, got {val}")
    if width < 0 or length <= 0 or spacing <= 0:
        raise ValueError(f"lawnmower: need width >= 0, length > 0, spacing > 0; got {width}, {length}, {spacing}")
    ox, oy = (float(v) for v in origin)
    along = np.linspace(0.0, length, int(math.ceil(length / spacing - 1e-9)) + 1)
    across = np.linspace(0.0, width, int(math.ceil(width / spacing - 1e-9)) + 1) if width > 0 else np.zeros(1)
    pts = []
    for i, y in enumerate(across):
        xs = along if i % 2 == 0 else along[::-1]
        pts.extend((x, y) for x in xs)
    p = np.asarray(pts, dtype=float)
    c, s = math.cos(heading), math.sin(heading)
    return np.stack([ox + c * p[:, 0] - s * p[:, 1], oy + s * p[:, 0] + c * p[:, 1]], axis=1)
