"""The interface every plant (reduced LIPM, full rigid-body MuJoCo) implements."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from udewalk.plants.push import PushSchedule


@dataclass(frozen=True)
class ComMeasurement:
    """What a CoM controller measures from a plant.

    Attributes:
        t: Time [s].
        p_world_com: CoM position [m], shape (3,).
        v_world_com: CoM velocity [m/s], shape (3,).
    """

    t: float
    p_world_com: NDArray[np.float64]
    v_world_com: NDArray[np.float64]


class Plant(ABC):
    """A simulated robot that pushes act on.

    Subclasses take their command type in :meth:`step` (a ZMP for the LIPM plant,
    joint torques for the rigid-body plant) and share the push schedule and the
    CoM measurement.
    """

    def __init__(self, pushes: PushSchedule | None = None) -> None:
        self.pushes = pushes if pushes is not None else PushSchedule()

    @property
    @abstractmethod
    def t(self) -> float:
        """Current simulation time [s]."""

    @property
    @abstractmethod
    def dt(self) -> float:
        """Integration period [s]."""

    @abstractmethod
    def measure_com(self) -> ComMeasurement:
        """The CoM state a controller would measure now."""

    def push_force(self) -> NDArray[np.float64]:
        """True total push force [N] in world acting now (for logging)."""
        return self.pushes.force_at(self.t)


@dataclass(frozen=True, eq=False)
class PlantTruth:
    """What a joint-level plant knows and a controller does not (for the recorder).

    The state fields (CoM, soles) are those after the last tick; the push, the
    ZMP, the contacts and their forces those during it.

    Attributes:
        t: Time after the tick [s].
        p_world_com: True CoM [m], shape (3,).
        v_world_com: True CoM velocity [m/s], shape (3,).
        push_force_in_world: Total push force applied over the tick [N], shape (3,).
        feet_in_contact: Whether the left and right soles touch the floor, shape (2,).
        T_world_soles: Left and right sole frames, shape (2, 4, 4).
        foot_force_in_world: Contact force on each foot [N], shape (2, 3)
            (NaN where the plant does not model forces).
        cop_in_world: Centre of pressure of each foot [m], shape (2, 3) (NaN
            when unloaded or not modelled).
        p_world_zmp: ZMP the contacts applied [m], shape (2,) (NaN when not known).
        non_foot_contact: Whether a body other than the soles touches the floor.
        base_height: Height of the base (free flyer) origin above the floor [m].
        base_tilt: Angle between the base z axis and the world z axis [rad].
        min_leg_distance: Smallest distance between the legs [m] (NaN when
            not known).
        self_penetration: Deepest penetration between two robot bodies [m]
            (0 without self contact or when not modelled).
        leg_contact: Whether the two legs touch each other.
    """

    t: float
    p_world_com: NDArray[np.float64]
    v_world_com: NDArray[np.float64]
    push_force_in_world: NDArray[np.float64]
    feet_in_contact: NDArray[np.bool_]
    T_world_soles: NDArray[np.float64]
    foot_force_in_world: NDArray[np.float64]
    cop_in_world: NDArray[np.float64]
    p_world_zmp: NDArray[np.float64]
    non_foot_contact: bool
    base_height: float
    base_tilt: float
    min_leg_distance: float = float("nan")
    self_penetration: float = 0.0
    leg_contact: bool = False
