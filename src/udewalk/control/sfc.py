"""State-feedback controller (SFC), eqs. (6)-(8)."""

from __future__ import annotations

from udewalk.control.axis_controller import AxisCommand, AxisController, Feedforward
from udewalk.control.gains import FeedbackGains


class SfcAxis(AxisController):
    """The SFC of one axis: it cancels the pendulum term and tracks with a PD.

    With ``u_x = (u_ax + nu_x) / b`` (eq. (6)) the model becomes ``x'' = nu_x``
    (eq. (7)), and

    .. math::

        \\nu_x = \\ddot x^* + k_1 (x^* - x) + k_2 (\\dot x^* - \\dot x)  \\quad (8)

    The commanded model acceleration is ``nu``; a disturbance ``d`` leaves the
    error dynamics ``e'' + k2 e' + k1 e = -d``.

    Args:
        gains: Feedback gains.
        dt: Control period [s].
        feedforward: Reading of the feed-forward term of eq. (8).
    """

    def __init__(
        self, gains: FeedbackGains, dt: float = 1e-3, feedforward: Feedforward = "acceleration"
    ) -> None:
        super().__init__(gains, dt, feedforward)

    def _advance(self, x: float, v: float, x_ref: float, v_ref: float, a_ref: float) -> AxisCommand:
        """Command of eq. (8); see :meth:`AxisController.step`."""
        nu = self.outer_loop(x, v, x_ref, v_ref, a_ref)
        return AxisCommand._unchecked(nu=nu, acceleration=nu, d_hat=0.0)

    def reset(self) -> None:
        """The SFC has no state."""
