"""The paper's integration experiments (E1, E2, E3), a drift scenario and a dense-cluster
scenario, as :class:`Mission` s.

Target layouts: E2 Large uses the five programmed positions of the authors' Large grid
(``kingfisher_experiments/config/grid_large.yaml``); E2 Small the three of their Small grid plus two
more (the paper ran five; the released file lists three). E1 samples 100 targets uniformly in the
Large area. The paper's simulation ran without disturbances (calm water); E3 and the drift
scenario run in the twin's weather, the targets drifting with its surface current, a steady
leeway and its gusting wind (``windage`` [m/s per N] of the twin's 0.06 N wind-force std: 0.25 in
E3, ~0.015 m/s of gusts, and 0.5 in the drift scenario).
"""

from __future__ import annotations

import numpy as np

from asvrl.envs.twin import WeatherConfig
from asvrl.integration.mission import Mission, large_area, small_area

__all__ = ["EXPERIMENTS", "e1_mission", "e2_mission", "e3_mission", "drift_mission", "cluster_mission",
           "experiment_missions", "START_POSE"]  # fmt: skip

#: The boat starts 2 m before the first waypoint, heading along the first lane.
START_POSE = (-2.0, 0.0, 0.0)

E2_TARGETS = {
    "small": [(2.3, 1.7), (7.8, 3.2), (2.5, 5.0), (5.5, 0.8), (8.8, 4.4)],
    "large": [(2.5, 1.5), (7.1, 0.1), (17.9, 2.2), (12.3, 7.8), (25.0, 14.5)],
}

EXPERIMENTS = ("E1", "E2", "E3", "drift", "cluster")


def _area(name: str):
    if name == "small":
        return small_area()
    if name == "large":
        return large_area()
    raise ValueError(f"area must be 'small' or 'large', got {name!r}")


def e1_mission(seed: int = 0, n_targets: int = 100) -> Mission:
    """E1-Sim-Feasibility: ``n_targets`` uniform in the Large area, calm water; the tour repeats
    (the authors' waypoint publisher wraps around) until every target is caught, as the paper's
    run ("all targets are captured")."""
    area, wps = _area("large")
    rng = np.random.default_rng(seed)
    x0, y0, x1, y1 = area
    tg = np.column_stack([rng.uniform(x0, x1, n_targets), rng.uniform(y0, y1, n_targets)])
    return Mission("E1", area, wps, tg, start_pose=START_POSE, time_limit_s=3600.0, stop_when_all_captured=True)


def e2_mission(area: str = "small", laps: int = 2) -> Mission:
    """E2-Sim-to-Real: five programmed targets, calm water, simulated perception.

    Two laps of the tour by default: the authors' waypoint publisher wraps around to the first
    waypoint, and the paper's E2 distances are twice what one lap takes here in both areas
    (Small 73 m against 39 m for one lap, Large 323 m against 171 m), so their runs went round
    twice. ``laps=1`` gives the single tour."""
    box, wps = _area(area)
    name = f"E2-{area}" if laps == 2 else f"E2-{area}-{laps}lap"
    return Mission(name, box, wps, E2_TARGETS[area], laps=laps, start_pose=START_POSE, time_limit_s=1800.0)


def e3_mission(area: str = "small", seed: int = 0, n_targets: int | None = None,
               leeway: tuple[float, float] = (0.01, 0.01)) -> Mission:  # fmt: skip
    """E3-Real-Perception in simulation: up to 5 bottles afloat at once, each capture deploys the
    next (``n_targets`` in all: 10 Small, 15 Large by default, 40 over both areas and two seeds
    in the recipe as the paper's 40 bottles), drifting in the twin's weather; the tour repeats
    until every bottle is caught or the time limit."""
    box, wps = _area(area)
    n = n_targets if n_targets is not None else (10 if area == "small" else 15)
    rng = np.random.default_rng(1000 + seed)
    x0, y0, x1, y1 = box
    tg = np.column_stack([rng.uniform(x0 + 0.5, x1 - 0.5, n), rng.uniform(y0 + 0.5, y1 - 0.5, n)])
    return Mission(f"E3-{area}", box, wps, tg, max_active=5, leeway=leeway, windage=0.25, weather=WeatherConfig(),
                   start_pose=START_POSE, time_limit_s=900.0 if area == "small" else 1800.0,
                   stop_when_all_captured=True)  # fmt: skip


def drift_mission(seed: int = 0, leeway: tuple[float, float] = (0.0, 0.08)) -> Mission:
    """Several bottles in view at once, drifting across the lanes with the wind (``leeway``
    [m/s] plus the twin's current): the situation where the paper's memoryless arbiter oscillates
    between targets, forgets those that leave the view and drops those that leave the region
    around the current waypoint."""
    box, wps = _area("small")
    rng = np.random.default_rng(2000 + seed)
    centre = np.array([4.0, 1.0])
    tg = centre + rng.uniform(-1.5, 1.5, (6, 2)) * np.array([1.5, 1.0])
    return Mission("drift", box, wps, tg, leeway=leeway, windage=0.5, weather=WeatherConfig(), start_pose=START_POSE,
                   time_limit_s=600.0)  # fmt: skip


def cluster_mission(seed: int = 0, per_cluster: int = 8, spread: float = 1.0) -> Mission:
    """Dense clusters: 3 to 5 clusters (drawn per seed) of ``per_cluster`` bottles each, normally
    spread (``spread`` [m] std) around centres uniform in the Large area, calm water; the tour
    repeats until every bottle is caught (as E1). Where several bottles are in view at once the
    collection order matters most: a greedy order leaves stragglers behind and comes back."""
    area, wps = _area("large")
    rng = np.random.default_rng(3000 + seed)
    x0, y0, x1, y1 = area
    k = int(rng.integers(3, 6))
    centres = np.column_stack([rng.uniform(x0 + 3, x1 - 3, k), rng.uniform(y0 + 3, y1 - 3, k)])
    tg = (centres[:, None] + rng.normal(0.0, spread, (k, per_cluster, 2))).reshape(-1, 2)
    tg = np.clip(tg, [x0 + 0.5, y0 + 0.5], [x1 - 0.5, y1 - 0.5])
    return Mission("cluster", area, wps, tg, start_pose=START_POSE, time_limit_s=1800.0, stop_when_all_captured=True)


def experiment_missions(experiment: str, area: str | None = None, seed: int = 0) -> list[Mission]:
    """The missions of one experiment (``area`` None: both areas where the experiment has two)."""
    areas = [area] if area else ["small", "large"]
    if experiment == "E1":
        return [e1_mission(seed)]
    if experiment == "E2":
        return [e2_mission(a) for a in areas]
    if experiment == "E3":
        return [e3_mission(a, seed) for a in areas]
    if experiment == "drift":
        return [drift_mission(seed)]
    if experiment == "cluster":
        return [cluster_mission(seed)]
    raise ValueError(f"experiment must be one of {EXPERIMENTS}, got {experiment!r}")
