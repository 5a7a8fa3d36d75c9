"""Capture-point bounds on a finite horizontal push (ankle strategy, no step).

The LIPM of mass ``m`` at constant height ``z_c`` above the sole, with ZMP ``p``,
pushed by a horizontal force ``F`` applied at height ``h`` above the sole. The
robot's angular momentum about its CoM is neglected (the LIPM's assumption), so
the rate of angular momentum about the ZMP is that of the point mass; the ground
reaction has no moment there, and the moments of gravity and of the push give

.. math::

    m z_c \\ddot x = m g (x - p) + h F
    \\quad\\Longleftrightarrow\\quad
    \\ddot x = \\omega^2 (x - p) + \\frac{h}{z_c} \\frac{F}{m},
    \\qquad \\omega = \\sqrt{g / z_c}.

A push at height ``h`` therefore acts on the LIPM like a push ``F h / z_c`` at the
CoM (equivalently, a CoP shift ``F (h - z_c) / (m g)`` from the moment
``F (h - z_c)`` about the CoM that the ankles must absorb). With the capture point
(DCM) ``xi = x + x' / omega`` the dynamics are first order,

.. math::

    \\dot \\xi = \\omega (\\xi - p) + \\frac{h}{z_c} \\frac{F}{m \\omega}.

Hold the ZMP at the support edge ``p = e`` from the push start, with the DCM a
distance ``d = e - xi(0)`` inside it (``d`` = CoM-to-edge distance at rest). For a
constant push over ``[0, T]``, with ``y = xi - e``,

.. math::

    y(T) = -d \\, e^{\\omega T}
           + \\frac{h}{z_c} \\frac{F}{m \\omega^2} \\left(e^{\\omega T} - 1\\right),

and after the push ``y' = omega y``: the LIPM is captured iff ``y(T) <= 0``, i.e.

.. math::

    F \\le F_{exact} = \\frac{z_c}{h} \\,
        \\frac{m \\omega^2 d}{1 - e^{-\\omega T}}.

At this force the DCM ends exactly on the edge. For ``T -> 0`` it tends to the
impulsive bound ``m omega d / T`` (times ``z_c / h``); for ``T -> inf`` to the static
tipping force ``m g d / h`` (the moment ``F h`` of the push about the edge equals
that of gravity, ``m g d``). Since ``1 - e^{-x} < x``, the exact bound is above the
impulsive one at the CoM height (+18 % at ``omega T = 0.35``).

Standing the polygon is the convex hull of both soles (double support); walking,
the stance sole (single support), with ``d`` measured from the DCM at the push
start along the push (the DCM of a walk is not at rest, so ``d`` may be small or
negative: a bound of 0 means the stance foot alone cannot capture the walk).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from udewalk._validation import finite, positive
from udewalk.planning.support_polygon import SupportPolygon

GRAVITY = 9.81  # [m/s^2]


def exact_push_bound(
    mass: float,
    com_height: float,
    d_edge: float,
    duration: float,
    push_height: float | None = None,
    *,
    gravity: float = GRAVITY,
) -> float:
    """Largest constant push [N] held for ``duration`` that the LIPM captures (module eq.).

    Args:
        mass: ``m`` [kg].
        com_height: ``z_c``, CoM height above the sole [m].
        d_edge: Distance from the capture point at the push start (the CoM at rest)
            to the support edge along the push [m]; <= 0 gives 0.
        duration: ``T`` [s].
        push_height: ``h``, height of the push above the sole [m]; None: the CoM height.
        gravity: ``g`` [m/s^2].
    """
    m = positive("mass", mass)
    z_c = positive("com_height", com_height)
    d = finite("d_edge", d_edge)
    T = positive("duration", duration)
    h = z_c if push_height is None else positive("push_height", push_height)
    omega = math.sqrt(positive("gravity", gravity) / z_c)
    if d <= 0.0:
        return 0.0
    return (z_c / h) * m * omega**2 * d / -math.expm1(-omega * T)


def impulsive_push_bound(
    mass: float, com_height: float, d_edge: float, duration: float, *, gravity: float = GRAVITY
) -> float:
    """The impulsive bound ``m omega d / T`` [N] (a push at the CoM, ``T -> 0``)."""
    m = positive("mass", mass)
    z_c = positive("com_height", com_height)
    d = finite("d_edge", d_edge)
    T = positive("duration", duration)
    omega = math.sqrt(positive("gravity", gravity) / z_c)
    return max(d, 0.0) * m * omega / T


def distance_to_edge(polygon: SupportPolygon, point: ArrayLike, direction: ArrayLike) -> float:
    """Distance [m] from ``point`` along ``direction`` to the polygon's edge.

    Outside the polygon: its (negative) :meth:`SupportPolygon.margin`.
    """
    p = np.asarray(point, dtype=float)
    u = np.asarray(direction, dtype=float)
    u = u / np.linalg.norm(u)
    v = polygon.vertices
    edges = np.roll(v, -1, axis=0) - v
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    slack = np.einsum("ij,ij->i", normals, p - v)  # >= 0 inside each half-plane
    rate = normals @ u
    if np.any(slack < 0.0):
        return polygon.margin(p)
    hits = [s / -r for s, r in zip(slack, rate, strict=True) if r < -1e-12]
    return float(min(hits)) if hits else math.inf


@dataclass(frozen=True)
class PushBounds:
    """The capture-point bounds of one push direction, duration and support.

    Attributes:
        direction_deg: Push direction [deg], 0 forward, 90 left.
        duration: Push duration ``T`` [s].
        mass: ``m`` [kg].
        com_height: ``z_c`` above the sole [m].
        push_height: ``h`` above the sole [m].
        omega: ``sqrt(g / z_c)`` [1/s].
        edge_distance: ``d``, capture point to support edge along the push [m].
        support: ``"double"`` or ``"single"``.
        exact: :func:`exact_push_bound` at the push height [N].
        exact_at_com: :func:`exact_push_bound` for a push at the CoM height [N].
        impulsive: :func:`impulsive_push_bound` [N].
    """

    direction_deg: float
    duration: float
    mass: float
    com_height: float
    push_height: float
    omega: float
    edge_distance: float
    support: str
    exact: float
    exact_at_com: float
    impulsive: float

    @property
    def impulse(self) -> float:
        """``m omega d`` [N s]: the impulse of the impulsive bound."""
        return self.mass * self.omega * max(self.edge_distance, 0.0)


def push_bounds(
    *,
    mass: float,
    p_world_com: ArrayLike,
    polygon: SupportPolygon,
    direction_deg: float,
    duration: float,
    push_height: float | None = None,
    v_world_com: ArrayLike = (0.0, 0.0, 0.0),
    ground_height: float = 0.0,
    support: str = "double",
    gravity: float = GRAVITY,
) -> PushBounds:
    """The exact and impulsive bounds of a push against ``polygon``.

    Args:
        mass: Robot mass [kg].
        p_world_com: CoM at the push start [m], shape (3,).
        polygon: Support polygon (both soles standing, the stance sole walking).
        direction_deg: Push direction [deg], 0 = +x, 90 = +y.
        duration: Push duration [s].
        push_height: Height of the pushed point above the ground [m]; None: the CoM's.
        v_world_com: CoM velocity at the push start [m/s] (walking), shape (3,).
        ground_height: Height of the soles [m].
        support: Label stored in the result (``"double"`` / ``"single"``).
        gravity: [m/s^2].
    """
    c = np.asarray(p_world_com, dtype=float)
    z_c = positive("com height above the ground", float(c[2]) - finite("ground", ground_height))
    omega = math.sqrt(gravity / z_c)
    a = math.radians(finite("direction_deg", direction_deg))
    u = np.array([math.cos(a), math.sin(a)])
    xi = c[:2] + np.asarray(v_world_com, dtype=float)[:2] / omega
    d = distance_to_edge(polygon, xi, u)
    h = z_c if push_height is None else positive("push_height", push_height)
    m = positive("mass", mass)
    return PushBounds(
        direction_deg=float(direction_deg),
        duration=positive("duration", duration),
        mass=m,
        com_height=z_c,
        push_height=h,
        omega=omega,
        edge_distance=d,
        support=support,
        exact=exact_push_bound(m, z_c, d, duration, h, gravity=gravity),
        exact_at_com=exact_push_bound(m, z_c, d, duration, gravity=gravity),
        impulsive=impulsive_push_bound(m, z_c, d, duration, gravity=gravity),
    )


def standing_push_bounds(
    robot: Any, direction_deg: float, duration: float, body: str = "trunk"
) -> PushBounds:
    """Double-support bounds of a push on ``body`` at the robot's initial posture.

    The polygon is the hull of both sole rectangles; ``z_c`` and ``h`` (the height
    of the pushed frame, where the MuJoCo plant applies the push) are measured from
    the soles' mean height.
    """
    import pinocchio as pin

    feet = [robot.frame_placement(f).homogeneous for f in ("left_foot", "right_foot")]
    polygon = SupportPolygon.of_soles(feet, robot.spec.foot.rectangles)
    q0 = np.asarray(robot.q0)
    com = pin.centerOfMass(robot.model, robot.model.createData(), q0)
    ground = float(np.mean([T[2, 3] for T in feet]))
    h = float(robot.frame_placement(body).translation[2]) - ground
    return push_bounds(
        mass=float(robot.mass),
        p_world_com=com,
        polygon=polygon,
        direction_deg=direction_deg,
        duration=duration,
        push_height=h,
        ground_height=ground,
        support="double",
    )


def walking_push_bounds(
    reference: Any,
    mass: float,
    t_push: float,
    direction_deg: float,
    duration: float,
    push_height: float | None = None,
    rectangles: Any = None,
) -> PushBounds:
    """Bounds of a push at ``t_push`` [s] of a planned walk, on the support of that instant.

    In single support the polygon is the stance sole and ``d`` is measured from the
    planned ZMP (the room the ankle has for the capture point's deviation from its
    plan); in double support the hull of both soles, from the planned capture point.

    Args:
        reference: The :class:`~udewalk.planning.WalkReference`.
        mass: Robot mass [kg].
        t_push: Push start [s].
        direction_deg: Push direction [deg].
        duration: Push duration [s].
        push_height: Height of the push above the soles [m]; None: the CoM's.
        rectangles: Each foot's own rectangle by side (``{"left": ..., "right": ...}``,
            a spec's ``foot.rectangle(side)``); None: the plan's polygons (the
            planner's one rectangle, inside both feet).
    """
    sample = reference.sample(t_push)
    phase = sample.phase
    ground = float(np.mean([f.T_world_sole[2, 3] for f in phase.footsteps]))
    # In single support the ankle holds a deviation of the capture point from its
    # plan by moving the ZMP off the planned one, up to the sole's edge: ``d`` runs
    # from the planned ZMP (the planned capture point itself may lie outside the
    # stance sole, the next step catching it: G1's 5 cm wide soles gave d < 0).
    origin, velocity = sample.p_world_com, sample.v_world_com
    if not phase.is_double:
        origin = np.array([*sample.p_world_zmp[:2], sample.p_world_com[2]])
        velocity = np.zeros(3)
    polygon = phase.polygon
    if rectangles is not None:
        polygon = SupportPolygon.of_soles(
            [f.T_world_sole for f in phase.footsteps], [rectangles[f.side] for f in phase.footsteps]
        )
    return push_bounds(
        mass=mass,
        p_world_com=origin,
        v_world_com=velocity,
        polygon=polygon,
        direction_deg=direction_deg,
        duration=duration,
        push_height=push_height,
        ground_height=ground,
        support="double" if phase.is_double else "single",
    )


# ---------------------------------------------------------------- with steps
@dataclass(frozen=True)
class ZmpHold:
    """The ZMP held at ``p`` [m] (along the push axis) until ``t_end`` [s]."""

    t_end: float
    p: float


def stepping_push_bound(
    mass: float,
    com_height: float,
    duration: float,
    schedule: tuple[ZmpHold, ...] | list[ZmpHold],
    capture_limit: float,
    xi0: float = 0.0,
    push_height: float | None = None,
    *,
    gravity: float = GRAVITY,
) -> float:
    """Largest constant push [N] over ``[0, duration]`` after which a ZMP schedule
    (e.g. the ankle's point of each stance sole, one interval per swing) leaves the
    capture point at the last touchdown ``t_N`` no farther than ``capture_limit``
    along the push (the edge the ZMP may use once the last foot is down),
    ``xi_lim`` below.

    The LIPM's capture point is linear in the force: with the ZMP ``p_i`` held on
    ``[t_{i-1}, t_i]``,

    .. math::

        \\xi_i = p_i + (\\xi_{i-1} - p_i) e^{\\omega (t_i - t_{i-1})}
        \\;(F = 0), \\qquad
        \\frac{\\partial \\xi(t_N)}{\\partial F} = \\frac{h}{z_c}
        \\frac{e^{\\omega T} - 1}{m \\omega^2} e^{\\omega (t_N - T)},

        F_{max} = \\frac{\\xi_{lim} - \\xi_N(F = 0)}
                       {\\partial \\xi(t_N) / \\partial F}.

    With one hold at the support edge ``e`` and ``capture_limit = e`` it is
    :func:`exact_push_bound` (any ``t_N >= T``).

    Args:
        mass: ``m`` [kg].
        com_height: ``z_c`` [m].
        duration: ``T`` [s]; the last touchdown must not come before it.
        schedule: The holds, ``t_end`` increasing from > 0.
        capture_limit: Farthest capture point at ``t_N`` that the last support holds [m].
        xi0: Capture point at the push start (the CoM at rest) [m].
        push_height: ``h`` [m]; None: the CoM height.
        gravity: ``g`` [m/s^2].

    Returns:
        The force [N]; 0 when even no push ends beyond the limit.

    Raises:
        InvalidParameterError: An empty or unordered schedule, or ``t_N < T``.
    """
    from udewalk.errors import InvalidParameterError

    m = positive("mass", mass)
    z_c = positive("com_height", com_height)
    T = positive("duration", duration)
    h = z_c if push_height is None else positive("push_height", push_height)
    omega = math.sqrt(positive("gravity", gravity) / z_c)
    holds = list(schedule)
    if not holds:
        raise InvalidParameterError("schedule", holds, "needs at least one ZMP hold")
    xi, t = finite("xi0", xi0), 0.0
    for hold in holds:
        t_end = finite("t_end", hold.t_end)
        if t_end <= t:
            raise InvalidParameterError("schedule", holds, "t_end must increase from > 0")
        xi = hold.p + (xi - hold.p) * math.exp(omega * (t_end - t))
        t = t_end
    if t < T - 1e-12:
        raise InvalidParameterError(
            "schedule", t, f"the last touchdown comes before the push ends ({T} s)"
        )
    gain = (h / z_c) * math.expm1(omega * T) / (m * omega**2) * math.exp(omega * (t - T))
    return max(0.0, (finite("capture_limit", capture_limit) - xi) / gain)


@dataclass(frozen=True)
class LateralStepBounds:
    """Largest lateral push one or two steps capture (LIPM, standing start).

    Attributes:
        ankle: No step: :func:`exact_push_bound` with the ZMP at the near sole's
            outer edge less ``zmp_margin`` [N].
        one_step: The near foot (the pushed side) steps out [N].
        two_steps: The far foot first steps in to ``min_width``, then the near
            foot out from it [N] (an outward step and then a closing one hold no
            more than the outward step: the closing foot lands on the inner side).
        best: The largest of the three [N].
    """

    ankle: float
    one_step: float
    two_steps: float

    @property
    def best(self) -> float:
        """The largest bound [N]."""
        return max(self.ankle, self.one_step, self.two_steps)


def lateral_step_push_bounds(
    *,
    mass: float,
    com_height: float,
    duration: float,
    feet_spacing: float,
    foot_width: float,
    max_width: float,
    min_width: float,
    swing_time: float,
    lift_off_time: float = 0.0,
    zmp_margin: float = 0.0,
    push_height: float | None = None,
    xi0: float = 0.0,
    gravity: float = GRAVITY,
) -> LateralStepBounds:
    """The lateral push bounds of a standing robot with the reach of its adjuster.

    Axis ``y`` along the push, the soles' centres at ``+-feet_spacing / 2`` (the
    near one, on the side pushed to, at ``+``). A step lifts at ``lift_off_time``
    (until then both feet are down and the ZMP is at the near sole's outer edge,
    which holds the capture point best) and lands ``swing_time`` later; during a
    swing the ZMP is at the stance sole's edge nearest the push; a sole lands at
    most ``max_width`` from the stance sole, at least ``min_width`` (no crossing,
    no leg contact); the capture point is held at the last touchdown if it is
    within the landed sole's outer edge. Every edge is ``zmp_margin`` inside the
    sole. The swing foot is assumed to reach any landing within ``swing_time``.

    Args:
        mass: [kg].
        com_height: ``z_c`` [m].
        duration: Push duration ``T`` [s].
        feet_spacing: Lateral distance of the sole centres [m].
        foot_width: Sole width [m].
        max_width: Largest lateral distance of the sole centres after a step [m].
        min_width: Smallest one [m].
        swing_time: Shortest swing [s].
        lift_off_time: Double support from the push start to the first lift-off [s].
        zmp_margin: Margin of the ZMP inside the sole edges [m].
        push_height: ``h`` [m]; None: the CoM height.
        xi0: Capture point at the push start [m] (0: midway between the feet).
        gravity: [m/s^2].
    """
    s = positive("feet_spacing", feet_spacing)
    half = positive("foot_width", foot_width) / 2.0 - finite("zmp_margin", zmp_margin)
    if half <= 0.0:
        from udewalk.errors import InvalidParameterError

        raise InvalidParameterError("zmp_margin", zmp_margin, "leaves no sole")
    T_s = positive("swing_time", swing_time)
    t_l = max(0.0, finite("lift_off_time", lift_off_time))
    near, far = s / 2.0, -s / 2.0
    t_land = max(t_l + T_s, duration)
    kwargs = {"xi0": xi0, "push_height": push_height, "gravity": gravity}

    def bound(holds: list[ZmpHold], limit: float) -> float:
        holds = [h for h in holds if h.t_end > 0.0]
        # The holds merge when lift-off is at the push start.
        return stepping_push_bound(mass, com_height, duration, holds, limit, **kwargs)  # type: ignore[arg-type]

    d_ankle = near + half - xi0
    ankle = exact_push_bound(mass, com_height, d_ankle, duration, push_height, gravity=gravity)
    # One step: the near foot lands at far + max_width.
    landing = far + positive("max_width", max_width)
    one = bound(
        [ZmpHold(t_l, near + half), ZmpHold(t_land, far + half)],
        landing + half,
    )
    # Two steps: the far foot in to near - min_width (ZMP on the near sole), then the
    # near foot out from there.
    inner = near - positive("min_width", min_width)
    t_mid = t_l + T_s
    two = bound(
        [
            ZmpHold(t_mid, near + half),
            ZmpHold(max(t_mid + T_s, duration), inner + half),
        ],
        inner + max_width + half,
    )
    return LateralStepBounds(ankle=ankle, one_step=one, two_steps=two)
