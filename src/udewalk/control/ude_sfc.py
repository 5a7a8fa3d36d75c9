"""UDE-augmented state-feedback controller (UDE+SFC), eqs. (12)-(21)."""

from __future__ import annotations

import math

from udewalk._validation import finite, positive
from udewalk.control.axis_controller import AxisCommand, AxisController, Feedforward
from udewalk.control.gains import FeedbackGains


class UdeSfcAxis(AxisController):
    """The SFC of eq. (8) plus the UDE estimate of the disturbance, one axis.

    The control is eq. (12) with ``u_dx = -d_hat`` (eq. (13)), so the commanded
    model acceleration is ``nu - d_hat``. The estimate is the disturbance seen
    through the filter of eq. (16), ``d_hat = d / (1 + tau s)``, i.e. eq. (17):

    .. math::

        \\tau \\dot{\\hat d} + \\hat d = d = \\ddot x - a_{\\mathrm{applied}}

    where ``a_applied`` is the model acceleration actually applied (without the
    disturbance). When the plant applies what was commanded,
    ``a_applied = nu - d_hat`` and this is eq. (19), whose integral is eq. (20).
    Taking the *applied* acceleration instead of the commanded one keeps the
    estimate right when a lower layer saturates (no wind-up).

    Discrete form at period ``dt``, as a robot runs it: the disturbance over the
    last tick is ``(v_k - v_{k-1}) / dt - a_applied_{k-1}``, and the filter is
    discretized exactly for an input held over the tick,
    ``d_hat_k = alpha d_hat_{k-1} + (1 - alpha) d_k`` with
    ``alpha = exp(-dt / tau)``.

    Args:
        gains: Feedback gains of eq. (8).
        filter_time_constant: ``tau`` of eq. (16) [s].
        dt: Control period [s].
        feedforward: Reading of the feed-forward term of eq. (8).
        initial_estimate: ``d_hat`` at the first tick [m/s^2].
    """

    def __init__(
        self,
        gains: FeedbackGains,
        filter_time_constant: float = 0.005,
        dt: float = 1e-3,
        feedforward: Feedforward = "acceleration",
        initial_estimate: float = 0.0,
    ) -> None:
        super().__init__(gains, dt, feedforward)
        self.filter_time_constant = positive("filter_time_constant", filter_time_constant)
        self.initial_estimate = finite("initial_estimate", initial_estimate)
        self._alpha = math.exp(-self.dt / self.filter_time_constant)
        self.reset()

    def reset(self) -> None:
        """Forget the estimate and the last measurement."""
        self.d_hat = self.initial_estimate
        self._v_prev: float | None = None
        self._a_applied_prev = 0.0

    def _advance(self, x: float, v: float, x_ref: float, v_ref: float, a_ref: float) -> AxisCommand:
        """Update the estimate and compute ``nu - d_hat``; see :meth:`AxisController.step`."""
        if self._v_prev is not None:
            d_measured = (v - self._v_prev) / self.dt - self._a_applied_prev
            self.d_hat = self._alpha * self.d_hat + (1.0 - self._alpha) * d_measured
        nu = self.outer_loop(x, v, x_ref, v_ref, a_ref)
        acceleration = nu - self.d_hat
        self._v_prev = v
        self._a_applied_prev = acceleration
        return AxisCommand._unchecked(nu=nu, acceleration=acceleration, d_hat=self.d_hat)

    def report_applied(self, acceleration: float) -> None:
        """Use ``acceleration`` [m/s^2] instead of the command for the next estimate."""
        self._a_applied_prev = finite("acceleration", acceleration)
