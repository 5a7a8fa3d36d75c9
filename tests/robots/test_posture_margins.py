"""Shipped postures keep every joint off its limits (a simulator and a QP need room)."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.robots import list_specs, load_robot

#: Smallest distance [rad] of a joint from its limits at the initial posture. A
#: joint exactly at a limit (Talos' grippers at 0 did) drifts past it in MuJoCo,
#: whose soft joint limit acts only once crossed, and makes a QP with joint-limit
#: constraints infeasible.
MARGIN = 0.01


@pytest.mark.parametrize("name", list_specs())
def test_initial_posture_is_inside_every_joint_range(name: str) -> None:
    robot = load_robot(name)
    q = np.asarray(robot.q0)[7:]
    margin = np.minimum(q - robot.position_lower, robot.position_upper - q)
    tight = {n: float(m) for n, m in zip(robot.joint_names, margin, strict=True) if m < MARGIN}
    assert not tight, f"{name}: joints within {MARGIN} rad of a limit at q0: {tight}"


def test_joints_missing_from_the_posture_start_inside_their_range():
    from udewalk.robots.robot import DEFAULT_ANGLE_MARGIN, _default_angle

    m = DEFAULT_ANGLE_MARGIN
    assert _default_angle(-1.0, 1.0) == 0.0
    assert _default_angle(-1.0, 0.0) == -m  # Talos' grippers: 0 is the upper limit
    assert _default_angle(0.0, 2.0) == m
    assert _default_angle(0.3, 2.0) == 0.3 + m
    assert _default_angle(0.0, 0.06) == 0.03  # too narrow for the margin: the middle
