"""The vessel's parameter dataclasses refuse what no boat has, naming the field."""

import pytest

from asvrl.spec import VesselParams
from asvrl.spec.vessel import ThrusterParams


@pytest.mark.parametrize("positions", [
    ((-0.53, 0.38),),  # one thruster
    ((-0.53, 0.38), (-0.53,)),  # a point without y
    ((-0.53, float("nan")), (-0.53, -0.38)),
    ((-0.53, 0.38), ("aft", -0.38)),
    ((-0.53, 0.38), (-0.53, -0.38), (0.0, 0.0)),
])  # fmt: skip
def test_thruster_positions_are_checked(positions):
    with pytest.raises(ValueError, match=r"positions must be \(\(x_left, y_left\), \(x_right, y_right\)\)"):
        ThrusterParams(positions=positions)


def test_the_kingfishers_thruster_positions_by_the_reference():
    # reference/kingfisher.md: both thrusters at (x, y) = (-0.53, +-0.377654) m from the body origin
    t = VesselParams().thrusters
    assert t.positions == ((-0.53, 0.377654), (-0.53, -0.377654))
    assert ThrusterParams(positions=[[-0.5, 0.4], [-0.5, -0.4]]).positions == [[-0.5, 0.4], [-0.5, -0.4]]
