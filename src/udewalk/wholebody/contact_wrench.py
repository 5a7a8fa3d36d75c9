"""The yaw-moment bound of a rectangular contact (the part PlaCo's planar contact lacks).

A rigid rectangular sole of half-length ``X`` (along its x) and half-width ``Y``
pressed on a floor with friction ``mu`` (a pyramid at each corner) can transmit
a wrench ``(f, tau)``, in the sole frame at its centre, iff (Caron, Pham and
Nakamura 2015, the contact wrench cone of a rectangle):

.. math::

    |f_x| \\le \\mu f_z, \\quad |f_y| \\le \\mu f_z, \\quad
    |\\tau_x| \\le Y f_z, \\quad |\\tau_y| \\le X f_z, \\\\
    \\tau_{min} \\le \\tau_z \\le \\tau_{max}, \\\\
    \\tau_{min} = -\\mu (X + Y) f_z + |Y f_x - \\mu \\tau_x| + |X f_y - \\mu \\tau_y|, \\\\
    \\tau_{max} = +\\mu (X + Y) f_z - |Y f_x + \\mu \\tau_x| - |X f_y + \\mu \\tau_y|.

PlaCo 0.10.2's ``PlanarContact`` (``Contact6D``) imposes the first four, not the
yaw bound: its QP may ask an unloaded sole (``f_z = 0``) for tens of N m of yaw
moment, which the floor cannot give, and the real sole spins.
:class:`~udewalk.wholebody.id.InverseDynamicsController` checks its solution
against :func:`yaw_moment_bounds` and solves again when a sole is asked for more.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from udewalk._validation import positive


class YawMomentBounds(NamedTuple):
    """``tau_min <= tau_z <= tau_max`` [N m] for the rest of a contact wrench."""

    tau_min: float
    tau_max: float


def yaw_moment_bounds(
    wrench: ArrayLike, half_length: float, half_width: float, mu: float
) -> YawMomentBounds:
    """The yaw moments a rectangular contact can transmit beside ``wrench``'s other parts.

    Args:
        wrench: ``(f_x, f_y, f_z, tau_x, tau_y, tau_z)`` in the sole frame at its
            centre [N, N m] (``tau_z`` is not read).
        half_length: ``X`` [m].
        half_width: ``Y`` [m].
        mu: Friction coefficient (pyramid).

    Returns:
        The bounds; ``tau_min > tau_max`` when the rest of the wrench is itself
        outside the cone.
    """
    X = positive("half_length", half_length)
    Y = positive("half_width", half_width)
    m = positive("mu", mu)
    fx, fy, fz, tx, ty = np.asarray(wrench, dtype=float).reshape(-1)[:5].tolist()
    reach = m * (X + Y) * fz
    tau_min = -reach + abs(Y * fx - m * tx) + abs(X * fy - m * ty)
    tau_max = reach - abs(Y * fx + m * tx) - abs(X * fy + m * ty)
    return YawMomentBounds(tau_min, tau_max)


def yaw_moment_excess(wrench: ArrayLike, half_length: float, half_width: float, mu: float) -> float:
    """How far ``wrench``'s yaw moment lies outside :func:`yaw_moment_bounds` [N m] (0 inside)."""
    bounds = yaw_moment_bounds(wrench, half_length, half_width, mu)
    tz = float(np.asarray(wrench, dtype=float).reshape(-1)[5])
    return max(0.0, bounds.tau_min - tz, tz - bounds.tau_max)
