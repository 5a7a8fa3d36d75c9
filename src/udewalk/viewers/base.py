"""The interface a run loop uses to show the robot, live or recorded."""

from __future__ import annotations

import abc
from types import TracebackType

import numpy as np
from numpy.typing import NDArray


class Viewer(abc.ABC):
    """Something that is told the robot's configuration as a run advances.

    A run loop calls :meth:`show` every tick; :class:`~udewalk.viewers.LiveViewer`
    draws (at its own rate), :class:`~udewalk.viewers.ReplayRecorder` records.
    """

    @abc.abstractmethod
    def show(
        self,
        t: float,
        q: NDArray[np.float64],
        *,
        p_world_com: NDArray[np.float64] | None = None,
        p_world_com_ref: NDArray[np.float64] | None = None,
    ) -> None:
        """Show the robot at time ``t`` [s] in configuration ``q`` (shape (nq,)).

        Args:
            t: Time of the run [s].
            q: Configuration, Pinocchio layout.
            p_world_com: Measured CoM [m], shape (3,), if known.
            p_world_com_ref: Reference CoM [m], shape (3,), if any.
        """

    def close(self) -> None:  # noqa: B027 (a viewer without resources needs nothing)
        """Release what the viewer holds (a server process, sockets)."""

    def __enter__(self) -> Viewer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
