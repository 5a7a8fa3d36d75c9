"""What the walking controller sends to the robot each tick."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, eq=False)
class JointCommand:
    """One tick's command, in the robot model's (Pinocchio's) conventions.

    A torque-controlled robot applies ``tau``; a position-controlled robot sends
    ``q`` (and ``v``, ``a`` as feed-forward) to its joint servos. Both come from
    the same whole-body solution: in dynamics mode ``tau`` and ``a`` are the
    inverse dynamics' and ``q``, ``v`` its one-tick integration; in kinematic
    mode ``q``, ``v`` are the inverse kinematics' and ``tau`` is None.

    Attributes:
        ok: False when the whole-body QP failed or the IK diverged (``tau`` is
            then zero, ``q`` the last good one); the loop records ``failure``.
        tau: Joint torques [N m], order of ``v[6:]``, shape (nv - 6,); None in
            kinematic mode.
        q: Desired configuration at the end of the tick, shape (nq,).
        v: Desired velocity [SI], shape (nv,).
        a: Desired acceleration [SI], shape (nv,); None when the whole-body
            layer gives none (kinematic mode).
        p_world_zmp: ZMP of the commanded motion [m], shape (2,): the CoM
            loop's command after saturation to the support polygon. A
            kinematic plant drives its CoM with it; a torque plant ignores it.
        failure: ``"qp_failed"`` or ``"ik_diverged"`` when not ``ok``.
        message: What failed (the solver's diagnosis), empty when ``ok``.
        constraint_group: For ``"qp_failed"``: the constraint group that made the
            inverse dynamics infeasible (:class:`~udewalk.errors.QpInfeasibleError`).
    """

    ok: bool
    tau: NDArray[np.float64] | None
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64] | None
    p_world_zmp: NDArray[np.float64]
    failure: str | None = None
    message: str = ""
    constraint_group: str | None = None
