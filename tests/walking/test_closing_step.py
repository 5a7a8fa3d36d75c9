"""The closing step after a recovery never leaves the capture point behind the feet."""

from __future__ import annotations

import types

import numpy as np

from udewalk.experiments.walk_tuning import default_tuning
from udewalk.planning.footsteps import Footstep
from udewalk.planning.support_polygon import SupportPolygon
from udewalk.robots import load_robot
from udewalk.walking import WalkingConfig, WalkingController
from udewalk.walking.stepping import CheckState


def _sole(x: float, y: float) -> np.ndarray:
    T = np.eye(4)
    T[:2, 3] = x, y
    return T


def test_a_closing_step_back_from_a_capture_point_ahead_is_refused() -> None:
    """A split stance: the left sole at x = 0, the right one landed a sole length ahead,
    the capture point on the right sole's centre line a tenth of a sole length ahead
    of its centre. Taking the right foot back beside the left puts the capture point
    outside the new support (refused); bringing the left foot up beside the right keeps
    it inside by 0.4 sole lengths, more than the standing trigger margin (allowed)."""
    robot = load_robot("small_humanoid")
    tuning = default_tuning(robot)
    controller = WalkingController(
        robot,
        WalkingConfig(
            mode="kinematic",
            steps=4,
            step_length=0.05,
            gait=tuning.gait,
            settling_time=tuning.settling_time,
            stepping=True,
        ),
    )
    stepping = controller.stepping
    assert stepping is not None
    stepping.reset(np.asarray(robot.q0, dtype=float))  # the adjuster of the start posture
    assert stepping.adjuster is not None
    length, width = stepping.adjuster.foot_length, stepping.adjuster.foot_width
    half = 0.5 * tuning.gait.feet_spacing
    left, right = Footstep("left", _sole(0.0, half)), Footstep("right", _sole(length, -half))
    now = SupportPolygon.of_feet([left.T_world_sole, right.T_world_sole], length, width)
    sample = types.SimpleNamespace(phase=types.SimpleNamespace(polygon=now))
    xi = np.array([1.1 * length, -half])
    assert now.margin(xi) > 0.0  # balanced where it stands
    back = stepping._beside(left)  # the right foot back beside the left
    state = CheckState(0.0, np.zeros(3), np.zeros(3), np.zeros(2), xi, sample)
    assert not stepping._closing_keeps_support(state, left, back)
    up = stepping._beside(right)  # the left foot up beside the right
    assert stepping._closing_keeps_support(state, right, up)
