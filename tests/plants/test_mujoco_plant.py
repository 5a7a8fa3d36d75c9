"""MuJoCo plant: conventions cross-checked against Pinocchio, pushes, ground truth, falls."""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.plants.mujoco_plant import FallCriteria, MujocoPlant, MujocoPlantOptions
from udewalk.plants.push import Push, PushSchedule
from udewalk.robots import load_robot


@pytest.fixture(scope="module")
def small():
    return load_robot("small_humanoid")


@pytest.fixture(scope="module")
def small_plant(small):
    return MujocoPlant(small)


def _random_state(robot, rng):
    """A state with a tilted, turned base (all quaternion components non-zero)."""
    q = np.array(robot.q0, dtype=float)
    q[:3] += rng.uniform(-0.3, 0.3, 3)
    quat = pin.Quaternion(pin.rpy.rpyToMatrix(0.4, -0.3, 1.1))
    q[3:7] = quat.coeffs()  # (x, y, z, w)
    lo, hi = robot.position_lower, robot.position_upper
    q[7:] = lo + rng.uniform(0.2, 0.8, lo.size) * (hi - lo)
    v = rng.normal(0.0, 1.0, robot.nv)
    return q, v


def _mujoco_com(plant):
    """CoM and CoM velocity from MuJoCo's own subtree quantities."""
    mujoco.mj_forward(plant.model, plant.data)
    mujoco.mj_subtreeVel(plant.model, plant.data)
    root = plant.model.body("world").id
    return plant.data.subtree_com[root].copy(), plant.data.subtree_linvel[root].copy()


def test_mass_matches_pinocchio(small, small_plant):
    np.testing.assert_allclose(
        small_plant.model.body_mass.sum(), pin.computeTotalMass(small.model), rtol=1e-9
    )


def test_state_round_trip(small, small_plant):
    q, v = _random_state(small, np.random.default_rng(0))
    small_plant.set_state(q, v)
    state = small_plant.measure()
    np.testing.assert_allclose(state.q, q, atol=1e-12)
    np.testing.assert_allclose(state.v, v, atol=1e-12)


def test_com_and_com_velocity_match_mujoco_subtree(small, small_plant):
    """Pinocchio on the converted (q, v) gives MuJoCo's own CoM and CoM velocity.

    A swapped quaternion order or a base velocity in the wrong frame moves both.
    """
    rng = np.random.default_rng(1)
    for _ in range(3):
        q, v = _random_state(small, rng)
        small_plant.set_state(q, v)
        p_mj, v_mj = _mujoco_com(small_plant)
        com = small_plant.measure_com()
        np.testing.assert_allclose(com.p_world_com, p_mj, atol=1e-9)
        np.testing.assert_allclose(com.v_world_com, v_mj, atol=1e-9)


def test_base_velocity_frames(small, small_plant):
    """MuJoCo's free joint: linear velocity in world, angular in the base frame."""
    q, v = _random_state(small, np.random.default_rng(2))
    small_plant.set_state(q, v)
    R_world_base = pin.Quaternion(q[3:7]).toRotationMatrix()
    qvel = small_plant.data.qvel
    np.testing.assert_allclose(qvel[0:3], R_world_base @ v[0:3], atol=1e-12)
    np.testing.assert_allclose(qvel[3:6], v[3:6], atol=1e-12)
    np.testing.assert_allclose(small_plant.data.qpos[3:7], [q[6], q[3], q[4], q[5]], atol=1e-12)


def test_foot_bodies_at_pinocchio_frames(small, small_plant):
    q, v = _random_state(small, np.random.default_rng(3))
    small_plant.set_state(q, v)
    data = small.model.createData()
    pin.framesForwardKinematics(small.model, data, q)
    for frame in ("left_foot", "right_foot"):
        f = small.model.frames[small.model.getFrameId(frame)]
        body = small.model.names[f.parentJoint]
        bid = mujoco.mj_name2id(small_plant.model, mujoco.mjtObj.mjOBJ_JOINT, body)
        xpos = small_plant.data.xpos[small_plant.model.jnt_bodyid[bid]]
        np.testing.assert_allclose(xpos, data.oMi[f.parentJoint].translation, atol=1e-9)


def test_torque_limits_follow_the_urdf_in_pinocchio_order(small, small_plant):
    np.testing.assert_allclose(small_plant.tau_limit, small.effort_limit)


def test_push_applies_force_and_moment_about_the_com(small):
    """Zero gravity: one push step changes the centroidal momentum by (F, (p - c) x F) dt."""
    force = np.array([3.0, -2.0, 1.0])
    point = np.array([0.02, 0.05, 0.04])
    plant = MujocoPlant(small, PushSchedule.of([Push(force, 0.0, 0.01, "trunk", point)]))
    plant.model.opt.gravity[:] = 0.0
    q = np.array(small.q0, dtype=float)
    q[2] += 0.5  # in the air: no contact
    plant.set_state(q, np.zeros(small.nv))
    model, data = small.model, small.model.createData()
    pin.framesForwardKinematics(model, data, q)
    p_point = data.oMf[model.getFrameId("trunk")].act(point)
    c = pin.centerOfMass(model, data, q)
    plant.step(np.zeros(plant.nu))
    state = plant.measure()
    h = pin.computeCentroidalMomentum(model, data, state.q, state.v)
    dt = plant.dt
    # One semi-implicit Euler step: exact up to O(dt) changes of the CoM Jacobian.
    np.testing.assert_allclose(h.linear, force * dt, rtol=1e-3, atol=1e-12)
    np.testing.assert_allclose(h.angular, np.cross(p_point - c, force) * dt, rtol=1e-3, atol=1e-9)
    np.testing.assert_allclose(plant.ground_truth().push_force_in_world, force)


def test_unactuated_robot_falls_and_the_fall_is_recorded(small):
    plant = MujocoPlant(small)
    for _ in range(3000):
        plant.step(np.zeros(plant.nu))
        if plant.fall.fallen:
            break
    assert plant.fall.fallen
    assert 0.0 < plant.fall.t < 3.0
    assert plant.fall.reason
    # The status is kept, with the time of the fall, after further steps.
    t_fall = plant.fall.t
    plant.step(np.zeros(plant.nu))
    assert plant.fall.t == t_fall


def test_diverged_simulation_is_a_fall(small):
    """MuJoCo's bad-acceleration warning, or a NaN/inf velocity, ends the run as a fall."""
    plant = MujocoPlant(small)
    plant._update_fall(0.001)
    assert not plant.fall.fallen  # at rest: finite, no warning
    plant.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number = 1
    plant._update_fall(0.002)
    assert plant.fall.fallen and "diverged" in plant.fall.reason and plant.fall.t == 0.002
    for bad in (np.nan, np.inf):
        plant = MujocoPlant(small)
        plant.data.qvel[7] = bad
        plant._update_fall(0.003)
        assert plant.fall.fallen and "diverged" in plant.fall.reason
    # A new MjData (``plant.data`` replaced) is the one whose warnings are read.
    plant = MujocoPlant(small)
    plant._update_fall(0.001)
    plant.data = mujoco.MjData(plant.model)
    plant.reset()
    plant.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number = 2
    plant._update_fall(0.004)
    assert plant.fall.fallen and "diverged" in plant.fall.reason


def test_ground_truth_at_rest_names_the_feet(small):
    plant = MujocoPlant(small)
    for _ in range(5):
        plant.step(np.zeros(plant.nu))
    gt = plant.ground_truth()
    assert set(gt.bodies_touching_floor) == {"left_foot_link", "right_foot_link"}
    for foot in gt.feet.values():
        assert foot.in_contact
        assert foot.n_points >= 2


def test_contact_time_constant_reaches_every_contact(small):
    """Floor and robot geoms carry the option's solref, so every contact pair has it."""
    plant = MujocoPlant(small, options=MujocoPlantOptions(contact_time_constant=0.004))
    np.testing.assert_allclose(
        plant.model.geom_solref, np.tile([0.004, 1.0], (plant.model.ngeom, 1))
    )
    for _ in range(5):
        plant.step(np.zeros(plant.nu))
    assert plant.data.ncon > 0
    solref = plant.data.contact.solref[: plant.data.ncon]
    np.testing.assert_allclose(solref, np.tile([0.004, 1.0], (plant.data.ncon, 1)))


def test_bad_inputs(small, small_plant):
    with pytest.raises(ShapeError, match="tau"):
        small_plant.step(np.zeros(small_plant.nu + 1))
    with pytest.raises(InvalidParameterError, match="base_height_ratio"):
        FallCriteria(base_height_ratio=1.5)
    with pytest.raises(InvalidParameterError, match="noslip_iterations"):
        MujocoPlantOptions(noslip_iterations=-1)
    with pytest.raises(InvalidParameterError, match="contact_time_constant=0.001: must be at"):
        MujocoPlantOptions(contact_time_constant=0.001)  # MuJoCo needs >= 2 dt
    with pytest.raises(InvalidParameterError, match="no_such_body"):
        MujocoPlant(small, PushSchedule.of([Push(np.ones(3), 0.0, 0.1, "no_such_body")]))


@pytest.mark.slow
def test_talos_mass_and_conventions():
    talos = load_robot("talos")
    plant = MujocoPlant(talos)
    np.testing.assert_allclose(plant.model.body_mass.sum(), talos.mass, rtol=1e-9)
    np.testing.assert_allclose(talos.mass, 90.27, atol=0.01)
    assert (plant.model.nq, plant.model.nv) == (39, 38)
    q, v = _random_state(talos, np.random.default_rng(4))
    plant.set_state(q, v)
    p_mj, v_mj = _mujoco_com(plant)
    com = plant.measure_com()
    np.testing.assert_allclose(com.p_world_com, p_mj, atol=1e-9)
    np.testing.assert_allclose(com.v_world_com, v_mj, atol=1e-9)


def _legs_driven_together(robot, self_collisions):
    """Zero gravity, base held in the air: both hip rolls pushed inward for 0.3 s.

    Returns the ground truth of every tick.
    """
    plant = MujocoPlant(robot, options=MujocoPlantOptions(self_collisions=self_collisions))
    plant.model.opt.gravity[:] = 0.0
    q = np.array(robot.q0, dtype=float)
    q[2] += 0.3
    plant.set_state(q, np.zeros(robot.nv))
    tau = np.zeros(plant.nu)
    # Negative left / positive right hip roll moves the legs toward each other.
    tau[robot.joint_names.index("left_hip_roll_joint")] = -2.0
    tau[robot.joint_names.index("right_hip_roll_joint")] = 2.0
    truths = []
    for _ in range(300):
        plant.step(tau)
        truths.append(plant.ground_truth())
    return truths


def test_legs_driven_into_each_other_are_stopped_and_reported(small):
    """With self-collisions (the default) the legs stop where they meet and the contact
    is reported leg-leg with its penetration; without, they pass through each other."""
    assert MujocoPlantOptions().self_collisions
    on = _legs_driven_together(small, self_collisions=True)
    touching = [gt for gt in on if gt.self_contacts]
    assert touching
    first = touching[0]
    assert first.leg_contact
    for a, b in first.self_contacts:
        assert {small_plant_limb(a), small_plant_limb(b)} == {"left", "right"}
    deepest = max(gt.self_penetration_max_m for gt in on)
    assert 0.0 < deepest < 0.005  # [m] soft contact, a few mm at most
    assert min(gt.min_leg_distance_m for gt in on) > -0.005
    off = _legs_driven_together(small, self_collisions=False)
    assert not any(gt.self_contacts for gt in off)
    assert min(gt.min_leg_distance_m for gt in off) < -0.03


def small_plant_limb(body):
    return "left" if body.startswith("left_") else "right" if body.startswith("right_") else ""


def test_crossed_legs_penetration_matches_the_leg_distance(small):
    """Thighs placed 39 mm into each other: the contact's depth and the distance query
    (two independent MuJoCo paths) agree, and the thighs are named."""
    plant = MujocoPlant(small)
    q = np.array(small.q0, dtype=float)
    q[2] += 0.3
    q[7 + small.joint_names.index("left_hip_roll_joint")] = -0.4
    q[7 + small.joint_names.index("right_hip_roll_joint")] = 0.4
    plant.set_state(q, np.zeros(small.nv))  # runs mj_forward: contacts of this pose
    gt = plant.ground_truth()
    assert gt.leg_contact
    assert ("left_thigh_link", "right_thigh_link") in gt.self_contacts
    assert gt.self_penetration_max_m > 0.03
    np.testing.assert_allclose(-gt.min_leg_distance_m, gt.self_penetration_max_m, atol=1e-6)


def test_collision_groups(small, small_plant):
    """Legs and arms are limbs; the torso (carrying several limbs) is in none."""
    limbs = small_plant.limb_of_body
    assert limbs["left_thigh_link"] == "left" and limbs["right_shin_link"] == "right"
    assert limbs["left_forearm_link"] == "upper"
    assert "torso" not in limbs
    assert small_plant.excluded_body_pairs == ()  # nothing overlaps at the start posture


def test_ground_truth_com_and_base(small, small_plant):
    """CoM from MuJoCo's subtree matches Pinocchio; base height and tilt of a known pose."""
    q, v = _random_state(small, np.random.default_rng(5))
    tilt = 0.3
    q[3:7] = pin.Quaternion(
        pin.rpy.rpyToMatrix(0.0, 0.0, 0.7) @ pin.utils.rotate("x", tilt)
    ).coeffs()
    small_plant.set_state(q, v)
    gt = small_plant.ground_truth()
    com = small_plant.measure_com()
    np.testing.assert_allclose(gt.p_world_com, com.p_world_com, atol=1e-9)
    np.testing.assert_allclose(gt.v_world_com, com.v_world_com, atol=1e-9)
    np.testing.assert_allclose(gt.base_height, q[2], atol=1e-12)
    np.testing.assert_allclose(gt.base_tilt, tilt, atol=1e-9)
