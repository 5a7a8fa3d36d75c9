"""A plan of zero steps: hold the CoM, soles and trunk where they are."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import finite_array, positive
from udewalk.planning.base import ReferenceSample, SupportPhase, WalkReference
from udewalk.planning.footsteps import Footstep, FootstepPlan
from udewalk.planning.support_polygon import SupportPolygon

#: Gravity [m/s^2] of the LIPM frequency.
GRAVITY = 9.81


class StandingReference(WalkReference):
    """A double support that never ends, at constant CoM, soles and trunk.

    Args:
        p_world_com: CoM to hold [m], shape (3,).
        T_world_left: Left sole, shape (4, 4).
        T_world_right: Right sole, shape (4, 4).
        R_world_trunk: Trunk orientation, shape (3, 3).
        foot_length: Sole length of the support polygon [m].
        foot_width: Sole width of the support polygon [m].
        foot_offset: Centre of the sole rectangle in the sole frame [m], shape (2,).
    """

    def __init__(
        self,
        p_world_com: ArrayLike,
        T_world_left: ArrayLike,
        T_world_right: ArrayLike,
        R_world_trunk: ArrayLike,
        foot_length: float,
        foot_width: float,
        foot_offset: ArrayLike = (0.0, 0.0),
    ) -> None:
        com = finite_array("p_world_com", p_world_com, (3,)).copy()
        left = Footstep("left", np.asarray(T_world_left, dtype=float))
        right = Footstep("right", np.asarray(T_world_right, dtype=float))
        polygon = SupportPolygon.of_feet(
            [left.T_world_sole, right.T_world_sole],
            positive("foot_length", foot_length),
            positive("foot_width", foot_width),
            foot_offset,
        )
        phase = SupportPhase(0.0, math.inf, "double", (left, right), polygon)
        ground = 0.5 * (left.T_world_sole[2, 3] + right.T_world_sole[2, 3])
        omega = math.sqrt(GRAVITY / max(float(com[2] - ground), 1e-3))
        super().__init__(
            (phase,), FootstepPlan((left, right), 0.0), omega, 0.0, foot_length, foot_width
        )
        zero = np.zeros(3)
        self._sample = ReferenceSample(
            t=0.0,
            p_world_com=com,
            v_world_com=zero,
            a_world_com=zero.copy(),
            p_world_zmp=com[:2].copy(),
            T_world_left=left.T_world_sole,
            T_world_right=right.T_world_sole,
            R_world_trunk=finite_array("R_world_trunk", R_world_trunk, (3, 3)).copy(),
            phase=phase,
        )

    def com(self, t: float) -> NDArray[np.float64]:
        """The held CoM [m], shape (3,)."""
        return self._sample.p_world_com.copy()

    def zmp(self, t: float) -> NDArray[np.float64]:
        """The CoM's ground projection [m], shape (2,)."""
        return self._sample.p_world_zmp.copy()

    def sample(self, t: float) -> ReferenceSample:
        """The same sample at every ``t`` (its ``t`` field is 0)."""
        return self._sample
