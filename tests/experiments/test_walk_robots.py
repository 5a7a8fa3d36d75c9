"""Each shipped humanoid walks six steps on the LIPM plant, pushed sideways, feasibly."""

import math

import pytest

from udewalk.experiments.walk import WalkConfig, run_walk
from udewalk.experiments.walk_tuning import default_tuning
from udewalk.plants.push import Push
from udewalk.robots import load_robot

STEPS = 6
#: Bound on the CoM tracking error [m]. The UDE's share under these pushes is
#: d (tau + 2 dt) / (e omega_n) < 0.05 mm (see test_walk.py); the rest is the
#: zero-order hold of the ZMP over a tick (~0.03 mm without push).
COM_ERROR_BOUND = 2e-4
#: Bound on the IK's CoM error [m] (it tracks to ~1e-7 m at 1 kHz).
IK_COM_ERROR_BOUND = 1e-5


def _lateral_push(name: str) -> Push:
    """Half of the lateral force the sole can resist: m omega^2 times half the room
    the ZMP margin leaves between the planned ZMP and the sole's edge."""
    robot = load_robot(name)
    gait = default_tuning(robot).gait
    room = gait.foot_width / 2 - gait.zmp_margin
    force = 0.5 * robot.mass * (9.81 / gait.com_height) * room
    t = gait.startend_double_support_duration + gait.single_support_duration + 0.1
    return Push.parse(f"t={t},fy={force:.3f},duration=0.2")


@pytest.mark.slow
@pytest.mark.parametrize("name", ["small_humanoid", "talos", "g1"])
def test_walks_six_steps_feasibly_under_a_push(name):
    push = _lateral_push(name)
    result = run_walk(
        WalkConfig(robot=name, steps=STEPS, pushes=(push,), write_plots=False, write_replay=False)
    )
    s = result.summary
    assert s["outcome"] == "completed", s["failure"]
    assert s["steps"] == STEPS
    assert s["distance_m"] == pytest.approx((STEPS - 1) * s["step_length_m"], abs=1e-3)
    assert s["com_tracking_max_m"] < COM_ERROR_BOUND
    assert s["ik_com_error_max_m"] < IK_COM_ERROR_BOUND
    assert s["joint_position_violations"] == 0
    assert s["joint_velocity_violations"] == 0
    assert s["planned_zmp_min_margin_m"] > 0.0
    assert s["zmp_outside_support_s"] == 0.0 and s["zmp_min_margin_m"] > 0.0
    assert s["zmp_clamped_s"] == 0.0  # the push is sized to be resisted without saturating
    d = push.force_in_world[1] / s["mass_kg"]
    assert s["d_hat_rms_error"] < 0.25 * d * math.sqrt(push.duration / s["duration_s"])
