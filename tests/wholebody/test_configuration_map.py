"""Joint layouts of the robot's model and PlaCo's: the maps, and the shape check."""

import numpy as np
import pytest

from udewalk.errors import ShapeError
from udewalk.robots import load_robot
from udewalk.wholebody import ConfigurationMap


@pytest.fixture(scope="module")
def small():
    return load_robot("small_humanoid")


def test_same_layout_maps_are_copies_and_check_the_shape(small):
    placo_robot = small.make_placo_robot()
    mapping = ConfigurationMap(small.model, placo_robot.model)
    assert mapping._same  # one URDF, one joint order
    q = np.array(small.q0, dtype=float)
    v = np.arange(small.nv, dtype=float)
    for out, given in (
        (mapping.q_to_placo(q), q),
        (mapping.q_from_placo(q), q),
        (mapping.v_to_placo(v), v),
        (mapping.v_from_placo(v), v),
    ):
        np.testing.assert_array_equal(out, given)
        assert out is not given and not np.shares_memory(out, given)
    with pytest.raises(ShapeError):
        mapping.q_from_placo(q[:-1])
    with pytest.raises(ShapeError):
        mapping.v_to_placo(np.zeros(small.nv + 1))
