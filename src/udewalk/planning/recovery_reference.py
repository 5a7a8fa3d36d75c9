"""A closed-form reference for one recovery step, cheap enough to make inside a tick.

After a step adjustment (:mod:`udewalk.planning.step_adjuster`) the CoM/ZMP
reference is replanned from the measured CoM state ``(c0, v0)`` at ``t0``:

- until touchdown the ZMP is held at ``p`` on the stance sole (its centre, or
  ``p_world_zmp``: the ankle's point nearest the capture point), shifted by
  ``zmp_shift`` (``-d_hat / omega^2`` when the estimate is in the prediction), so
  the capture point runs ``xi(t) = p + (xi0 - p) e^{omega (t - t0)}`` and the CoM
  ``c = p + A e^{omega tau} + B e^{-omega tau}`` with ``A = (xi0 - p) / 2``,
  ``B = c0 - p - A``;
- from touchdown on (both feet down, a double support that does not end) the
  capture point converges to the feet's midpoint ``g`` at rate ``k``:
  ``xi = g + (xi_td - g) e^{-k tau}``, and the CoM, from ``c' = -omega (c - xi)``,
  ``c = g + K e^{-k tau} + C e^{-omega tau}`` with ``K = omega (xi_td - g) / (omega - k)``.

The swing foot starts from the pose and velocity it had on the previous
reference (no jump) and follows quintic polynomials to the landing point, at
rest there; the vertical one has a bump that lifts it to ``foot_height``
above the ground when it starts low (a standing start). Everything is a few
exponentials per sample (no QP): PlaCo's ``WalkPatternGenerator.replan`` costs
5.8 ms median on Talos.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import finite_array, non_negative, positive
from udewalk.errors import InvalidParameterError
from udewalk.planning.base import ReferenceSample, Stance, SupportPhase, WalkReference
from udewalk.planning.footsteps import Footstep, FootstepPlan, Side
from udewalk.planning.support_polygon import SoleRectangles, SupportPolygon


def _quintic(
    x0: NDArray, v0: NDArray, x1: NDArray, duration: float, v1: NDArray | None = None
) -> NDArray[np.float64]:
    """Coefficients (6, n) of x(s), s in [0, 1]: x(0) = x0, x'(0) = v0 D, x''(0) = 0,
    x(1) = x1, x'(1) = v1 D (default 0), x''(1) = 0."""
    d0 = v0 * duration
    dx = x1 - x0 - d0
    coeffs = np.stack(
        [x0, d0, 0.0 * x0, 10.0 * dx + 4.0 * d0, -15.0 * dx - 7.0 * d0, 6.0 * dx + 3.0 * d0]
    )
    if v1 is not None:
        # The part with x(0) = x(1) = 0, x'(0) = 0, x'(1) = d1 and no curvature at
        # either end: d1 s^3 (1 - s)(3 s - 4) = d1 (-4 s^3 + 7 s^4 - 3 s^5).
        d1 = np.asarray(v1, dtype=float) * duration
        coeffs = coeffs + np.stack([0.0 * d1, 0.0 * d1, 0.0 * d1, -4.0 * d1, 7.0 * d1, -3.0 * d1])
    return coeffs


_RECTANGLES: dict[tuple[float, float, float, float], SoleRectangles] = {}


def _sole_rectangles(length: float, width: float, offset: ArrayLike) -> SoleRectangles:
    """Both soles' rectangles (the same for each), made once per size: the polygons
    of a recovery reference are built in the tick that plans it, and
    :meth:`SoleRectangles.of` gives :meth:`SupportPolygon.of_feet`'s polygon without
    its checks of each sole's size and of the hull's convexity (the hull is convex
    by construction), about half of its ~0.1 ms a polygon on Talos."""
    o = np.asarray(offset, dtype=float)
    key = (float(length), float(width), float(o[0]), float(o[1]))
    rectangles = _RECTANGLES.get(key)
    if rectangles is None:
        rectangles = _RECTANGLES[key] = SoleRectangles([length] * 2, [width] * 2, [o, o])
    return rectangles


class _RecoveryPhase(SupportPhase):
    """A support phase of a recovery reference whose polygon is made when it is
    first asked for (the hull of ``soles`` at ``transforms``, then kept).

    The reference is made inside the tick that plans the step, and the polygons of
    its phases were a third of that (0.1-0.4 ms each on a loaded machine, in a tick
    whose code is not in the caches); the dynamics controller reads the final
    double support's only in its checks after the touchdown, the single
    support's not at all.
    """

    def __init__(
        self,
        t_start: float,
        t_end: float,
        stance: Stance,
        footsteps: tuple[Footstep, ...],
        polygon: SupportPolygon | SoleRectangles,
    ) -> None:
        # ``polygon``: the soles' rectangles to make it from, or made (a copy).
        lazy = isinstance(polygon, SoleRectangles)
        for name, value in (
            ("t_start", t_start),
            ("t_end", t_end),
            ("stance", stance),
            ("footsteps", footsteps),
            ("_soles" if lazy else "polygon", polygon),
        ):
            object.__setattr__(self, name, value)
        self.__post_init__()

    def __getattr__(self, name: str) -> Any:
        # Reached only for what is not set: the polygon before its first use.
        if name != "polygon" or "_soles" not in self.__dict__:
            raise AttributeError(name)
        footsteps = self.__dict__["footsteps"]
        polygon = self.__dict__["_soles"].of(
            [f.T_world_sole for f in footsteps], tuple(range(len(footsteps)))
        )
        object.__setattr__(self, "polygon", polygon)
        return polygon


def _eval(coeffs: NDArray, s: float) -> tuple[NDArray, NDArray]:
    """Position and d/ds of a polynomial of :func:`_quintic`."""
    powers = np.array([1.0, s, s * s, s**3, s**4, s**5])
    dpowers = np.array([0.0, 1.0, 2 * s, 3 * s * s, 4 * s**3, 5 * s**4])
    return powers @ coeffs, dpowers @ coeffs


class RecoveryStepReference(WalkReference):
    """One recovery step from ``t0``: (double support until ``t_lift``,) the swing,
    then both feet down for good.

    Args:
        t0: Start [s] (the adjustment's tick).
        omega: LIPM frequency [1/s].
        p_world_com: Measured CoM [m], shape (2,) or (3,) (its height is ``com_height``).
        v_world_com: Measured CoM velocity [m/s], shape (2,) or (3,).
        com_height: CoM height of the reference [m] (absolute z).
        stance: The stance sole.
        T_world_swing: Swing sole pose at ``t0`` on the previous reference, (4, 4).
        v_world_swing: Its velocity [m/s], shape (3,).
        p_world_landing: Landing point of the swing sole centre [m], shape (2,).
        t_lift: Lift-off [s] (``t0`` for a swing already in the air).
        t_touchdown: Touchdown [s].
        R_world_trunk: Trunk orientation to hold, (3, 3).
        foot_length: Sole length [m].
        foot_width: Sole width [m].
        foot_height: Clearance of a swing starting on the ground [m].
        zmp_shift: Added to the stance sole centre for the ZMP until touchdown [m], (2,).
        convergence_ratio: ``k / omega`` after touchdown, in (0, 1).
        foot_offset: Centre of the sole rectangle in the sole frame [m], (2,).
        p_world_zmp: ZMP until touchdown before ``zmp_shift`` [m], (2,); None:
            the stance sole centre.
        landing_speed: Downward speed of the swing sole at touchdown [m/s].
    """

    def __init__(
        self,
        t0: float,
        omega: float,
        p_world_com: ArrayLike,
        v_world_com: ArrayLike,
        com_height: float,
        stance: Footstep,
        T_world_swing: ArrayLike,
        v_world_swing: ArrayLike,
        p_world_landing: ArrayLike,
        t_lift: float,
        t_touchdown: float,
        R_world_trunk: ArrayLike,
        foot_length: float,
        foot_width: float,
        foot_height: float,
        zmp_shift: ArrayLike = (0.0, 0.0),
        convergence_ratio: float = 0.3,
        foot_offset: ArrayLike = (0.0, 0.0),
        p_world_zmp: ArrayLike | None = None,
        landing_speed: float = 0.0,
    ) -> None:
        if not t0 <= t_lift < t_touchdown:
            raise InvalidParameterError(
                "t_touchdown", t_touchdown, f"needs t0={t0} <= t_lift={t_lift} < t_touchdown"
            )
        w = positive("omega", omega)
        k = positive("convergence_ratio", convergence_ratio) * w
        if k >= w:
            raise InvalidParameterError("convergence_ratio", convergence_ratio, "must be < 1")
        self.t0, self.t_lift, self.t_touchdown = float(t0), float(t_lift), float(t_touchdown)
        self._w, self._k = w, k
        self.com_height = float(com_height)
        c0 = np.asarray(p_world_com, dtype=float)[:2]
        v0 = np.asarray(v_world_com, dtype=float)[:2]
        T_swing = finite_array("T_world_swing", T_world_swing, (4, 4)).copy()
        swing_side: Side = "left" if stance.side == "right" else "right"
        ground = float(stance.T_world_sole[2, 3])
        T_land = T_swing.copy()
        T_land[:2, 3] = finite_array("p_world_landing", p_world_landing, (2,))
        T_land[2, 3] = ground
        swing_start = T_swing.copy()
        if t_lift > t0:  # a standing start: the swing foot is on the ground
            swing_start[2, 3] = ground
        self.landed = Footstep(swing_side, T_land)
        self.stance = stance
        self.swing_side = swing_side
        # CoM before touchdown: ZMP held at p.
        self.zmp_shift = finite_array("zmp_shift", zmp_shift, (2,)).copy()
        base = (
            stance.T_world_sole[:2, 3]
            if p_world_zmp is None
            else finite_array("p_world_zmp", p_world_zmp, (2,))
        )
        p = base + self.zmp_shift
        xi0 = c0 + v0 / w
        self._p = p
        self._A = (xi0 - p) / 2.0
        self._B = c0 - p - self._A
        c_td = self._before(self.t_touchdown)[0]
        tau = self.t_touchdown - self.t0
        xi_td = p + (xi0 - p) * math.exp(w * tau)
        self.xi_touchdown = xi_td
        g = 0.5 * (stance.T_world_sole[:2, 3] + T_land[:2, 3])
        self._g = g
        self._K = w / (w - k) * (xi_td - g)
        self._C = c_td - g - self._K
        # Swing foot.
        v_swing = finite_array("v_world_swing", v_world_swing, (3,))
        if t_lift > t0:
            v_swing = np.zeros(3)
        self._swing_T0 = swing_start
        duration = self.t_touchdown - self.t_lift
        self._swing_duration = duration
        self._swing_xy = _quintic(swing_start[:2, 3], v_swing[:2], T_land[:2, 3], duration)
        z0 = float(swing_start[2, 3])
        # The sole comes down at ``landing_speed``: a swing that ends at rest hovers
        # within a millimetre of the floor for its last ~50 ms, touches early with
        # any tracking error and is pressed into the floor while the contact is off.
        self._swing_z = _quintic(
            np.array([z0]),
            v_swing[2:3],
            np.array([ground]),
            duration,
            np.array([-non_negative("landing_speed", landing_speed)]),
        )
        self._bump = max(0.0, float(foot_height) - (z0 - ground))
        self._R_trunk = finite_array("R_world_trunk", R_world_trunk, (3, 3)).copy()
        # Phases.
        soles = _sole_rectangles(foot_length, foot_width, foot_offset)
        swing_foot = Footstep(swing_side, swing_start)
        pair = (stance, swing_foot) if stance.side == "left" else (swing_foot, stance)
        phases: list[SupportPhase] = []
        if t_lift > t0:
            phases.append(_RecoveryPhase(t0, t_lift, "double", pair, soles))
        phases.append(_RecoveryPhase(t_lift, t_touchdown, stance.side, (stance,), soles))
        landed = (stance, self.landed) if stance.side == "left" else (self.landed, stance)
        phases.append(_RecoveryPhase(t_touchdown, math.inf, "double", landed, soles))
        super().__init__(
            tuple(phases),
            FootstepPlan((swing_foot, stance, self.landed), 0.0),
            w,
            0.0,
            foot_length,
            foot_width,
        )

    # ------------------------------------------------------------ CoM
    def _before(self, t: float) -> tuple[NDArray, NDArray, NDArray]:
        w = self._w
        tau = t - self.t0
        ep, em = math.exp(w * tau), math.exp(-w * tau)
        c = self._p + self._A * ep + self._B * em
        v = w * (self._A * ep - self._B * em)
        a = w * w * (c - self._p)
        return c, v, a

    def _after(self, t: float) -> tuple[NDArray, NDArray, NDArray]:
        w, k = self._w, self._k
        tau = t - self.t_touchdown
        ek, ew = math.exp(-k * tau), math.exp(-w * tau)
        c = self._g + self._K * ek + self._C * ew
        v = -k * self._K * ek - w * self._C * ew
        a = k * k * self._K * ek + w * w * self._C * ew
        return c, v, a

    def _com(self, t: float) -> tuple[NDArray, NDArray, NDArray]:
        t = max(t, self.t0)
        return self._before(t) if t < self.t_touchdown else self._after(t)

    def com(self, t: float) -> NDArray[np.float64]:
        """CoM [m], shape (3,)."""
        c = self._com(t)[0]
        return np.array([c[0], c[1], self.com_height])

    def zmp(self, t: float) -> NDArray[np.float64]:
        """ZMP ``c - a / omega^2`` [m], shape (2,)."""
        c, _, a = self._com(t)
        return np.asarray(c - a / (self._w * self._w))

    def dcm(self, t: float) -> NDArray[np.float64]:
        """Capture point ``c + v / omega`` of the reference [m], shape (2,)."""
        c, v, _ = self._com(t)
        return np.asarray(c + v / self._w)

    # ------------------------------------------------------------ feet
    def swing_pose(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Swing sole pose (4, 4) and velocity [m/s] (3,) at ``t``."""
        if t <= self.t_lift:
            return self._swing_T0, np.zeros(3)
        if t >= self.t_touchdown:
            return self.landed.T_world_sole, np.zeros(3)
        D = self._swing_duration
        s = (t - self.t_lift) / D
        xy, dxy = _eval(self._swing_xy, s)
        z, dz = _eval(self._swing_z, s)
        bump = self._bump * 64.0 * s**3 * (1.0 - s) ** 3
        dbump = self._bump * 64.0 * 3.0 * s * s * (1.0 - s) ** 2 * (1.0 - 2.0 * s)
        T = self._swing_T0.copy()
        T[:2, 3] = xy
        T[2, 3] = z[0] + bump
        return T, np.array([dxy[0], dxy[1], dz[0] + dbump]) / D

    def sample(self, t: float) -> ReferenceSample:
        """The reference at ``t`` [s] (held at ``t0`` before it)."""
        c, v, a = self._com(t)
        T_swing, _ = self.swing_pose(t)
        T_stance = self.stance.T_world_sole
        left, right = (T_stance, T_swing) if self.stance.side == "left" else (T_swing, T_stance)
        return ReferenceSample(
            t=t,
            p_world_com=np.array([c[0], c[1], self.com_height]),
            v_world_com=np.array([v[0], v[1], 0.0]),
            a_world_com=np.array([a[0], a[1], 0.0]),
            p_world_zmp=c - a / (self._w * self._w),
            T_world_left=left,
            T_world_right=right,
            R_world_trunk=self._R_trunk,
            phase=self.phase_at(t),
        )


class ResumedWalkReference(WalkReference):
    """A walk planned from rest (its own clock from 0) followed from ``t0`` on: the
    rest of a walk after a recovery, planned from the landed feet.

    ``sample(t)`` is the inner plan's at ``t - t0`` with the time and the support
    phase shifted (the phases are the inner ones moved by ``t0``, one to one).

    Args:
        inner: The plan, from its own ``t = 0``.
        t0: When it starts on the controller's clock [s].
    """

    def __init__(self, inner: WalkReference, t0: float) -> None:
        import dataclasses

        self.inner = inner
        self.t0 = float(t0)
        shifted = tuple(
            dataclasses.replace(p, t_start=p.t_start + self.t0, t_end=p.t_end + self.t0)
            for p in inner.phases
        )
        self._index = {id(p): k for k, p in enumerate(inner.phases)}
        super().__init__(
            shifted,
            inner.footstep_plan,
            inner.omega,
            inner.sample_dt,
            inner.foot_length,
            inner.foot_width,
        )

    def com(self, t: float) -> NDArray[np.float64]:
        """CoM [m], shape (3,)."""
        return self.inner.com(t - self.t0)

    def zmp(self, t: float) -> NDArray[np.float64]:
        """ZMP [m], shape (2,)."""
        return self.inner.zmp(t - self.t0)

    def sample(self, t: float) -> ReferenceSample:
        """The inner plan's sample at ``t - t0``, on this clock."""
        import dataclasses

        s = self.inner.sample(t - self.t0)
        k = self._index.get(id(s.phase))
        phase = self.phases[k] if k is not None else self.phase_at(t)
        return dataclasses.replace(s, t=t, phase=phase)
