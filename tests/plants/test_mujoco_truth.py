"""MuJoCo plant's per-tick ground truth (``truth``) against the plant's own slower paths."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.plants.mujoco_plant import FOOT_FRAMES, MujocoPlant, MujocoPlantOptions
from udewalk.robots import load_robot
from udewalk.walking.joint_command import JointCommand


@pytest.fixture(scope="module")
def small():
    return load_robot("small_humanoid")


def _command(tau):
    nv = len(tau) + 6
    return JointCommand(
        ok=True, tau=tau, q=np.zeros(nv + 1), v=np.zeros(nv), a=None, p_world_zmp=np.zeros(2)
    )


def _collapse(plant, ticks, rng):
    """Ticks of weak random torques: the robot sags, feet and then other bodies touch."""
    scale = 0.2 * plant.tau_limit
    for _ in range(ticks):
        plant.apply(_command(rng.uniform(-1.0, 1.0, plant.nu) * scale))
        yield plant.truth()


def test_truth_matches_the_slow_ground_truth_every_tick(small):
    plant = MujocoPlant(small, options=MujocoPlantOptions(leg_distance_period=1))
    sole_ids = [small.model.getFrameId(FOOT_FRAMES[s]) for s in ("left", "right")]
    data = small.model.createData()
    loaded = non_foot = 0
    for truth in _collapse(plant, 600, np.random.default_rng(0)):
        slow = plant.ground_truth()  # mj_contactForce per contact, Python over names
        for i, side in enumerate(("left", "right")):
            foot = slow.feet[side]
            np.testing.assert_allclose(truth.foot_force_in_world[i], foot.force_in_world, atol=1e-9)
            np.testing.assert_allclose(truth.cop_in_world[i], foot.cop_in_world, atol=1e-12)
            assert bool(truth.feet_in_contact[i]) == (foot.n_points > 0)
            loaded += int(foot.in_contact)
        allowed = {plant._body_name(b) for b in plant._foot_bodies.values()}
        expect_non_foot = any(b not in allowed for b in slow.bodies_touching_floor)
        assert truth.non_foot_contact == expect_non_foot
        non_foot += int(expect_non_foot)
        assert truth.self_penetration == pytest.approx(slow.self_penetration_max_m, abs=1e-15)
        assert truth.leg_contact == slow.leg_contact
        assert truth.min_leg_distance == pytest.approx(slow.min_leg_distance_m, abs=1e-12)
        np.testing.assert_allclose(truth.p_world_com, slow.p_world_com, atol=1e-12)
        assert truth.base_tilt == pytest.approx(slow.base_tilt, abs=1e-9)
        # Sole frames from MuJoCo's bodies equal Pinocchio's at the measured state.
        pin.framesForwardKinematics(small.model, data, plant.measure().q)
        for i, fid in enumerate(sole_ids):
            np.testing.assert_allclose(truth.T_world_soles[i], data.oMf[fid].homogeneous, atol=1e-9)
    assert loaded > 0 and non_foot > 0  # both cases were exercised


def test_leg_distance_is_sampled_every_period_and_held_between(small):
    period = 7
    plant = MujocoPlant(
        small, options=MujocoPlantOptions(leg_distance_period=period, leg_distance_near=0.0)
    )
    values, exact = [], []
    for truth in _collapse(plant, 40, np.random.default_rng(1)):
        values.append(truth.min_leg_distance)
        exact.append(plant.min_leg_distance())
    for k, (value, true) in enumerate(zip(values, exact, strict=True)):
        computed_at = k - k % period
        assert value == exact[computed_at]  # held since its last computation
        if k % period == 0:
            assert value == true


def test_leg_distance_every_tick_when_near(small):
    plant = MujocoPlant(
        small, options=MujocoPlantOptions(leg_distance_period=50, leg_distance_near=10.0)
    )
    for truth in _collapse(plant, 20, np.random.default_rng(2)):
        assert truth.min_leg_distance == plant.min_leg_distance()


def test_leg_distance_options_validated():
    with pytest.raises(InvalidParameterError, match="leg_distance_period"):
        MujocoPlantOptions(leg_distance_period=0)
    with pytest.raises(InvalidParameterError, match="leg_distance_near"):
        MujocoPlantOptions(leg_distance_near=-1.0)


def test_apply_refuses_non_finite_and_misshaped_torques(small):
    plant = MujocoPlant(small)
    tau = np.zeros(plant.nu)
    tau[3] = math.nan
    with pytest.raises(InvalidParameterError, match="finite"):
        plant.apply(_command(tau))
    with pytest.raises(InvalidParameterError):
        plant.apply(_command(np.zeros(plant.nu + 1)))
    plant.apply(_command(np.zeros(plant.nu).tolist()))  # a list is converted
    assert plant.t == pytest.approx(plant.dt)
