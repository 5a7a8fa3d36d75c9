"""The legs' gap that bounds a recovery step's width, against MuJoCo's own distance."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.planning.step_adjuster import LEG_GAP_CLEARANCE


def test_talos_leg_gap_matches_mujoco_and_bounds_the_step_width() -> None:
    """Pinocchio/coal's distance between the leg meshes at Talos' initial posture
    equals MuJoCo's (a separate collision engine, same URDF meshes) within 1 mm; the
    adjuster then keeps the sole centres at least ``spacing - (gap - clearance)``
    apart, which is wider than Talos' sole width rule alone would allow."""
    from udewalk.plants.mujoco_plant import MujocoPlant
    from udewalk.robots import load_robot
    from udewalk.walking.stepping import default_adjuster_config, leg_gap

    robot = load_robot("talos")
    q0 = np.asarray(robot.q0, dtype=float)
    gap = leg_gap(robot, q0)
    assert gap is not None
    plant = MujocoPlant(robot)
    plant.reset(q0)
    plant.ground_truth()
    assert plant.min_leg_distance() == pytest.approx(gap, abs=1e-3)
    left = np.asarray(robot.frame_placement("left_foot").translation)
    right = np.asarray(robot.frame_placement("right_foot").translation)
    spacing = float(np.linalg.norm((left - right)[:2]))
    config = default_adjuster_config(robot)
    assert config.min_width == pytest.approx(spacing - (gap - LEG_GAP_CLEARANCE), abs=1e-9)
    assert config.min_width > robot.foot_width + 0.02
    assert config.min_width <= spacing
