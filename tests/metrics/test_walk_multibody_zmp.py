"""The default ten-step kinematic walks keep their whole-body ZMP in the support polygon."""

from __future__ import annotations

import numpy as np
import placo
import pytest

from udewalk.experiments.walk import WalkConfig, run_walk
from udewalk.experiments.walk_tuning import default_tuning
from udewalk.metrics import kinematic_walk_zmp_metrics, zmp_margins_to_support
from udewalk.planning import PlacoWalkPlanner
from udewalk.robots import load_robot
from udewalk.walking.whole_body_pass import placo_multibody_zmp_of
from udewalk.wholebody.ik import WalkIk

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("robot", ["talos", "g1", "small_humanoid"])
def test_default_kinematic_walk_keeps_the_multibody_zmp_inside(robot: str) -> None:
    result = run_walk(
        WalkConfig(robot=robot, steps=10, plant="lipm", write_plots=False, write_replay=False)
    )
    assert result.outcome == "completed"
    data = result.data
    metrics = kinematic_walk_zmp_metrics(
        load_robot(robot).model, data["t"], data["q"], result.reference, 1e-3
    )
    assert metrics["zmp_multibody_outside_s"] == 0.0
    assert metrics["zmp_multibody_min_margin_m"] > 0.002
    # The walk's summary states the same figures.
    for key in ("zmp_multibody_outside_s", "zmp_multibody_min_margin_m"):
        assert result.summary[key] == metrics[key]


def test_g1_without_the_dynamics_filter_leaves_the_polygon() -> None:
    # The same plan, LIPM only: its whole-body ZMP leaves the soles (issue 7: 10.5 %).
    robot = load_robot("g1")
    gait = default_tuning(robot).gait
    placo_robot = robot.make_placo_robot()
    placo.seed(0)
    ik = WalkIk(placo_robot)
    T_world_left = placo.flatten_on_floor(placo_robot.get_T_world_left())
    ik.reach_initial_pose(T_world_left, gait.feet_spacing, gait.com_height, gait.trunk_pitch)
    length = round(2.0 / 3.0 * gait.max_step_length, 3)
    reference = PlacoWalkPlanner(placo_robot, gait, dynamics_filter=None).plan(10, length)
    zmp = placo_multibody_zmp_of(placo_robot, 1e-3)(reference)
    t = reference.t_start + 1e-3 * np.arange(len(zmp))
    margins = zmp_margins_to_support(t, zmp, reference, 1e-3)
    assert margins.outside_s > 0.5
    assert margins.min_margin < -0.01
