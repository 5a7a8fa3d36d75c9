"""The sampled closed loop: the package's controller at a fixed rate on the exact LIPM."""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from udewalk._validation import finite
from udewalk.control.axis_controller import AxisController
from udewalk.errors import InvalidParameterError
from udewalk.model.lipm_parameters import LipmParameters
from udewalk.simulation.disturbance import SinusoidalDisturbance
from udewalk.simulation.trajectory import AxisTrajectory


class DiscreteClosedLoop:
    """One LIPM axis driven by an :class:`AxisController` at its period ``dt``.

    The controller's command is turned into a ZMP (equivalently an ankle torque)
    held over the tick; the pendulum ``x'' = omega^2 (x - p) + d`` and the
    disturbance's exosystem are integrated exactly over each tick (matrix
    exponential of the augmented system). The reference is the LIPM's natural
    response, as in the paper's scenario.

    Args:
        params: LIPM parameters.
        controller: The axis controller (its ``dt`` is the control period).
    """

    def __init__(self, params: LipmParameters, controller: AxisController) -> None:
        self.params = params
        self.controller = controller

    def simulate(
        self,
        initial_position: float,
        initial_velocity: float,
        disturbance: SinusoidalDisturbance,
        n_samples: int,
    ) -> AxisTrajectory:
        """Run ``n_samples`` ticks from ``t = 0`` (sample ``j`` at ``t = j dt``).

        Args:
            initial_position: ``x(0) = x*(0)`` [m].
            initial_velocity: ``v(0) = v*(0)`` [m/s].
            disturbance: The disturbance ``d(t)``.
            n_samples: Number of ticks (> 0).
        """
        if isinstance(n_samples, bool) or not isinstance(n_samples, int) or n_samples <= 0:
            raise InvalidParameterError("n_samples", n_samples, "must be a positive integer")
        x0 = finite("initial_position", initial_position)
        v0 = finite("initial_velocity", initial_velocity)
        dt, a = self.controller.dt, self.params.a
        E, z0, c_d = disturbance.exosystem()
        # State [x, v, x*, v*, exo(3), p] with the ZMP p held over the tick.
        M = np.zeros((8, 8))
        M[0, 1] = 1.0
        M[1, 0] = a
        M[1, 4:7] = c_d
        M[1, 7] = -a
        M[2, 3] = 1.0
        M[3, 2] = a
        M[4:7, 4:7] = E
        Phi = expm(M * dt)
        s = np.concatenate([[x0, v0, x0, v0], z0, [0.0]])
        self.controller.reset()
        out = np.empty((n_samples, 7))
        for j in range(n_samples):
            x, v, xr, vr = s[:4]
            cmd = self.controller.step(x, v, xr, vr, a * xr)
            s[7] = x - cmd.acceleration / a
            out[j] = (x, v, xr, vr, s[4:7] @ c_d, cmd.d_hat, cmd.acceleration)
            s = Phi @ s
        return AxisTrajectory(
            t=np.asarray(np.arange(n_samples) * dt, dtype=np.float64),
            x=out[:, 0],
            v=out[:, 1],
            x_ref=out[:, 2],
            v_ref=out[:, 3],
            d=out[:, 4],
            d_hat=out[:, 5],
            acceleration=out[:, 6],
        )
