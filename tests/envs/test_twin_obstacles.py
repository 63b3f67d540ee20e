"""The twin's own obstacle model against shapely: the tilted hull's footprint and its clearance, the
lidar's ranges, REP 117 markers, rate and latency."""

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon

from asvrl.envs.twin.obstacles import Lidar2D, LidarConfig, TwinObstacles
from asvrl.spec.obstacles import Disc, ObstacleLayout, Wall


def test_clearance_of_the_tilted_hull_matches_shapely():
    rng = np.random.default_rng(2)
    for _ in range(200):
        discs = np.concatenate([rng.uniform(-2.5, 2.5, (2, 2)), rng.uniform(0.1, 0.6, (2, 1))], 1)
        segs = rng.uniform(-3, 3, (2, 4))
        obst = TwinObstacles(discs, segs)
        eta = np.array([*rng.uniform(-0.5, 0.5, 2), 0.0, *rng.uniform(-0.3, 0.3, 2), rng.uniform(-math.pi, math.pi)])
        poly = Polygon(obst.footprint(eta))
        want = min([poly.distance(Point(*d[:2])) - d[2] for d in discs] + [poly.distance(LineString([s[:2], s[2:]])) for s in segs])
        got = obst.clearance(eta)
        assert (got <= 0) == (want <= 0)
        if want > 0:
            assert got == pytest.approx(want, abs=1e-9)
    # hand: level, heading 0, a wall 1 m ahead of the bow; pitched 0.3 rad the bow's shadow is 0.675 cos 0.3 m ahead
    wall = TwinObstacles(np.zeros((0, 3)), [[1.675, -3, 1.675, 3]])
    assert wall.clearance(np.zeros(6)) == pytest.approx(1.0)
    assert wall.clearance(np.array([0, 0, 0, 0, 0.3, 0])) == pytest.approx(1.675 - 0.675 * math.cos(0.3))


def test_a_layout_is_placed_from_the_start_frame():
    lay = ObstacleLayout((Disc(2.0, 0.0, 0.5),), (Wall(((0.0, 3.0), (4.0, 3.0))),))
    obst = TwinObstacles.from_layout(lay, (10.0, 5.0, math.pi / 2))  # 2 m ahead of a boat heading +y
    assert obst.discs[0].tolist() == pytest.approx([10.0, 7.0, 0.5])
    assert obst.segments[0].tolist() == pytest.approx([7.0, 5.0, 7.0, 9.0])


def test_lidar_ranges_markers_rate_and_latency():
    obst = TwinObstacles([[3.0, 0.0, 0.5]], [[-2.0, -4.0, -2.0, 4.0]])
    cfg = LidarConfig(beams=8, noise_std=0.0, dropout=0.0, latency_s=0.05, rate_hz=10.0, height=0.5, max_range=12.0)
    lidar = Lidar2D(cfg, obst)
    eta = np.zeros(6)
    scan = lidar.scan(0.0, eta)
    a = np.degrees(scan.angles).round().tolist()
    assert a == [-180, -135, -90, -45, 0, 45, 90, 135]
    got = dict(zip(a, scan.ranges.tolist()))
    # hand: the disc's near edge 2.5 m ahead; the wall 2 m astern, at 45 deg off astern 2 sqrt 2
    assert got[0] == pytest.approx(2.5) and got[-180] == pytest.approx(2.0)
    assert got[135] == pytest.approx(2 * math.sqrt(2)) and got[90] == math.inf and got[45] == math.inf
    # pitched 0.2 rad (bow down): the mast head moves 0.5 sin 0.2 m forward and the bow beam slants, so the
    # range to the disc's edge is (2.5 - 0.5 sin 0.2) / cos 0.2 along the beam
    tilt = lidar.scan(0.0, np.array([0, 0, 0, 0, 0.2, 0]))
    assert tilt.ranges[4] == pytest.approx((2.5 - 0.5 * math.sin(0.2)) / math.cos(0.2), rel=1e-6)
    close = Lidar2D(LidarConfig(beams=4, noise_std=0.0, dropout=0.0, min_range=0.5), TwinObstacles([[0.3, 0.0, 0.1]], np.zeros((0, 4))))
    assert close.scan(0.0, eta).ranges[2] == -math.inf  # straight ahead, inside the minimum range
    drop = Lidar2D(LidarConfig(beams=2000, noise_std=0.0, dropout=0.2), obst, seed=1).scan(0.0, eta)
    assert 0.17 < np.isnan(drop.ranges).mean() < 0.23
    # 10 Hz, seen 0.05 s late
    for k in range(31):
        lidar.sample(k * 0.01, eta)
    assert lidar.latest(0.03) is None and lidar.latest(0.05).stamp == 0.0
    assert lidar.latest(0.3).stamp == pytest.approx(0.2) and lidar.latest(0.26).stamp == pytest.approx(0.2)
    with pytest.raises(ValueError, match="LidarConfig"):
        LidarConfig(dropout=1.0)
