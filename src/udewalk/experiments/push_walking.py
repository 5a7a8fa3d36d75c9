"""The rigid-body walk plant: MuJoCo driven by whole-body inverse dynamics.

``udewalk walk --plant mujoco`` and ``udewalk push --phase walking`` run the
walking loop of :mod:`udewalk.experiments.walk` on this plant: every tick the
loop's CoM controller command and the reference sample (CoM, soles, trunk,
support phase) go to :meth:`InverseDynamicsController.solve`, whose torques
MuJoCo integrates with the pushes applied. The support of the QP follows the
plan's phases: the swing sole's contact is removed at lift-off and added back
at touchdown, where the sole is then held.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

from udewalk.control import ComCommand
from udewalk.experiments.walk_dynamics import FEET, DynamicsRecorder, DynamicsTick, SoleGeometry
from udewalk.experiments.walk_plants import RobotFailureError, WalkPlant, WalkSetup, WalkTick
from udewalk.planning.base import ReferenceSample
from udewalk.plants.base import ComMeasurement
from udewalk.plants.mujoco_plant import MujocoPlant, MujocoPlantOptions
from udewalk.wholebody.id import (
    InverseDynamicsController,
    InverseDynamicsGains,
    SoleRectangle,
    WholeBodyReference,
)

#: Whole-body gains of a walk: the defaults, the torso held four times stiffer
#: (closed-loop natural frequency 20 rad/s instead of 10) so that the momentum the
#: QP borrows from it in each single support does not accumulate over the steps
#: (see ``InverseDynamicsGains.torso_posture_kp``). With the standing default,
#: G1's waist roll runs into its limit within three 0.2 m steps.
WALKING_GAINS = InverseDynamicsGains(torso_posture_kp=400.0)


def placo_to_model_q(robot: Any, placo_robot: Any) -> NDArray[np.float64]:
    """PlaCo's configuration in the layout of ``robot.model`` (joints mapped by name)."""
    model, pmodel = robot.model, placo_robot.model
    q_placo = np.asarray(placo_robot.state.q, dtype=float)
    q = np.empty(model.nq)
    q[:7] = q_placo[:7]
    for j in range(2, model.njoints):
        pj = pmodel.joints[pmodel.getJointId(model.names[j])]
        q[model.joints[j].idx_q] = q_placo[pj.idx_q]
    return q


class MujocoWalkPlant(WalkPlant):
    """MuJoCo + inverse dynamics behind the walking loop's plant interface.

    The robot starts in the pose the walk's IK reached (PlaCo's robot in
    ``setup``), at rest. A fall or an infeasible QP raises
    :class:`~udewalk.experiments.walk_plants.RobotFailureError`, which the loop
    records as the outcome.

    Args:
        setup: The walk's plant inputs.
        gains: Whole-body QP gains (:data:`WALKING_GAINS` when None).
        options: MuJoCo settings.
    """

    name = "mujoco"

    def __init__(
        self,
        setup: WalkSetup,
        gains: InverseDynamicsGains | None = None,
        options: MujocoPlantOptions | None = None,
    ) -> None:
        robot = setup.robot
        self.robot = robot
        self.reference = setup.reference
        self.dt = setup.dt
        q0 = placo_to_model_q(robot, setup.placo_robot)
        self.plant = MujocoPlant(robot, setup.pushes, options=options, q0=q0)
        sole = SoleRectangle.inside(robot.foot_length, robot.foot_width, robot.spec.foot.offset)
        self.controller = InverseDynamicsController(
            robot.make_placo_robot(),
            robot.model,
            None,
            sole,
            q0,
            gains=WALKING_GAINS if gains is None else gains,
            dt=setup.dt,
        )

    def measure_com(self) -> ComMeasurement:
        """CoM state from the simulator's joint state (through Pinocchio)."""
        return self.plant.measure_com()

    def dynamics_recorder(self, capacity: int) -> DynamicsRecorder:
        """Recorder of torques (against the URDF effort limits), contacts and pushes."""
        foot = self.robot.spec.foot
        return DynamicsRecorder(
            capacity,
            self.plant.tau_limit,
            self.plant.options.friction,
            SoleGeometry(foot.length, foot.width, (foot.offset[0], foot.offset[1])),
        )

    def _reference(self, sample: ReferenceSample) -> WholeBodyReference:
        t_next = min(sample.t + self.dt, self.reference.t_end)
        later = self.reference.sample(t_next)
        h = t_next - sample.t
        v_left = (later.T_world_left[:3, 3] - sample.T_world_left[:3, 3]) / h if h > 0 else 0.0
        v_right = (later.T_world_right[:3, 3] - sample.T_world_right[:3, 3]) / h if h > 0 else 0.0
        return WholeBodyReference(
            p_world_com=sample.p_world_com,
            v_world_com=sample.v_world_com,
            a_world_com=sample.a_world_com,
            T_world_left_foot=sample.T_world_left,
            T_world_right_foot=sample.T_world_right,
            v_world_left_foot=np.zeros(3) + v_left,
            v_world_right_foot=np.zeros(3) + v_right,
            R_world_trunk=sample.R_world_trunk,
            support=sample.phase.stance,
        )

    def step(self, command: ComCommand, sample: ReferenceSample) -> WalkTick:
        """Inverse dynamics for ``command``, then one MuJoCo step with the pushes.

        The tick's :class:`DynamicsTick` comes from the plant's ground truth after
        the step: MuJoCo's contact forces of a step are those computed at its
        start, so they and the CoPs (put in the sole frames of the measured
        state) belong to this tick.
        """
        start = time.perf_counter()
        state = self.plant.measure()
        measured = time.perf_counter()
        cmd = self.controller.solve(state.q, state.v, self._reference(sample), command)
        if not cmd.success:
            raise RobotFailureError("qp_failed", state.t, "the inverse-dynamics QP failed")
        push = self.plant.pushes.force_at(state.t)
        stepped = time.perf_counter()
        self.plant.step(cmd.tau)
        plant_time = (measured - start) + (time.perf_counter() - stepped)
        if self.plant.fall.fallen:
            raise RobotFailureError("fell", self.plant.fall.t, self.plant.fall.reason)
        dynamics = self._dynamics_tick(cmd.tau, cmd.solve_time, plant_time)
        omega2 = self.controller.lipm_omega2(cmd.p_world_com)
        zmp_applied = cmd.p_world_com[:2] - cmd.a_world_com_achieved[:2] / omega2
        return WalkTick(
            q=state.q,
            p_world_com=cmd.p_world_com,
            p_world_com_wholebody=cmd.p_world_com,
            zmp_commanded=np.asarray(command.zmp, dtype=float),
            zmp_applied=zmp_applied,
            clamped=cmd.clipped,
            acceleration_applied=cmd.a_world_com_achieved[:2],
            disturbance=push[:2] / self.robot.mass,
            wholebody_com_error=float(np.linalg.norm(cmd.p_world_com - sample.p_world_com)),
            wholebody_solve_time=cmd.solve_time if math.isfinite(cmd.solve_time) else math.nan,
            dynamics=dynamics,
        )

    def _dynamics_tick(
        self, tau: NDArray[np.float64], controller_time: float, plant_time: float
    ) -> DynamicsTick:
        truth = self.plant.ground_truth()
        force = np.empty((2, 3))
        cop_in_sole = np.full((2, 2), np.nan)
        touching = np.zeros(2, dtype=bool)
        for i, side in enumerate(FEET):
            contact = truth.feet[side]
            force[i] = contact.force_in_world
            touching[i] = contact.n_points > 0
            if np.all(np.isfinite(contact.cop_in_world)):
                # The ID's robot still holds the measured state of this tick.
                T_world_sole = np.asarray(self.controller.robot.get_T_world_frame(f"{side}_foot"))
                p = T_world_sole[:3, :3].T @ (contact.cop_in_world - T_world_sole[:3, 3])
                cop_in_sole[i] = p[:2]
        return DynamicsTick(
            tau=np.array(tau, dtype=float),
            force_in_world=force,
            cop_in_sole=cop_in_sole,
            touching=touching,
            push_force_in_world=truth.push_force_in_world,
            controller_time=controller_time,
            plant_time=plant_time,
        )
