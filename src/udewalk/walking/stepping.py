"""Reactive stepping of the walking controller: when and where a recovery step goes.

:class:`Stepping` runs inside :meth:`~udewalk.walking.WalkingController.step`
every ``check_period`` (100 Hz by default) on the measured CoM state and the CoM
loop's own estimate ``d_hat`` (never the plant's ground truth):

- in a single support (a walk's, or a recovery step's) it predicts the
  effective capture point at the planned touchdown
  (:class:`~udewalk.planning.step_adjuster.StepAdjuster`); when the next sole
  cannot hold its deviation from the plan's, the QP moves the landing point
  and the touchdown time and the reference becomes a
  :class:`~udewalk.planning.recovery_reference.RecoveryStepReference` from the
  measured state, the swing foot retargeted from where it is (no jump);
- standing (the last, endless double support of a plan), when the capture
  point comes within ``standing_trigger_margin`` of the double-support
  polygon's edge, it lifts the foot that captures it (the side it runs to on
  a tie) and steps; after a touchdown the same check may start a second step
  (up to ``max_recovery_steps``), and a recovery step that left the feet
  spread (a split stance the legs cannot hold: the unloaded foot slides off)
  is followed by a closing step of the other foot beside it.

In every recovery swing the ankle keeps working: the ZMP is held at the point
of the stance sole nearest the capture point
(:meth:`~udewalk.planning.step_adjuster.StepAdjuster.ankle_zmp`), in the
prediction and in the reference alike.

A recovery ends standing, both feet down: a walk's remaining nominal steps are
dropped.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from udewalk.planning.base import ReferenceSample, WalkReference
from udewalk.planning.footsteps import Footstep, Side
from udewalk.planning.recovery_reference import RecoveryStepReference
from udewalk.planning.step_adjuster import StepAdjuster, StepAdjusterConfig, StepAdjustment
from udewalk.planning.support_polygon import SupportPolygon


def default_adjuster_config(robot: Any, **changes: object) -> StepAdjusterConfig:
    """:meth:`StepAdjusterConfig.for_robot` for ``robot``: its step-length limit, sole
    width, the spacing of its soles and the gap between its legs (:func:`leg_gap`)
    at its initial posture, the swing speed of its gait table (twice the step limit
    in the fastest single support), the fields of its spec's ``[stepping]`` table
    (:class:`~udewalk.robots.spec.SteppingSpec`), with ``changes``."""
    left = np.asarray(robot.frame_placement("left_foot").translation)
    right = np.asarray(robot.frame_placement("right_foot").translation)
    spacing = float(np.linalg.norm((left - right)[:2]))
    fields: dict[str, object] = {}
    rows = getattr(getattr(robot.spec, "gait", None), "gait_by_speed", ())
    if rows:
        # A nominal swing of the longest step (behind to ahead of the stance sole)
        # in the spec's fastest single support.
        fastest = min(float(row.single_support_duration) for row in rows)
        fields["max_swing_speed"] = 2.0 * float(robot.spec.max_step_length) / fastest
    stepping = getattr(robot.spec, "stepping", None)
    if stepping is not None:
        fields.update(stepping.given())
    fields.update(changes)
    return StepAdjusterConfig.for_robot(
        robot.spec.max_step_length,
        robot.foot_width,
        spacing,
        leg_gap(robot, np.asarray(robot.q0, dtype=float)),
        **fields,
    )


_LEG_GAPS: dict[tuple[int, bytes], float | None] = {}


def leg_gap(robot: Any, q: NDArray[np.float64]) -> float | None:
    """Smallest distance [m] between the left and the right leg's collision geometry
    at ``q`` (Pinocchio's collision model of the URDF; a leg is the chain of joints
    from the free flyer to its sole frame); None when the model has no leg geometry
    or it cannot be loaded. Cached per robot and posture."""
    key = (id(robot), np.asarray(q, dtype=float).tobytes())
    if key in _LEG_GAPS:
        return _LEG_GAPS[key]
    gap: float | None = None
    try:
        model = robot.model
        geometry = robot.collision_model.copy()
    except Exception:  # noqa: BLE001 - no collision model: the sole-width rule applies
        geometry = None
    if geometry is not None:

        def chain(frame: str) -> set[int]:
            joints, j = set(), model.frames[model.getFrameId(frame)].parentJoint
            while j > 1:  # 0 the universe, 1 the free flyer
                joints.add(int(j))
                j = model.parents[j]
            return joints

        left, right = chain("left_foot"), chain("right_foot")
        objects = list(geometry.geometryObjects)
        a = [i for i, g in enumerate(objects) if g.parentJoint in left]
        b = [i for i, g in enumerate(objects) if g.parentJoint in right]
        for i in a:
            for j in b:
                geometry.addCollisionPair(pin.CollisionPair(i, j))
        if a and b:
            geometry_data = pin.GeometryData(geometry)
            pin.computeDistances(model, model.createData(), geometry, geometry_data, q)
            gap = float(min(r.min_distance for r in geometry_data.distanceResults))
    _LEG_GAPS[key] = gap
    return gap


#: How much nearer the support's edge [m] a closing step may leave the capture point.
CLOSING_SLACK = 0.005

#: Gravity [m/s^2]: the bound of the estimate the prediction takes as a force.
GRAVITY = 9.81


@dataclass(frozen=True, eq=False)
class CheckState:
    """What one stepping check works from at ``t``: the measured CoM state, the
    estimate the prediction takes as a sustained force, the effective capture
    point they give and the followed reference's sample.

    Attributes:
        t: Time of the check [s].
        c: Measured CoM position [m], shape (3,).
        cd: Measured CoM velocity [m/s], shape (3,).
        d: Disturbance estimate used by the prediction [m/s^2], shape (2,).
        xi_e: Effective capture point
            (:meth:`~udewalk.planning.step_adjuster.StepAdjuster.effective_dcm`)
            [m], shape (2,).
        sample: The followed reference at ``t``.
    """

    t: float
    c: NDArray[np.float64]
    cd: NDArray[np.float64]
    d: NDArray[np.float64]
    xi_e: NDArray[np.float64]
    sample: ReferenceSample


class Stepping:
    """The step-adjustment state of one controller run.

    Args:
        robot: The robot (model, sole frames, step limit).
        omega: LIPM frequency of the CoM loop [1/s].
        dt: Control period [s].
        config: Adjuster settings; None: :meth:`StepAdjusterConfig.for_robot`
            with the feet spacing found at :meth:`reset`.
        foot_height: Clearance of a swing that starts on the ground [m].
    """

    def __init__(
        self,
        robot: Any,
        omega: float,
        dt: float,
        config: StepAdjusterConfig | None,
        foot_height: float,
    ) -> None:
        self.robot = robot
        self.omega = float(omega)
        self.dt = float(dt)
        self._given = config
        self.foot_height = float(foot_height)
        self._data = robot.model.createData()
        self._sole_ids = {
            side: robot.model.getFrameId(f"{side}_foot") for side in ("left", "right")
        }
        self.adjuster: StepAdjuster | None = None
        self.log: list[dict[str, Any]] = []
        self.check_times: list[float] = []
        self._pending: tuple[RecoveryStepReference, dict[str, Any]] | None = None
        self._tick = 0
        self._every = 1
        self.recovery_steps = 0
        self._d_filtered = np.zeros(2)
        self._d_lean = np.zeros(2)
        self._d_last = np.zeros(2)
        self._alpha = 1.0
        self._alpha_lean = 1.0
        self._armed = 0
        self._spacing = 0.0
        self._unloading: WalkReference | None = None
        #: When the walk resumed after a recovery (set by the controller) [s].
        self.resumed_at: list[float] = []

    @property
    def pending(self) -> bool:
        """Whether a recovery swing is under way (planned, not yet touched down)."""
        return self._pending is not None

    @property
    def steps_taken(self) -> int:
        """Recovery steps that touched down."""
        return sum(1 for entry in self.log if entry.get("landed") is not None)

    @property
    def steps(self) -> list[dict[str, Any]]:
        """One entry per recovery step: its first plan, the last retarget's plan and
        timing, where it landed (measured), and how many retargets it had."""
        out: list[dict[str, Any]] = []
        for entry in self.log:
            if entry["kind"] == "retarget" and out:
                out[-1].update(
                    planned=entry["planned"],
                    yaw=entry["yaw"],
                    t_touchdown=entry["t_touchdown"],
                    timing_change_s=entry["t_touchdown"] - out[-1]["t_touchdown_nominal"],
                    captured=entry["captured"],
                    clamped=entry["clamped"] or out[-1]["clamped"],
                    qp_status=entry["qp_status"],
                    landed=entry["landed"],
                    landing_error_m=entry.get("landing_error_m"),
                    retargets=out[-1].get("retargets", 0) + 1,
                )
            else:
                out.append({**entry, "first_planned": entry["planned"], "retargets": 0})
        return out

    def reset(self, q: NDArray[np.float64]) -> None:
        """Forget earlier steps; make the adjuster for the soles of ``q``."""
        model, data = self.robot.model, self._data
        pin.framesForwardKinematics(model, data, q)
        left = data.oMf[self._sole_ids["left"]].translation
        right = data.oMf[self._sole_ids["right"]].translation
        spacing = float(np.linalg.norm((left - right)[:2]))
        self._spacing = spacing
        config = self._given or StepAdjusterConfig.for_robot(
            self.robot.spec.max_step_length,
            self.robot.foot_width,
            spacing,
            leg_gap(self.robot, np.asarray(q, dtype=float)),
        )
        self.adjuster = StepAdjuster(
            self.omega, config, self.robot.foot_length, self.robot.foot_width
        )
        # The first QP imports and sets up the solver (~10 ms): not inside a tick.
        self.adjuster.adjust(0.0, np.zeros(2), np.eye(4), "left", np.zeros(2), 0.3, (0.2, 0.4))
        self._every = max(1, int(round(config.check_period / self.dt)))
        self._alpha = 1.0 - math.exp(-self.dt / config.d_hat_filter_time)
        self._alpha_lean = 1.0 - math.exp(-self.dt / config.lean_filter_time)
        self._d_filtered = np.zeros(2)
        self._d_lean = np.zeros(2)
        self._d_last = np.zeros(2)
        self._armed = 0
        self._tick = 0
        self.log = []
        self.check_times = []
        self._pending = None
        self._unloading = None
        self.resumed_at = []
        self.recovery_steps = 0

    def lean(self) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """The CoM shift [m] and its rate [m/s] (each shape (2,)) into a sustained
        force that the controller adds to the followed plan, or None (``use_d_hat``
        off, or before :meth:`reset`).

        .. math::

            \\Delta c = -\\hat d_{lean} / \\omega^2, \\qquad
            \\dot{\\hat d}_{lean} = (\\hat d - \\hat d_{lean}) / \\tau_{lean}

        With the CoM at ``c_ref + Delta c`` the LIPM under ``d`` has the plan's ZMP,
        ``c - (a_ref - d) / omega^2 = p_ref`` once ``d_lean = d``; without it the UDE
        moves the ZMP ``d / omega^2`` off the plan's. ``|Delta c|`` is capped at
        ``max_lean``."""
        adjuster = self.adjuster
        if adjuster is None or not adjuster.config.use_d_hat:
            return None
        cfg = adjuster.config
        w2 = self.omega * self.omega
        shift = -self._d_lean / w2
        rate = -(self._d_last - self._d_lean) / (cfg.lean_filter_time * w2)
        norm = float(np.hypot(shift[0], shift[1]))
        if norm > cfg.max_lean:
            return shift * (cfg.max_lean / norm), np.zeros(2)
        return shift, rate

    # ------------------------------------------------------------ per tick
    def check(
        self,
        t: float,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        d_hat: NDArray[np.float64],
        reference: WalkReference,
        sample_at: Any,
    ) -> WalkReference | None:
        """At the check rate: the new reference when a step is (re)planned, else None.

        Args:
            t: Now [s].
            q: Measured configuration.
            v: Measured velocity.
            d_hat: The CoM loop's disturbance estimate [m/s^2], shape (2,).
            reference: The reference followed.
            sample_at: ``t -> ReferenceSample`` of the followed reference (cached).
        """
        self._tick += 1
        if self.adjuster is None:
            return None
        # d_hat low-passed for the prediction: a touchdown's impact is a few
        # milliseconds of tens of m/s^2 in the estimate, not a sustained force.
        d = np.asarray(d_hat, dtype=float)
        if np.all(np.isfinite(d)):
            # Clipped to 1 g: beyond it the "force" is an impact, not a push to plan for.
            norm = float(np.hypot(d[0], d[1]))
            d2 = d[:2] * min(1.0, GRAVITY / norm) if norm > 0.0 else d[:2]
            self._d_filtered += self._alpha * (d2 - self._d_filtered)
            self._d_lean += self._alpha_lean * (d2 - self._d_lean)
            self._d_last = d2.copy()
        if (self._tick - 1) % self._every != 0:
            return None
        start = time.perf_counter()
        # With the estimate in the prediction, its sustained part (see ``lean``).
        used = self._d_lean if self.adjuster.config.use_d_hat else self._d_filtered
        try:
            return self._check(t, q, v, used.copy(), reference, sample_at)
        finally:
            self.check_times.append(time.perf_counter() - start)

    def _check(
        self,
        t: float,
        q: NDArray[np.float64],
        v: NDArray[np.float64],
        d_hat: NDArray[np.float64],
        reference: WalkReference,
        sample_at: Any,
    ) -> WalkReference | None:
        adjuster = self.adjuster
        assert adjuster is not None
        cfg = adjuster.config
        model, data = self.robot.model, self._data
        if self._pending is not None and t >= self._pending[0].t_touchdown:
            pin.framesForwardKinematics(model, data, q)
            ref, entry = self._pending
            landed = data.oMf[self._sole_ids[ref.swing_side]].translation[:2]
            entry["landed"] = [float(landed[0]), float(landed[1])]
            entry["landing_error_m"] = float(np.linalg.norm(landed - ref.landed.p_world_sole[:2]))
            self._pending = None
        if self.recovery_steps >= cfg.max_recovery_steps:
            return None
        pin.centerOfMass(model, data, q, v)
        c, cd = data.com[0], data.vcom[0]
        d = np.asarray(d_hat, dtype=float) if np.all(np.isfinite(d_hat)) else np.zeros(2)
        xi_e = adjuster.effective_dcm(c, cd, d)
        sample: ReferenceSample = sample_at(t)
        state = CheckState(t, c, cd, d, xi_e, sample)
        phase = sample.phase
        if phase.is_double:
            if phase is not reference.phases[-1]:
                return None
            if isinstance(reference, RecoveryStepReference) and (
                t - phase.t_start < cfg.double_support_duration
            ):
                return None
            # Standing, the trigger takes d_hat as held for ``standing_horizon`` only
            # (the ZMP holding the capture point meanwhile): a short push under the
            # ankle bound does not ask for a step. The step itself is planned with
            # d_hat sustained, and retargeted once the estimate falls.
            w = adjuster.omega
            xi_h = xi_e
            if cfg.use_d_hat:
                xi_h = xi_e - d / (w * w) * (2.0 - math.exp(w * cfg.standing_horizon))
            # After a recovery step the capture point rests over the landed sole by
            # design, near the polygon's edge: a further step once it leaves it.
            after_step = isinstance(reference, RecoveryStepReference)
            if after_step:
                if adjuster.standing_needs_step(xi_h, phase.polygon, True):
                    if self._persists(True):
                        return self._standing_step(state)
                    return None
                closing = self._closing_step(state)
                if closing is not None:
                    self._armed = 0
                    return closing
            # A capture point the near ankle holds, all the load on it: the far foot
            # is lifted and put back (before a step out, which would have to unload
            # the near foot and let the capture point run: laterally one step holds
            # about what the ankle holds, metrics.lateral_step_push_bounds).
            unload = self._unload_plan(xi_e, sample) if cfg.unload_steps else None
            if unload is not None:
                if self._persists(True):
                    return self._unloading_step(state, unload)
                return None
            if adjuster.standing_needs_step(xi_h, phase.polygon, after_step):
                if self._persists(True):
                    return self._standing_step(state)
                return None
            self._armed = 0
            return None
        remaining = phase.t_end - t
        if remaining < cfg.min_remaining:
            return None
        stance = phase.footsteps[0]
        swing: Side = "left" if stance.side == "right" else "right"
        # The deviation d of the capture point from the reference's grows as
        # e^{omega T} (sigma) whatever ZMP plan both follow; the stance ankle, its ZMP
        # up to ``room`` off the plan's, takes (sigma - 1) room of it by touchdown,
        # and the next sole holds ``room``: a step is needed once |d| > room (per
        # axis of the sole, the capture region of the adjuster).
        if (
            isinstance(reference, RecoveryStepReference)
            and self._unloading is not None
            and self._unloading is reference
        ):
            return self._unload_retarget(state, reference, remaining)
        if isinstance(reference, RecoveryStepReference):
            landing = reference.landed
            xi_ref = reference.dcm(t) - reference.zmp_shift
        else:
            after = reference.phase_at(phase.t_end + 1e-6)
            found = [f for f in after.footsteps if f.side == swing]
            if not found or after is phase:
                return None
            landing = found[0]
            xi_ref = sample.p_world_com[:2] + sample.v_world_com[:2] / reference.omega
        p_stance = stance.p_world_sole[:2]
        nominal_xi = adjuster.predict(xi_ref, p_stance, remaining)
        if isinstance(reference, RecoveryStepReference):
            # The recovery's ZMP is already at the ankle's limit: a deviation now is
            # the touchdown's, grown by e^{omega T}; retarget once it would miss the
            # planned landing by more than ``retarget_tolerance``.
            R = landing.T_world_sole[:2, :2]
            miss = R.T @ (xi_e - xi_ref) * math.exp(adjuster.omega * remaining)
            needed = bool(np.any(np.abs(miss) > cfg.retarget_tolerance))
        else:
            needed = adjuster.needs_step(xi_e, xi_ref, landing.T_world_sole)
        if not self._persists(needed):
            return None
        if isinstance(reference, RecoveryStepReference):
            p_zmp = adjuster.ankle_zmp(xi_e, stance.T_world_sole)
        else:
            # A walk's ZMP sits near the stance centre: the ankle moves it toward the
            # deviation, within the sole less the margin.
            R = stance.T_world_sole[:2, :2]
            room = adjuster.sole_room(cfg.zmp_margin)
            p_zmp = p_stance + R @ np.clip(R.T @ (xi_e - xi_ref), -room, room)
        elapsed = t - phase.t_start
        lo = max(cfg.min_remaining, cfg.min_step_duration - elapsed)
        if not isinstance(reference, RecoveryStepReference):
            # A walk's swing lands at most max_timing_advance before its plan.
            lo = max(lo, remaining - cfg.max_timing_advance)
        hi = max(lo, max(cfg.max_step_duration, phase.duration) - elapsed)
        u_nom = landing.p_world_sole[:2]
        # A walk's own offset at touchdown is the nominal one; a recovery step aims
        # the capture point at the sole.
        offset = np.zeros(2) if isinstance(reference, RecoveryStepReference) else nominal_xi - u_nom
        T_swing = sample.T_world_foot(swing)
        adjustment = adjuster.adjust(
            t,
            xi_e,
            stance.T_world_sole,
            swing,
            u_nom,
            remaining,
            (lo, hi),
            offset,
            p_zmp,
            p_world_swing=T_swing[:2, 3],
        )
        kind = "walking" if not isinstance(reference, RecoveryStepReference) else "retarget"
        return self._lift(kind, adjustment, state, stance, T_swing, p_zmp, reference)

    def _persists(self, triggered: bool) -> bool:
        """Whether the trigger held for ``confirm_checks`` checks in a row."""
        assert self.adjuster is not None
        self._armed = self._armed + 1 if triggered else 0
        if self._armed >= self.adjuster.config.confirm_checks:
            self._armed = 0
            return True
        return False

    def _standing_step(self, state: CheckState) -> WalkReference:
        xi_e, sample = state.xi_e, state.sample
        feet = {f.side: f for f in sample.phase.footsteps}
        mid = 0.5 * (feet["left"].p_world_sole[:2] + feet["right"].p_world_sole[:2])
        R = feet["left"].T_world_sole[:2, :2]
        lateral = float((R.T @ (xi_e - mid))[1])
        # The foot on the side the capture point runs to is tried first; if it does
        # not capture, the other too, and the step that captures (else the smaller
        # offset left) wins (one QP on most ticks that step, two at most).
        best: (
            tuple[tuple[bool, float, bool], StepAdjustment, Footstep, NDArray[np.float64]] | None
        ) = None
        order: tuple[Side, Side] = ("left", "right") if lateral >= 0.0 else ("right", "left")
        for swing in order:
            if best is not None and best[1].captured:
                break
            stance = feet["right" if swing == "left" else "left"]
            trial, p_zmp = self._from_ground(state, stance, swing, feet[swing].p_world_sole[:2])
            key = (
                not trial.captured,
                round(float(np.linalg.norm(trial.dcm_offset)), 3),
                (swing == "left") != (lateral >= 0.0),
            )
            if best is None or key < best[0]:
                best = (key, trial, stance, p_zmp)
        assert best is not None
        _, adjustment, stance, p_zmp = best
        T_swing = feet[adjustment.swing].T_world_sole
        return self._lift("standing", adjustment, state, stance, T_swing, p_zmp)

    def _unload_plan(
        self, xi_e: NDArray[np.float64], sample: ReferenceSample
    ) -> tuple[Side, NDArray[np.float64], float] | None:
        """Standing: whether the near sole holds the capture point alone. When
        ``xi_e`` is (laterally) within ``unload_margin`` of the near sole's centre or
        beyond it, and short of that sole's braking point (``unload_zmp_margin``
        inside its outer edge; forward, inside the sole), the far foot carries little
        or no load: the near side, the ZMP and the swing time of
        :meth:`_unload_zmp`. None otherwise."""
        adjuster = self.adjuster
        assert adjuster is not None
        cfg = adjuster.config
        feet = {f.side: f for f in sample.phase.footsteps}
        if set(feet) != {"left", "right"}:
            return None
        mid = 0.5 * (feet["left"].p_world_sole[:2] + feet["right"].p_world_sole[:2])
        R = feet["left"].T_world_sole[:2, :2]
        half = 0.5 * float(
            np.linalg.norm(feet["left"].p_world_sole[:2] - feet["right"].p_world_sole[:2])
        )
        lateral = float((R.T @ (xi_e - mid))[1])
        if abs(lateral) < half - cfg.unload_margin:
            return None
        near: Side = "left" if lateral > 0.0 else "right"
        found = self._unload_zmp(xi_e, feet[near], mid, half, 0.0)
        if found is None:
            return None
        return near, found[0], found[1]

    def _unload_zmp(
        self,
        xi_e: NDArray[np.float64],
        stance: Footstep,
        mid: NDArray[np.float64],
        half: float,
        elapsed: float,
    ) -> tuple[NDArray[np.float64], float] | None:
        """The ZMP on ``stance`` and the swing time [s] from now that bring the
        capture point back to ``unload_target`` of the way from the feet's midpoint
        ``mid`` to the stance sole (``half`` the spacing). The braking ZMP
        (``unload_zmp_margin`` inside the outer edge, the capture point's forward
        position clipped to the sole) does it in :meth:`StepAdjuster.unload_timing`;
        when that is shorter than the swing can be (``min_step_duration`` less the
        ``elapsed`` swing), the ZMP is moved in so that the capture point gets there
        at the shortest swing instead of overshooting. None when the capture point is
        beyond the braking point, or out of the sole forward or back."""
        adjuster = self.adjuster
        assert adjuster is not None
        cfg = adjuster.config
        R = stance.T_world_sole[:2, :2]
        sign = 1.0 if stance.side == "left" else -1.0
        room = adjuster.sole_room(cfg.unload_zmp_margin)
        local = R.T @ (xi_e - mid)
        x_stance = float((R.T @ (stance.p_world_sole[:2] - mid))[0])
        if abs(local[0] - x_stance) > room[0]:
            return None  # the capture point leaves the sole forward or back: a real step
        far_out = xi_e + R @ np.array([0.0, sign * 10.0 * half])
        p_zmp = adjuster.ankle_zmp(far_out, stance.T_world_sole, room)
        zmp_lateral = float((R.T @ (p_zmp - mid))[1])
        target = sign * half * cfg.unload_target
        duration = adjuster.unload_timing(float(local[1]), zmp_lateral, target)
        if duration is None:
            return None  # beyond the braking point: a step out
        shortest = max(cfg.min_step_duration - elapsed, cfg.min_remaining)
        if duration < shortest:
            # xi(T) = p + (xi0 - p) e^{omega T} = target at T = shortest.
            e = math.exp(adjuster.omega * shortest)
            p_lat = (float(local[1]) * e - target) / (e - 1.0)
            p_zmp = p_zmp + R @ np.array([0.0, p_lat - zmp_lateral])
            duration = shortest
        return p_zmp, min(duration, max(cfg.unload_max_duration - elapsed, shortest))

    def _unloading_step(
        self, state: CheckState, plan: tuple[Side, NDArray[np.float64], float]
    ) -> WalkReference:
        """The far foot lifted now and put back where it is (:meth:`_unload_plan`)."""
        adjuster = self.adjuster
        assert adjuster is not None
        near, p_zmp, duration = plan
        feet = {f.side: f for f in state.sample.phase.footsteps}
        swing: Side = "right" if near == "left" else "left"
        t_td = state.t + adjuster.config.lift_off_delay + duration
        adjustment = self._unload_adjustment(
            state, swing, feet[swing].p_world_sole[:2], p_zmp, t_td
        )
        T_swing = feet[swing].T_world_sole
        out = self._lift("unload", adjustment, state, feet[near], T_swing, p_zmp)
        self._unloading = out
        return out

    def _unload_adjustment(
        self,
        state: CheckState,
        swing: Side,
        landing: NDArray[np.float64],
        p_zmp: NDArray[np.float64],
        t_touchdown: float,
    ) -> StepAdjustment:
        assert self.adjuster is not None
        landing = np.array(landing, dtype=float)
        xi_td = self.adjuster.predict(state.xi_e, p_zmp, t_touchdown - state.t)
        return StepAdjustment(
            t=state.t,
            swing=swing,
            p_world_landing=landing,
            p_world_nominal=landing.copy(),
            t_touchdown=t_touchdown,
            t_touchdown_nominal=t_touchdown,
            xi_touchdown=xi_td,
            dcm_offset=xi_td - landing,
            captured=True,
            clamped=False,
            timing_clamped=False,
            status="unload",
            solve_time=0.0,
        )

    def _unload_retarget(
        self, state: CheckState, reference: RecoveryStepReference, remaining: float
    ) -> WalkReference | None:
        """An unloading swing re-timed from the measured state once the capture
        point is ``retarget_tolerance`` off the reference's (the push went on after
        the lift): the same landing, the braking ZMP and the time to the target
        again. Left as it is when the capture point passed the braking point."""
        adjuster = self.adjuster
        assert adjuster is not None
        cfg = adjuster.config
        t, xi_e = state.t, state.xi_e
        miss = np.abs(xi_e - reference.dcm(t))
        if remaining < cfg.min_remaining or not np.any(miss > cfg.retarget_tolerance):
            return None
        stance, swing = reference.stance, reference.swing_side
        landed = reference.landed.p_world_sole[:2]
        mid = 0.5 * (stance.p_world_sole[:2] + landed)
        half = 0.5 * float(np.linalg.norm(stance.p_world_sole[:2] - landed))
        found = self._unload_zmp(xi_e, stance, mid, half, t - reference.t_lift)
        if found is None:
            return None
        p_zmp, duration = found
        adjustment = self._unload_adjustment(
            state, swing, reference.landed.p_world_sole[:2], p_zmp, t + duration
        )
        T_swing = state.sample.T_world_foot(swing)
        out = self._lift("retarget", adjustment, state, stance, T_swing, p_zmp, reference)
        self._unloading = out
        return out

    def _closing_step(self, state: CheckState) -> WalkReference | None:
        """After a recovery step, both feet down: when they are spread beyond
        ``closing_tolerance`` of their nominal placement, the foot farther from the
        capture point steps beside the other (the nominal spacing), the adjuster
        moving it if the capture point asks."""
        adjuster = self.adjuster
        assert adjuster is not None
        xi_e = state.xi_e
        feet = {f.side: f for f in state.sample.phase.footsteps}
        far = max(feet, key=lambda side: float(np.linalg.norm(feet[side].p_world_sole[:2] - xi_e)))
        swing: Side = "left" if far == "left" else "right"
        stance = feet["right" if swing == "left" else "left"]
        if not self._spread(stance, feet[swing].p_world_sole[:2]):
            return None
        u_nom = self._beside(stance)
        if not self._closing_keeps_support(state, stance, u_nom):
            return None
        adjustment, p_zmp = self._from_ground(
            state, stance, swing, u_nom, closing=True, p_world_swing=feet[swing].p_world_sole[:2]
        )
        T_swing = feet[swing].T_world_sole
        return self._lift("closing", adjustment, state, stance, T_swing, p_zmp)

    def _closing_keeps_support(
        self, state: CheckState, stance: Footstep, u_nom: NDArray[np.float64]
    ) -> bool:
        """Whether a closing step to ``u_nom`` leaves the capture point as well inside
        the support as it is now (within ``CLOSING_SLACK``), or inside by the standing
        trigger margin. A walking step that could not capture (a push towards the
        stance foot: the swing foot cannot cross) lands ahead of the stance foot; the
        closing step then took the landed foot back beside the other while the
        capture point ran ahead of both, and the robot tipped forward."""
        adjuster = self.adjuster
        assert adjuster is not None
        T_target = np.array(stance.T_world_sole, dtype=float)
        T_target[:2, 3] = u_nom
        after = SupportPolygon.of_feet(
            [stance.T_world_sole, T_target], adjuster.foot_length, adjuster.foot_width
        )
        xi = np.asarray(state.xi_e, dtype=float)[:2]
        margin_after = after.margin(xi)
        if margin_after >= adjuster.config.standing_trigger_margin:
            return True
        return margin_after >= state.sample.phase.polygon.margin(xi) - CLOSING_SLACK

    def _beside(self, stance: Footstep) -> NDArray[np.float64]:
        """The nominal place of the other sole beside ``stance`` [m], shape (2,)."""
        R, p = stance.T_world_sole[:2, :2], stance.p_world_sole[:2]
        sign = -1.0 if stance.side == "left" else 1.0
        return np.asarray(p + R @ np.array([0.0, sign * self._spacing]))

    def _spread(self, stance: Footstep, p_world_other: NDArray[np.float64]) -> bool:
        """Whether the other sole at ``p_world_other`` is farther than
        ``closing_tolerance`` from its place beside ``stance``."""
        assert self.adjuster is not None
        gap = float(np.linalg.norm(np.asarray(p_world_other)[:2] - self._beside(stance)))
        return gap > self.adjuster.config.closing_tolerance

    def _from_ground(
        self,
        state: CheckState,
        stance: Footstep,
        swing: Side,
        u_nom: NDArray[np.float64],
        closing: bool = False,
        p_world_swing: NDArray[np.float64] | None = None,
    ) -> tuple[StepAdjustment, NDArray[np.float64]]:
        """The adjusted step of ``swing`` lifted from the ground now (from
        ``p_world_swing``, default ``u_nom``), the ZMP at the ankle's point of
        ``stance``. A closing step keeps the offset of the capture point (held by the
        stance sole) from its nominal landing."""
        adjuster = self.adjuster
        assert adjuster is not None
        cfg = adjuster.config
        t, xi_e = state.t, state.xi_e
        delay = cfg.lift_off_delay
        p_zmp = adjuster.ankle_zmp(xi_e, stance.T_world_sole)
        duration = delay + cfg.step_duration
        offset = adjuster.predict(xi_e, p_zmp, duration) - u_nom if closing else np.zeros(2)
        adjustment = adjuster.adjust(
            t,
            xi_e,
            stance.T_world_sole,
            swing,
            u_nom,
            duration,
            (delay + cfg.min_step_duration, delay + cfg.max_step_duration),
            offset,
            p_zmp,
            p_world_swing=u_nom if p_world_swing is None else p_world_swing,
            swing_delay=delay,
        )
        return adjustment, p_zmp

    def _lift(
        self,
        kind: str,
        adjustment: StepAdjustment,
        state: CheckState,
        stance: Footstep,
        T_swing: NDArray[np.float64],
        p_zmp: NDArray[np.float64],
        in_air: WalkReference | None = None,
    ) -> WalkReference:
        """A recovery step whose swing foot starts at rest on the ground, or, with
        ``in_air``, goes on from where it is in the air on that reference: its pose
        ``T_swing`` now and its velocity there (a finite difference over one tick),
        lifted now (no jump)."""
        assert self.adjuster is not None
        t = state.t
        if in_air is None:
            t_lift, v_swing = t + self.adjuster.config.lift_off_delay, np.zeros(3)
        else:
            t_lift = t
            if isinstance(in_air, RecoveryStepReference) and in_air.swing_side == adjustment.swing:
                # The pose its sample would hold, without the rest of the sample.
                T_later = in_air.swing_pose(t + self.dt)[0]
            else:
                T_later = in_air.sample(t + self.dt).T_world_foot(adjustment.swing)
            v_swing = (T_later[:3, 3] - T_swing[:3, 3]) / self.dt
        return self._recovery(kind, adjustment, state, stance, T_swing, v_swing, t_lift, p_zmp)

    def _recovery(
        self,
        kind: str,
        adjustment: StepAdjustment,
        state: CheckState,
        stance: Footstep,
        T_swing: NDArray[np.float64],
        v_swing: NDArray[np.float64],
        t_lift: float,
        p_zmp: NDArray[np.float64] | None = None,
    ) -> WalkReference:
        adjuster = self.adjuster
        assert adjuster is not None
        cfg = adjuster.config
        w = self.omega
        sample = state.sample
        shift = -state.d / (w * w) if cfg.use_d_hat else np.zeros(2)
        t_td = max(adjustment.t_touchdown, t_lift + cfg.min_remaining)
        reference = RecoveryStepReference(
            t0=state.t,
            omega=w,
            p_world_com=state.c,
            v_world_com=state.cd,
            com_height=float(sample.p_world_com[2]),
            stance=stance,
            T_world_swing=T_swing,
            v_world_swing=v_swing,
            p_world_landing=adjustment.p_world_landing,
            t_lift=t_lift,
            t_touchdown=t_td,
            R_world_trunk=sample.R_world_trunk,
            foot_length=self._reference_foot(sample)[0],
            foot_width=self._reference_foot(sample)[1],
            foot_height=self.foot_height,
            zmp_shift=shift,
            convergence_ratio=cfg.dcm_convergence_ratio,
            p_world_zmp=p_zmp,
            landing_speed=cfg.landing_speed,
        )
        entry: dict[str, Any] = {"kind": kind, **adjustment.as_dict(), "landed": None}
        # The landing keeps the swing sole's heading (RecoveryStepReference): its yaw [rad].
        entry["yaw"] = float(math.atan2(T_swing[1, 0], T_swing[0, 0]))
        if p_zmp is not None:
            entry["zmp"] = [float(p_zmp[0]), float(p_zmp[1])]
        # A retarget moves the step under way (its entry is kept, its landing is the
        # step's); the others start a step.
        self.log.append(entry)
        if kind != "retarget":
            self.recovery_steps += 1
        self._pending = (reference, entry)
        return reference

    def _reference_foot(self, sample: ReferenceSample) -> tuple[float, float]:
        return float(self.robot.foot_length), float(self.robot.foot_width)


def stepping_summary(
    stepping: Stepping | None,
    data: dict[str, Any],
    resumes: Sequence[tuple[float, float]] = (),
) -> dict[str, Any]:
    """JSON-ready stepping figures of a run: ``enabled``, ``use_d_hat``,
    ``steps_taken``, each step (first and last plan, nominal, landed, timing
    change, QP status, travel bound, retargets), the steps by kind, when the walk
    resumed after a recovery (``walk_resumed_at``), the adjuster's own time per
    check and the controller's tick times during recoveries (from the loop's
    ``ctrl_time``), the resumes' ``(t_request, t_switch)`` windows among them."""
    if stepping is None or stepping.adjuster is None:
        return {"enabled": False, "steps_taken": 0, "steps": []}
    checks = np.asarray(stepping.check_times, dtype=float) * 1e3
    t = np.asarray(data.get("t", []), dtype=float)
    ctrl = np.asarray(data.get("ctrl_time", np.full(t.shape, np.nan)), dtype=float)
    cfg = stepping.adjuster.config
    return {
        "enabled": True,
        "use_d_hat": cfg.use_d_hat,
        "steps_taken": stepping.steps_taken,
        "adjustments": len(stepping.log),
        "steps": stepping.steps,
        "steps_by_kind": {
            kind: sum(1 for e in stepping.steps if e["kind"] == kind)
            for kind in ("standing", "walking", "closing", "unload")
        },
        "walk_resumed_at": list(stepping.resumed_at),
        "check_ms": {
            "checks": int(checks.size),
            "p50": float(np.median(checks)) if checks.size else None,
            "p999": float(np.percentile(checks, 99.9)) if checks.size else None,
            "max": float(checks.max()) if checks.size else None,
        },
        "recovery_tick_ms": recovery_tick_times(
            t, ctrl, stepping.log, cfg.double_support_duration, resumes
        ),
    }


def recovery_tick_times(
    t: NDArray[np.float64],
    ctrl_time: NDArray[np.float64],
    log: list[dict[str, Any]],
    after: float,
    resumes: Sequence[tuple[float, float]] = (),
) -> dict[str, Any]:
    """The controller's tick times during recoveries: from each adjustment to
    ``after`` [s] past its touchdown, and of each resume of the walk from the tick
    that asks for its plan to ``after`` past the tick that switches to it
    (``resumes``: ``(t_request, t_switch)``); and (``outside``) the other ticks of
    the same run, which saw the same machine load: the like-for-like comparison.

    Returns:
        ``ticks``, ``p50_ms``, ``p99_ms``, ``p999_ms``, ``max_ms`` (None without
        recoveries), ``over_1ms`` (ticks above 1 ms) and ``outside`` (the same
        figures of the ticks outside the recoveries).
    """
    t = np.asarray(t, dtype=float)
    ctrl = np.asarray(ctrl_time, dtype=float)
    mask = np.zeros(t.shape, dtype=bool)
    for entry in log:
        mask |= (t >= entry["t"]) & (t <= entry["t_touchdown"] + after)
    for t_request, t_switch in resumes:
        mask |= (t >= t_request - 1e-9) & (t <= t_switch + after)
    finite = np.isfinite(ctrl)
    return {
        **_tick_percentiles(ctrl[mask & finite]),
        "outside": _tick_percentiles(ctrl[~mask & finite]),
    }


def _tick_percentiles(chosen: NDArray[np.float64]) -> dict[str, Any]:
    """``ticks``, ``p50_ms``, ``p99_ms``, ``p999_ms``, ``max_ms``, ``over_1ms`` of tick
    times [s] (None but the counts when there are none)."""
    if chosen.size == 0:
        return {
            "ticks": 0,
            "p50_ms": None,
            "p99_ms": None,
            "p999_ms": None,
            "max_ms": None,
            "over_1ms": 0,
        }
    q = np.percentile(chosen, [50, 99, 99.9]) * 1e3
    return {
        "ticks": int(chosen.size),
        "p50_ms": float(q[0]),
        "p99_ms": float(q[1]),
        "p999_ms": float(q[2]),
        "max_ms": float(chosen.max() * 1e3),
        "over_1ms": int(np.sum(chosen > 1e-3)),
    }
