"""Obstacles as data: validation naming the field, the YAML round trip, the named layouts and the
sampler's promises (a wall 0.4-1.5 m behind the goal, a clear start, a reachable goal)."""

import math

import numpy as np
import pytest

from asvrl.spec import from_dict, load_yaml, save_yaml, to_dict
from asvrl.spec.obstacles import FAR, LAYOUTS, Disc, LayoutSampler, ObstacleLayout, Wall, get_layout, point_clearance

# the Kingfisher's footprint, reference/kingfisher.md: 1.35 m x 0.98 m; its half-diagonal
HULL_RADIUS = math.hypot(1.35 / 2, 0.98 / 2)


def test_invalid_obstacles_are_refused_naming_the_field():
    with pytest.raises(ValueError, match=r"Disc\(buoy\).radius must be > 0"):
        Disc(1.0, 2.0, -0.5)
    with pytest.raises(ValueError, match=r"Disc\(buoy\).x, y must be a finite number, got nan"):
        Disc(float("nan"), 0.0, 1.0)
    with pytest.raises(ValueError, match=r"radius must be a finite number, got inf"):
        Disc(0.0, 0.0, float("inf"))
    with pytest.raises(ValueError, match=r"Wall\(pontoon\) needs >= 3 points \(closed\)"):
        Wall(((0, 0), (1, 0)), closed=True, kind="pontoon")
    with pytest.raises(ValueError, match="repeats a point"):
        Wall(((0, 0), (0, 0), (1, 0)))
    with pytest.raises(ValueError, match=r"points\[1\] must be a finite number"):
        Wall(((0, 0), (float("inf"), 0)))
    lay = ObstacleLayout((Disc(0.5, 0.0, 0.2),), name="tight")
    with pytest.raises(ValueError, match=r"layout tight: the start \(0.0, 0.0\) is 0.30 m from an obstacle"):
        lay.check_start()
    with pytest.raises(ValueError, match="LayoutSampler.wall_distance must be a pair with 0.0 <= low <= high"):
        LayoutSampler(wall_distance=(1.5, 0.4))
    with pytest.raises(ValueError, match="LayoutSampler.discs must be two integers"):
        LayoutSampler(discs=(0, 2.5))
    with pytest.raises(ValueError, match="max_discs must be an integer >= discs"):
        LayoutSampler(discs=(0, 9), max_discs=8)
    with pytest.raises(ValueError, match="has 3 discs and 0 wall segments; the env holds 2 and 4"):
        ObstacleLayout((Disc(5, 0, 1), Disc(6, 0, 1), Disc(7, 0, 1))).padded(2, 4)


def test_layouts_round_trip_through_yaml(tmp_path):
    for name, lay in LAYOUTS.items():
        save_yaml(lay, tmp_path / f"{name}.yaml")
        back = load_yaml(tmp_path / f"{name}.yaml", ObstacleLayout)
        assert back == lay
        np.testing.assert_array_equal(back.segment_array(), lay.segment_array())
    s = LayoutSampler(discs=(2, 5), max_discs=6)
    assert from_dict(LayoutSampler, to_dict(s)) == s
    with pytest.raises(TypeError, match="radius"):
        from_dict(ObstacleLayout, {"discs": [{"x": 1.0, "y": 2.0, "radius": "big"}]})


def test_named_layouts_leave_the_start_and_the_paper_goals_clear():
    # the paper's 15 goals: 3, 6, 9 m at -30 ... 30 deg from the start heading (start at the origin, heading 0)
    goals = np.array([(r * math.cos(math.radians(b)), r * math.sin(math.radians(b)))
                      for r in (3.0, 6.0, 9.0) for b in (-30, -15, 0, 15, 30)])  # fmt: skip
    assert set(LAYOUTS) == {"harbour-basin", "canal", "buoy-field"}
    for lay in LAYOUTS.values():
        lay.check_start()
        assert lay.clearance(goals).min() >= 0.99
    assert get_layout("canal") is LAYOUTS["canal"]
    with pytest.raises(KeyError, match="unknown obstacle layout 'quay'"):
        get_layout("quay")
    # a closed pontoon is four segments; the canal's widest goal lies 1 m from its wall (hand-computed: 5.5 - 9 sin 30)
    assert len(LAYOUTS["harbour-basin"].walls[1].segments()) == 4
    assert LAYOUTS["canal"].clearance([9 * math.cos(math.pi / 6), 9 * math.sin(math.pi / 6)]) == pytest.approx(1.0)


def test_the_sampler_keeps_its_promises():
    s = LayoutSampler(wall_probability=0.7, discs=(3, 8), max_discs=8)
    rng = np.random.default_rng(3)
    n = 4000
    r, b = rng.uniform(1, 10, n), rng.uniform(-math.pi, math.pi, n)
    goals = np.stack([r * np.cos(b), r * np.sin(b)], -1)
    discs, segs = s.sample(np.random.default_rng(7), goals)
    assert discs.shape == (n, 8, 3) and segs.shape == (n, 1, 4)
    again = s.sample(np.random.default_rng(7), goals)
    np.testing.assert_array_equal(again[0], discs)
    on = discs[..., 2] > 0
    wall = segs[:, 0, 0] < FAR / 2
    assert 0.5 < wall.mean() < 0.7  # 0.7, less the walls that would crowd the start
    assert (on.sum(1) <= 8).all() and 3 <= on.sum(1).mean() <= 8
    assert (discs[~on][:, :2] == FAR).all()
    # the wall behind the goal at 0.4-1.5 m; the goal and the start on the same side
    g, a, bb = goals[wall], segs[wall, 0, :2], segs[wall, 0, 2:]
    cross = lambda u, w: u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]  # noqa: E731
    dist = np.abs(cross(bb - a, g - a)) / np.linalg.norm(bb - a, axis=1)
    assert dist.min() >= 0.4 - 1e-9 and dist.max() <= 1.5 + 1e-9
    side = lambda p: np.sign(cross(bb - a, p - a))  # noqa: E731
    assert (side(g) == side(np.zeros_like(g))).all()
    for i in range(0, n, 97):  # each layout: the start clear of the hull by the margin, the goal of every disc
        lay_d = discs[i][on[i]]
        lay_s = segs[i][segs[i, :, 0] < FAR / 2]
        assert point_clearance(np.zeros(2), lay_d, lay_s) > HULL_RADIUS + 0.5 - 1e-9
        if len(lay_d):
            assert (np.linalg.norm(lay_d[:, :2] - goals[i], axis=1) - lay_d[:, 2]).min() > 1.0
