"""Footsteps and the CoM/ZMP reference from PlaCo's planners and walk pattern generator."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import finite_array, positive
from udewalk.errors import InvalidParameterError, PlanningError
from udewalk.planning.base import ReferenceSample, Stance, SupportPhase, WalkReference
from udewalk.planning.dynamics_filter import (
    CorrectedWalkReference,
    DynamicsFilterResult,
    DynamicsFilterSettings,
    dynamics_filter,
    placo_multibody_zmp_of,
)
from udewalk.planning.footsteps import Footstep, FootstepPlan, Side, plan_footsteps, to_footsteps
from udewalk.planning.gait import GaitParameters
from udewalk.planning.support_polygon import SupportPolygon
from udewalk.planning.zmp_check import DEFAULT_CHECK_DT, ZmpSupportCheck, require_zmp_in_support

if TYPE_CHECKING:
    import placo

#: Gravity used for the LIPM of the generator [m/s^2] (PlaCo's value).
GRAVITY = 9.81
#: The dynamics filter a planner runs unless told otherwise.
DEFAULT_DYNAMICS_FILTER = DynamicsFilterSettings()


class PlacoWalkReference(WalkReference):
    """A :class:`WalkReference` read from PlaCo's ``WPGTrajectory``.

    Args:
        trajectory: The generator's trajectory.
        gait: The gait it was planned with (foot size of the polygons).
        footstep_plan: Its footsteps.
        keep_alive: PlaCo objects the trajectory refers to (parameters, generator).
    """

    def __init__(
        self,
        trajectory: placo.WPGTrajectory,
        gait: GaitParameters,
        footstep_plan: FootstepPlan,
        keep_alive: tuple[object, ...] = (),
    ) -> None:
        self.trajectory = trajectory
        self.gait = gait
        self._keep_alive = keep_alive
        super().__init__(
            _phases_of(trajectory, gait),
            footstep_plan,
            omega=math.sqrt(GRAVITY / gait.com_height),
            sample_dt=gait.dt,
            foot_length=gait.foot_length,
            foot_width=gait.foot_width,
        )
        self.zmp_check: ZmpSupportCheck | None = None
        self.filter_result: DynamicsFilterResult | None = None

    def _clamp(self, t: float) -> float:
        return min(max(t, self.t_start), self.t_end - 1e-9)

    def com(self, t: float) -> NDArray[np.float64]:
        """CoM position [m], shape (3,)."""
        return np.asarray(self.trajectory.get_p_world_CoM(self._clamp(t)))

    def zmp(self, t: float) -> NDArray[np.float64]:
        """ZMP [m], shape (2,)."""
        return np.asarray(self.trajectory.get_p_world_ZMP(self._clamp(t), self.omega))

    def sample(self, t: float) -> ReferenceSample:
        """The reference at ``t`` [s] (held at the ends outside the walk)."""
        tc = self._clamp(t)
        traj = self.trajectory
        return ReferenceSample(
            t=t,
            p_world_com=np.asarray(traj.get_p_world_CoM(tc)),
            v_world_com=np.asarray(traj.get_v_world_CoM(tc)),
            a_world_com=np.asarray(traj.get_a_world_CoM(tc)),
            p_world_zmp=np.asarray(traj.get_p_world_ZMP(tc, self.omega)),
            T_world_left=np.asarray(traj.get_T_world_left(tc)),
            T_world_right=np.asarray(traj.get_T_world_right(tc)),
            R_world_trunk=np.asarray(traj.get_R_world_trunk(tc)),
            phase=self.phase_at(tc),
        )


def _phases_of(trajectory: placo.WPGTrajectory, gait: GaitParameters) -> tuple[SupportPhase, ...]:
    phases: list[SupportPhase] = []
    t = float(trajectory.t_start)
    t_end = float(trajectory.t_end)
    while t < t_end - 1e-9:
        inside = t + 1e-6
        t_start = float(trajectory.get_part_t_start(inside))
        t_stop = float(trajectory.get_part_t_end(inside))
        support = trajectory.get_support(inside)
        footsteps: tuple[Footstep, ...] = to_footsteps(support.footsteps)
        stance: Stance = "double" if support.is_both() else footsteps[0].side
        polygon = SupportPolygon.of_feet(
            [f.T_world_sole for f in footsteps], gait.foot_length, gait.foot_width
        )
        phases.append(SupportPhase(t_start, t_stop, stance, footsteps, polygon))
        if t_stop <= t + 1e-9:
            raise PlanningError(f"PlaCo trajectory has an empty support part at t={t:.3f} s")
        t = t_stop
    return tuple(phases)


class PlacoWalkPlanner:
    """Plans a straight walk with PlaCo: footsteps, then the CoM/ZMP reference.

    The generator (``placo.WalkPatternGenerator``) solves one jerk QP over the
    whole support sequence; its ZMP is then checked densely against the support
    polygons (:func:`~udewalk.planning.zmp_check.require_zmp_in_support`).
    Then the dynamics filter (:mod:`udewalk.planning.dynamics_filter`) runs the
    plan through the walk's IK from the robot's pose, and where the whole body's
    ZMP would leave the soles it corrects the CoM (a
    :class:`~udewalk.planning.dynamics_filter.CorrectedWalkReference`, checked
    densely again); a plan whose whole-body ZMP stays inside is returned as is.

    Args:
        robot: PlaCo robot in its initial pose (feet and CoM are read from it).
        gait: Gait parameters.
        footstep_planner: ``"repetitive"`` or ``"naive"``.
        check_dt: Period of the dense ZMP check [s].
        dynamics_filter: Settings of the dynamics filter; None plans the LIPM only.
    """

    def __init__(
        self,
        robot: placo.HumanoidRobot,
        gait: GaitParameters,
        footstep_planner: str = "repetitive",
        check_dt: float = DEFAULT_CHECK_DT,
        dynamics_filter: DynamicsFilterSettings | None = DEFAULT_DYNAMICS_FILTER,
    ) -> None:
        self.robot = robot
        self.gait = gait
        self.footstep_planner = footstep_planner
        self.check_dt = positive("check_dt", check_dt)
        self.dynamics_filter = dynamics_filter

    def plan(
        self,
        steps: int,
        step_length: float,
        *,
        T_world_left: ArrayLike | None = None,
        T_world_right: ArrayLike | None = None,
        p_world_com: ArrayLike | None = None,
        first_swing: Side = "left",
    ) -> PlacoWalkReference | CorrectedWalkReference:
        """Plan ``steps`` steps of ``step_length`` [m], starting and ending in double support.

        Args:
            steps: Number of steps (> 0).
            step_length: Forward offset between successive footsteps [m].
            T_world_left: Initial left sole (default: the robot's), shape (4, 4).
            T_world_right: Initial right sole (default: the robot's), shape (4, 4).
            p_world_com: Initial CoM [m] (default: the robot's), shape (3,).
            first_swing: Foot that swings first.

        Raises:
            InvalidParameterError: Bad ``steps`` or ``step_length``.
            PlanningError: PlaCo fails, or the ZMP leaves the support polygon.
            SolverError: The IK diverges on the dynamics filter's pass.
        """
        import placo

        if isinstance(steps, bool) or not isinstance(steps, int) or steps <= 0:
            raise InvalidParameterError("steps", steps, "must be a positive integer")
        T_left = np.asarray(self.robot.get_T_world_left() if T_world_left is None else T_world_left)
        T_right = np.asarray(
            self.robot.get_T_world_right() if T_world_right is None else T_world_right
        )
        com = finite_array(
            "p_world_com", self.robot.com_world() if p_world_com is None else p_world_com, (3,)
        )
        gait = self.gait
        horizon = math.ceil(gait.walk_duration(steps) / gait.dt) + gait.single_support_timesteps
        parameters = gait.to_placo(planned_timesteps=horizon)
        plan, placo_steps = plan_footsteps(
            gait,
            parameters,
            T_left,
            T_right,
            steps=steps,
            step_length=step_length,
            first_swing=first_swing,
            planner=self.footstep_planner,
        )
        try:
            supports = placo.FootstepsPlanner.make_supports(
                placo_steps, 0.0, True, parameters.has_double_support(), True
            )
            generator = placo.WalkPatternGenerator(self.robot, parameters)
            trajectory = generator.plan(supports, com, 0.0)
        except RuntimeError as exc:
            raise PlanningError(f"PlaCo's walk pattern generator failed: {exc}") from exc
        reference = PlacoWalkReference(
            trajectory, gait, plan, keep_alive=(parameters, generator, supports, placo_steps)
        )
        expected = gait.walk_duration(plan.steps)
        if abs(reference.t_end - expected) > 1e-6:
            raise PlanningError(
                f"PlaCo planned {reference.t_end:.3f} s of walk, expected {expected:.3f} s "
                f"(horizon of {horizon} samples too short?)"
            )
        reference.zmp_check = require_zmp_in_support(reference, self.check_dt)
        if self.dynamics_filter is None:
            return reference
        result = dynamics_filter(
            reference,
            placo_multibody_zmp_of(self.robot, self.dynamics_filter.pass_dt),
            self.dynamics_filter.pass_dt,
            settings=self.dynamics_filter,
        )
        reference.filter_result = result
        corrected = result.reference
        if not isinstance(corrected, CorrectedWalkReference):
            return reference
        corrected.zmp_check = require_zmp_in_support(corrected, self.check_dt)
        corrected.filter_result = result
        return corrected
