"""Joint position and velocity limit counts on constructed arrays with known answers."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.metrics.limits import position_limit_check, velocity_limit_check


def test_velocity_violations_are_counted_per_sample_and_joint():
    v_max = np.array([1.0, 2.0, 5.0])
    v = np.array(
        [
            [0.5, -2.0, 0.0],  # at the limit exactly: not a violation
            [-1.2, 2.1, 4.9],  # joint 0 and 1 beyond
            [1.0, -3.0, -5.2],  # joint 1 (-1.5 x) and 2 beyond
        ]
    )
    check = velocity_limit_check(v, v_max, ("a", "b", "c"))
    assert check.violations == 4
    assert check.violations_per_joint == {"a": 1, "b": 2, "c": 1}
    assert check.worst_joint == "b"
    np.testing.assert_allclose(check.worst_excess, 0.5, rtol=1e-12)  # |-3| / 2 - 1


def test_velocity_tolerance_is_relative():
    v = np.array([[1.004, -2.02]])
    v_max = np.array([1.0, 2.0])
    assert velocity_limit_check(v, v_max).violations == 2
    # 0.4 % passes a 0.5 % tolerance, 1 % does not
    assert velocity_limit_check(v, v_max, tolerance=0.005).violations == 1
    assert velocity_limit_check(v, v_max, tolerance=0.011).violations == 0


def test_a_check_made_to_pass_everything_would_fail_here():
    """A velocity ramp through the limit: exactly the samples past it count."""
    t = np.linspace(0.0, 1.0, 101)
    v = 3.0 * t[:, None]  # crosses v_max = 2 at t = 2/3
    check = velocity_limit_check(v, [2.0])
    assert check.violations == int(np.count_nonzero(3.0 * t > 2.0 * (1 + 1e-6)))
    assert check.violations == 34  # t = 0.67 ... 1.00
    assert velocity_limit_check(v[:60], [2.0]).violations == 0


def test_position_violations():
    lower, upper = np.array([-1.0, 0.0]), np.array([1.0, 2.0])
    q = np.array([[-1.0, 2.0], [1.2, -0.1], [0.0, 2.5]])
    check = position_limit_check(q, lower, upper, ("hip", "knee"))
    assert check.violations == 3
    assert check.violations_per_joint == {"hip": 1, "knee": 2}
    assert check.worst_joint == "knee"
    np.testing.assert_allclose(check.worst_excess, 0.5, rtol=1e-12)
    inside = position_limit_check(q[:1], lower, upper)
    assert inside.violations == 0
    assert inside.worst_excess <= 0.0


def test_empty_and_bad_inputs():
    assert velocity_limit_check(np.zeros((0, 2)), [1.0, 1.0]).violations == 0
    with pytest.raises(ShapeError, match="v"):
        velocity_limit_check(np.zeros((3, 2)), [1.0, 1.0, 1.0])
    with pytest.raises(InvalidParameterError, match="v_max"):
        velocity_limit_check(np.zeros((3, 2)), [1.0, 0.0])
    with pytest.raises(InvalidParameterError, match="upper"):
        position_limit_check(np.zeros((1, 1)), [1.0], [0.0])
    with pytest.raises(InvalidParameterError, match="joint_names"):
        velocity_limit_check(np.zeros((1, 2)), [1.0, 1.0], ("a",))
