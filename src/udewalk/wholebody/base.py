"""What the whole-body layer takes (task-space targets) and gives (a configuration)."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from udewalk._validation import finite_array
from udewalk.errors import InvalidParameterError
from udewalk.planning.base import Stance

_TARGET_SHAPES: tuple[tuple[str, tuple[int, ...]], ...] = (
    ("p_world_com", (3,)),
    ("T_world_left", (4, 4)),
    ("T_world_right", (4, 4)),
    ("R_world_trunk", (3, 3)),
)


@dataclass(frozen=True, eq=False)
class WholeBodyTargets:
    """Task-space targets of one tick (world frame).

    Attributes:
        p_world_com: CoM target [m], shape (3,).
        T_world_left: Left sole target, shape (4, 4).
        T_world_right: Right sole target, shape (4, 4).
        R_world_trunk: Trunk orientation target, shape (3, 3).
        stance: ``"double"`` in double support, else the stance foot.
    """

    p_world_com: NDArray[np.float64]
    T_world_left: NDArray[np.float64]
    T_world_right: NDArray[np.float64]
    R_world_trunk: NDArray[np.float64]
    stance: Stance

    def __post_init__(self) -> None:
        for name, shape in _TARGET_SHAPES:
            value = getattr(self, name)
            # A float array of the shape whose sum is finite is finite (finite_array
            # would return it as is); anything else takes the full check.
            if not (
                type(value) is np.ndarray
                and value.dtype == np.float64
                and value.shape == shape
                and math.isfinite(value.sum())
            ):
                object.__setattr__(self, name, finite_array(name, value, shape))
        if self.stance not in ("double", "left", "right"):
            raise InvalidParameterError(
                "stance", self.stance, "must be 'double', 'left' or 'right'"
            )


@dataclass(frozen=True, eq=False)
class WholeBodySolution:
    """What one tick of the whole-body layer produced.

    Attributes:
        q: Configuration after the tick (Pinocchio layout), shape (nq,).
        dq: Configuration velocity over the tick, shape (nv,).
        p_world_com: CoM of ``q`` [m], shape (3,).
        com_error: Distance from the CoM of ``q`` to its target [m].
        foot_error: Largest sole position error of both feet [m].
        solve_time: Wall time of the tick: task update, QP, integration,
            kinematics [s].
    """

    q: NDArray[np.float64]
    dq: NDArray[np.float64]
    p_world_com: NDArray[np.float64]
    com_error: float
    foot_error: float
    solve_time: float


class WholeBodySolver(ABC):
    """Maps task-space targets to a joint configuration, one tick at a time.

    The kinematic implementation (:class:`~udewalk.wholebody.ik.WalkIk`) integrates
    its velocity solution; a dynamic one would return torques beside ``q``.
    """

    @property
    @abstractmethod
    def q(self) -> NDArray[np.float64]:
        """Current configuration, shape (nq,)."""

    @property
    @abstractmethod
    def dt(self) -> float:
        """Tick period [s]."""

    @abstractmethod
    def step(self, targets: WholeBodyTargets) -> WholeBodySolution:
        """Track ``targets`` over one tick.

        Raises:
            SolverError: The QP failed.
        """
