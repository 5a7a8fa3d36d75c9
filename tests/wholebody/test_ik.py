"""Walking IK on the small humanoid: task tracking, support switching, joint limits."""

import numpy as np
import pinocchio as pin
import placo
import pytest

from udewalk.errors import InvalidParameterError, SolverError
from udewalk.robots import load_robot
from udewalk.wholebody.base import WholeBodyTargets
from udewalk.wholebody.ik import IkSettings, WalkIk

SPACING, HEIGHT = 0.10, 0.34  # [m]


@pytest.fixture
def start():
    robot = load_robot("small_humanoid")
    placo_robot = robot.make_placo_robot()
    ik = WalkIk(placo_robot, IkSettings(dt=1e-3))
    T_left = placo.flatten_on_floor(placo_robot.get_T_world_left())
    ik.reach_initial_pose(T_left, SPACING, HEIGHT)
    return robot, placo_robot, ik, T_left


def _targets(placo_robot, com, T_left, T_right, stance="double"):
    return WholeBodyTargets(
        p_world_com=np.asarray(com, dtype=float),
        T_world_left=T_left,
        T_world_right=T_right,
        R_world_trunk=np.eye(3),
        stance=stance,
    )


def test_initial_pose_puts_the_com_above_the_feet_midpoint(start):
    _, placo_robot, _, T_left = start
    T_right = placo_robot.get_T_world_right()
    np.testing.assert_allclose(T_left[:3, 3] - T_right[:3, 3], [0.0, SPACING, 0.0], atol=1e-4)
    mid = 0.5 * (T_left[:3, 3] + T_right[:3, 3])
    np.testing.assert_allclose(placo_robot.com_world(), [mid[0], mid[1], HEIGHT], atol=1e-4)


def test_tracks_a_moving_com_with_feet_fixed(start):
    """A 4 cm lateral CoM sway in 0.4 s (0.3 m/s peak): CoM error stays under 0.1 mm."""
    _, placo_robot, ik, T_left = start
    T_right = placo_robot.get_T_world_right()
    c0 = placo_robot.com_world().copy()
    worst = 0.0
    for k in range(400):
        s = 0.5 - 0.5 * np.cos(np.pi * k / 400)
        solution = ik.step(_targets(placo_robot, c0 + [0.0, 0.04 * s, 0.0], T_left, T_right))
        worst = max(worst, solution.com_error)
        assert solution.foot_error < 1e-4
    assert worst < 1e-4
    np.testing.assert_allclose(solution.p_world_com, placo_robot.com_world())


def test_joint_velocity_and_position_limits_hold_on_infeasible_targets(start):
    """A CoM target 10 cm away in one tick, then one above straight legs: the step is
    cut to the velocity limits, and the knees stop at their lower limit (0 rad)."""
    robot, placo_robot, ik, T_left = start
    T_right = placo_robot.get_T_world_right()
    c0 = placo_robot.com_world().copy()
    vmax = robot.velocity_limit
    lower, upper = robot.position_lower, robot.position_upper
    names = robot.joint_names
    for k, offset in enumerate([[0.1, 0.0, 0.0]] * 5 + [[0.0, 0.0, 0.2]] * 300):
        q_before = ik.q
        solution = ik.step(_targets(placo_robot, c0 + offset, T_left, T_right))
        dq = pin.difference(placo_robot.model, q_before, solution.q)[6:] / ik.dt
        assert np.all(np.abs(dq) <= vmax * (1 + 1e-6)), (k, dq / vmax)
        joints = np.array([placo_robot.get_joint(n) for n in names])
        assert np.all(joints >= lower - 1e-6) and np.all(joints <= upper + 1e-6)
    knee = names.index("left_knee_joint")
    assert placo_robot.get_joint(names[knee]) == pytest.approx(lower[knee], abs=1e-4)
    assert solution.com_error > 0.01  # the target is out of reach


def test_single_support_keeps_the_stance_sole_on_the_floor(start):
    _, placo_robot, ik, T_left = start
    T_right = placo_robot.get_T_world_right()
    c0 = placo_robot.com_world().copy()
    for k in range(200):
        lift = T_left.copy()
        lift[2, 3] = 0.02 * min(k / 100, 1.0)
        com = c0 + [0.0, 0.05 * min(k / 100, 1.0), 0.0]
        solution = ik.step(_targets(placo_robot, com, lift, T_right, stance="right"))
    assert placo_robot.get_support_side() == placo.HumanoidRobot_Side.right
    assert abs(placo_robot.get_T_world_right()[2, 3]) < 1e-9  # ensure_on_floor
    assert placo_robot.get_T_world_left()[2, 3] == pytest.approx(0.02, abs=1e-4)
    assert solution.com_error < 1e-4


def test_targets_are_validated():
    with pytest.raises(InvalidParameterError, match="stance"):
        WholeBodyTargets(np.zeros(3), np.eye(4), np.eye(4), np.eye(3), "both")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="p_world_com"):
        WholeBodyTargets(np.zeros(2), np.eye(4), np.eye(4), np.eye(3), "double")


def test_qp_failure_becomes_a_solver_error(start, monkeypatch):
    _, placo_robot, ik, T_left = start

    class Failing:
        def solve(self, integrate):
            raise RuntimeError("QPError: infeasible")

    monkeypatch.setattr(ik, "solver", Failing())
    targets = _targets(
        placo_robot, placo_robot.com_world(), T_left, placo_robot.get_T_world_right()
    )
    with pytest.raises(SolverError, match="IK QP failed: QPError: infeasible"):
        ik.step(targets)
