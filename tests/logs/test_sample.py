"""The shared resampler of field logs onto the identification grid, by hand."""

import numpy as np
import pytest

from asvrl.logs.sample import to_manoeuvre_log


def test_the_grid_starts_when_both_streams_have_a_value_by_hand():
    t_odo = np.arange(0.0, 3.0001, 0.1)  # odometry from 0 s, x = t (1 m/s east)
    odo = np.column_stack([t_odo, t_odo, np.zeros_like(t_odo), np.zeros((len(t_odo), 4))])
    t_cmd = 0.35 + np.arange(0.0, 2.6501, 0.1)  # commands only from 0.35 s, left = t
    cmd = np.column_stack([t_cmd, t_cmd / 10.0, -t_cmd / 10.0])
    log = to_manoeuvre_log("hand", odo, cmd)
    assert len(log) == 27  # 0.35 .. 2.95 s at the median command interval
    np.testing.assert_allclose(log.t[:3], [0.0, 0.1, 0.2], atol=1e-9)
    assert log.pose[0, 0] == pytest.approx(0.35)  # the odometry at the first command, not at 0 s
    np.testing.assert_allclose(log.command[0], [0.035, -0.035])  # the first command, never one before it
    assert log.pose[-1, 0] == pytest.approx(2.95)
