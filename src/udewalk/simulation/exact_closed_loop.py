"""Exact continuous-time solution of the single-axis closed loop (for reproduction)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm

from udewalk._validation import finite, positive
from udewalk.control.axis_controller import Feedforward
from udewalk.control.gains import FeedbackGains
from udewalk.errors import InvalidParameterError
from udewalk.model.lipm_parameters import LipmParameters
from udewalk.simulation.disturbance import SinusoidalDisturbance
from udewalk.simulation.trajectory import AxisTrajectory

# Indices of the augmented state.
_X, _V, _XR, _VR, _DH = 0, 1, 2, 3, 4
_EXO = slice(5, 8)


class ExactClosedLoop:
    """One LIPM axis under the continuous-time SFC or UDE+SFC, solved exactly.

    The reference is the natural response of the LIPM (``x*'' = a x*``), the
    plant is eq. (10), ``x'' = a x + b u + d``, the control is eq. (6) or
    eq. (12), and the UDE is the filter of eq. (17), ``tau d_hat' = d - d_hat``,
    which is eq. (19) once the control is substituted. With the disturbance
    produced by a linear exosystem the whole loop is linear time-invariant,
    ``s' = M s``, and the samples are ``s(t) = expm(M t) s(0)``: no integration
    error.

    Args:
        params: LIPM parameters.
        gains: Feedback gains of eq. (8).
        estimator: ``False`` for the SFC, ``True`` for the UDE+SFC.
        filter_time_constant: ``tau`` [s] (UDE+SFC only).
        feedforward: Reading of the feed-forward term of eq. (8).
    """

    def __init__(
        self,
        params: LipmParameters,
        gains: FeedbackGains,
        estimator: bool,
        filter_time_constant: float = 0.005,
        feedforward: Feedforward = "acceleration",
    ) -> None:
        if feedforward not in ("acceleration", "velocity"):
            raise InvalidParameterError(
                "feedforward", feedforward, "must be 'acceleration' or 'velocity'"
            )
        self.params = params
        self.gains = gains
        self.estimator = estimator
        self.filter_time_constant = positive("filter_time_constant", filter_time_constant)
        self.feedforward: Feedforward = feedforward

    def system_matrix(self, disturbance: SinusoidalDisturbance) -> np.ndarray:
        """The 8x8 matrix ``M`` of the augmented state ``[x, v, x*, v*, d_hat, exo(3)]``."""
        a, k1, k2 = self.params.a, self.gains.k1, self.gains.k2
        E, _, c_d = disturbance.exosystem()
        M = np.zeros((8, 8))
        M[_X, _V] = 1.0
        M[_XR, _VR] = 1.0
        M[_VR, _XR] = a
        # x'' = nu - d_hat + d, with nu = ff + k1 (x* - x) + k2 (v* - v).
        M[_V, _XR] += k1
        M[_V, _X] -= k1
        M[_V, _VR] += k2
        M[_V, _V] -= k2
        if self.feedforward == "acceleration":
            M[_V, _XR] += a  # x*'' = a x* for the natural-response reference
        else:
            M[_V, _VR] += 1.0
        M[_V, _EXO] += c_d
        if self.estimator:
            tau = self.filter_time_constant
            M[_V, _DH] -= 1.0
            M[_DH, _DH] = -1.0 / tau
            M[_DH, _EXO] = c_d / tau
        M[_EXO, _EXO] = E
        return M

    def simulate(
        self,
        initial_position: float,
        initial_velocity: float,
        disturbance: SinusoidalDisturbance,
        times: ArrayLike,
        initial_estimate: float = 0.0,
    ) -> AxisTrajectory:
        """Sample the closed loop at ``times``.

        The plant and the reference start at the same state.

        Args:
            initial_position: ``x(0) = x*(0)`` [m].
            initial_velocity: ``v(0) = v*(0)`` [m/s].
            disturbance: The disturbance ``d(t)``.
            times: Sample times [s], shape (T,), non-decreasing from >= 0.
            initial_estimate: ``d_hat(0)`` [m/s^2].
        """
        x0 = finite("initial_position", initial_position)
        v0 = finite("initial_velocity", initial_velocity)
        t = np.asarray(times, dtype=float)
        if t.ndim != 1 or t.size == 0 or not np.all(np.isfinite(t)) or np.any(t < 0):
            raise InvalidParameterError("times", times, "must be a non-empty 1-D array of t >= 0")
        M = self.system_matrix(disturbance)
        _, z0, c_d = disturbance.exosystem()
        s0 = np.concatenate([[x0, v0, x0, v0, finite("initial_estimate", initial_estimate)], z0])
        # Uniform grids reuse one matrix exponential; otherwise one per sample.
        steps = np.diff(t)
        if t.size > 1 and np.allclose(steps, steps[0], rtol=0, atol=1e-12):
            Phi = expm(M * steps[0])
            S = np.empty((t.size, 8))
            S[0] = expm(M * t[0]) @ s0
            for j in range(1, t.size):
                S[j] = Phi @ S[j - 1]
        else:
            S = np.array([expm(M * tj) @ s0 for tj in t])
        d = S[:, _EXO] @ c_d
        d_hat = S[:, _DH] if self.estimator else np.zeros(t.size)
        accel = S @ M[_V] - d  # model acceleration = x'' - d
        return AxisTrajectory(
            t=t,
            x=S[:, _X],
            v=S[:, _V],
            x_ref=S[:, _XR],
            v_ref=S[:, _VR],
            d=d,
            d_hat=d_hat,
            acceleration=accel,
        )
