"""The dynamics filter's whole-body pass: the walk's IK run open loop along a plan.

Planning corrects a plan from the multibody ZMP of its whole-body motion
(:func:`~udewalk.planning.dynamics_filter.dynamics_filter`) without running the
whole body itself: the walking layer hands the planner this pass
(:class:`~udewalk.planning.placo_planner.PlacoWalkPlanner`'s ``whole_body_pass``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from udewalk._validation import positive
from udewalk.metrics.multibody_zmp import finite_difference_motion, ground_heights, multibody_zmp
from udewalk.planning.base import WalkReference
from udewalk.planning.dynamics_filter import MultibodyZmpOf, WholeBodyPass
from udewalk.wholebody.base import WholeBodyTargets
from udewalk.wholebody.ik import IkSettings, WalkIk

if TYPE_CHECKING:
    import placo


def whole_body_pass(robot: placo.HumanoidRobot) -> WholeBodyPass:
    """The pass of :func:`placo_multibody_zmp_of` on ``robot`` at any period."""
    return lambda dt: placo_multibody_zmp_of(robot, dt)


def placo_multibody_zmp_of(robot: placo.HumanoidRobot, dt: float) -> MultibodyZmpOf:
    """The multibody ZMP of a reference's kinematic walk on PlaCo's ``robot``.

    Each call runs the walk's IK (:class:`~udewalk.wholebody.ik.WalkIk`) open loop
    along the reference (its CoM, soles and trunk every ``dt``) from the robot's
    current pose, the walk's start pose, differentiates the configurations
    (:func:`~udewalk.metrics.multibody_zmp.finite_difference_motion`) and takes
    their ZMP on the ground of each phase; then puts the robot back in its start
    state (configuration, velocities, support), so a walk planned afterwards
    starts exactly where it would have. On the LIPM plant without pushes the
    closed loop tracks the reference to a fraction of a millimetre, so this is
    the kinematic walk's motion.

    Where the IK diverges (its divergence threshold) the ZMP is NaN from there on.

    Raises:
        SolverError: The IK's QP fails.
    """
    h = positive("dt", dt)

    def zmp_of(reference: WalkReference) -> NDArray[np.float64]:
        state = robot.state
        saved = (np.array(state.q), np.array(state.qd), np.array(state.qdd))
        side, both = robot.support_side, robot.support_is_both
        T_support = np.array(robot.get_T_world_support())
        try:
            ik = WalkIk(robot, IkSettings(dt=h))
            n = int(round((reference.t_end - reference.t_start) / h)) + 1
            q = np.empty((n, robot.model.nq))
            for k in range(n):
                t = reference.t_start + k * h
                s = reference.sample(t)
                solution = ik.step(
                    WholeBodyTargets(
                        p_world_com=s.p_world_com,
                        T_world_left=s.T_world_left,
                        T_world_right=s.T_world_right,
                        R_world_trunk=s.R_world_trunk,
                        stance=s.phase.stance,
                    )
                )
                if ik.diverged(solution):  # no motion to differentiate from here on
                    q[k:] = np.nan
                    break
                q[k] = solution.q
        finally:
            state.q, state.qd, state.qdd = saved
            robot.update_support_side(side.name)
            robot.support_is_both = both
            robot.set_T_world_support(T_support)
            robot.update_kinematics()
        zmp = np.full((n, 2), np.nan)
        good = int(np.argmin(np.all(np.isfinite(q), axis=1))) if np.isnan(q).any() else n
        if good >= 3:
            motion = finite_difference_motion(robot.model, q[:good], h)
            times = reference.t_start + h * np.arange(good)
            zmp[:good] = multibody_zmp(
                robot.model, motion.q, motion.v, motion.a, ground_heights(reference, times)
            )
        return zmp

    return zmp_of
