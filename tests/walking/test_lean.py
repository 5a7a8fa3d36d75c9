"""A sustained push with the estimate in the stepping's prediction: the plan's CoM
leans into the force by d / omega^2 and the ZMP stays where the plan has it."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.plants import KinematicPlant, Push, PushSchedule
from udewalk.robots import load_robot
from udewalk.walking import WalkingConfig, WalkingController
from udewalk.walking.stepping import default_adjuster_config


@pytest.fixture(scope="module")
def small():
    return load_robot("small_humanoid")


def _stand(robot, use_d_hat: bool, force: float, duration: float = 2.5):
    pushes = PushSchedule.of([Push(np.array([0.0, force, 0.0]), 0.2, duration)])
    controller = WalkingController(
        robot,
        WalkingConfig(
            mode="kinematic",
            settling_time=0.25,
            stepping=True,
            step_adjuster=default_adjuster_config(robot, use_d_hat=use_d_hat),
        ),
    )
    plant = KinematicPlant(robot, controller.initial_q, pushes)
    state = plant.measure()
    controller.reset(state.q, state.v)
    c0 = plant.truth().p_world_com.copy()
    for k in range(int(round((0.2 + duration - 0.2) / controller.dt))):
        state = plant.measure()
        command = controller.step(k * controller.dt, state.q, state.v)
        assert command.ok, command.message
        plant.apply(command)
    return controller, plant, c0


@pytest.mark.parametrize("use_d_hat", [True, False])
def test_sustained_push_is_held_by_the_lean_with_the_plan_zmp(small, use_d_hat: bool) -> None:
    """2 s after a constant lateral push starts (d = F / m): with the estimate in the
    prediction the CoM sits d / omega^2 into the force and the ZMP at the plan's
    (the feet's midpoint); without it the CoM stays and the ZMP moves d / omega^2."""
    omega2 = 9.81 / small.com_height
    shift = 0.02  # [m] d / omega^2, well inside the double support
    force = shift * omega2 * small.mass
    controller, plant, c0 = _stand(small, use_d_hat, force)
    com = plant.truth().p_world_com
    zmp = controller.status.zmp_applied
    assert controller.stepping is not None and controller.stepping.steps_taken == 0
    if use_d_hat:
        assert com[1] - c0[1] == pytest.approx(-shift, abs=2e-3)
        assert zmp[1] - c0[1] == pytest.approx(0.0, abs=2e-3)
    else:
        assert com[1] - c0[1] == pytest.approx(0.0, abs=2e-3)
        assert zmp[1] - c0[1] == pytest.approx(shift, abs=2e-3)
