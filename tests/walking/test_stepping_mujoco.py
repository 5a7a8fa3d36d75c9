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
    """450 N x 0.1 s forward on a standing Talos (exact double-support bound 301 N at
    the trunk; the ankle strategy alone falls from 320 N): a recovery step forward,
    then a closing step of the other foot beside it (the split stance left by the
    first step is not held), both feet down and balance held for 1 s (ground truth)."""
    from udewalk.plants.mujoco_plant import MujocoPlant
    from udewalk.robots import load_robot

    robot = load_robot("talos")
    setup = PushSetup(robot="talos", force=450.0, direction_deg=0.0, duration=0.1)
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
            assert first["kind"] == "standing"
            assert first["landed"][0] > 0.1
            assert first["landing_error_m"] < 0.03
            # The other foot closed beside it (then, the load all on one sole, the
            # other may be lifted and put back): both feet down, side by side.
            assert steps[1]["kind"] == "closing"
            assert all(s["kind"] == "unload" for s in steps[2:])
            truth = plant.truth()
            assert all(truth.feet_in_contact)
            left, right = (T[:2, 3] for T in truth.T_world_soles)
            assert abs(left[0] - right[0]) < 0.06
            assert 0.12 < left[1] - right[1] < 0.25
            assert np.isfinite(result.recorder.arrays()["ctrl_time"]).all()
    assert outcomes == {False: "fell", True: "recovered"}


@pytest.mark.slow
def test_talos_lateral_push_recovers_with_an_unloading_step() -> None:
    """360 N x 0.1 s to the left (exact double-support bound 460.7 N): all the load
    goes to the left sole and the right one, unloaded, is lifted and put back where it
    was (an "unload" step, within 1 cm of its place), the legs stay apart and balance
    holds (ground truth). Without the step the unloaded sole drifted and slammed back
    (the ankle strategy alone fell from 280 N at bc38e6c)."""
    from udewalk.plants.mujoco_plant import MujocoPlant
    from udewalk.robots import load_robot

    robot = load_robot("talos")
    setup = PushSetup(robot="talos", force=360.0, direction_deg=90.0, duration=0.1)
    end = setup.push_start + setup.duration
    controller = WalkingController(
        robot,
        WalkingConfig(
            steps=0,
            settling_time=STANDING_SETTLING_TIME,
            com_height=robot.com_height,
            stepping=True,
        ),
    )
    plant = MujocoPlant(robot, setup.schedule())
    scenario = Scenario(
        duration=end, balance_from=end, criteria=BalanceCriteria(horizon=4.0), name="push"
    )
    result = run(controller, plant, scenario)
    assert result.outcome == "recovered"
    assert controller.stepping is not None
    steps = controller.stepping.steps
    assert steps and all(s["kind"] == "unload" for s in steps)
    first = steps[0]
    assert first["swing"] == "right"
    assert first["landed"] is not None
    assert float(np.linalg.norm(np.subtract(first["landed"], first["planned"]))) < 0.01
    truth = plant.truth()
    assert all(truth.feet_in_contact)
    assert np.nanmin(result.recorder.arrays()["min_leg_distance"]) > 0.0
