"""DCM (capture-point) tracking with proportional and integral feedback (DCM-PI).

The baseline used by humanoid stabilizers such as lipm_walking_controller
(Caron et al., ICRA 2019; Englsberger et al., T-RO 2015): the divergent
component of motion ``xi = c + c' / omega`` of the LIPM obeys
``xi' = omega (xi - z)``, so commanding the ZMP

.. math::

    z = \\xi^* - \\frac{\\dot\\xi^*}{\\omega} + k_p (\\xi - \\xi^*)
        + k_i \\int (\\xi - \\xi^*) \\, dt

leaves the DCM error ``e = xi - xi*`` with ``e' = -omega (k_p - 1) e - omega k_i
integral(e)``: for ``k_i = 0`` it decays as ``exp(-(k_p - 1) omega t)``; with
``k_i > 0`` it obeys ``e'' + omega (k_p - 1) e' + omega k_i e = 0`` and a constant
disturbance acceleration ``d`` (``c'' = omega^2 (c - z) + d``) is rejected, the
integral settling at ``d / (omega^2 k_i)``. The CoM follows the DCM at rate
``omega`` (``c' = omega (xi - c)``), so both errors vanish. With the reference
on the LIPM, ``xi* - xi*' / omega = c* - c*'' / omega^2`` is the reference ZMP.

The command is returned as the CoM acceleration ``omega^2 (c - z)`` like the SFC
and UDE+SFC, so the same whole-body layer turns it into torques. Discrete form at
period ``dt``, as a robot runs it: the integral is a sum of ``e dt`` (the current
tick's error included), the ZMP held over the tick.

Anti-windup (conditional integration): the layer below reports the acceleration
it achieved (:meth:`DcmPiAxis.report_applied`); when the ZMP it implies differs
from the command by more than ``saturation_tolerance`` and this tick's integral
increment pushed the command further that way, the increment is undone, so a
saturated ZMP (at the sole's edge) does not wind up the integral.
"""

from __future__ import annotations

import math

from udewalk._validation import finite, non_negative, positive
from udewalk.control.axis_controller import AxisCommand, AxisController
from udewalk.control.gains import FeedbackGains
from udewalk.errors import InvalidParameterError

#: ZMP difference [m] between command and achievement above which the command counts as
#: saturated. Above the ``v dt / 2`` (0.25 mm at 0.5 m/s, 1 ms) by which a tick's mean
#: acceleration (what the kinematic walking loop reports) differs from its start value.
DEFAULT_SATURATION_TOLERANCE = 1e-3


class DcmPiAxis(AxisController):
    """DCM-PI tracking of one horizontal axis (module docstring for the law).

    ``gains`` (the base class's attribute) holds the CoM-error PD that the
    proportional part equals: with ``k_i = 0`` the CoM error obeys eq. (9),
    ``e'' + k2 e' + k1 e = 0``, with ``k1 = omega^2 (k_p - 1)`` and ``k2 = omega k_p``
    (poles ``-omega`` and ``-(k_p - 1) omega``).

    Args:
        omega: LIPM natural frequency ``sqrt(g / z_c)`` [1/s].
        dcm_gain: Proportional gain ``k_p`` on the DCM error (> 1 for stability).
        integral_gain: Integral gain ``k_i`` [1/s] (>= 0).
        dt: Control period [s].
        saturation_tolerance: ZMP difference [m] beyond which a reported
            achievement counts as saturated (anti-windup).
    """

    def __init__(
        self,
        omega: float,
        dcm_gain: float,
        integral_gain: float = 0.0,
        dt: float = 1e-3,
        *,
        saturation_tolerance: float = DEFAULT_SATURATION_TOLERANCE,
    ) -> None:
        self.omega = positive("omega", omega)
        self.dcm_gain = finite("dcm_gain", dcm_gain)
        if self.dcm_gain <= 1.0:
            raise InvalidParameterError(
                "dcm_gain", dcm_gain, "must be > 1 (the DCM error grows as exp((1 - k_p) omega t))"
            )
        self.integral_gain = non_negative("integral_gain", integral_gain)
        self.saturation_tolerance = non_negative("saturation_tolerance", saturation_tolerance)
        w = self.omega
        super().__init__(
            FeedbackGains(k1=w * w * (self.dcm_gain - 1.0), k2=w * self.dcm_gain),
            dt,
            "acceleration",
        )
        self.reset()

    @classmethod
    def from_gains(
        cls, gains: FeedbackGains, omega: float, dt: float = 1e-3, **kwargs: float
    ) -> DcmPiAxis:
        """The DCM-PI whose DCM error obeys ``e'' + k2 e' + k1 e = 0`` (eq. (9)'s polynomial).

        ``k_p = 1 + k2 / omega`` and ``k_i = k1 / omega``: the DCM error settles
        like the SFC's CoM error with the same gains.
        """
        w = positive("omega", omega)
        return cls(w, 1.0 + gains.k2 / w, gains.k1 / w, dt, **kwargs)

    def reset(self) -> None:
        """Forget the integral and the last command."""
        self.integral = 0.0  # [m s]
        self._increment = 0.0
        self._x = 0.0
        self._zmp: float | None = None

    def _advance(self, x: float, v: float, x_ref: float, v_ref: float, a_ref: float) -> AxisCommand:
        """ZMP of the DCM-PI law as a CoM acceleration; see :meth:`AxisController.step`."""
        w = self.omega
        xi = x + v / w
        xi_ref = x_ref + v_ref / w
        xi_ref_dot = v_ref + a_ref / w
        error = xi - xi_ref
        self._increment = error * self.dt
        self.integral += self._increment
        zmp = xi_ref - xi_ref_dot / w + self.dcm_gain * error + self.integral_gain * self.integral
        acceleration = w * w * (x - zmp)
        if not math.isfinite(acceleration):
            raise InvalidParameterError("x", x, "gives a non-finite DCM-PI command")
        self._x, self._zmp = x, zmp
        return AxisCommand._unchecked(nu=acceleration, acceleration=acceleration, d_hat=0.0)

    def report_applied(self, acceleration: float) -> None:
        """Undo this tick's integral increment if the achieved ZMP was saturated against it."""
        a = finite("acceleration", acceleration)
        if self._zmp is None:
            return
        zmp_applied = self._x - a / (self.omega * self.omega)
        excess = self._zmp - zmp_applied
        if abs(excess) > self.saturation_tolerance and self._increment * excess > 0.0:
            self.integral -= self._increment
            self._increment = 0.0
