"""Dynamics of the 3D-LIPM in the paper's torque form and in ZMP form."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import finite, finite_array
from udewalk.errors import InvalidParameterError
from udewalk.model.lipm_parameters import LipmParameters

Vec2 = NDArray[np.float64]

# Sign of the ankle torque in eqs. (2)-(3): x'' = a x + b u_x, y'' = a y - b u_y.
_TORQUE_SIGN = np.array([1.0, -1.0])


@dataclass(frozen=True)
class LipmState:
    """Horizontal CoM state of the LIPM.

    Attributes:
        position: CoM position relative to the pivot [m], shape (2,) or (T, 2).
        velocity: CoM velocity [m/s], same shape.
        acceleration: CoM acceleration [m/s^2], same shape.
    """

    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]


class Lipm:
    """The decoupled x/y dynamics of the 3D-LIPM.

    Torque form, eqs. (2)-(3), with ``(x, y)`` the CoM relative to the pivot
    (the stance ankle) and ``(u_x, u_y)`` the ankle torques:

    .. math::

        \\ddot x = \\frac{g}{z_c} x + \\frac{1}{m z_c} u_x, \\qquad
        \\ddot y = \\frac{g}{z_c} y - \\frac{1}{m z_c} u_y

    ZMP form, with ``p`` the zero-moment point and ``omega^2 = g / z_c``:

    .. math::

        \\ddot c = \\omega^2 (c - p)

    Both describe the same pendulum: ``u_x = -m g p_x`` and ``u_y = m g p_y``.

    Args:
        params: Mass, CoM height and gravity.
    """

    def __init__(self, params: LipmParameters | None = None) -> None:
        if params is not None and not isinstance(params, LipmParameters):
            raise InvalidParameterError("params", params, "must be LipmParameters")
        self.params = params if params is not None else LipmParameters()

    def acceleration_from_torque(self, position: ArrayLike, torque: ArrayLike) -> Vec2:
        """CoM acceleration [m/s^2] from eqs. (2)-(3).

        Args:
            position: CoM relative to the pivot [m], shape (2,).
            torque: Ankle torques ``(u_x, u_y)`` [N m], shape (2,).
        """
        c = finite_array("position", position, (2,))
        u = finite_array("torque", torque, (2,))
        return self.params.a * c + self.params.b * _TORQUE_SIGN * u

    def torque_from_acceleration(self, position: ArrayLike, acceleration: ArrayLike) -> Vec2:
        """Ankle torques [N m] producing ``acceleration`` at ``position``, eqs. (2)-(3)."""
        c = finite_array("position", position, (2,))
        acc = finite_array("acceleration", acceleration, (2,))
        return _TORQUE_SIGN * (acc - self.params.a * c) / self.params.b

    def acceleration_from_zmp(self, com: ArrayLike, zmp: ArrayLike) -> Vec2:
        """CoM acceleration ``omega^2 (c - p)`` [m/s^2]."""
        c = finite_array("com", com, (2,))
        p = finite_array("zmp", zmp, (2,))
        return self.params.a * (c - p)

    def zmp_from_acceleration(self, com: ArrayLike, acceleration: ArrayLike) -> Vec2:
        """ZMP ``p = c - acceleration / omega^2`` [m] that produces ``acceleration``."""
        c = finite_array("com", com, (2,))
        acc = finite_array("acceleration", acceleration, (2,))
        return c - acc / self.params.a

    def torque_from_zmp(self, zmp: ArrayLike) -> Vec2:
        """Ankle torques [N m] equivalent to a ZMP given relative to the pivot [m]."""
        p = finite_array("zmp", zmp, (2,))
        return -_TORQUE_SIGN * self.params.mass * self.params.gravity * p

    def zmp_from_torque(self, torque: ArrayLike) -> Vec2:
        """ZMP relative to the pivot [m] equivalent to ankle torques [N m]."""
        u = finite_array("torque", torque, (2,))
        return -_TORQUE_SIGN * u / (self.params.mass * self.params.gravity)

    def natural_response(self, position: ArrayLike, velocity: ArrayLike, t: ArrayLike) -> LipmState:
        """Zero-input response (ZMP on the pivot) in closed form.

        .. math::

            c(t) = c_0 \\cosh(\\omega t) + \\frac{\\dot c_0}{\\omega} \\sinh(\\omega t)

        Args:
            position: Initial CoM position relative to the pivot [m], shape (2,).
            velocity: Initial CoM velocity [m/s], shape (2,).
            t: Times [s], scalar or shape (T,).

        Returns:
            The state at each time, shape (2,) for a scalar ``t``, else (T, 2).

        Raises:
            InvalidParameterError: ``t`` not finite, or so long that the state
                (which grows as ``exp(omega t)``) overflows a float.
        """
        c0 = finite_array("position", position, (2,))
        v0 = finite_array("velocity", velocity, (2,))
        times = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(times)):
            finite("t", float("nan"))
        w = self.params.omega
        with np.errstate(over="ignore", invalid="ignore"):
            ch = np.cosh(w * times)[..., None]
            sh = np.sinh(w * times)[..., None]
            # A zero initial component stays 0 exactly (0 * inf would be NaN).
            pos = _times(c0, ch) + _times(v0 / w, sh)
            vel = _times(c0 * w, sh) + _times(v0, ch)
            acc = w * w * pos
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel)) and np.all(np.isfinite(acc))):
            t_max = float(np.max(np.abs(times)))
            raise InvalidParameterError(
                "t",
                t_max if times.ndim else float(times),
                f"the state grows as exp(omega t) (omega = {w:.4g} 1/s) and overflows a float "
                "at this time; ask for shorter times",
            )
        return LipmState(pos, vel, acc)


def _times(coefficient: Vec2, growth: NDArray[np.float64]) -> NDArray[np.float64]:
    """``coefficient * growth``, 0 where the coefficient is 0 (also when growth is inf)."""
    result: NDArray[np.float64] = np.where(coefficient == 0.0, 0.0, coefficient * growth)
    return result
