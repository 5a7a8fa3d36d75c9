"""A small humanoid in its walking start pose, shared by the planning tests."""

import placo
import pytest

from udewalk.experiments.walk_tuning import default_tuning
from udewalk.robots import load_robot
from udewalk.wholebody.ik import WalkIk


@pytest.fixture(scope="module")
def small_start():
    """(robot, gait, PlaCo robot at the start pose) of the small humanoid."""
    robot = load_robot("small_humanoid")
    gait = default_tuning(robot).gait
    placo_robot = robot.make_placo_robot()
    ik = WalkIk(placo_robot)
    ik.reach_initial_pose(
        placo.flatten_on_floor(placo_robot.get_T_world_left()), gait.feet_spacing, gait.com_height
    )
    return robot, gait, placo_robot
