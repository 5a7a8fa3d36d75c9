"""What every walking reference offers: CoM/ZMP, feet, trunk and support phases in time."""

from __future__ import annotations

import bisect
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk.errors import InvalidParameterError
from udewalk.planning.footsteps import Footstep, FootstepPlan, Side
from udewalk.planning.support_polygon import SupportPolygon

#: ``"double"`` for a double support, else the side of the stance foot.
Stance = Literal["double", "left", "right"]
#: Integer code of each stance in logs (``trajectory.npz``'s ``support``).
STANCE_CODES: dict[str, int] = {"double": 0, "left": 1, "right": 2}


@dataclass(frozen=True, eq=False)
class SupportPhase:
    """A time interval with a fixed set of feet on the ground.

    Attributes:
        t_start: Start time [s].
        t_end: End time [s].
        stance: ``"double"``, or the stance foot of a single support.
        footsteps: The soles on the ground (one or two).
        polygon: Where the ZMP may be: the stance sole, or the convex hull of both.
    """

    t_start: float
    t_end: float
    stance: Stance
    footsteps: tuple[Footstep, ...]
    polygon: SupportPolygon

    def __post_init__(self) -> None:
        if not self.t_end > self.t_start:
            raise InvalidParameterError(
                "t_end", self.t_end, f"must be after t_start={self.t_start}"
            )
        expected = 2 if self.stance == "double" else 1
        if len(self.footsteps) != expected:
            raise InvalidParameterError(
                "footsteps", len(self.footsteps), f"a {self.stance!r} support has {expected}"
            )

    @property
    def is_double(self) -> bool:
        """Whether both feet are on the ground."""
        return self.stance == "double"

    @property
    def duration(self) -> float:
        """Duration [s]."""
        return self.t_end - self.t_start


@dataclass(frozen=True, eq=False)
class ReferenceSample:
    """The walking reference at one instant (world frame).

    Attributes:
        t: Time [s].
        p_world_com: CoM position [m], shape (3,).
        v_world_com: CoM velocity [m/s], shape (3,).
        a_world_com: CoM acceleration [m/s^2], shape (3,).
        p_world_zmp: ZMP ``c - a / omega^2`` [m], shape (2,).
        T_world_left: Left sole target, shape (4, 4).
        T_world_right: Right sole target, shape (4, 4).
        R_world_trunk: Trunk orientation target, shape (3, 3).
        phase: The support phase containing ``t``.
    """

    t: float
    p_world_com: NDArray[np.float64]
    v_world_com: NDArray[np.float64]
    a_world_com: NDArray[np.float64]
    p_world_zmp: NDArray[np.float64]
    T_world_left: NDArray[np.float64]
    T_world_right: NDArray[np.float64]
    R_world_trunk: NDArray[np.float64]
    phase: SupportPhase

    def T_world_foot(self, side: Side) -> NDArray[np.float64]:
        """The sole target of ``side``."""
        return self.T_world_left if side == "left" else self.T_world_right


class WalkReference(ABC):
    """A planned walk: CoM/ZMP of the LIPM, swing feet and trunk, over ``[0, t_end]``.

    Subclasses give the samples; the support phases are stored here. Phases are
    half-open ``[t_start, t_end)`` except the last, which is closed.

    Args:
        phases: Consecutive support phases covering the walk.
        footstep_plan: The footsteps the phases were made from.
        omega: LIPM natural frequency ``sqrt(g / z_c)`` [1/s].
        sample_dt: Period of the generator's samples [s] (where its ZMP
            constraints hold; between samples they are not imposed).
        foot_length: Sole length of the support polygons [m].
        foot_width: Sole width of the support polygons [m].
    """

    def __init__(
        self,
        phases: tuple[SupportPhase, ...],
        footstep_plan: FootstepPlan,
        omega: float,
        sample_dt: float,
        foot_length: float,
        foot_width: float,
    ) -> None:
        if not phases:
            raise InvalidParameterError("phases", phases, "needs at least one phase")
        for prev, nxt in zip(phases[:-1], phases[1:], strict=True):
            if abs(prev.t_end - nxt.t_start) > 1e-9:
                raise InvalidParameterError(
                    "phases", f"gap at t={prev.t_end}", "phases must be contiguous"
                )
        self.phases = phases
        self.footstep_plan = footstep_plan
        self.omega = float(omega)
        self.sample_dt = float(sample_dt)
        self.foot_length = float(foot_length)
        self.foot_width = float(foot_width)
        self._starts = [p.t_start for p in phases]

    @property
    def t_start(self) -> float:
        """Start of the walk [s]."""
        return self.phases[0].t_start

    @property
    def t_end(self) -> float:
        """End of the walk [s]."""
        return self.phases[-1].t_end

    def phase_at(self, t: float) -> SupportPhase:
        """The support phase containing ``t`` [s] (clamped to the walk)."""
        i = bisect.bisect_right(self._starts, t) - 1
        return self.phases[min(max(i, 0), len(self.phases) - 1)]

    def phase_indices(self, t: ArrayLike) -> NDArray[np.intp]:
        """Index in :attr:`phases` of the phase containing each time of ``t`` [s] (clamped)."""
        starts = np.asarray(self._starts)
        index = np.searchsorted(starts, np.asarray(t, dtype=float), side="right") - 1
        return np.clip(index, 0, len(self.phases) - 1)

    def footstep_polygon(self, footstep: Footstep) -> SupportPolygon:
        """The sole rectangle of ``footstep``."""
        return SupportPolygon.of_feet([footstep.T_world_sole], self.foot_length, self.foot_width)

    @abstractmethod
    def com(self, t: float) -> NDArray[np.float64]:
        """CoM position [m] at ``t``, shape (3,)."""

    @abstractmethod
    def zmp(self, t: float) -> NDArray[np.float64]:
        """ZMP [m] at ``t``, shape (2,)."""

    @abstractmethod
    def sample(self, t: float) -> ReferenceSample:
        """Everything the reference prescribes at ``t`` [s]."""

    def zmps(self, t: ArrayLike) -> NDArray[np.float64]:
        """ZMP [m] at each time of ``t`` [s], shape (n, 2).

        One :meth:`zmp` per time here; a subclass may evaluate them all at once.
        """
        times = np.asarray(t, dtype=float).reshape(-1)
        out = np.empty((len(times), 2))
        for k, time in enumerate(times):
            out[k] = self.zmp(float(time))
        return out
