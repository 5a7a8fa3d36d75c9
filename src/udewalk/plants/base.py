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
