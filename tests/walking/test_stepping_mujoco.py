"""Reactive stepping in MuJoCo: a push that falls with stepping off recovers with it on."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.experiments.push import STANDING_SETTLING_TIME, PushSetup
from udewalk.metrics.balance import BalanceCriteria
from udewalk.runner import Scenario, run
from udewalk.walking import WalkingConfig, WalkingController


@pytest.mark.slow
def test_talos_forward_push_falls_without_stepping_and_recovers_with_it() -> None:
    """340 N x 0.1 s forward on a standing Talos (exact double-support bound ~350 N
    at the pelvis; the ankle strategy alone falls): one recovery step, then both feet
    down and balance held for 1 s (ground truth)."""
    from udewalk.plants.mujoco_plant import MujocoPlant
    from udewalk.robots import load_robot

    robot = load_robot("talos")
    setup = PushSetup(robot="talos", force=340.0, direction_deg=0.0, duration=0.1)
    end = setup.push_start + setup.duration
    outcomes = {}
    for stepping in (False, True):
        controller = WalkingController(
            robot,
            WalkingConfig(
                steps=0,
                settling_time=STANDING_SETTLING_TIME,
                com_height=robot.com_height,
                stepping=stepping,
            ),
        )
        plant = MujocoPlant(robot, setup.schedule())
        scenario = Scenario(
            duration=end, balance_from=end, criteria=BalanceCriteria(horizon=4.0), name="push"
        )
        result = run(controller, plant, scenario)
        outcomes[stepping] = result.outcome
        if stepping:
            assert controller.stepping is not None
            steps = controller.stepping.steps
            assert controller.stepping.steps_taken >= 1
            first = steps[0]
            assert first["swing"] in ("left", "right")
            assert first["landed"] is not None
            # Landed forward, where the plan put it (within 3 cm).
            assert first["landed"][0] > 0.15
            assert first["landing_error_m"] < 0.03
            # Both feet on the floor at the end.
            truth = plant.truth()
            assert all(truth.feet_in_contact)
            assert np.isfinite(result.recorder.arrays()["ctrl_time"]).all()
    assert outcomes == {False: "fell", True: "recovered"}
