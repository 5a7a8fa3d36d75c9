"""The walking controller's internals after a tick, for logging."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from udewalk.planning.base import ReferenceSample


@dataclass(frozen=True, eq=False)
class WalkingStatus:
    """What :meth:`WalkingController.step` computed (world frame).

    Attributes:
        t: Time of the tick [s].
        sample: The reference at ``t`` (CoM, ZMP, soles, trunk, support phase).
        p_world_com: CoM measured from ``(q, v)`` [m], shape (3,).
        v_world_com: CoM velocity measured from ``(q, v)`` [m/s], shape (3,).
        d_hat: Disturbance estimate of the CoM loop [m/s^2], shape (2,)
            (zeros for the SFC).
        zmp_commanded: ZMP of the CoM loop's command [m], shape (2,).
        zmp_applied: ZMP of the acceleration the whole-body layer produces [m],
            shape (2,) (after saturation to the support polygon).
        a_commanded: Horizontal CoM acceleration the CoM loop asked for [m/s^2],
            shape (2,).
        a_achieved: Horizontal CoM acceleration the whole-body layer produces
            and reports back to the CoM loop [m/s^2], shape (2,) (NaN when
            the QP failed).
        clamped: Whether the command was saturated to the support polygon.
        qp_ok: Whether the whole-body QP (or IK) succeeded.
        wholebody_com_error: Kinematic mode: distance of the IK's CoM from its
            target [m]; dynamics mode: of the measured CoM from the plan's.
        wholebody_solve_time: Wall time of the whole-body layer [s].
    """

    t: float
    sample: ReferenceSample
    p_world_com: NDArray[np.float64]
    v_world_com: NDArray[np.float64]
    d_hat: NDArray[np.float64]
    zmp_commanded: NDArray[np.float64]
    zmp_applied: NDArray[np.float64]
    a_commanded: NDArray[np.float64]
    a_achieved: NDArray[np.float64]
    clamped: bool
    qp_ok: bool
    wholebody_com_error: float
    wholebody_solve_time: float

    @property
    def support(self) -> str:
        """Planned support: ``"double"``, ``"left"`` or ``"right"``."""
        return self.sample.phase.stance
