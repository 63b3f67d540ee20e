"""Range beams and hull clearance against shapely (an independent geometry library) and against
hand-computed cases."""

import math

import numpy as np
import pytest
import torch
from shapely.affinity import rotate, translate
from shapely.geometry import LineString, Point, Polygon

from asvrl.geometry.rays import beam_angles, hull_clearance, ray_cast
from asvrl.spec.obstacles import FAR


def _scene(rng, n_discs=5, n_segs=4):
    discs = np.concatenate([rng.uniform(-6, 6, (n_discs, 2)), rng.uniform(0.2, 1.2, (n_discs, 1))], 1)
    segs = rng.uniform(-7, 7, (n_segs, 4))
    return discs, segs


def test_beams_match_shapely_on_random_scenes():
    rng = np.random.default_rng(0)
    angles = beam_angles(24, 2 * math.pi)
    poses, D, S, want = [], [], [], []
    for _ in range(12):
        discs, segs = _scene(rng)
        pose = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-math.pi, math.pi)])
        shapes = [Point(*d[:2]).buffer(d[2], quad_segs=512) for d in discs] + [LineString([s[:2], s[2:]]) for s in segs]
        row = []
        for a in angles.tolist():
            th = pose[2] + a
            ray = LineString([pose[:2], pose[:2] + 8.0 * np.array([math.cos(th), math.sin(th)])])
            best = 8.0
            for g in shapes:
                hit = ray.intersection(g if g.geom_type == "LineString" else g.exterior)
                if not hit.is_empty:
                    best = min(best, Point(pose[:2]).distance(hit))
                if g.geom_type == "Polygon" and g.contains(Point(pose[:2])):
                    best = 0.0
            row.append(best)
        poses.append(pose), D.append(discs), S.append(segs), want.append(row)
    t = lambda a: torch.tensor(np.array(a), dtype=torch.float32)  # noqa: E731
    got = ray_cast(t(poses), angles, t(D), t(S), 8.0).numpy()
    np.testing.assert_allclose(got, np.array(want), atol=2e-3)  # the polygonised circles
    assert (np.array(want) < 8.0).mean() > 0.3  # the scenes are not empty


def test_hand_computed_beams_and_padding():
    pose = torch.tensor([[0.0, 0.0, 0.0]])
    discs = torch.tensor([[[5.0, 0.0, 1.0], [FAR, FAR, 0.0]]])
    segs = torch.tensor([[[2.0, -1.0, 2.0, 1.0], [FAR, FAR, FAR, FAR]]])
    a = torch.tensor([0.0, math.pi / 2, math.pi])
    np.testing.assert_allclose(ray_cast(pose, a, discs, segs, 10.0).numpy(), [[2.0, 10.0, 10.0]])
    no_wall = ray_cast(pose, a, discs, segs[:, 1:], 10.0)
    np.testing.assert_allclose(no_wall.numpy(), [[4.0, 10.0, 10.0]])
    inside = ray_cast(torch.tensor([[5.0, 0.5, 1.0]]), a, discs, segs[:, 1:], 10.0)
    np.testing.assert_allclose(inside.numpy(), [[0.0, 0.0, 0.0]])
    assert beam_angles(4, 2 * math.pi).tolist() == pytest.approx([-math.pi, -math.pi / 2, 0.0, math.pi / 2])
    assert beam_angles(3, math.pi).tolist() == pytest.approx([-math.pi / 2, 0.0, math.pi / 2])
    with pytest.raises(ValueError, match="0 < fov"):
        beam_angles(8, 7.0)


def test_hull_clearance_matches_shapely():
    rng = np.random.default_rng(1)
    L, B = 1.35, 0.98
    poses, D, S, want = [], [], [], []
    for _ in range(300):
        discs, segs = _scene(rng, 3, 2)
        discs[:, :2] *= 0.4
        segs *= 0.5
        pose = np.array([*rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi)])
        box = Polygon([(-L / 2, -B / 2), (L / 2, -B / 2), (L / 2, B / 2), (-L / 2, B / 2)])
        box = translate(rotate(box, pose[2], origin=(0, 0), use_radians=True), *pose[:2])
        dd = [box.distance(Point(*d[:2])) - d[2] for d in discs] + [box.distance(LineString([s[:2], s[2:]])) for s in segs]
        poses.append(pose), D.append(discs), S.append(segs), want.append(min(dd))
    t = lambda a: torch.tensor(np.array(a), dtype=torch.float64)  # noqa: E731
    got = hull_clearance(t(poses), t(D), t(S), L, B).numpy()
    want = np.array(want)
    # shapely's distance is 0 for any contact; ours is the same outside and <= 0 in contact
    np.testing.assert_allclose(np.maximum(got, 0) * (want > 0), want.clip(min=0), atol=1e-9)
    assert ((got <= 0) == (want <= 0)).all()
    assert 0.2 < (want <= 0).mean() < 0.9  # both contact and clearance are exercised
    empty = hull_clearance(t([[0, 0, 0]]), torch.zeros(1, 0, 3, dtype=torch.float64), torch.zeros(1, 0, 4, dtype=torch.float64), L, B)
    assert torch.isinf(empty).all()
