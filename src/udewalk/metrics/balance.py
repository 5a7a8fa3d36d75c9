"""Balance outcome of a push trial or a walk's end, decided from recorded ground truth.

A trial is decided by the first of two events after the push ends:

- ``fell``: a fall criterion trips (at any time): the base drops below
  ``fall_base_height_ratio`` of its initial height, the base tilts beyond
  ``fall_base_tilt``, or a body other than the soles touches the floor.
- ``recovered``: balance, once regained, has held for ``hold_time``. The robot is
  *balanced* at an instant when all of

  .. math::

      \\|\\dot c_{xy}\\| < v_{max}, \\qquad
      m_{dcm} = \\operatorname{margin}_{\\mathcal{S}}(c_{xy} + \\dot c_{xy} / \\omega) > 0,
      \\qquad \\theta_{base} < \\theta_{max}, \\qquad \\text{only soles on the floor},

  with :math:`\\mathcal{S}` the support polygon of the soles actually in contact
  (the capture point inside it: the LIPM can stop over it without a step).

``not_settled`` when neither happens by ``t_push_end + horizon``. A slow fall, a CoM
drifting below ``com_speed_max`` with its capture point leaving the polygon, is not
balanced, so it cannot be reported ``recovered``.

:class:`BalanceWatch` decides online, one tick at a time, so a loop can stop at the
decision; :func:`classify_balance` replays recorded arrays through the same watch,
so both agree by construction.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import finite, non_negative, positive
from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.planning.support_polygon import SoleRectangles, SupportPolygon

GRAVITY = 9.81  # [m/s^2]

BalanceDecision = Literal["recovered", "fell", "not_settled"]


@dataclass(frozen=True)
class BalanceCriteria:
    """Thresholds that decide a balance outcome.

    Attributes:
        hold_time: Balance must hold this long to count as ``recovered`` [s].
        com_speed_max: Largest horizontal CoM speed while balanced [m/s].
        base_tilt_max: Largest base tilt while balanced [rad].
        fall_base_tilt: Base tilt beyond which the robot has fallen [rad].
        fall_base_height_ratio: Fallen when the base is below this fraction of its
            initial height.
        horizon: Time after the push end by which a decision must be reached [s];
            past it the trial is ``not_settled``.
    """

    hold_time: float = 1.0
    com_speed_max: float = 0.05
    base_tilt_max: float = 0.2
    fall_base_tilt: float = 0.8
    fall_base_height_ratio: float = 0.6
    horizon: float = 5.0

    def __post_init__(self) -> None:
        positive("hold_time", self.hold_time)
        positive("com_speed_max", self.com_speed_max)
        positive("base_tilt_max", self.base_tilt_max)
        positive("fall_base_tilt", self.fall_base_tilt)
        if self.fall_base_tilt <= self.base_tilt_max:
            raise InvalidParameterError(
                "fall_base_tilt",
                self.fall_base_tilt,
                f"must exceed base_tilt_max={self.base_tilt_max}",
            )
        ratio = positive("fall_base_height_ratio", self.fall_base_height_ratio)
        if ratio >= 1.0:
            raise InvalidParameterError("fall_base_height_ratio", ratio, "must be < 1")
        horizon = positive("horizon", self.horizon)
        if horizon < self.hold_time:
            raise InvalidParameterError(
                "horizon", horizon, f"must be at least hold_time={self.hold_time}"
            )
        for name in (
            "hold_time",
            "com_speed_max",
            "base_tilt_max",
            "fall_base_tilt",
            "fall_base_height_ratio",
            "horizon",
        ):
            object.__setattr__(self, name, float(getattr(self, name)))


@dataclass(frozen=True, eq=False)
class BalanceSignals:
    """Ground-truth signals recorded per tick, all of shape (n,).

    Attributes:
        t: Time [s], increasing.
        base_height: Height of the base above the floor [m].
        base_tilt: Angle between the base z axis and the world z axis [rad].
        com_speed: Horizontal CoM speed [m/s].
        dcm_margin: Signed distance of the capture point to the edge of the support
            polygon of the soles in contact [m], > 0 inside (NaN: no sole in contact).
        non_foot_contact: Whether a body other than the soles touches the floor.
    """

    t: NDArray[np.float64]
    base_height: NDArray[np.float64]
    base_tilt: NDArray[np.float64]
    com_speed: NDArray[np.float64]
    dcm_margin: NDArray[np.float64]
    non_foot_contact: NDArray[np.bool_]

    def __post_init__(self) -> None:
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or len(t) == 0:
            raise ShapeError("t", (len(t) if t.ndim == 1 else -1,), t.shape)
        if np.any(np.diff(t) <= 0.0) or not np.all(np.isfinite(t)):
            raise InvalidParameterError("t", "array", "must be finite and increasing")
        object.__setattr__(self, "t", t)
        for name in ("base_height", "base_tilt", "com_speed", "dcm_margin"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != t.shape:
                raise ShapeError(name, t.shape, arr.shape)
            object.__setattr__(self, name, arr)
        contact = np.asarray(self.non_foot_contact, dtype=bool)
        if contact.shape != t.shape:
            raise ShapeError("non_foot_contact", t.shape, contact.shape)
        object.__setattr__(self, "non_foot_contact", contact)


@dataclass(frozen=True)
class BalanceOutcome:
    """The decision of :class:`BalanceWatch` / :func:`classify_balance`.

    Attributes:
        outcome: ``"recovered"``, ``"fell"`` or ``"not_settled"``.
        t_decided: Time of the decision [s] (for ``not_settled`` without a full
            horizon recorded: the last recorded time).
        time_to_settle: For ``recovered``: the start of the held balance minus the
            push end [s]; else None.
        settled_at: For ``recovered``: the start of the held balance [s] (its
            time, whatever the watch was started from); else None.
        fall_time: Time the fall criterion tripped [s], or None.
        fall_reason: Which criterion tripped (empty unless fell).
    """

    outcome: BalanceDecision
    t_decided: float
    time_to_settle: float | None = None
    fall_time: float | None = None
    fall_reason: str = ""
    settled_at: float | None = None

    def as_dict(self) -> dict[str, object]:
        """JSON-ready fields."""
        return {
            "outcome": self.outcome,
            "t_decided": self.t_decided,
            "time_to_settle": self.time_to_settle,
            "settled_at": self.settled_at,
            "fall_time": self.fall_time,
            "fall_reason": self.fall_reason,
        }


class BalanceWatch:
    """Online balance decision, one tick at a time (see the module docstring).

    Args:
        criteria: The thresholds.
        t_push_end: End of the push, or of the last step of a walk [s]; ``recovered``
            counts balance from here on only.
        initial_base_height: Base height the fall ratio refers to [m].
    """

    def __init__(
        self, criteria: BalanceCriteria, t_push_end: float, *, initial_base_height: float
    ) -> None:
        self.criteria = criteria
        self.t_push_end = finite("t_push_end", t_push_end)
        self.initial_base_height = positive("initial_base_height", initial_base_height)
        self._balanced_since: float | None = None
        self._outcome: BalanceOutcome | None = None
        self._t_last = -math.inf

    @property
    def outcome(self) -> BalanceOutcome | None:
        """The decision once made, else None."""
        return self._outcome

    def balanced(
        self, com_speed: float, base_tilt: float, dcm_margin: float, non_foot_contact: bool
    ) -> bool:
        """Whether one instant satisfies every balance criterion (NaN fails)."""
        c = self.criteria
        return bool(
            com_speed < c.com_speed_max
            and dcm_margin > 0.0
            and base_tilt < c.base_tilt_max
            and not non_foot_contact
        )

    def fall_reason(self, base_height: float, base_tilt: float, non_foot_contact: bool) -> str:
        """Which fall criterion one instant trips ("" when none)."""
        c = self.criteria
        if base_height < c.fall_base_height_ratio * self.initial_base_height:
            return (
                f"base height {base_height:.3f} m below {c.fall_base_height_ratio:g} x "
                f"{self.initial_base_height:.3f} m"
            )
        if base_tilt > c.fall_base_tilt:
            return f"base tilt {base_tilt:.3f} rad beyond {c.fall_base_tilt:g} rad"
        if non_foot_contact:
            return "a body other than the soles touches the floor"
        return ""

    def update(
        self,
        t: float,
        base_height: float,
        base_tilt: float,
        com_speed: float,
        dcm_margin: float,
        non_foot_contact: bool,
    ) -> BalanceDecision | None:
        """Feed one tick; return the decision once made (and after), else None."""
        if self._outcome is not None:
            return self._outcome.outcome
        if not t > self._t_last:
            raise InvalidParameterError("t", t, f"must be after the last tick {self._t_last}")
        self._t_last = t
        c = self.criteria
        reason = self.fall_reason(base_height, base_tilt, non_foot_contact)
        if reason:
            self._outcome = BalanceOutcome("fell", t, fall_time=t, fall_reason=reason)
            return "fell"
        if self.balanced(com_speed, base_tilt, dcm_margin, non_foot_contact):
            if self._balanced_since is None:
                self._balanced_since = t
            start = max(self._balanced_since, self.t_push_end)
            if t - start >= c.hold_time - 1e-9:
                self._outcome = BalanceOutcome(
                    "recovered", t, time_to_settle=start - self.t_push_end, settled_at=start
                )
                return "recovered"
        else:
            self._balanced_since = None
        if t > self.t_push_end + c.horizon + 1e-9:
            self._outcome = BalanceOutcome("not_settled", t)
            return "not_settled"
        return None


def classify_balance(
    signals: BalanceSignals,
    t_push_end: float,
    criteria: BalanceCriteria | None = None,
    *,
    initial_base_height: float,
) -> BalanceOutcome:
    """Decide the outcome of recorded signals (the same rule as :class:`BalanceWatch`).

    A recording that ends before any decision is ``not_settled`` at its last time.
    """
    watch = BalanceWatch(
        criteria or BalanceCriteria(), t_push_end, initial_base_height=initial_base_height
    )
    s = signals
    for i in range(len(s.t)):
        if watch.update(
            float(s.t[i]),
            float(s.base_height[i]),
            float(s.base_tilt[i]),
            float(s.com_speed[i]),
            float(s.dcm_margin[i]),
            bool(s.non_foot_contact[i]),
        ):
            break
    return watch.outcome or BalanceOutcome("not_settled", float(s.t[-1]))


def capture_point(
    p_world_com: ArrayLike, v_world_com: ArrayLike, omega: float
) -> NDArray[np.float64]:
    """Horizontal capture point (DCM) ``xi = c + v / omega`` [m], shape (2,)."""
    c = np.asarray(p_world_com, dtype=float)
    v = np.asarray(v_world_com, dtype=float)
    return np.asarray(c[:2] + v[:2] / positive("omega", omega))


def dcm_margin(
    p_world_com: ArrayLike,
    v_world_com: ArrayLike,
    T_world_soles_in_contact: Sequence[ArrayLike],
    foot_length: float | Sequence[float],
    foot_width: float | Sequence[float],
    *,
    omega: float | None = None,
    offset: ArrayLike = (0.0, 0.0),
    gravity: float = GRAVITY,
) -> float:
    """Signed distance [m] of the capture point to the support polygon's edge, > 0 inside.

    Inside it is the distance to the nearest edge; outside, minus the Euclidean
    distance to the polygon.

    Args:
        p_world_com: CoM position [m], shape (3,).
        v_world_com: CoM velocity [m/s], shape (3,).
        T_world_soles_in_contact: Frames of the soles actually in contact; none gives NaN.
        foot_length: Sole length [m]: one for every sole, or one per sole in
            contact (feet whose rectangles differ).
        foot_width: Sole width [m]: one for every sole, or one per sole.
        omega: LIPM frequency [1/s]; by default ``sqrt(g / h)`` with ``h`` the CoM
            height above the mean sole height.
        offset: Centre of the sole rectangle in the sole frame [m]: shape (2,),
            or (n, 2) one per sole.
        gravity: [m/s^2], for the default ``omega``.
    """
    if len(T_world_soles_in_contact) == 0:
        return math.nan
    soles = [np.asarray(T, dtype=float) for T in T_world_soles_in_contact]
    c = np.asarray(p_world_com, dtype=float)
    if omega is None:
        height = float(c[2]) - float(np.mean([T[2, 3] for T in soles]))
        if height <= 0.0:
            return math.nan
        omega = math.sqrt(gravity / height)
    polygon = SupportPolygon.of_feet(soles, foot_length, foot_width, offset)
    xi = capture_point(c, v_world_com, omega)
    inside = polygon.margin(xi)
    return inside if inside >= 0.0 else -polygon.distance_outside(xi)


def soles_dcm_margin(
    rectangles: SoleRectangles,
    p_world_com: NDArray[np.float64],
    v_world_com: NDArray[np.float64],
    T_world_soles: NDArray[np.float64],
    soles: Sequence[int],
    *,
    gravity: float = GRAVITY,
) -> float:
    """:func:`dcm_margin` of the soles ``soles`` (indices into ``T_world_soles``,
    shape (n, 4, 4)) with the rectangles of ``rectangles``, bit for bit: for a
    loop that asks it every tick (the rectangles are checked once, when
    ``rectangles`` is made).
    """
    if len(soles) == 0:
        return math.nan
    c = np.asarray(p_world_com, dtype=float)
    heights = [float(T_world_soles[k][2, 3]) for k in soles]
    # np.mean's value: the sum, then divided by the count
    height = float(c[2]) - (heights[0] if len(heights) == 1 else sum(heights) / len(heights))
    if height <= 0.0:
        return math.nan
    omega = math.sqrt(gravity / height)
    polygon = rectangles.of([T_world_soles[k] for k in soles], soles)
    xi = capture_point(c, v_world_com, omega)
    inside = polygon.margin(xi)
    return inside if inside >= 0.0 else -polygon.distance_outside(xi)


@dataclass(frozen=True, eq=False)
class FootTrack:
    """Recorded ground truth of one foot, shape (n, ...) per tick.

    Attributes:
        T_world_sole: Sole frame [m], shape (n, 4, 4).
        in_contact: Whether the foot carries load, shape (n,).
        force_in_world: Total contact force [N], shape (n, 3), or None.
        cop_in_world: Centre of pressure [m], shape (n, 3) (NaN when unloaded), or None.
    """

    T_world_sole: NDArray[np.float64]
    in_contact: NDArray[np.bool_]
    force_in_world: NDArray[np.float64] | None = None
    cop_in_world: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        T = np.asarray(self.T_world_sole, dtype=float)
        if T.ndim != 3 or T.shape[1:] != (4, 4):
            raise ShapeError("T_world_sole", (len(T), 4, 4), T.shape)
        object.__setattr__(self, "T_world_sole", T)
        contact = np.asarray(self.in_contact, dtype=bool)
        if contact.shape != (len(T),):
            raise ShapeError("in_contact", (len(T),), contact.shape)
        object.__setattr__(self, "in_contact", contact)
        for name in ("force_in_world", "cop_in_world"):
            value = getattr(self, name)
            if value is not None:
                arr = np.asarray(value, dtype=float)
                if arr.shape != (len(T), 3):
                    raise ShapeError(name, (len(T), 3), arr.shape)
                object.__setattr__(self, name, arr)

    @property
    def tilt(self) -> NDArray[np.float64]:
        """Angle between the sole's z axis and the world z axis [rad], shape (n,)."""
        return np.arccos(np.clip(self.T_world_sole[:, 2, 2], -1.0, 1.0))

    def max_slip(self) -> float:
        """Largest horizontal displacement of the sole within one contact interval [m].

        Each interval in contact is measured from the sole's position at its start
        (a touchdown, or the first tick).
        """
        slip = 0.0
        p = self.T_world_sole[:, :2, 3]
        start: int | None = None
        for i, contact in enumerate(self.in_contact):
            if not contact:
                start = None
                continue
            if start is None:
                start = i
            slip = max(slip, float(np.linalg.norm(p[i] - p[start])))
        return slip


def foot_tracks(T_world_soles: ArrayLike, feet_in_contact: ArrayLike) -> dict[str, FootTrack]:
    """Left and right :class:`FootTrack` from recorded sole frames and contact flags.

    Args:
        T_world_soles: Left and right sole frames per tick [m], shape (n, 2, 4, 4).
        feet_in_contact: Whether each foot touches the floor, shape (n, 2).
    """
    T = np.asarray(T_world_soles, dtype=float)
    contact = np.asarray(feet_in_contact, dtype=bool)
    if T.ndim != 4 or T.shape[1:] != (2, 4, 4):
        raise ShapeError("T_world_soles", (len(T), 2, 4, 4), T.shape)
    if contact.shape != (len(T), 2):
        raise ShapeError("feet_in_contact", (len(T), 2), contact.shape)
    return {side: FootTrack(T[:, i], contact[:, i]) for i, side in enumerate(("left", "right"))}


@dataclass(frozen=True)
class StaticContactCheck:
    """The contact forces of a robot at rest against its weight (:func:`check_static_contact`).

    At rest the feet's vertical forces sum to ``m g`` and their combined centre of
    pressure lies under the CoM.

    Attributes:
        force_error_ratio: Largest ``|sum F_z - m g| / (m g)`` over the samples.
        cop_offset: Largest horizontal distance between the combined CoP and the
            CoM's ground projection [m].
        ok: Both within the tolerances.
    """

    force_error_ratio: float
    cop_offset: float
    ok: bool


def check_static_contact(
    mass: float,
    p_world_com: ArrayLike,
    forces_in_world: Sequence[ArrayLike],
    cops_in_world: Sequence[ArrayLike],
    *,
    force_tolerance_ratio: float = 0.02,
    cop_tolerance: float = 0.005,
    gravity: float = GRAVITY,
) -> StaticContactCheck:
    """Check that contact forces at rest sum to ``m g`` with the CoP under the CoM.

    Args:
        mass: Robot mass [kg].
        p_world_com: CoM at the rest samples [m], shape (n, 3).
        forces_in_world: Per foot, its contact force [N], shape (n, 3).
        cops_in_world: Per foot, its centre of pressure [m], shape (n, 3) (NaN when
            unloaded).
        force_tolerance_ratio: Allowed ``|sum F_z - m g| / (m g)``.
        cop_tolerance: Allowed CoP-to-CoM horizontal distance [m].
        gravity: [m/s^2].
    """
    weight = positive("mass", mass) * positive("gravity", gravity)
    c = np.atleast_2d(np.asarray(p_world_com, dtype=float))
    if len(forces_in_world) != len(cops_in_world) or not forces_in_world:
        raise InvalidParameterError(
            "forces_in_world", len(forces_in_world), "needs one force and one CoP per foot"
        )
    fz = np.stack([np.atleast_2d(np.asarray(f, dtype=float))[:, 2] for f in forces_in_world])
    cops = np.stack([np.atleast_2d(np.asarray(p, dtype=float))[:, :2] for p in cops_in_world])
    total = fz.sum(axis=0)  # (n,)
    weights = np.where(fz > 0.0, fz, 0.0)
    cop = (
        np.einsum("fn,fnk->nk", weights, np.nan_to_num(cops))
        / np.maximum(weights.sum(axis=0), 1e-12)[:, None]
    )
    force_error = float(np.max(np.abs(total - weight)) / weight)
    offset = float(np.max(np.linalg.norm(cop - c[:, :2], axis=1)))
    ok = force_error <= non_negative("force_tolerance_ratio", force_tolerance_ratio) and (
        offset <= non_negative("cop_tolerance", cop_tolerance)
    )
    return StaticContactCheck(force_error, offset, ok)


def balance_summary(
    *,
    base_tilt: ArrayLike,
    p_world_com: ArrayLike,
    feet: Mapping[str, FootTrack] | None = None,
    min_leg_distance: ArrayLike | None = None,
    mass: float | None = None,
    rest: ArrayLike | None = None,
) -> dict[str, float | bool | None]:
    """Summary figures of a trial's balance (JSON-ready, None where not given).

    Args:
        base_tilt: Base tilt per tick [rad], shape (n,).
        p_world_com: CoM per tick [m], shape (n, 3); the drop is from its first value.
        feet: Ground truth of each foot (for slip, tilt and, with ``mass``, the
            static contact check).
        min_leg_distance: Smallest distance between the legs per tick [m], shape (n,).
        mass: Robot mass [kg], for the static contact check.
        rest: Boolean mask (n,) of ticks at rest for the static contact check
            (default: the first tick).

    Returns:
        ``max_base_tilt_rad``, ``max_com_drop_m``, ``max_foot_slip_m``,
        ``max_foot_tilt_rad``, ``min_leg_distance_m``, and with forces and mass
        ``rest_force_error_ratio``, ``rest_cop_offset_m``, ``rest_contact_ok``.
    """
    tilt = np.asarray(base_tilt, dtype=float)
    c = np.asarray(p_world_com, dtype=float)
    if c.ndim != 2 or c.shape != (len(tilt), 3):
        raise ShapeError("p_world_com", (len(tilt), 3), c.shape)
    summary: dict[str, float | bool | None] = {
        "max_base_tilt_rad": float(np.max(tilt)),
        "max_com_drop_m": float(c[0, 2] - np.min(c[:, 2])),
        "max_foot_slip_m": None,
        "max_foot_tilt_rad": None,
        "min_leg_distance_m": None,
    }
    if feet:
        summary["max_foot_slip_m"] = max(track.max_slip() for track in feet.values())
        summary["max_foot_tilt_rad"] = max(
            float(np.max(track.tilt[track.in_contact], initial=0.0)) for track in feet.values()
        )
    if min_leg_distance is not None:
        summary["min_leg_distance_m"] = float(np.min(np.asarray(min_leg_distance, dtype=float)))
    tracks = list(feet.values()) if feet else []
    if (
        mass is not None
        and tracks
        and all(t.force_in_world is not None and t.cop_in_world is not None for t in tracks)
    ):
        mask = np.zeros(len(tilt), dtype=bool)
        if rest is None:
            mask[0] = True
        else:
            mask = np.asarray(rest, dtype=bool)
        if np.any(mask):
            check = check_static_contact(
                mass,
                c[mask],
                [t.force_in_world[mask] for t in tracks if t.force_in_world is not None],
                [t.cop_in_world[mask] for t in tracks if t.cop_in_world is not None],
            )
            summary["rest_force_error_ratio"] = check.force_error_ratio
            summary["rest_cop_offset_m"] = check.cop_offset
            summary["rest_contact_ok"] = check.ok
    return summary
