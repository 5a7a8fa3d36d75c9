"""Standing unloading steps: the far foot lifted while the near ankle holds the
capture point, put back once the capture point is on its way home."""

from __future__ import annotations

import math

import numpy as np
import pytest

from udewalk.planning.recovery_reference import RecoveryStepReference
from udewalk.walking.stepping import CheckState


@pytest.fixture(scope="module")
def talos_stepping():
    from udewalk.robots import load_robot
    from udewalk.walking.standing_reference import StandingReference
    from udewalk.walking.stepping import Stepping

    robot = load_robot("talos")
    omega = math.sqrt(9.81 / robot.com_height)
    stepping = Stepping(robot, omega, 0.001, None, 0.05)
    q0 = np.asarray(robot.q0, dtype=float)
    stepping.reset(q0)
    left = robot.frame_placement("left_foot").homogeneous
    right = robot.frame_placement("right_foot").homogeneous
    reference = StandingReference(
        np.array([0.0, 0.0, robot.com_height]),
        left,
        right,
        np.eye(3),
        robot.foot_length,
        robot.foot_width,
    )
    return stepping, reference, left, right, omega


def test_unload_plan_only_while_the_near_ankle_holds_the_capture_point(talos_stepping) -> None:
    """Talos' soles at y = +-0.085 m, 0.134 m wide: the braking ZMP is 1 cm inside
    the left sole's outer edge (y = 0.142 m); from xi = 0.12 m the capture point comes
    back to half-way to the left sole (0.0425 m) in ln(0.0995 / 0.022) / omega."""
    stepping, reference, left, right, omega = talos_stepping
    sample = reference.sample(0.0)
    x, y_left = float(left[0, 3]), float(left[1, 3])
    half = 0.5 * (y_left - float(right[1, 3]))
    p_y = y_left + stepping.robot.foot_width / 2 - 0.01
    assert stepping._unload_plan(np.array([x, 0.0]), sample) is None
    margin = stepping.adjuster.config.unload_margin
    assert stepping._unload_plan(np.array([x, half - margin - 0.005]), sample) is None
    plan = stepping._unload_plan(np.array([x, 0.12]), sample)
    assert plan is not None
    near, p_zmp, duration = plan
    assert near == "left"
    np.testing.assert_allclose(p_zmp, [x, p_y], atol=1e-9)
    mid = 0.5 * (y_left + float(right[1, 3]))
    expected = math.log((p_y - mid - half / 2) / (p_y - 0.12)) / omega
    assert duration == pytest.approx(expected, rel=1e-9)
    # Mirror: a push to the right lifts the left foot.
    assert stepping._unload_plan(np.array([x, -0.12]), sample)[0] == "right"
    # Beyond the braking point, or out of the sole forward: a real step, not this.
    assert stepping._unload_plan(np.array([x, p_y + 0.002]), sample) is None
    assert stepping._unload_plan(np.array([x + 0.2, 0.12]), sample) is None


def test_unloading_step_reference_puts_the_foot_back_with_the_capture_point_home(
    talos_stepping,
) -> None:
    stepping, reference, left, right, omega = talos_stepping
    sample = reference.sample(0.0)
    x = float(left[0, 3])
    xi = np.array([x, 0.12])
    plan = stepping._unload_plan(xi, sample)
    out = stepping._unloading_step(CheckState(0.0, xi, np.zeros(3), np.zeros(2), xi, sample), plan)
    assert isinstance(out, RecoveryStepReference)
    assert out.stance.side == "left" and out.swing_side == "right"
    # It lands where the right foot is, at the time the plan says.
    np.testing.assert_allclose(out.landed.p_world_sole[:2], right[:2, 3], atol=1e-12)
    assert out.t_touchdown == pytest.approx(plan[2])
    # The reference's capture point (CoM at rest at xi) is then half-way home.
    mid = 0.5 * (float(left[1, 3]) + float(right[1, 3]))
    half = 0.5 * (float(left[1, 3]) - float(right[1, 3]))
    assert out.dcm(out.t_touchdown - 1e-9)[1] == pytest.approx(mid + half / 2, abs=1e-6)
    # The foot is in the air in between, and the summary records the step's kind.
    T_mid, _ = out.swing_pose(0.5 * out.t_touchdown)
    assert T_mid[2, 3] > right[2, 3] + 0.02
    assert stepping.log[-1]["kind"] == "unload"


def test_a_small_lean_is_brought_home_at_the_shortest_swing(talos_stepping) -> None:
    """From xi = 0.05 m the braking ZMP would bring the capture point home in less
    than the shortest swing (0.3 s) and overshoot: the ZMP moves in to
    p = (xi e^{omega T} - target) / (e^{omega T} - 1) so that it gets there at 0.3 s."""
    stepping, reference, left, right, omega = talos_stepping
    sample = reference.sample(0.0)
    x = float(left[0, 3])
    mid = 0.5 * (float(left[1, 3]) + float(right[1, 3]))
    half = 0.5 * (float(left[1, 3]) - float(right[1, 3]))
    xi0, target = 0.05, mid + half / 2
    plan = stepping._unload_plan(np.array([x, xi0]), sample)
    assert plan is not None
    T = stepping.adjuster.config.min_step_duration
    assert plan[2] == pytest.approx(T)
    e = math.exp(omega * T)
    assert plan[1][1] == pytest.approx((xi0 * e - target) / (e - 1.0), abs=1e-9)
    xi = np.array([x, xi0])
    out = stepping._unloading_step(CheckState(0.0, xi, np.zeros(3), np.zeros(2), xi, sample), plan)
    assert out.dcm(out.t_touchdown - 1e-9)[1] == pytest.approx(target, abs=1e-6)
