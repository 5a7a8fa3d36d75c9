"""Whole-body inverse dynamics on the MuJoCo plant: standing, commanded vs achieved, anti-windup."""

from __future__ import annotations

import math

import numpy as np
import pytest

from udewalk.control import ComController
from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.model import LipmParameters
from udewalk.plants.mujoco_plant import MujocoPlant
from udewalk.plants.push import Push, PushSchedule
from udewalk.robots import load_robot
from udewalk.wholebody.id import (
    InverseDynamicsController,
    InverseDynamicsGains,
    SoleRectangle,
    WholeBodyReference,
    joint_braking_decelerations,
    torso_joints,
)

GRAVITY = 9.81


@pytest.fixture(scope="module")
def small():
    return load_robot("small_humanoid")


def _standing_reference(robot):
    import pinocchio as pin

    com = pin.centerOfMass(robot.model, robot.model.createData(), np.asarray(robot.q0))
    return WholeBodyReference(
        p_world_com=np.array(com),
        T_world_left_foot=robot.frame_placement("left_foot").homogeneous,
        T_world_right_foot=robot.frame_placement("right_foot").homogeneous,
        R_world_trunk=robot.frame_placement("trunk").rotation,
    )


def _controller(robot, kind="ude-sfc", report_achieved=True, posture=None, **kwargs):
    com = ComController.create(
        kind,
        LipmParameters(mass=robot.mass, com_height=robot.com_height),
        settling_time=0.5,
        filter_time_constant=0.005,
        dt=1e-3,
    )
    return InverseDynamicsController(
        robot.make_placo_robot(),
        robot.model,
        com,
        SoleRectangle(robot.foot_length, robot.foot_width),
        robot.q0 if posture is None else posture,
        report_achieved=report_achieved,
        **kwargs,
    )


def _run(robot, controller, pushes, duration):
    plant = MujocoPlant(robot, pushes)
    reference = _standing_reference(robot)
    log = []
    for _ in range(int(round(duration / plant.dt))):
        state = plant.measure()
        cmd = controller.step(state.q, state.v, reference)
        assert cmd.success
        plant.step(cmd.tau)
        log.append((state.t, cmd))
        if plant.fall.fallen:
            break
    return plant, log


def test_quiet_standing(small):
    """No push: the CoM stays put, the feet carry m g, the QP realizes its command."""
    plant, log = _run(small, _controller(small), PushSchedule(), 1.0)
    assert not plant.fall.fallen
    reference = _standing_reference(small)
    com = np.array([c.p_world_com for _, c in log])
    assert np.max(np.linalg.norm(com[:, :2] - reference.p_world_com[:2], axis=1)) < 1e-3
    gt = plant.ground_truth()
    assert set(gt.bodies_touching_floor) == {"left_foot_link", "right_foot_link"}
    weight = sum(f.force_in_world[2] for f in gt.feet.values())
    np.testing.assert_allclose(weight, small.mass * GRAVITY, rtol=0.01)
    # At rest the centre of pressure of both feet is under the CoM (MuJoCo's own CoM).
    cop = sum(f.force_in_world[2] * f.cop_in_world for f in gt.feet.values()) / weight
    np.testing.assert_allclose(cop[:2], gt.p_world_com[:2], atol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(gt.v_world_com), 0.0, atol=1e-3)
    assert gt.base_tilt < 0.01
    assert gt.self_contacts == () and gt.min_leg_distance_m > 0.0
    late = [c for t, c in log if t > 0.5]
    for cmd in late:
        np.testing.assert_allclose(
            cmd.a_world_com_achieved[:2], cmd.a_world_com_commanded[:2], atol=1e-3
        )
        assert abs(small.mass * cmd.com.d_hat).max() < 0.05  # [N], vs m g = 43 N


def test_sustained_push_is_estimated_and_rejected(small):
    """1.5 N lateral for 1 s (30 N on Talos, scaled by mass): m d_hat -> F, no CoM offset."""
    force = np.array([0.0, 1.5, 0.0])
    pushes = PushSchedule.of([Push(force, 0.2, 1.0)])
    _, log = _run(small, _controller(small), pushes, 1.2)
    steady = [c for t, c in log if 0.9 < t < 1.2]
    estimate = small.mass * np.mean([c.com.d_hat for c in steady], axis=0)
    np.testing.assert_allclose(estimate, force[:2], atol=0.1 * np.linalg.norm(force))
    offset = np.mean([c.p_world_com[1] for c in steady]) - _standing_reference(small).p_world_com[1]
    assert abs(offset) < 1e-4


def test_anti_windup_keeps_the_estimate_near_the_push(small):
    """A push that drives the CoP to the sole edge: the UDE stays near F when told the
    achieved acceleration, and winds up when told the (unrealized) command."""
    force = 10.0  # [N] for 0.1 s forward: the ZMP of the command leaves the support
    pushes = PushSchedule.of([Push(np.array([force, 0.0, 0.0]), 0.2, 0.1)])
    peaks = {}
    for report in (True, False):
        _, log = _run(small, _controller(small, report_achieved=report), pushes, 0.5)
        during = [c for t, c in log if 0.2 <= t < 0.3]
        if report:
            clipped = [
                not np.allclose(c.a_world_com_commanded[:2], c.com.acceleration) for c in during
            ]
            assert np.mean(clipped) > 0.5  # the command was saturated most of the push
            end = small.mass * during[-1].com.d_hat[0]
            np.testing.assert_allclose(end, force, rtol=0.1)
        peaks[report] = max(abs(small.mass * c.com.d_hat[0]) for t, c in log)
    assert peaks[True] < 1.2 * force
    assert peaks[False] > 3.0 * force


def test_reference_and_gains_validation(small):
    T = np.eye(4)
    with pytest.raises(InvalidParameterError, match="support"):
        WholeBodyReference(np.zeros(3), T, T, support="both")  # type: ignore[arg-type]
    with pytest.raises(ShapeError, match="p_world_com"):
        WholeBodyReference(np.zeros(2), T, T)
    with pytest.raises(InvalidParameterError, match="cop_scale"):
        InverseDynamicsGains(cop_scale=1.5)
    with pytest.raises(InvalidParameterError, match="length"):
        SoleRectangle.inside(0.1, 0.05, offset=(0.06, 0.0))
    np.testing.assert_allclose(
        [SoleRectangle.inside(0.2, 0.1, (0.01, -0.02)).length], [0.18], rtol=1e-12
    )


def _pendulum_model(mass, length, inertia_yy, effort):
    """A free flyer carrying one revolute joint (axis y) and a body at ``length`` along x."""
    import pinocchio as pin

    model = pin.Model()
    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    model.appendBodyToJoint(base, pin.Inertia.FromBox(10.0, 0.2, 0.2, 0.2), pin.SE3.Identity())
    joint = model.addJoint(base, pin.JointModelRY(), pin.SE3.Identity(), "hinge")
    body = pin.Inertia(mass, np.array([length, 0.0, 0.0]), np.diag([1e-3, inertia_yy, 1e-3]))
    model.appendBodyToJoint(joint, body, pin.SE3.Identity())
    model.effortLimit[6] = effort
    return model


def test_joint_braking_deceleration_is_the_torque_limited_acceleration():
    """a = tau_max / (m l^2 + I_yy) about the hinge, capped at 2 delta / dt^2."""
    import pinocchio as pin

    model = _pendulum_model(mass=2.0, length=0.3, inertia_yy=0.02, effort=10.0)
    q = pin.neutral(model)
    expected = 10.0 / (2.0 * 0.3**2 + 0.02)  # 50 rad/s^2
    np.testing.assert_allclose(joint_braking_decelerations(model, q), [expected], rtol=1e-12)
    np.testing.assert_allclose(
        joint_braking_decelerations(model, q, ratio=0.5), [0.5 * expected], rtol=1e-12
    )
    # A light link: the discretisation cap 2 delta / dt^2 (1000 rad/s^2 for 0.5 mrad).
    light = _pendulum_model(mass=0.01, length=0.05, inertia_yy=1e-6, effort=10.0)
    np.testing.assert_allclose(
        joint_braking_decelerations(light, pin.neutral(light), dt=1e-3, overshoot=5e-4),
        [1000.0],
        rtol=1e-12,
    )
    with pytest.raises(InvalidParameterError, match="ratio"):
        joint_braking_decelerations(model, q, ratio=0.0)


def test_torso_joints_are_those_carrying_several_limbs(small):
    g1 = load_robot("g1")
    assert torso_joints(g1.model) == {"waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint"}
    assert torso_joints(small.model) == set()  # the arms hang from the torso link itself


def _elbow_pushed_past_its_limit(robot, joint_limits):
    """Stand with the posture task pulling the left elbow 0.5 rad past its upper limit
    (0); return the largest elbow angle MuJoCo reached."""
    k = robot.joint_names.index("left_elbow_joint")
    posture = np.array(robot.q0)
    posture[7 + k] = robot.position_upper[k] + 0.5
    controller = _controller(
        robot, posture=posture, gains=InverseDynamicsGains(joint_limits=joint_limits)
    )
    plant = MujocoPlant(robot)
    reference = _standing_reference(robot)
    peak = -np.inf
    for _ in range(600):
        state = plant.measure()
        command = controller.step(state.q, state.v, reference)
        assert command.success
        plant.step(command.tau)
        peak = max(peak, float(plant.measure().q[7 + k]))
    assert not plant.fall.fallen
    return peak - robot.position_upper[k]


def test_joint_limits_hold_a_joint_driven_past_its_limit(small):
    """With the QP's joint limits the elbow stops within the braking constraint's
    one-tick overshoot (2 mrad by default; 1.2 mrad here); without them only
    MuJoCo's soft joint limit stops it (20 mrad past)."""
    overshoot = InverseDynamicsGains().joint_limit_overshoot
    assert _elbow_pushed_past_its_limit(small, joint_limits=True) <= overshoot
    assert _elbow_pushed_past_its_limit(small, joint_limits=False) > 5 * overshoot


def test_infeasible_velocity_limit_is_named(small):
    """The elbow at 5 v_max, to be braked back under v_max within a tick (a braking
    deceleration of 1e7 rad/s^2, 24000 needed, also at the fallback's softer braking)
    with a 0.01 N m torque limit: relaxing the velocity limits (or the torques) solves
    it; the failure names the velocity limits."""
    controller = _controller(small)
    k = small.joint_names.index("left_elbow_joint")
    v = np.zeros(small.nv)
    v[6 + k] = 5.0 * small.velocity_limit[k]
    controller.joint_braking[k] = 1e7
    controller.solver.set_torque_limit("left_elbow_joint", 0.01)
    command = controller.step(small.q0, v, _standing_reference(small))
    assert not command.success
    assert command.failure is not None
    assert command.failure.constraint_group == "joint_velocity"
    assert "joint_velocity constraints" in str(command.failure)
    assert "torque" in str(command.failure)  # relaxing the torque limit alone also works
    # The relaxations were undone: the same state with a sane torque limit solves.
    controller.solver.set_torque_limit("left_elbow_joint", float(small.effort_limit[k]))
    assert controller.step(small.q0, v, _standing_reference(small)).success


def test_velocity_bound_brakes_a_joint_past_its_limit_at_its_braking_deceleration(small):
    """The bound of the next tick's velocity: v_max, or |v| - a dt for a joint already
    faster; |v| + a dt for a joint past a position limit (PlaCo pushes it back at a)."""
    controller = _controller(small)
    dt, a = controller.dt, controller.joint_braking
    v_max = controller.velocity_limit
    k = small.joint_names.index("left_elbow_joint")
    j = small.joint_names.index("left_knee_joint")
    q = np.array(small.q0)
    v = np.zeros(small.nv)
    v[6 + k] = -3.0 * v_max[k]
    q[7 + j] = small.position_lower[j] - 0.01  # knee past its lower limit, returning
    v[6 + j] = 0.9 * v_max[j]
    controller.step(q, v, _standing_reference(small))
    bound = np.asarray(controller.robot.model.velocityLimit)[controller._placo_v_idx]
    np.testing.assert_allclose(bound[k], 3.0 * v_max[k] - a[k] * dt, rtol=1e-12)
    np.testing.assert_allclose(bound[j], 0.9 * v_max[j] + a[j] * dt, rtol=1e-12)
    others = np.ones(len(bound), dtype=bool)
    others[[k, j]] = False
    np.testing.assert_allclose(bound[others], v_max[others], rtol=1e-12)


def test_infeasible_position_limit_is_named_and_raised(small):
    """The elbow 0.05 rad past its upper limit, with PlaCo's rule to accelerate it back
    at 4e6 rad/s^2 (62500 at the fallback's softest braking) and a 0.1 N m torque
    limit: the position limits make it infeasible (relaxing the torque limit also
    solves it); ``raise_on_failure`` raises it."""
    from udewalk.errors import QpInfeasibleError, SolverError

    controller = _controller(small, raise_on_failure=True)
    k = small.joint_names.index("left_elbow_joint")
    q = np.array(small.q0)
    q[7 + k] = small.position_upper[k] + 0.05
    v = np.zeros(small.nv)
    controller.joint_braking[k] = 4e6
    controller.solver.set_qdd_safe("left_elbow_joint", 4e6)
    controller.solver.set_torque_limit("left_elbow_joint", 0.1)
    with pytest.raises(QpInfeasibleError, match="joint_position constraints") as info:
        controller.step(q, v, _standing_reference(small))
    assert info.value.constraint_group == "joint_position"
    assert "torque" in str(info.value)
    assert isinstance(info.value, SolverError)
    # With the default braking (what the torque can give) the same state is feasible.
    assert _controller(small).step(q, v, _standing_reference(small)).success


def _placo_rows_only(controller):
    """The controller with PlaCo's own braking rows (no per-tick relaxation)."""
    controller._set_position_limits = lambda rq, rv, braking=None: None
    return controller


def test_joint_returning_beyond_the_other_limits_envelope_solves(small):
    """The elbow 0.01 rad past its lower limit, returning at 150 rad/s toward its upper
    limit 2.41 rad away, whose braking envelope is sqrt(2 a d) = 120 rad/s (G1's ankle
    roll in an 80 N lateral push): PlaCo's rows ask for qdd >= a and v' <= 120 rad/s at
    once, infeasible whatever the torques. With the upper row relaxed to braking at
    ``a`` it solves: the elbow accelerates back at a, its next-tick velocity within
    the velocity bound |v| + a dt."""
    from udewalk.errors import QpInfeasibleError

    k = small.joint_names.index("left_elbow_joint")
    q = np.array(small.q0)
    q[7 + k] = small.position_lower[k] - 0.01
    v = np.zeros(small.nv)
    v[6 + k] = 150.0
    reference = _standing_reference(small)
    old = _placo_rows_only(_controller(small, raise_on_failure=True))
    a, dt = old.joint_braking[k], old.dt
    assert math.sqrt(2.0 * a * (small.position_upper[k] - q[7 + k])) < v[6 + k] - 10.0
    with pytest.raises(QpInfeasibleError) as info:
        old.step(q, v, reference)
    assert info.value.constraint_group == "joint_position"

    controller = _controller(small, raise_on_failure=True)
    command = controller.step(q, v, reference)
    assert command.limits_relaxed and command.braking_scale == 1.0
    v_next = v[6 + k] + dt * command.qdd[6 + k]
    bound = np.asarray(controller.robot.model.velocityLimit)[controller._placo_v_idx][k]
    np.testing.assert_allclose(bound, v[6 + k] + a * dt, rtol=1e-12)
    assert v_next <= bound * (1.0 + 1e-9)
    assert v_next >= v[6 + k] + a * dt - 1e-6  # PlaCo's rule past a limit: back at >= a
    # The limits PlaCo reads are the URDF's again after the solve.
    upper = np.asarray(controller.robot.model.upperPositionLimit)[controller._placo_q_idx]
    np.testing.assert_array_equal(upper, controller._placo_upper)


def test_joint_beyond_its_braking_envelope_is_asked_for_its_braking_deceleration(small):
    """The elbow 10 urad below its upper limit at 0.9 v_max: PlaCo's row asks for
    v' <= sqrt(2 a d) = 0.24 rad/s, a deceleration of 5155 rad/s^2 with a = 3000.
    The torques give it, so the QP keeps PlaCo's rows; the relaxed row would be
    v' <= v - a dt (the braking of a joint past its limit), the other joints' and
    the other side's rows unchanged."""
    k = small.joint_names.index("left_elbow_joint")
    q = np.array(small.q0)
    q[7 + k] = small.position_upper[k] - 1e-5
    v = np.zeros(small.nv)
    v[6 + k] = 0.9 * small.velocity_limit[k]
    reference = _standing_reference(small)
    old = _placo_rows_only(_controller(small))
    a, dt = old.joint_braking[k], old.dt
    envelope = math.sqrt(2.0 * a * 1e-5)
    assert (v[6 + k] - envelope) / dt > 1.5 * a
    old_next = v[6 + k] + dt * old.step(q, v, reference).qdd[6 + k]
    np.testing.assert_allclose(old_next, envelope, rtol=1e-6)

    controller = _controller(small)
    rq = np.empty(controller.robot.model.nq)
    rv = np.empty(controller.robot.model.nv)
    rq[:7], rv[:6] = q[:7], v[:6]
    rq[controller._placo_q_idx] = q[controller._model_q_idx]
    rv[controller._placo_v_idx] = v[controller._model_v_idx]
    controller._set_position_limits(rq, rv)
    upper = np.asarray(controller.robot.model.upperPositionLimit)[controller._placo_q_idx]
    lower = np.asarray(controller.robot.model.lowerPositionLimit)[controller._placo_q_idx]
    reach = (v[6 + k] - a * dt) ** 2 / (2.0 * a)
    np.testing.assert_allclose(upper[k], q[7 + k] + reach, rtol=1e-12)
    others = np.ones(len(upper), dtype=bool)
    others[k] = False
    np.testing.assert_array_equal(upper[others], controller._placo_upper[others])
    np.testing.assert_array_equal(lower, controller._placo_lower)
    controller._restore_position_limits()

    command = controller.step(q, v, reference)
    assert not command.limits_relaxed
    np.testing.assert_allclose(v[6 + k] + dt * command.qdd[6 + k], envelope, rtol=1e-6)


def test_braking_the_torques_cannot_give_falls_back_to_softer_braking(small):
    """The elbow 0.05 rad past its upper limit, to be accelerated back at 1e5 rad/s^2
    with a 0.1 N m torque limit: infeasible at that braking and at a quarter of it, it
    solves at 1/16 (6250 rad/s^2), the elbow pushed back at least that hard; the next
    tick's rows are the nominal ones again."""
    k = small.joint_names.index("left_elbow_joint")
    q = np.array(small.q0)
    q[7 + k] = small.position_upper[k] + 0.05
    v = np.zeros(small.nv)
    controller = _controller(small)
    controller.joint_braking[k] = 1e5
    controller.solver.set_qdd_safe("left_elbow_joint", 1e5)
    controller.solver.set_torque_limit("left_elbow_joint", 0.1)
    command = controller.step(q, v, _standing_reference(small))
    assert command.success and command.limits_relaxed
    assert command.braking_scale == 0.0625
    assert command.qdd[6 + k] <= -0.0625 * 1e5 * (1.0 - 1e-9)
    assert abs(command.tau[k]) <= 0.1 * (1.0 + 1e-9)
    bound = np.asarray(controller.robot.model.velocityLimit)[controller._placo_v_idx][k]
    np.testing.assert_allclose(bound, 1e5 * controller.dt, rtol=1e-12)  # |v| + a dt
    # A feasible tick keeps the nominal braking.
    quiet = controller.step(small.q0, np.zeros(small.nv), _standing_reference(small))
    assert not quiet.limits_relaxed and quiet.braking_scale == 1.0


def _elbow_swing_peak_velocity(robot, velocity_limits):
    """Stand with the posture task swinging the left elbow over 2 rad (kp = 400):
    return the largest |elbow velocity| MuJoCo reached and the elbow's v_max."""
    k = robot.joint_names.index("left_elbow_joint")
    posture = np.array(robot.q0)
    posture[7 + k] = robot.position_lower[k] + 0.1
    gains = InverseDynamicsGains(velocity_limits=velocity_limits, posture_kp=400.0)
    controller = _controller(robot, posture=posture, gains=gains)
    plant = MujocoPlant(robot)
    reference = _standing_reference(robot)
    peak = 0.0
    for _ in range(500):
        state = plant.measure()
        command = controller.step(state.q, state.v, reference)
        assert command.success
        plant.step(command.tau)
        peak = max(peak, abs(float(plant.measure().v[6 + k])))
    assert not plant.fall.fallen
    return peak, float(robot.velocity_limit[k])


def test_velocity_limits_hold_a_fast_joint(small):
    """The elbow swung by a stiff posture task: with the velocity limits it stays within
    0.5 % of v_max in MuJoCo; without them it passes it."""
    peak, v_max = _elbow_swing_peak_velocity(small, velocity_limits=True)
    assert peak <= 1.005 * v_max
    peak_free, _ = _elbow_swing_peak_velocity(small, velocity_limits=False)
    assert peak_free > 1.1 * v_max


def _rigid_com_acceleration(model, q, v, tau, external=None):
    """CoM acceleration [m/s^2] of Pinocchio's constraint dynamics with both soles
    welded (6D contacts), joint torques ``tau`` and an optional generalized force."""
    import pinocchio as pin

    data = model.createData()
    contacts = []
    for side in ("left", "right"):
        frame = model.frames[model.getFrameId(f"{side}_foot")]
        contacts.append(
            pin.RigidConstraintModel(
                pin.ContactType.CONTACT_6D, model, frame.parentJoint, frame.placement, pin.LOCAL
            )
        )
    contact_datas = [c.createData() for c in contacts]
    tau_full = np.zeros(model.nv)
    tau_full[6:] = tau
    if external is not None:
        tau_full += external
    pin.initConstraintDynamics(model, data, contacts)
    ddq = pin.constraintDynamics(
        model, data, q, v, tau_full, contacts, contact_datas, pin.ProximalSettings(1e-12, 1e-12, 20)
    )
    pin.centerOfMass(model, data, q, v, ddq)
    return data.acom[0].copy()


def test_predicted_com_acceleration_is_what_its_torques_produce(small):
    """The QP's CoM acceleration J qdd + Jdot v for a lateral command equals the rigid-body
    response (both soles welded) to the QP's torques: the ID's prediction is not biased.

    The residual push-estimate bias (Talos: m d_hat = 31.6 N under a 30 N push) is the
    push's own effect at fixed torques: a force on the pelvis also changes the contact
    forces, so it moves the CoM like a larger force on the CoM (checked here: the push's
    CoM effect differs from F / m)."""
    import pinocchio as pin

    from udewalk.control import ComCommand

    controller = _controller(small)
    q, v = np.array(small.q0), np.zeros(small.nv)
    a_cmd = np.array([0.0, -0.3])  # [m/s^2]
    zero = np.zeros(2)
    command = ComCommand(nu=a_cmd, acceleration=a_cmd, zmp=zero, ankle_torque=zero, d_hat=zero)
    result = controller.solve(q, v, _standing_reference(small), command)
    assert result.success
    np.testing.assert_allclose(result.a_world_com_achieved[:2], a_cmd, atol=0.01)
    rigid = _rigid_com_acceleration(small.model, q, v, result.tau)
    np.testing.assert_allclose(rigid, result.a_world_com_achieved, atol=0.01 * 0.3)
    # A lateral push on the torso frame at the same torques: the CoM's response is
    # not F / m (the contact forces change with it).
    force = np.array([0.0, 1.5, 0.0])
    data = small.model.createData()
    pin.computeJointJacobians(small.model, data, q)
    pin.updateFramePlacements(small.model, data)
    J = pin.getFrameJacobian(
        small.model, data, small.model.getFrameId("trunk"), pin.LOCAL_WORLD_ALIGNED
    )
    pushed = _rigid_com_acceleration(small.model, q, v, result.tau, J[:3].T @ force)
    effect = small.mass * (pushed - rigid)[1]
    assert abs(effect - force[1]) > 0.01 * force[1]


def test_measured_state_is_checked_whatever_its_form(small):
    """q, v as float vectors, lists or long doubles give one CoM; NaN, inf, shape refused."""
    controller = _controller(small)
    q0, v0 = np.asarray(small.q0, dtype=float), np.zeros(small.model.nv)
    p_com, v_com = controller._load_state(q0, v0)
    for q, v in ((q0.tolist(), v0.tolist()), (q0.astype(np.longdouble), v0[::-1][::-1])):
        p, v_c = controller._load_state(q, v)
        np.testing.assert_array_equal(p, p_com)
        np.testing.assert_array_equal(v_c, v_com)
    bad_q = q0.copy()
    bad_q[9] = math.nan
    with pytest.raises(InvalidParameterError, match="q.*finite"):
        controller._load_state(bad_q, v0)
    bad_v = v0.copy()
    bad_v[3] = math.inf
    with pytest.raises(InvalidParameterError, match="v.*finite"):
        controller._load_state(q0, bad_v)
    huge = np.full(small.model.nv, 1e308)  # finite entries whose sum overflows: accepted
    with np.errstate(over="ignore"):
        controller._load_state(q0, huge)
    with pytest.raises(ShapeError, match="v"):
        controller._load_state(q0, v0[:-1])


def test_ground_height_and_support_polygon_follow_the_held_soles(small):
    """lipm_omega2 and the support polygon are those of the soles held in the current support."""
    controller = _controller(small)
    controller._load_state(np.asarray(small.q0, dtype=float), np.zeros(small.model.nv))
    p_com = np.array([0.0, 0.0, 0.4])
    controller._set_support("double")
    z_left = float(controller._stance_targets["left"][2, 3])
    z_right = float(controller._stance_targets["right"][2, 3])
    assert controller.lipm_omega2(p_com) == GRAVITY / (0.4 - (z_left + z_right) / 2.0)
    both = controller._support_polygon(("left", "right"))
    assert controller._support_polygon(("left", "right")) is both  # cached
    controller._set_support("right")
    assert controller.lipm_omega2(p_com) == GRAVITY / (0.4 - z_right)
    right = controller._support_polygon(("right",))
    assert right is not both
    sole_y = float(controller._stance_targets["right"][1, 3])
    np.testing.assert_allclose(right.vertices[:, 1].mean(), sole_y, atol=1e-12)
    assert not controller._stance_targets["right"].flags.writeable
