"""Capture-point step adjustment: where and when the next foot must land.

The LIPM's capture point (DCM) ``xi = c + c_dot / omega`` moves away from the
ZMP ``p``; a disturbance estimate ``d_hat`` [m/s^2] held constant (the UDE's)
adds a drift:

.. math::

    \\dot\\xi = \\omega (\\xi - p) + \\hat d / \\omega
             = \\omega \\left(\\xi + \\hat d / \\omega^2 - p\\right).

So the *effective* capture point ``xi_e = xi + d_hat / omega^2`` obeys the
undisturbed law, and with the ZMP held at the stance sole ``p`` it reaches

.. math::

    \\xi_e(T) = p + (\\xi_e(0) - p)\\, \\sigma, \\qquad \\sigma = e^{\\omega T}

at the touchdown after ``T``. The ankle keeps working in the swing: the ZMP
``p`` is the point of the stance sole nearest the capture point, ``zmp_margin``
inside its edges (:meth:`StepAdjuster.ankle_zmp`), which slows the divergence
(``p`` at the sole centre gives the plain capture step). The robot comes to
rest over a new foot at ``u`` (ZMP there, CoM leaning ``d_hat / omega^2`` into
the force) when ``xi_e(T) = u``. With the DCM offset ``b = xi_e(T) - u``
(Khadiv et al., 2016) this is linear in ``(u, sigma, b)`` (stance sole frame,
``p`` the ZMP in it):

.. math::

    u + b - r \\sigma = p, \\qquad r = \\xi_e(0) - p,

and :meth:`StepAdjuster.adjust` solves the QP (ProxQP's dense solver, the
problem ``qpsolvers.solve_qp(..., solver="proxqp")`` poses: :func:`solve_proxqp`)
in the stance sole's frame:

.. math::

    \\min\\; w_u \\lVert u - u_0 \\rVert^2 + w_\\sigma (\\sigma - \\sigma_0)^2
         + w_b \\lVert b - b_0 \\rVert^2

subject to the equality above, the reach box of ``u`` (step length forward and
back, lateral distance between ``min_width`` and ``max_width`` on the swing
foot's side: no crossing, no leg collision) and ``sigma`` between the timing
limits. ``b`` is left free (a large weight): the QP is always feasible, and a
push beyond the reach gives a step clamped at the limit whose ``b`` is not
captured (``captured`` False; the next step follows).

:meth:`StepAdjuster.needs_step` is the trigger: ``xi_e`` is farther from the
plan's capture point than a sole can hold (its half length / width less
``capture_margin``, in the sole's axes). The deviation ``delta`` grows as
``sigma``; with the stance ZMP up to that room ``r`` off the plan's it is
``|delta| sigma - r (sigma - 1)`` at touchdown, which the next sole holds while
it is below ``r``, i.e. while ``|delta| <= r``, whatever the time left.
Standing, ``xi_e`` is closer than ``standing_trigger_margin`` to the edge of
the double-support polygon (or out of it): the CoP cannot sit on the very edge,
and a foot that starts to roll over it unloads the other one.

Without ``use_d_hat`` the prediction takes ``d_hat = 0``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import finite, finite_array, non_negative, positive
from udewalk.errors import InvalidParameterError, MissingOptionalDependencyError
from udewalk.planning.footsteps import Side
from udewalk.planning.support_polygon import SupportPolygon

# ProxQP is imported with this module, not in the first StepAdjuster: that is built
# in the run loop's first tick, where a SIGINT's KeyboardInterrupt could land inside
# proxsuite 0.8.0's nanobind module set-up, which then aborts the process
# ("Critical nanobind error", exit -6) instead of leaving a final summary.
try:
    from proxsuite import proxqp
except ImportError:  # pragma: no cover - a declared dependency
    proxqp = None

#: Gap [m] kept between the soles beyond PlaCo's 1 cm overlap margin on each side
#: (the minimum step width when the legs' geometry is not known).
LEG_CLEARANCE = 0.03
#: Distance [m] kept between the legs' collision geometry (thighs, shanks) of a
#: step that brings the feet together.
LEG_GAP_CLEARANCE = 0.01


@dataclass(frozen=True)
class StepAdjusterConfig:
    """Reach, timing and weights of the step adjustment.

    Attributes:
        use_d_hat: Include the disturbance estimate in the prediction (off by
            default: held as a sustained force it over-predicts a 0.1 s push,
            measured on Talos in the stepping issue's report).
        check_period: How often the controller asks :meth:`StepAdjuster.needs_step` [s].
        max_step_length: Largest forward or backward offset of the new sole from
            the stance sole [m] (the spec's ``walking.max_step_length``).
        min_width: Smallest lateral distance between the sole centres [m] (no
            crossing, no leg collision).
        max_width: Largest lateral distance between the sole centres [m].
        step_duration: Nominal swing duration of a recovery step [s].
        min_step_duration: Shortest swing [s].
        max_step_duration: Longest swing [s].
        min_remaining: Shortest time to touchdown of a retargeted swing [s].
        lift_off_delay: Standing: double support before the swing foot lifts,
            while the ZMP moves to the stance sole [s].
        double_support_duration: Double support after a recovery touchdown
            before another recovery step may start [s].
        capture_margin: Margin [m] inside the sole half-size of the trigger and of
            ``captured``.
        standing_trigger_margin: Standing: a step starts once the effective
            capture point is closer than this [m] to the double-support polygon's
            edge (or outside it).
        zmp_margin: The ZMP of the swing (:meth:`StepAdjuster.ankle_zmp`) stays
            this far [m] inside the stance sole's edges.
        retarget_tolerance: A recovery swing is retargeted once the capture
            point, as it runs now, would land farther than this [m] from the
            planned one (per axis of the sole).
        closing_tolerance: After a recovery step, standing, the other foot steps
            beside the landed one when the feet are farther than this [m] from
            their nominal placement (a split stance the legs cannot hold).
        max_recovery_steps: Most recovery steps in a row.
        position_weight: ``w_u`` [1/m^2].
        timing_weight: ``w_sigma``.
        offset_weight: ``w_b`` [1/m^2].
        dcm_convergence_ratio: After touchdown the reference capture point
            converges to the feet's midpoint at ``ratio * omega`` [-].
        d_hat_filter_time: Time constant of the low-pass on ``d_hat`` before the
            prediction [s] (a touchdown's impact is a spike of the estimate).
        confirm_checks: Checks in a row a trigger must hold before a step.
        max_timing_advance: A walk's adjusted touchdown comes at most this much
            before the planned one [s] (a swing cut short lands hard).
        standing_horizon: Standing, the trigger predicts the capture point this
            far ahead with ``d_hat`` held and the ZMP on the capture point [s].
        unload_steps: Standing, once the capture point is (laterally) within
            ``unload_margin`` of the near sole's centre or beyond it, all the load is
            on that sole and the far one, unloaded, drifts and tips on the floor:
            lift it instead and put it back where it was once the ankle (the ZMP
            ``zmp_margin`` inside the near sole's edge) has brought the capture
            point back to ``unload_target`` of the way from the feet's midpoint to
            the near sole's centre (:meth:`StepAdjuster.unload_timing`).
        unload_margin: See ``unload_steps`` [m].
        unload_target: See ``unload_steps`` [-], in (0, 1).
        unload_zmp_margin: The braking ZMP of an unloading swing stays this far
            [m] inside the near sole's edges (the whole-body layer's CoP limit is
            ``(1 - cop_scale)`` of the half-width inside: 6.7 mm on Talos).
        unload_max_duration: Longest unloading swing [s].
        max_swing_speed: Largest mean speed of the swing sole over its swing
            [m/s]: the landing is at most ``max_swing_speed`` times the time left
            (less the lift-off delay) from where the swing sole is. Default: a
            nominal swing of Talos' longest step, ``2 x 0.30 m`` in its fastest
            single support (0.55 s), 1.09 m/s, rounded to 1.1 m/s
            (:meth:`for_robot` derives it from a spec's gait table).
        landing_speed: Downward speed of a recovery swing sole at touchdown [m/s]
            (:class:`~udewalk.planning.recovery_reference.RecoveryStepReference`).
        lean_filter_time: With ``use_d_hat``, the estimate the prediction takes is
            ``d_hat`` low-passed with this time constant [s] (its sustained part: a
            0.1 s push barely moves it), and the walking controller leans the
            followed plan's CoM by ``-d_lean / omega^2`` into the force
            (:meth:`udewalk.walking.stepping.Stepping.lean`): with the ZMP of the
            plan the lean holds the force, where the UDE alone shifts the ZMP by
            ``d / omega^2`` off the plan's (6 cm for 60 N on Talos) and a stance sole
            whose inner half is narrower saturates.
        max_lean: Largest lean [m].
    """

    use_d_hat: bool = False
    check_period: float = 0.01
    max_step_length: float = 0.3
    min_width: float = 0.15
    max_width: float = 0.45
    step_duration: float = 0.4
    min_step_duration: float = 0.3
    max_step_duration: float = 0.7
    min_remaining: float = 0.12
    lift_off_delay: float = 0.0
    double_support_duration: float = 0.15
    capture_margin: float = 0.01
    standing_trigger_margin: float = 0.02
    zmp_margin: float = 0.03
    closing_tolerance: float = 0.06
    retarget_tolerance: float = 0.02
    max_recovery_steps: int = 4
    position_weight: float = 1.0
    timing_weight: float = 0.05
    offset_weight: float = 1e4
    dcm_convergence_ratio: float = 0.3
    d_hat_filter_time: float = 0.02
    confirm_checks: int = 2
    max_timing_advance: float = 0.05
    standing_horizon: float = 0.1
    unload_steps: bool = True
    unload_margin: float = 0.045
    unload_target: float = 0.5
    unload_zmp_margin: float = 0.01
    unload_max_duration: float = 1.5
    max_swing_speed: float = 1.1
    landing_speed: float = 0.1
    lean_filter_time: float = 0.3
    max_lean: float = 0.1

    def __post_init__(self) -> None:
        for name in (
            "check_period",
            "max_step_length",
            "min_width",
            "max_width",
            "step_duration",
            "min_step_duration",
            "max_step_duration",
            "min_remaining",
            "position_weight",
            "timing_weight",
            "offset_weight",
            "dcm_convergence_ratio",
            "d_hat_filter_time",
            "unload_max_duration",
            "max_swing_speed",
            "lean_filter_time",
        ):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        for name in (
            "lift_off_delay",
            "double_support_duration",
            "capture_margin",
            "standing_trigger_margin",
            "zmp_margin",
            "closing_tolerance",
            "retarget_tolerance",
            "max_timing_advance",
            "standing_horizon",
            "unload_margin",
            "unload_zmp_margin",
            "landing_speed",
            "max_lean",
        ):
            object.__setattr__(self, name, non_negative(name, getattr(self, name)))
        if self.max_width <= self.min_width:
            raise InvalidParameterError("max_width", self.max_width, "must exceed min_width")
        if not self.min_step_duration <= self.step_duration <= self.max_step_duration:
            raise InvalidParameterError(
                "step_duration",
                self.step_duration,
                f"must lie in [{self.min_step_duration}, {self.max_step_duration}]",
            )
        if not 0.0 < self.unload_target < 1.0:
            raise InvalidParameterError("unload_target", self.unload_target, "must be in (0, 1)")
        if self.dcm_convergence_ratio >= 1.0:
            raise InvalidParameterError(
                "dcm_convergence_ratio", self.dcm_convergence_ratio, "must be < 1"
            )
        for name in ("max_recovery_steps", "confirm_checks"):
            n = getattr(self, name)
            if isinstance(n, bool) or not isinstance(n, int) or n < 1:
                raise InvalidParameterError(name, n, "must be an integer >= 1")

    @classmethod
    def for_robot(
        cls,
        max_step_length: float,
        foot_width: float,
        feet_spacing: float,
        leg_gap: float | None = None,
        **changes: object,
    ) -> StepAdjusterConfig:
        """The reach of a robot: its step-length limit forward and back, sideways
        from ``min_width`` between the sole centres (no crossing, no leg contact) to
        ``feet_spacing + max_step_length``.

        ``min_width`` keeps the soles ``2 cm`` apart and, when ``leg_gap`` is given
        (the distance of the legs' collision geometry at ``feet_spacing``, e.g.
        :func:`udewalk.walking.stepping.leg_gap`), the legs ``LEG_GAP_CLEARANCE``
        apart: a sole moved in by ``delta`` moves its leg in by at most ``delta``
        (the hip stays; the thigh, nearer to it, moves less), so

        .. math::

            w_{min} = \\min\\big(s, \\max(w_{foot} + 0.02,\\;
                      s - (g_{legs} - c_{legs}))\\big).

        Without ``leg_gap``: ``foot_width + 2 cm + LEG_CLEARANCE`` (at most the
        spacing), which on a narrow-soled robot brings the legs into contact.

        Args:
            max_step_length: The spec's ``walking.max_step_length`` [m].
            foot_width: Sole width [m].
            feet_spacing: Nominal lateral distance of the sole centres [m].
            leg_gap: Distance between the left and right legs' collision
                geometry at ``feet_spacing`` [m] (negative: they touch).
            **changes: Other fields.
        """
        length = positive("max_step_length", max_step_length)
        width = positive("foot_width", foot_width)
        spacing = positive("feet_spacing", feet_spacing)
        if leg_gap is None:
            min_width = min(width + 0.02 + LEG_CLEARANCE, spacing)
        else:
            room = max(0.0, finite("leg_gap", leg_gap) - LEG_GAP_CLEARANCE)
            min_width = min(spacing, max(width + 0.02, spacing - room))
        fields: dict[str, object] = {
            "max_step_length": length,
            "min_width": min_width,
            "max_width": spacing + length,
        }
        fields.update(changes)
        return cls(**fields)  # type: ignore[arg-type]


@dataclass(frozen=True)
class StepAdjustment:
    """One solved step adjustment (world frame unless said otherwise).

    Attributes:
        t: Time of the adjustment [s].
        swing: Side of the foot that lands.
        p_world_landing: Adjusted landing point of the sole centre [m], shape (2,).
        p_world_nominal: Nominal landing point [m], shape (2,).
        t_touchdown: Adjusted touchdown time [s].
        t_touchdown_nominal: Nominal touchdown time [s].
        xi_touchdown: Predicted effective capture point at the adjusted touchdown
            [m], shape (2,).
        dcm_offset: ``xi_touchdown - p_world_landing`` [m], shape (2,).
        captured: Whether the offset lies inside the new sole (less the margin).
        clamped: Whether a reach limit is active (the step is shorter than asked).
        timing_clamped: Whether a timing limit is active (when they differ).
        status: ``"optimal"``, or ``"failed"`` (the QP gave no solution; the
            nominal step stands, clamped to the reach).
        solve_time: Wall time of the QP [s].
        travel_clamped: Whether the swing-travel bound is active (the swing
            sole could not get farther in the time it has).
    """

    t: float
    swing: Side
    p_world_landing: NDArray[np.float64]
    p_world_nominal: NDArray[np.float64]
    t_touchdown: float
    t_touchdown_nominal: float
    xi_touchdown: NDArray[np.float64]
    dcm_offset: NDArray[np.float64]
    captured: bool
    clamped: bool
    timing_clamped: bool
    status: str
    solve_time: float
    travel_clamped: bool = False

    def as_dict(self) -> dict[str, object]:
        """JSON-ready fields."""
        return {
            "t": self.t,
            "swing": self.swing,
            "planned": self.p_world_landing.tolist(),
            "nominal": self.p_world_nominal.tolist(),
            "t_touchdown": self.t_touchdown,
            "t_touchdown_nominal": self.t_touchdown_nominal,
            "timing_change_s": self.t_touchdown - self.t_touchdown_nominal,
            "xi_touchdown": self.xi_touchdown.tolist(),
            "dcm_offset": self.dcm_offset.tolist(),
            "captured": self.captured,
            "clamped": self.clamped,
            "timing_clamped": self.timing_clamped,
            "qp_status": self.status,
            "solve_time_s": self.solve_time,
            "travel_clamped": self.travel_clamped,
        }


class StepAdjuster:
    """Predicts the capture point at touchdown and adjusts the next footstep.

    Args:
        omega: LIPM frequency ``sqrt(g / z_c)`` [1/s].
        config: Reach, timing and weights.
        foot_length: Sole length [m] (the capture region of the trigger).
        foot_width: Sole width [m].
    """

    def __init__(
        self,
        omega: float,
        config: StepAdjusterConfig,
        foot_length: float,
        foot_width: float,
    ) -> None:
        if proxqp is None:  # pragma: no cover - declared dependency
            raise MissingOptionalDependencyError("proxsuite", "step adjustment")
        self.omega = positive("omega", omega)
        self.config = config
        self.foot_length = positive("foot_length", foot_length)
        self.foot_width = positive("foot_width", foot_width)
        # Made once (the adjuster runs inside a control tick): the QP's weights, the
        # unit normals of the swing-travel octagon, the capture region.
        self._weights_2 = (
            2.0 * config.position_weight,
            2.0 * config.timing_weight,
            2.0 * config.offset_weight,
        )
        angles = np.arange(8) * (math.pi / 4)
        self._octagon = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        self._region = self.capture_region()
        self._workspace = ProxQPWorkspace()

    # ------------------------------------------------------------ prediction
    def effective_dcm(self, c: ArrayLike, v: ArrayLike, d_hat: ArrayLike) -> NDArray[np.float64]:
        """``xi + d_hat / omega^2`` [m] from the CoM ``c``, its velocity ``v`` and
        ``d_hat`` [m/s^2] (left out without ``use_d_hat``), shape (2,)."""
        w = self.omega
        xi = np.asarray(c, dtype=float)[:2] + np.asarray(v, dtype=float)[:2] / w
        if self.config.use_d_hat:
            xi = xi + np.asarray(d_hat, dtype=float)[:2] / (w * w)
        return np.asarray(xi)

    def predict(self, xi_e: ArrayLike, p_zmp: ArrayLike, duration: float) -> NDArray[np.float64]:
        """The effective capture point after ``duration`` [s] with the ZMP held at ``p_zmp``."""
        p = np.asarray(p_zmp, dtype=float)[:2]
        return np.asarray(
            p + (np.asarray(xi_e, dtype=float)[:2] - p) * math.exp(self.omega * duration)
        )

    def sole_room(self, margin: float) -> NDArray[np.float64]:
        """Half-sizes ``(x, y)`` [m] of the sole less ``margin``, the margin at most
        half the half-size on each axis: a margin set for a wide sole (Talos' 13.4 cm)
        leaves a narrow one (G1's 5 cm, 2.5 cm a side: ``zmp_margin`` 3 cm) half its
        room, not none."""
        half = np.array([self.foot_length, self.foot_width]) / 2.0
        return np.asarray(half - np.minimum(margin, half / 2.0))

    def capture_region(self) -> NDArray[np.float64]:
        """Half-sizes ``(x, y)`` [m] of the region around a sole centre that holds
        the capture point (:meth:`sole_room` of ``capture_margin``)."""
        return self.sole_room(self.config.capture_margin)

    def needs_step(self, xi_e: ArrayLike, xi_nominal: ArrayLike, R_world_sole: ArrayLike) -> bool:
        """Whether the effective capture point is farther from the plan's (same
        instant) than a sole can hold, in the axes of ``R_world_sole``."""
        R = np.asarray(R_world_sole, dtype=float)[:2, :2]
        delta = R.T @ (np.asarray(xi_e)[:2] - np.asarray(xi_nominal)[:2])
        return bool(np.any(np.abs(delta) > self._region))

    def standing_needs_step(
        self, xi_e: ArrayLike, polygon: SupportPolygon, outside_only: bool = False
    ) -> bool:
        """Standing: whether ``xi_e`` is closer than ``standing_trigger_margin`` to the
        double-support polygon's edge, or outside it (``outside_only``: outside)."""
        margin = 0.0 if outside_only else self.config.standing_trigger_margin
        return polygon.margin(np.asarray(xi_e)[:2]) < margin

    def ankle_zmp(
        self, xi_e: ArrayLike, T_world_stance: ArrayLike, room: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """The ZMP of a swing on ``T_world_stance`` [m], shape (2,): the point of the
        sole nearest ``xi_e``, ``zmp_margin`` inside its edges (:meth:`sole_room`; the
        ankle holds it there while the capture point runs away from it).

        Args:
            xi_e: Effective capture point [m], shape (2,).
            T_world_stance: Stance sole, (4, 4).
            room: Half-sizes [m] of the rectangle around the sole centre the ZMP
                may use instead (e.g. the room left to a walk's own ZMP), (2,).
        """
        T = np.asarray(T_world_stance, dtype=float)
        R, p = T[:2, :2], T[:2, 3]
        if room is None:
            room = self.sole_room(self.config.zmp_margin)
        half = np.asarray(room, dtype=float)
        local = np.clip(R.T @ (np.asarray(xi_e, dtype=float)[:2] - p), -half, half)
        return np.asarray(p + R @ local)

    def unload_timing(self, xi_lateral: float, zmp_lateral: float, target: float) -> float | None:
        """Time [s] for the capture point to come from ``xi_lateral`` to ``target``
        with the ZMP held at ``zmp_lateral`` (one axis, ``xi - p`` grows as
        ``e^{omega t}``: ``t = ln((p - target) / (p - xi)) / omega``), or None when
        it never gets there (the ZMP not beyond the capture point, or the target
        not between them)."""
        gap0, gap1 = zmp_lateral - xi_lateral, zmp_lateral - target
        if gap0 == 0.0 or gap1 / gap0 <= 1.0:
            return None
        return math.log(gap1 / gap0) / self.omega

    def _touchdown_aim(
        self, x: NDArray[np.float64], sign: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """The aim of the offset ``b`` where the support after touchdown asks for it,
        or None (``x = (u, sigma, b)`` a solution in the stance sole frame, the swing
        foot on the ``sign`` side).

        After touchdown the reference's capture point converges to the feet's
        midpoint ``g = u / 2`` at ``k = ratio * omega``
        (:class:`~udewalk.planning.recovery_reference.RecoveryStepReference`), which
        needs the ZMP ``p = xi + (k / omega) (xi - g)``: with ``xi = u + b`` and
        ``rho = k / omega``, ``p - u = (1 + rho) b + (rho / 2) u``, beyond the
        capture point, away from the stance foot. Where that ZMP would leave the
        landed sole's capture region outward (per axis, ``o`` the axis' direction
        of the step, ``zeta`` the region's half-size), the foot lands outboard of
        the capture point instead:

        .. math::

            o\\, b = \\frac{\\zeta - (\\rho / 2)\\, o\\, u}{1 + \\rho}
            \\quad\\Leftrightarrow\\quad b = \\beta - \\kappa u, \\qquad
            \\beta = \\frac{o \\zeta}{1 + \\rho}, \\; \\kappa = \\frac{\\rho}{2 (1 + \\rho)},

        and the capture point at touchdown lies inside the double support, not on
        a sole that cannot hold the ZMP it needs. It binds when the step is wider
        than ``2 zeta / rho`` (a narrow sole's lateral step: G1's 5 cm sole beyond
        10 cm, Talos' 13.4 cm sole beyond 38 cm). Returns ``(kappa, beta)`` per axis
        (0 where the aim does not bind).
        """
        rho = self.config.dcm_convergence_ratio
        u, b = x[:2], x[3:5]
        o = np.array([1.0 if u[0] >= 0.0 else -1.0, sign])
        zeta = self._region
        binds = o * ((1.0 + rho) * b + 0.5 * rho * u) > zeta + 1e-9
        if not np.any(binds):
            return None
        kappa = np.where(binds, rho / (2.0 * (1.0 + rho)), 0.0)
        beta = np.where(binds, o * zeta / (1.0 + rho), 0.0)
        return kappa, beta

    # ------------------------------------------------------------ the QP
    def adjust(
        self,
        t: float,
        xi_e: ArrayLike,
        T_world_stance: ArrayLike,
        swing: Side,
        p_world_nominal: ArrayLike,
        remaining_nominal: float,
        remaining_bounds: tuple[float, float],
        dcm_offset_nominal: ArrayLike = (0.0, 0.0),
        p_world_zmp: ArrayLike | None = None,
        p_world_swing: ArrayLike | None = None,
        swing_delay: float = 0.0,
    ) -> StepAdjustment:
        """Solve for the landing point and the time to touchdown.

        With ``p_world_swing`` the landing is also within the swing sole's reach in
        the time it has, ``|u - s| <= v_max (T(sigma) - swing_delay)`` with
        ``T(sigma) = ln(sigma) / omega``. ``T`` is concave in ``sigma``: its chord
        between the timing limits lies below it, so the constraint with the chord is
        linear and never allows more travel than the swing has; the disc is the
        octagon circumscribing it (8 rows, at most 8 % more at its corners). When
        the sole cannot reach the reach box at all in the longest swing, the
        travel rows are dropped (the step stays feasible, ``travel_clamped``).

        A step clamped at the reach whose capture point is not held gets no longer
        swing than the nominal one: waiting only lets the capture point run
        farther (the QP is solved again with ``sigma <= sigma_0``).

        Args:
            t: Now [s].
            xi_e: Effective capture point now [m], shape (2,).
            T_world_stance: Stance sole (its centre holds the ZMP until touchdown), (4, 4).
            swing: Side of the landing foot.
            p_world_nominal: Nominal landing point [m], shape (2,).
            remaining_nominal: Nominal time to touchdown [s].
            remaining_bounds: Shortest and longest time to touchdown [s].
            dcm_offset_nominal: Nominal ``xi_e(T) - u`` [m] in world axes, shape (2,).
            p_world_zmp: ZMP held until touchdown [m], shape (2,); None: the
                stance sole centre (e.g. :meth:`ankle_zmp` for the ankle's help).
            p_world_swing: Where the swing sole is now [m], shape (2,); None: no
                travel bound.
            swing_delay: Time [s] before the swing sole starts to move (a
                standing step's lift-off delay).
        """
        cfg = self.config
        w = self.omega
        T = finite_array("T_world_stance", T_world_stance, (4, 4))
        R, p = T[:2, :2], T[:2, 3]
        xi = finite_array("xi_e", xi_e, (2,))
        u_nom = R.T @ (finite_array("p_world_nominal", p_world_nominal, (2,)) - p)
        b_nom = R.T @ finite_array("dcm_offset_nominal", dcm_offset_nominal, (2,))
        z = np.zeros(2)
        if p_world_zmp is not None:
            z = R.T @ (finite_array("p_world_zmp", p_world_zmp, (2,)) - p)
        r = R.T @ (xi - p) - z
        t_lo, t_hi = (positive("remaining_bounds", x) for x in remaining_bounds)
        if t_hi < t_lo:
            t_hi = t_lo
        t_nom = min(max(positive("remaining_nominal", remaining_nominal), t_lo), t_hi)
        s_lo, s_hi, s_nom = (math.exp(w * x) for x in (t_lo, t_hi, t_nom))
        sign = 1.0 if swing == "left" else -1.0
        # Reach box in the stance sole frame.
        y_lo, y_hi = sorted((sign * cfg.min_width, sign * cfg.max_width))
        lb = np.array([-cfg.max_step_length, y_lo, s_lo, -np.inf, -np.inf])
        ub = np.array([cfg.max_step_length, y_hi, s_hi, np.inf, np.inf])
        # sigma is scaled by 1 / s_nom so that its weight does not depend on omega T:
        # the cost's diagonal is 2 w_i scale_i^2 (Python floats: the same roundings
        # as the arrays', a few microseconds less inside a tick).
        s_scale = 1.0 / s_nom
        w_u, w_s, w_b = self._weights_2
        diagonal = [w_u, w_u, w_s * (s_scale * s_scale), w_b, w_b]
        P = np.diag(diagonal)
        z_nom = (float(u_nom[0]), float(u_nom[1]), s_nom, float(b_nom[0]), float(b_nom[1]))
        q = np.array([-(d * x) for d, x in zip(diagonal, z_nom, strict=True)])
        A = np.array([[1.0, 0.0, -r[0], 1.0, 0.0], [0.0, 1.0, -r[1], 0.0, 1.0]])
        b = z.copy()
        G: NDArray[np.float64] | None = None
        h: NDArray[np.float64] | None = None
        delay = non_negative("swing_delay", swing_delay)
        if p_world_swing is not None:
            s_now = R.T @ (finite_array("p_world_swing", p_world_swing, (2,)) - p)
            v = cfg.max_swing_speed
            # The chord of T(sigma) = ln(sigma) / omega: T >= t_lo + k (sigma - s_lo).
            k = (t_hi - t_lo) / (s_hi - s_lo) if s_hi > s_lo else 0.0
            nearest = np.clip(s_now, lb[:2], ub[:2])
            if float(np.linalg.norm(nearest - s_now)) <= v * max(t_hi - delay, 0.0):
                normals = self._octagon
                G = np.zeros((8, 5))
                G[:, :2] = normals
                G[:, 2] = -v * k
                h = normals @ s_now + v * (t_lo - k * s_lo - delay)
        start = time.perf_counter()
        z_sol = solve_proxqp(P, q, G, h, A, b, lb, ub, self._workspace)
        solve_time = time.perf_counter() - start
        status = "optimal"
        if z_sol is None and G is not None:
            z_sol = solve_proxqp(P, q, None, None, A, b, lb, ub, self._workspace)
            G = h = None
        # The QP's last two variables are ``b' = b - beta + kappa u`` (the offset from
        # the aim, :meth:`_touchdown_aim`); ``b`` itself unless the aim binds.
        kappa, beta = np.zeros(2), np.zeros(2)
        if z_sol is not None:
            aim = self._touchdown_aim(np.asarray(z_sol), sign)
            if aim is not None:
                kappa, beta = aim
                A2, b2, q2 = A.copy(), b - beta, q.copy()
                A2[[0, 1], [0, 1]] = 1.0 - kappa
                q2[3:] = np.where(kappa > 0.0, 0.0, q[3:])
                again = solve_proxqp(P, q2, G, h, A2, b2, lb, ub, self._workspace)
                if again is not None:
                    z_sol, A, b, q = again, A2, b2, q2
                else:
                    kappa, beta = np.zeros(2), np.zeros(2)
        if z_sol is None:
            status = "failed"
            u = np.clip(u_nom, lb[:2], ub[:2])
            sigma = s_nom
            x = np.array([u[0], u[1], sigma, *(z + r * sigma - u)])
        else:
            x = np.asarray(z_sol)
        tol = 1e-5  # proxqp meets bounds to ~2e-6
        region = (self._region + 1e-9).tolist()

        # The bounds of (u, sigma) less the tolerance, in floats.
        near_lb = [x + tol * max(1.0, abs(x)) for x in (-cfg.max_step_length, y_lo, s_lo)]
        near_ub = [x - tol * max(1.0, abs(x)) for x in (cfg.max_step_length, y_hi, s_hi)]

        def limits(x: NDArray[np.float64]) -> tuple[bool, bool, bool, bool]:
            v = x.tolist()
            at = [v[i] <= near_lb[i] or v[i] >= near_ub[i] for i in range(3)]
            travel = G is not None and h is not None and bool(np.any(G @ x >= h - tol))
            held = abs(v[3]) <= region[0] and abs(v[4]) <= region[1]
            return at[0] or at[1], at[2] and s_hi > s_lo, travel, held

        clamped, timing_clamped, travel, captured = limits(x)
        if status == "optimal" and (clamped or travel) and not captured and x[2] > s_nom + 1e-9:
            ub2 = ub.copy()
            ub2[2] = max(s_nom, s_lo)
            again = solve_proxqp(P, q, G, h, A, b, lb, ub2, self._workspace)
            if again is not None:
                x = np.asarray(again)
                clamped, timing_clamped, travel, captured = limits(x)
        solve_time = time.perf_counter() - start
        u, sigma = x[:2], float(x[2])
        offset = x[3:] + beta - kappa * u
        remaining = math.log(max(sigma, 1.0)) / w
        landing = p + R @ u
        return StepAdjustment(
            t=finite("t", t),
            swing=swing,
            p_world_landing=landing,
            p_world_nominal=p + R @ u_nom,
            t_touchdown=t + remaining,
            t_touchdown_nominal=t + t_nom,
            xi_touchdown=landing + R @ offset,
            dcm_offset=R @ offset,
            captured=captured,
            clamped=clamped,
            timing_clamped=timing_clamped,
            status=status,
            solve_time=solve_time,
            travel_clamped=travel,
        )


class ProxQPWorkspace:
    """The stacked constraint arrays of :func:`solve_proxqp`, one set per problem size,
    made once and filled for each problem (a control tick that plans a step has
    its caches cold: each small array made there costs microseconds). The solver
    itself is made per call (``proxqp.dense.solve``): a ``proxqp.dense.QP`` kept and
    initialised again differs from a new one in the last bits after some problems
    (proxsuite 0.8.0, measured on the adjuster's QPs). Not shared between threads;
    a pickled copy starts empty."""

    def __init__(self) -> None:
        self._sizes: dict[tuple[int, int], tuple[NDArray, NDArray, NDArray]] = {}

    def __getstate__(self) -> dict[str, Any]:
        return {}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self._sizes = {}

    def arrays(
        self, n: int, m: int
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """qpsolvers' stacking for ``n`` variables and ``m`` rows of ``G``, to be
        filled: ``C = [G; I]`` (its identity block set), ``l = [-inf; lb]`` (its first
        ``m`` set) and ``u = [h; ub]``."""
        entry = self._sizes.get((n, m))
        if entry is None:
            C = np.zeros((m + n, n))
            C[range(m, m + n), range(n)] = 1.0
            entry = self._sizes[(n, m)] = (C, np.full(m + n, -np.inf), np.empty(m + n))
        return entry


#: Outer iterations ProxQP may take before giving up (its default, 10 000, let two
#: random unphysical adjuster problems run 13 s and 116 s inside one call: a tick). The
#: adjuster's QPs converge in at most 16 in the pushes measured (Talos 450 N, small
#: humanoid 20 N: 12 and 16), so the cap changes no solution; a problem that hits it is a failed
#: QP, recorded by the caller like an infeasible one.
PROXQP_MAX_ITER = 50


def solve_proxqp(
    P: NDArray[np.float64],
    q: NDArray[np.float64],
    G: NDArray[np.float64] | None,
    h: NDArray[np.float64] | None,
    A: NDArray[np.float64],
    b: NDArray[np.float64],
    lb: NDArray[np.float64],
    ub: NDArray[np.float64],
    workspace: ProxQPWorkspace | None = None,
) -> NDArray[np.float64] | None:
    """The solution of ``min x'Px/2 + q'x`` s.t. ``Gx <= h``, ``Ax = b``,
    ``lb <= x <= ub`` by ProxQP's dense solver, or None (any solver failure is
    recorded by the caller, not raised).

    This is the problem ``qpsolvers.solve_qp(P, q, G, h, A, b, lb, ub,
    solver="proxqp")`` poses (qpsolvers 4.13: ``G`` and the box stacked as
    ``l <= C x <= u``, then ``proxqp.dense.solve`` with ProxQP's default settings),
    solved without qpsolvers' layers (problem object, checks, conversions) and, with
    a ``workspace``, without making the stacked arrays again. With the caches cold,
    as in the control tick that plans a step, one call of the adjuster's QP
    (5 variables, 13 inequalities) measured 0.26-0.28 ms through qpsolvers and
    0.21-0.24 ms here (CPU time, median of 300 calls each after 32 MB of memory
    traffic, two runs on 2 loaded cores): the rest is ProxQP's own solve. The
    solution is the same bit for bit
    (``tests/planning/test_step_adjuster.py`` checks it against qpsolvers on random
    feasible problems and on every QP of the tests' cases).
    """
    n = q.shape[0]
    m = 0 if G is None or h is None else G.shape[0]
    C, lower, upper = (ProxQPWorkspace() if workspace is None else workspace).arrays(n, m)
    if G is not None and h is not None:
        C[:m] = G
        upper[:m] = h
    lower[m:] = lb
    upper[m:] = ub
    try:
        result = proxqp.dense.solve(
            P, q, A, b, C, lower, upper, verbose=False, max_iter=PROXQP_MAX_ITER
        )
    except Exception:  # noqa: BLE001
        return None
    if result.info.status != proxqp.QPSolverOutput.PROXQP_SOLVED:
        return None
    x = np.asarray(result.x)
    if not np.isfinite(x).all():
        return None
    return x
