"""The reduced plant: a two-axis LIPM driven by a ZMP clamped to the support polygon."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._records import unchecked
from udewalk._validation import finite_array, positive
from udewalk.model.lipm_parameters import LipmParameters
from udewalk.planning.support_polygon import SupportPolygon
from udewalk.plants.base import ComMeasurement, Plant
from udewalk.plants.push import PushSchedule


@dataclass(frozen=True, eq=False)
class LipmStep:
    """What one tick of :class:`LipmPlant` applied (world x-y, shape (2,) each).

    Attributes:
        t: Start of the tick [s].
        zmp_commanded: ZMP the controller asked for [m].
        zmp_applied: ZMP actually applied, clamped to the support polygon [m].
        clamped: Whether the command was outside the polygon.
        acceleration_applied: Tick average of the model acceleration
            ``omega^2 (c - p_applied)`` [m/s^2], i.e. the measured change of CoM
            velocity over the tick minus the push's share: what the UDE must be
            told (:meth:`~udewalk.control.ComController.report_applied`).
        push_acceleration: Tick average of the push acceleration ``F / m`` [m/s^2]
            (the true disturbance ``d``).
    """

    t: float
    zmp_commanded: NDArray[np.float64]
    zmp_applied: NDArray[np.float64]
    clamped: bool
    acceleration_applied: NDArray[np.float64]
    push_acceleration: NDArray[np.float64]


class LipmPlant(Plant):
    """The 3D-LIPM in ZMP form with pushes, integrated exactly over each tick.

    .. math::

        \\ddot c = \\omega^2 (c - p) + \\frac{F_{xy}(t)}{m}

    The ZMP ``p`` is held over the tick (zero-order hold) after clamping to the
    current support polygon (the stance sole, or the convex hull of both soles).
    Pushes are piecewise constant; a tick is split at push start and end times,
    and on each piece, with ``u = p - F / (m omega^2)``,

    .. math::

        c(t) = u + (c_0 - u) \\cosh \\omega t + \\frac{\\dot c_0}{\\omega} \\sinh \\omega t

    so the result does not depend on ``dt`` (up to the hold of ``p``).

    Args:
        params: Mass, CoM height and gravity.
        p_world_com: Initial CoM [m], shape (2,) or (3,) (z is ``params.com_height``).
        v_world_com: Initial CoM velocity [m/s], shape (2,) or (3,).
        dt: Tick period [s].
        pushes: Forces applied to the CoM (every push acts on the CoM here).
        support: Initial support polygon; ``None`` leaves the ZMP unclamped.
    """

    def __init__(
        self,
        params: LipmParameters,
        p_world_com: ArrayLike,
        v_world_com: ArrayLike = (0.0, 0.0),
        dt: float = 1e-3,
        pushes: PushSchedule | None = None,
        support: SupportPolygon | None = None,
    ) -> None:
        super().__init__(pushes)
        self.params = params
        self._dt = positive("dt", dt)
        # The horizontal CoM state (x, y, x', y') in Python floats.
        self._state: tuple[float, float, float, float] = (
            *_horizontal("p_world_com", p_world_com).tolist(),
            *_horizontal("v_world_com", v_world_com).tolist(),
        )
        self._ticks = 0
        self.support = support

    @property
    def t(self) -> float:
        """Current time [s] (ticks times ``dt``, no accumulated rounding)."""
        return self._ticks * self._dt

    @property
    def dt(self) -> float:
        """Tick period [s]."""
        return self._dt

    @property
    def omega(self) -> float:
        """``sqrt(g / z_c)`` [1/s]."""
        return self.params.omega

    def set_support(self, support: SupportPolygon | None) -> None:
        """Set the polygon the ZMP is clamped to from the next tick on."""
        self.support = support

    def measure_com(self) -> ComMeasurement:
        """The exact CoM state (the plant has no sensor noise)."""
        cx, cy, vx, vy = self._state
        return ComMeasurement(
            t=self.t,
            p_world_com=np.array([cx, cy, self.params.com_height]),
            v_world_com=np.array([vx, vy, 0.0]),
        )

    def horizontal_state(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The horizontal CoM position [m] and velocity [m/s], shape (2,) each."""
        cx, cy, vx, vy = self._state
        return np.array([cx, cy]), np.array([vx, vy])

    def step(self, p_world_zmp: ArrayLike) -> LipmStep:
        """Advance one tick with the commanded ZMP [m], shape (2,)."""
        p_cmd = finite_array("p_world_zmp", p_world_zmp, (2,))
        t0 = self.t
        _, _, vx0, vy0 = self._state
        p, clamped, ix, iy = self._advance(p_cmd)
        _, _, vx, vy = self._state
        mdt, dt = self.params.mass * self._dt, self._dt
        ax, ay = ix / mdt, iy / mdt
        return unchecked(
            LipmStep,
            t=t0,
            zmp_commanded=p_cmd,
            zmp_applied=p,
            clamped=clamped,
            acceleration_applied=np.array([(vx - vx0) / dt - ax, (vy - vy0) / dt - ay]),
            push_acceleration=np.array([ax, ay]),
        )

    def _advance(
        self, p_cmd: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], bool, float, float]:
        """One tick with the (checked) ZMP command ``p_cmd``, shape (2,): the ZMP
        applied, whether it was clamped, and the integral of the push force over the
        tick [N s] (x, y)."""
        support = self.support
        if support is None:
            p, clamped = p_cmd.copy(), False
        else:
            clamped = not support.contains(p_cmd, tolerance=0.0)
            p = support.clamp(p_cmd) if clamped else p_cmd.copy()
        t0 = self.t
        t1 = (self._ticks + 1) * self._dt
        pushes = self.pushes.pushes
        w = self.params.omega
        # Per axis on Python floats: the same operations, in the same order, as on
        # numpy's (2,) arrays (elementwise IEEE arithmetic), without their overhead.
        cx, cy, vx, vy = self._state
        px, py = p.tolist()
        ix = iy = 0.0  # integral of F_xy over the tick [N s]
        fx = fy = 0.0  # the force without pushes (PushSchedule.force_at's zeros)
        pieces: Iterable[tuple[float, float]] = ((t0, t1),)
        if pushes:  # the tick split at the pushes' starts and ends
            times = [t0, t1]
            for push in pushes:
                times += [b for b in (push.start, push.end) if t0 < b < t1]
            times.sort()
            pieces = zip(times[:-1], times[1:], strict=True)
        mw2 = self.params.mass * w * w
        for a, b in pieces:
            h = b - a
            if h <= 0.0:
                continue
            if pushes:
                fx, fy = self.pushes.force_at(a)[:2].tolist()
            ux, uy = px - fx / mw2, py - fy / mw2
            ch, sh = math.cosh(w * h), math.sinh(w * h)
            cx, vx = ux + (cx - ux) * ch + vx / w * sh, (cx - ux) * w * sh + vx * ch
            cy, vy = uy + (cy - uy) * ch + vy / w * sh, (cy - uy) * w * sh + vy * ch
            ix += fx * h
            iy += fy * h
        self._state = (cx, cy, vx, vy)
        self._ticks += 1
        return p, clamped, ix, iy


def _horizontal(name: str, value: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float)
    if arr.shape == (3,):
        arr = arr[:2]
    return finite_array(name, arr, (2,)).copy()
