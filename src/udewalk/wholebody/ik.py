"""Whole-body inverse kinematics of a walk with PlaCo's ``KinematicsSolver``."""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from udewalk._records import unchecked
from udewalk._validation import finite, finite_array, non_negative, positive
from udewalk.errors import InvalidParameterError, SolverError
from udewalk.wholebody.base import WholeBodySolution, WholeBodySolver, WholeBodyTargets

if TYPE_CHECKING:
    import placo


@dataclass(frozen=True)
class IkSettings:
    """Weights and limits of the walking IK.

    Attributes:
        dt: Tick period [s]; the velocity limits bound each tick's step to
            ``v_max dt``.
        joint_limits: Enforce the URDF position limits as hard constraints.
        velocity_limits: Enforce the URDF velocity limits as hard constraints.
        posture_weight: Weight of the soft task holding the joints off the legs
            (arms, head, torso) at the initial posture.
        divergence_threshold: CoM or sole error [m] past which the IK is
            considered diverged (the run records a failure).
    """

    dt: float = 1e-3
    joint_limits: bool = True
    velocity_limits: bool = True
    posture_weight: float = 0.1
    divergence_threshold: float = 0.05

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt", positive("dt", self.dt))
        object.__setattr__(
            self, "posture_weight", non_negative("posture_weight", self.posture_weight)
        )
        object.__setattr__(
            self,
            "divergence_threshold",
            positive("divergence_threshold", self.divergence_threshold),
        )


class WalkIk(WholeBodySolver):
    """Tracks CoM, soles and trunk orientation with one kinematic QP per tick.

    PlaCo's ``WalkTasks`` provides the tasks (both soles as frame tasks, the CoM,
    the trunk orientation; all soft with weight 1); a soft joints task holds the
    joints that are not on a leg at the initial posture. Each tick solves for a
    configuration step, integrates it, and (in single support) tells PlaCo the
    stance side (``update_support_side``) and puts the stance sole back on the
    floor (``ensure_on_floor``) against integration drift.

    Args:
        robot: PlaCo robot; its current configuration is the initial one.
        settings: Weights and limits.
    """

    def __init__(self, robot: placo.HumanoidRobot, settings: IkSettings | None = None) -> None:
        import placo

        self.robot = robot
        self.settings = settings if settings is not None else IkSettings()
        self.solver = placo.KinematicsSolver(robot)
        self.solver.mask_fbase(False)
        self.solver.enable_joint_limits(self.settings.joint_limits)
        self.solver.enable_velocity_limits(self.settings.velocity_limits)
        self.solver.dt = self.settings.dt
        self.tasks = placo.WalkTasks()
        self.tasks.initialize_tasks(self.solver, robot)
        self.posture_task = self.solver.add_joints_task()
        self._posture_joints = self._off_leg_joints()
        self.set_posture({j: robot.get_joint(j) for j in self._posture_joints})
        self._stance = "double"
        robot.update_kinematics()

    @property
    def model(self) -> pin.Model:
        """The Pinocchio model (free-flyer root)."""
        return self.robot.model

    @property
    def q(self) -> NDArray[np.float64]:
        """Current configuration, shape (nq,) (a copy)."""
        return np.array(self.robot.state.q)

    @property
    def dt(self) -> float:
        """Tick period [s]."""
        return self.settings.dt

    def _off_leg_joints(self) -> list[str]:
        model = self.robot.model
        leg_joints: set[int] = set()
        for frame in ("left_foot", "right_foot"):
            joint_id = model.frames[model.getFrameId(frame)].parentJoint
            leg_joints.update(int(j) for j in model.supports[joint_id])
        return [
            model.names[j]
            for j in range(2, model.njoints)  # 0 is the universe, 1 the free flyer
            if j not in leg_joints and model.joints[j].nq == 1
        ]

    def set_posture(self, posture: Mapping[str, float]) -> None:
        """Targets [rad] of the soft posture task (joints off the legs)."""
        unknown = set(posture) - set(self._posture_joints)
        if unknown:
            raise InvalidParameterError(
                "posture", sorted(unknown), f"not posture joints; they are {self._posture_joints}"
            )
        self.posture_task.set_joints({j: finite(j, v) for j, v in posture.items()})
        self.posture_task.configure("posture", "soft", self.settings.posture_weight)

    def reach_initial_pose(
        self,
        T_world_left: ArrayLike,
        feet_spacing: float,
        com_height: float,
        trunk_pitch: float = 0.0,
    ) -> NDArray[np.float64]:
        """Put the robot in the walk's start pose (soles side by side, CoM above their middle).

        Runs PlaCo's ``reach_initial_pose`` with the velocity limits lifted (it
        is a static posture search, not a motion).

        Args:
            T_world_left: Left sole frame, shape (4, 4).
            feet_spacing: Distance between the sole centres [m].
            com_height: CoM height above the soles [m].
            trunk_pitch: Trunk pitch [rad].

        Returns:
            The configuration reached, shape (nq,).
        """
        T = finite_array("T_world_left", T_world_left, (4, 4))
        self.solver.enable_velocity_limits(False)
        try:
            self.tasks.reach_initial_pose(
                T,
                positive("feet_spacing", feet_spacing),
                positive("com_height", com_height),
                finite("trunk_pitch", trunk_pitch),
            )
        except RuntimeError as exc:
            raise SolverError(f"IK could not reach the initial pose: {exc}") from exc
        finally:
            self.solver.enable_velocity_limits(self.settings.velocity_limits)
        self.robot.update_kinematics()
        return self.q

    def step(self, targets: WholeBodyTargets) -> WholeBodySolution:
        """One IK tick towards ``targets``.

        Raises:
            SolverError: The QP failed (infeasible or numerically broken).
        """
        robot = self.robot
        start = time.perf_counter()
        q_before = np.array(robot.state.q)
        self.tasks.update_tasks(
            targets.T_world_left, targets.T_world_right, targets.p_world_com, targets.R_world_trunk
        )
        try:
            self.solver.solve(True)
        except RuntimeError as exc:
            raise SolverError(f"IK QP failed: {exc}") from exc
        stance = targets.stance
        if stance != "double":
            if stance != self._stance:
                robot.update_support_side(stance)
            # PlaCo 0.10.2's ensure_on_floor ends with update_kinematics() (the
            # placement it makes moves the base): the kinematics are up to date.
            robot.ensure_on_floor()
        else:
            robot.update_kinematics()
        self._stance = stance
        q = np.array(robot.state.q)
        p_com = np.asarray(robot.com_world())
        solve_time = time.perf_counter() - start
        # The recorded CoM error as np.linalg.norm computes it for a float vector (sqrt
        # of x.dot(x)), without its Python dispatch; the soles' errors (the divergence
        # check alone) on floats.
        d_com = p_com - targets.p_world_com
        foot_error = max(
            math.dist(
                robot.get_T_world_left()[:3, 3].tolist(), targets.T_world_left[:3, 3].tolist()
            ),
            math.dist(
                robot.get_T_world_right()[:3, 3].tolist(), targets.T_world_right[:3, 3].tolist()
            ),
        )
        return unchecked(
            WholeBodySolution,
            q=q,
            dq=pin.difference(self.model, q_before, q) / self.settings.dt,
            p_world_com=p_com,
            com_error=math.sqrt(d_com.dot(d_com)),
            foot_error=foot_error,
            solve_time=solve_time,
        )

    def diverged(self, solution: WholeBodySolution) -> bool:
        """Whether ``solution``'s CoM or sole error exceeds the divergence threshold."""
        limit = self.settings.divergence_threshold
        # A finite sum has every element finite; a non-finite one (or an overflow)
        # gets the elementwise check.
        finite_q = math.isfinite(solution.q.sum()) or bool(np.isfinite(solution.q).all())
        return not finite_q or solution.com_error > limit or solution.foot_error > limit
