"""The walking controller on the small humanoid: kinematic and dynamics modes, standing."""

import math

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.experiments.walk_tuning import default_tuning
from udewalk.plants import KinematicPlant, MujocoPlant, Push, PushSchedule
from udewalk.robots import load_robot
from udewalk.walking import StandingReference, WalkingConfig, WalkingController
from udewalk.wholebody import ConfigurationMap


@pytest.fixture(scope="module")
def small():
    return load_robot("small_humanoid")


def _walk_config(robot, mode, steps=2):
    tuning = default_tuning(robot)
    return WalkingConfig(
        mode=mode,
        steps=steps,
        step_length=0.05,
        gait=tuning.gait,
        settling_time=tuning.settling_time,
    )


def _run(controller, plant, duration):
    errors = []
    state = plant.measure()
    controller.reset(state.q, state.v)
    for k in range(int(round(duration / controller.dt))):
        state = plant.measure()
        command = controller.step(k * controller.dt, state.q, state.v)
        assert command.ok, command.message
        status = controller.status
        errors.append(np.linalg.norm(status.p_world_com[:2] - status.sample.p_world_com[:2]))
        if command.tau is None:
            plant.apply(command)
        else:
            plant.step(command.tau)
    return np.array(errors)


def test_configuration_map_round_trips(small):
    placo_robot = small.make_placo_robot()
    mapping = ConfigurationMap(small.model, placo_robot.model)
    q = np.array(small.q0) + np.r_[np.zeros(7), np.linspace(0.01, 0.02, small.nq - 7)]
    np.testing.assert_array_equal(mapping.q_from_placo(mapping.q_to_placo(q)), q)
    v = np.arange(small.nv, dtype=float)
    np.testing.assert_array_equal(mapping.v_from_placo(mapping.v_to_placo(v)), v)
    # Each joint lands where PlaCo's model says it is.
    qp = mapping.q_to_placo(q)
    for j in range(2, small.model.njoints):
        name = small.model.names[j]
        pj = placo_robot.model.joints[placo_robot.model.getJointId(name)]
        assert qp[pj.idx_q] == q[small.model.joints[j].idx_q]


def test_kinematic_walk_tracks_the_plan_and_reaches_its_end(small):
    controller = WalkingController(small, _walk_config(small, "kinematic"))
    plant = KinematicPlant(small, controller.initial_q)
    reference = controller.reference
    errors = _run(controller, plant, reference.t_end)
    assert errors.max() < 1e-3
    final = plant.truth().p_world_com
    np.testing.assert_allclose(final[:2], reference.com(reference.t_end)[:2], atol=2e-3)
    # The soles the plant has on the floor match the plan's double support at the end.
    assert plant.truth().feet_in_contact.tolist() == [True, True]


def test_standing_is_a_plan_of_zero_steps(small):
    controller = WalkingController(small, WalkingConfig(mode="kinematic"))
    plant = KinematicPlant(small, controller.initial_q)
    state = plant.measure()
    controller.reset(state.q, state.v)
    reference = controller.reference
    assert isinstance(reference, StandingReference)
    assert reference.footstep_plan.steps == 0
    assert math.isinf(reference.t_end)
    errors = _run(controller, plant, 0.3)
    assert errors.max() < 1e-9


def test_standing_recovers_from_a_push_on_the_kinematic_plant(small):
    """A 0.1 s push moves the CoM; the UDE+SFC brings it back, d_hat ~ F / m under it."""
    force = 0.05 * small.mass * 9.81
    pushes = PushSchedule.of([Push(np.array([force, 0.0, 0.0]), 0.1, 0.3)])
    controller = WalkingController(small, WalkingConfig(mode="kinematic", settling_time=0.25))
    plant = KinematicPlant(small, controller.initial_q, pushes)
    state = plant.measure()
    controller.reset(state.q, state.v)
    c0 = plant.truth().p_world_com.copy()
    deviation, d_hat = [], []
    for k in range(1500):
        state = plant.measure()
        command = controller.step(k * 1e-3, state.q, state.v)
        assert command.ok
        plant.apply(command)
        deviation.append(plant.truth().p_world_com[0] - c0[0])
        d_hat.append(controller.status.d_hat[0])
    deviation = np.array(deviation)
    assert deviation.max() > 2e-5  # the push moved the CoM ...
    assert abs(deviation[-1]) < 0.05 * deviation.max()  # ... and the loop brought it back
    # Under the push, the UDE's estimate reaches the push acceleration F / m.
    np.testing.assert_allclose(d_hat[380], force / small.mass, rtol=0.05)


def test_standing_dynamics_mode_on_mujoco(small):
    controller = WalkingController(small, WalkingConfig(mode="dynamics"))
    plant = MujocoPlant(small)
    errors = _run(controller, plant, 0.5)
    assert not plant.fall.fallen
    assert errors.max() < 2e-3


def test_config_validation():
    with pytest.raises(InvalidParameterError, match="gait"):
        WalkingConfig(steps=2, step_length=0.1)
    with pytest.raises(InvalidParameterError, match="mode"):
        WalkingConfig(mode="torque")
    with pytest.raises(InvalidParameterError, match="steps"):
        WalkingConfig(steps=-1)


def test_a_reset_controller_runs_like_a_fresh_one(small):
    """Dynamics mode: after a first run, reset() gives the same torques as a new controller."""

    def torques(controller, shift=0.0, n=50):
        q0 = np.array(small.q0)
        q0[0] += shift  # the whole robot elsewhere on the floor
        plant = MujocoPlant(small, q0=q0)
        state = plant.measure()
        controller.reset(state.q, state.v)
        out = []
        for k in range(n):
            state = plant.measure()
            command = controller.step(k * 1e-3, state.q, state.v)
            plant.step(command.tau)
            out.append(command.tau)
        return np.array(out)

    used = WalkingController(small, WalkingConfig(mode="dynamics"))
    torques(used)  # stands at the origin: the QP holds its soles there
    fresh = WalkingController(small, WalkingConfig(mode="dynamics"))
    np.testing.assert_allclose(torques(used, 0.05), torques(fresh, 0.05), atol=1e-9)
