"""The kinematic plant: the command passes through; a push moves the body as the LIPM says."""

import math

import numpy as np
import pinocchio as pin
import pytest

from udewalk.plants import KinematicPlant, Push, PushSchedule
from udewalk.robots import load_robot
from udewalk.walking import JointCommand


@pytest.fixture(scope="module")
def small():
    return load_robot("small_humanoid")


def _hold(robot, q):
    """A command that holds ``q``, its ZMP under the CoM."""
    data = robot.model.createData()
    c = pin.centerOfMass(robot.model, data, q)
    return JointCommand(
        ok=True, tau=None, q=q, v=np.zeros(robot.nv), a=None, p_world_zmp=c[:2].copy()
    )


def test_unpushed_the_command_passes_through(small):
    q0 = np.array(small.q0)
    plant = KinematicPlant(small, q0)
    for _ in range(100):
        plant.apply(_hold(small, q0))
    np.testing.assert_allclose(plant.measure().q, q0, atol=1e-12)
    np.testing.assert_allclose(plant.measure().v, 0.0, atol=1e-12)
    truth = plant.truth()
    assert truth.feet_in_contact.tolist() == [True, True]
    assert not np.any(np.isfinite(truth.foot_force_in_world))


def test_a_push_moves_the_body_like_the_lipm(small):
    """Held command, push F from t = 0: the CoM deviates by F/(m w^2) (cosh(w t) - 1)."""
    q0 = np.array(small.q0)
    force = 2.0
    plant = KinematicPlant(small, q0, PushSchedule.of([Push(np.array([force, 0, 0]), 0.0, 1.0)]))
    command = _hold(small, q0)
    c0 = plant.truth().p_world_com.copy()
    w = plant.lipm.omega
    for _ in range(200):
        plant.apply(command)
    t = plant.t
    expected = force / (small.mass * w * w) * (math.cosh(w * t) - 1.0)
    truth = plant.truth()
    np.testing.assert_allclose(truth.p_world_com[0] - c0[0], expected, rtol=1e-9)
    # The whole body moved with it: base and soles by the same offset, the joints not at all.
    q = plant.measure().q
    np.testing.assert_allclose(q[0] - q0[0], expected, rtol=1e-9)
    np.testing.assert_array_equal(q[7:], q0[7:])
    data = small.model.createData()
    pin.centerOfMass(small.model, data, q, plant.measure().v)
    np.testing.assert_allclose(data.com[0][:2], truth.p_world_com[:2], atol=1e-12)
    v_expected = force / (small.mass * w) * math.sinh(w * t)
    np.testing.assert_allclose(data.vcom[0][0], v_expected, rtol=1e-9)
    np.testing.assert_allclose(truth.push_force_in_world, [force, 0, 0])


def test_the_zmp_is_clamped_to_the_soles_on_the_floor(small):
    q0 = np.array(small.q0)
    plant = KinematicPlant(small, q0)
    command = _hold(small, q0)
    far = JointCommand(
        ok=True, tau=None, q=q0, v=np.zeros(small.nv), a=None, p_world_zmp=np.array([5.0, 0.0])
    )
    soles = plant.truth().T_world_soles  # where they stand during the tick
    plant.apply(far)
    zmp = plant.truth().p_world_zmp
    assert zmp[0] < 0.5  # clamped to the soles' front edge
    front = (
        max(T[0, 3] for T in soles) + small.spec.foot.length / 2 + abs(small.spec.foot.offset[0])
    )
    np.testing.assert_allclose(zmp[0], front, atol=1e-9)
    assert command.ok
