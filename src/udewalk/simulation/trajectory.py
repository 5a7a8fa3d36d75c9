"""The logged trajectory of a single-axis closed loop."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class AxisTrajectory:
    """Samples of one axis of a CoM closed loop, each shape (T,).

    Attributes:
        t: Times [s].
        x: CoM position [m].
        v: CoM velocity [m/s].
        x_ref: Reference position [m].
        v_ref: Reference velocity [m/s].
        d: True disturbance [m/s^2].
        d_hat: Disturbance estimate [m/s^2] (zeros for the SFC).
        acceleration: Commanded model acceleration ``nu - d_hat`` [m/s^2].
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    v: NDArray[np.float64]
    x_ref: NDArray[np.float64]
    v_ref: NDArray[np.float64]
    d: NDArray[np.float64]
    d_hat: NDArray[np.float64]
    acceleration: NDArray[np.float64]

    @property
    def error(self) -> NDArray[np.float64]:
        """Tracking error ``x* - x`` [m]."""
        return np.asarray(self.x_ref - self.x)

    def rms_error(self) -> float:
        """Root-mean-square tracking error, eq. (32) [m]."""
        return float(np.sqrt(np.mean(self.error**2)))
