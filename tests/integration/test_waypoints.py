"""lawnmower: the paper's Small/Large tours, against the authors' hand-listed grid files."""

import math

import numpy as np
import pytest

from asvrl.integration import lawnmower

# kingfisher_experiments/config/grid_small.yaml and grid_large.yaml of the authors' field code
AUTHORS_SMALL = [(0, 0), (5, 0), (10, 0), (10, 5), (5, 5), (0, 5)]
AUTHORS_LARGE = ([(x, 0) for x in range(0, 31, 5)] + [(x, 5) for x in range(30, -1, -5)]
                 + [(x, 10) for x in range(0, 31, 5)] + [(x, 15) for x in range(30, -1, -5)])  # fmt: skip


def test_small_and_large_match_the_authors_grids():
    np.testing.assert_allclose(lawnmower(5.0, 10.0), AUTHORS_SMALL)
    large = lawnmower(15.0, 30.0, spacing=5.0)
    assert large.shape == (28, 2)
    np.testing.assert_allclose(large, AUTHORS_LARGE)


def test_origin_heading_and_uneven_sizes():
    w = lawnmower(5.0, 10.0, origin=(1.0, 2.0), heading=math.pi / 2)
    # rotated by 90 deg: the first lane runs along +y from the origin, the second is at x = 1 - 5
    np.testing.assert_allclose(w[:3], [(1, 2), (1, 7), (1, 12)], atol=1e-12)
    np.testing.assert_allclose(w[3], (-4, 12), atol=1e-12)
    # 7 m at 5 m spacing: both ends kept, evenly spread (0, 3.5, 7)
    np.testing.assert_allclose(lawnmower(0.0, 7.0), [(0, 0), (3.5, 0), (7, 0)])


@pytest.mark.parametrize("args", [(5, 0), (5, 10, 0), (-1, 10), (float("nan"), 10), (5, float("inf"))])
def test_bad_sizes_raise(args):
    with pytest.raises(ValueError, match="lawnmower"):
        lawnmower(*args)
