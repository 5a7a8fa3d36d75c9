"""The walking controller inside your own MuJoCo loop (no udewalk plant).

The controller reads only the measured ``(q, v)`` in Pinocchio's conventions
(quaternion ``(x, y, z, w)``, base velocities in the base frame, joints in the
model's order) and returns joint torques; the loop below builds the MuJoCo
model from the robot's URDF, converts the state both ways, and pushes the
trunk sideways with 1.5 N for 0.6 s in the middle of the walk. It prints the
distance walked, the CoM tracking error and the push the UDE estimated.

Run: ``python examples/mujoco_loop.py``.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from udewalk.experiments.walk_tuning import default_tuning
from udewalk.robots import load_robot
from udewalk.walking import WalkingConfig, WalkingController

PUSH_Y, PUSH_START, PUSH_END = 1.5, 2.0, 2.6  # [N], [s], [s]


def main() -> None:
    robot = load_robot("small_humanoid")
    tuning = default_tuning(robot)  # the spec's gait and the CoM gains of a walk
    config = WalkingConfig(
        steps=6, step_length=0.06, gait=tuning.gait, settling_time=tuning.settling_time
    )
    controller = WalkingController(robot, config)

    # MuJoCo: the robot's URDF on a floor, 1 kHz, stiff contacts, a motor per joint.
    spec = mujoco.MjSpec.from_file(str(robot.mujoco_urdf_path))
    spec.option.timestep, spec.option.noslip_iterations = config.dt, 5
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for geom in spec.geoms:  # robot geoms touch the floor only
        geom.contype, geom.conaffinity, geom.solref = 0, 1, [0.005, 1.0]
    spec.worldbody.add_geom(
        type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1], contype=1, conaffinity=0
    ).solref = [0.005, 1.0]
    joints = [robot.model.names[j] for j in range(2, robot.model.njoints)]  # order of v[6:]
    for name in joints:
        spec.add_actuator(target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT).gainprm[0] = 1.0
    model = spec.compile()
    data = mujoco.MjData(model)
    jq = [model.jnt_qposadr[model.joint(n).id] for n in joints]
    jv = [model.jnt_dofadr[model.joint(n).id] for n in joints]
    trunk = model.body(robot.spec.trunk.parent).id

    def measure() -> tuple[np.ndarray, np.ndarray]:
        w, x, y, z = data.qpos[3:7]
        R_world_base = pin.Quaternion(w, x, y, z).toRotationMatrix()
        q = np.concatenate([data.qpos[:3], [x, y, z, w], data.qpos[jq]])
        v = np.concatenate([R_world_base.T @ data.qvel[:3], data.qvel[3:6], data.qvel[jv]])
        return q, v

    q0 = controller.initial_q  # the plan's start pose: put the robot there
    data.qpos[:3], data.qpos[3:7] = q0[:3], [q0[6], *q0[3:6]]
    data.qpos[jq] = q0[7:]
    mujoco.mj_forward(model, data)
    controller.reset(*measure())

    errors, estimates, t = [], [], 0.0
    while t < controller.reference.t_end:
        command = controller.step(t, *measure())
        if not command.ok:
            raise SystemExit(f"whole-body failure at t={t:.3f} s: {command.message}")
        data.ctrl[:] = command.tau
        data.xfrc_applied[trunk, 1] = PUSH_Y if PUSH_START <= t < PUSH_END else 0.0
        mujoco.mj_step(model, data)
        t += config.dt
        status = controller.status
        assert status is not None  # step() sets it
        errors.append(np.linalg.norm(status.p_world_com[:2] - status.sample.p_world_com[:2]))
        if PUSH_END - 0.2 <= t < PUSH_END:
            estimates.append(robot.mass * status.d_hat[1])

    print(
        f"distance_m={data.qpos[0] - q0[0]:.4f} planned_m={(config.steps - 1) * 0.06:.4f} "
        f"base_height_m={data.qpos[2]:.4f} initial_base_height_m={q0[2]:.4f} "
        f"com_error_max_m={max(errors):.3e} push_estimate_n={np.mean(estimates):.3f} "
        f"push_n={PUSH_Y}"
    )


if __name__ == "__main__":
    main()
