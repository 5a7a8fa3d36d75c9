"""ZMP of a full multibody motion, and its margins to the support polygons of a walk.

The ground must supply the rate of change of the centroidal momentum: with ``c``
the CoM, ``m c''`` and ``L'`` the rates of linear and angular momentum about the
CoM (Pinocchio's ``computeCentroidalMomentumTimeVariation``), the contact force is
``f = m (c'' + g e_z)``, and at the ZMP ``p`` on the ground ``z = z_g`` the contact
moment has no horizontal part, ``(p - c) x f + tau_z e_z = L'``, so

.. math::

    p_x = c_x - \\frac{(c_z - z_g) f_x + L'_y}{f_z}, \\qquad
    p_y = c_y - \\frac{(c_z - z_g) f_y - L'_x}{f_z}.

For a point mass (``L' = 0``) at constant height this is the LIPM's
``p = c - z_c c'' / g``. A kinematic walk (joint positions from the IK) gives
``q``; :func:`finite_difference_motion` derives ``v`` and ``a`` on the
configuration manifold (``pinocchio.difference``), so they are Pinocchio's
(local-frame) velocities of the free flyer.

A walk on a rigid-body plant (MuJoCo) is judged the same way from its recorded
``q`` (:func:`contact_walk_zmp_metrics`), against the soles the plant has in
contact rather than the plan's: its feet land some 20 ms before the plan's double
support starts, and a landed foot carries load whatever the plan says. (The
contact forces' own CoP is inside the contact points by construction; the ZMP of
the motion is what tells whether the motion needs a support the robot does not
have.)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import non_negative, positive
from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.planning.base import WalkReference
from udewalk.planning.support_polygon import SupportPolygon, convex_hull

if TYPE_CHECKING:
    from udewalk.robots.spec import FootSpec

GRAVITY = 9.81  # [m/s^2]
#: The summary keys of :func:`kinematic_walk_zmp_metrics`.
ZMP_MULTIBODY_KEYS = (
    "zmp_multibody_outside_s",
    "zmp_multibody_min_margin_m",
    "zmp_multibody_t_worst_s",
    "zmp_multibody_support",
)
#: ``zmp_multibody_support`` of a kinematic walk (the plan's support polygons) and of
#: a rigid-body plant's (the hull of the soles in contact).
SUPPORT_PLAN, SUPPORT_CONTACT = "plan", "contact"
#: Span of the difference stencil of a kinematic walk's summary [s].
DEFAULT_STENCIL = 0.005
#: How far outside [m] still counts as inside (numerical noise of the differences).
ZMP_MULTIBODY_TOLERANCE = 1e-9


@dataclass(frozen=True, eq=False)
class MultibodyMotion:
    """A sampled motion of a Pinocchio model.

    Attributes:
        t: Times [s], shape (n,).
        q: Configurations, shape (n, nq).
        v: Velocities, shape (n, nv).
        a: Accelerations, shape (n, nv).
    """

    t: NDArray[np.float64]
    q: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]


def finite_difference_motion(
    model: pin.Model, q: ArrayLike, dt: float, stride: int = 1
) -> MultibodyMotion:
    """Velocities and accelerations of sampled configurations by central differences.

    With ``h = stride dt`` and ``dq_k = difference(q_k, q_{k+stride}) / h``:
    ``v_k = (dq_{k-stride} + dq_k) / 2``, ``a_k = (dq_k - dq_{k-stride}) / h``. The
    first and last ``stride`` samples take the nearest central value. A stride
    above 1 keeps the acceleration of the motion (its content well below
    ``1 / h``) and not the round-off of a solver: a 1 um kink of one sample,
    differenced twice at 1 ms, is 1 m/s^2 (about 7 cm of ZMP); at 5 ms, 4 cm/s^2.

    Args:
        model: The Pinocchio model.
        q: Configurations every ``dt``, shape (n, nq), n >= 2 stride + 1.
        dt: Sample period [s].
        stride: Samples between the points of the difference stencil (>= 1).
    """
    qs = np.asarray(q, dtype=float)
    if qs.ndim != 2 or qs.shape[1] != model.nq:
        raise ShapeError("q", (-1, model.nq), qs.shape)
    if isinstance(stride, bool) or not isinstance(stride, int) or stride < 1:
        raise InvalidParameterError("stride", stride, "must be an integer >= 1")
    n, s = len(qs), stride
    if n < 2 * s + 1:
        raise InvalidParameterError("q", f"{n} samples", f"needs at least {2 * s + 1} samples")
    h = positive("dt", dt) * s
    dq = np.array([pin.difference(model, qs[k], qs[k + s]) for k in range(n - s)]) / h
    v = np.empty((n, model.nv))
    a = np.empty_like(v)
    v[s:-s] = 0.5 * (dq[: n - 2 * s] + dq[s:])
    a[s:-s] = (dq[s:] - dq[: n - 2 * s]) / h
    v[:s], a[:s] = v[s], a[s]
    v[-s:], a[-s:] = v[-s - 1], a[-s - 1]
    return MultibodyMotion(np.arange(n, dtype=float) * dt, qs, v, a)


def multibody_zmp(
    model: pin.Model,
    q: ArrayLike,
    v: ArrayLike,
    a: ArrayLike,
    ground_height: float | ArrayLike = 0.0,
    *,
    gravity: float = GRAVITY,
) -> NDArray[np.float64]:
    """ZMP [m] of each sample of a multibody motion on the ground ``z = ground_height``.

    Args:
        model: The Pinocchio model (free flyer first).
        q: Configurations, shape (n, nq).
        v: Velocities, shape (n, nv).
        a: Accelerations, shape (n, nv).
        ground_height: Ground height [m], a scalar or shape (n,).
        gravity: [m/s^2].

    Returns:
        The ZMP ``(x, y)`` of each sample [m], shape (n, 2) (NaN where the contact
        force would pull, ``f_z <= 0``).
    """
    qs, vs, as_ = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, v, a))
    n = len(qs)
    for name, arr, width in (("q", qs, model.nq), ("v", vs, model.nv), ("a", as_, model.nv)):
        if arr.shape != (n, width):
            raise ShapeError(name, (n, width), arr.shape)
    z_g = np.broadcast_to(np.asarray(ground_height, dtype=float), (n,))
    data = model.createData()
    mass = float(sum(inertia.mass for inertia in model.inertias))
    zmp = np.empty((n, 2))
    for k in range(n):
        dh = pin.computeCentroidalMomentumTimeVariation(model, data, qs[k], vs[k], as_[k])
        c = data.com[0]
        f = np.asarray(dh.linear) + np.array([0.0, 0.0, mass * gravity])
        dL = np.asarray(dh.angular)
        if f[2] <= 0.0:
            zmp[k] = math.nan
            continue
        height = c[2] - z_g[k]
        zmp[k, 0] = c[0] - (height * f[0] + dL[1]) / f[2]
        zmp[k, 1] = c[1] - (height * f[1] - dL[0]) / f[2]
    return zmp


@dataclass(frozen=True)
class ZmpMargins:
    """Margins of a sampled ZMP to the support polygons (:func:`zmp_margins_to_support`).

    Attributes:
        margins: Signed distance of each sample to its polygon [m], > 0 inside, shape (n,).
        outside_s: Time spent outside [s] (samples outside times ``dt``).
        min_margin: Smallest margin [m] (negative: outside).
        t_worst: Time of ``min_margin`` [s].
        outside_fraction: Fraction of the samples outside.
    """

    margins: NDArray[np.float64]
    outside_s: float
    min_margin: float
    t_worst: float
    outside_fraction: float


def zmp_margins_to_support(
    t: ArrayLike,
    zmp: ArrayLike,
    support: WalkReference | Sequence[SupportPolygon],
    dt: float,
    tolerance: float = ZMP_MULTIBODY_TOLERANCE,
) -> ZmpMargins:
    """Signed distance of each ZMP sample to the support polygon of its instant.

    Args:
        t: Sample times [s], shape (n,).
        zmp: ZMP samples [m], shape (n, 2); NaN counts as outside.
        support: The walk (each sample takes the polygon of its phase) or one
            polygon per sample.
        dt: Sample period [s] (for the time outside).
        tolerance: How far outside [m] still counts as inside.
    """
    times = np.asarray(t, dtype=float)
    p = np.asarray(zmp, dtype=float)
    if p.shape != (len(times), 2):
        raise ShapeError("zmp", (len(times), 2), p.shape)
    if len(times) == 0:
        raise InvalidParameterError("t", "empty", "needs at least one sample")
    margins = np.empty(len(times))
    if isinstance(support, WalkReference):
        index = support.phase_indices(times)
        for i, phase in enumerate(support.phases):
            mask = index == i
            if np.any(mask):
                margins[mask] = phase.polygon.margins(p[mask])
    else:
        if len(support) != len(times):
            raise InvalidParameterError(
                "support", f"{len(support)} polygons", f"needs one per sample ({len(times)})"
            )
        margins[:] = [polygon.margin(point) for polygon, point in zip(support, p, strict=True)]
    margins = np.where(np.isfinite(margins), margins, -math.inf)
    outside = margins < -non_negative("tolerance", tolerance)
    k = int(np.argmin(margins))
    return ZmpMargins(
        margins=margins,
        outside_s=float(np.count_nonzero(outside)) * positive("dt", dt),
        min_margin=float(margins[k]),
        t_worst=float(times[k]),
        outside_fraction=float(np.count_nonzero(outside)) / len(times),
    )


def ground_heights(
    support: WalkReference | Sequence[SupportPolygon], t: ArrayLike
) -> NDArray[np.float64]:
    """Mean height of the soles on the ground at each time [m], shape (n,) (0 for polygons)."""
    times = np.asarray(t, dtype=float)
    if not isinstance(support, WalkReference):
        return np.zeros(len(times))
    heights = np.array(
        [
            float(np.mean([f.T_world_sole[2, 3] for f in phase.footsteps]))
            for phase in support.phases
        ]
    )
    return np.asarray(heights[support.phase_indices(times)])


def kinematic_walk_zmp_metrics(
    model: pin.Model,
    t: ArrayLike,
    q: ArrayLike,
    support: WalkReference | Sequence[SupportPolygon],
    dt: float,
    *,
    stencil: float = DEFAULT_STENCIL,
) -> dict[str, float | str | None]:
    """Multibody-ZMP summary keys of a kinematic walk (IK joint positions ``q``).

    ``v`` and ``a`` come from central differences of ``q`` over ``stencil``
    (:func:`finite_difference_motion`); the ground is at the soles' height of each
    support phase (0 for a list of polygons). At a 1 ms stencil the kinematic
    walk's support switches (PlaCo's ``ensure_on_floor`` moves the base by a
    micrometre) give single samples without a ZMP (``f_z <= 0``), on the small
    humanoid's 0.1 m steps 8 of them; at 5 ms they are gone and the swing leg's
    accelerations (tens of milliseconds) are kept: G1's LIPM-only walk measures
    -14.93 mm at 1 ms, -14.80 mm at 5 ms.

    Args:
        model: The Pinocchio model of the robot.
        t: Sample times [s], shape (n,), every ``dt``.
        q: Configurations, shape (n, nq).
        support: The walk reference or one polygon per sample.
        dt: Sample period [s].
        stencil: Span of the difference stencil [s] (rounded to whole samples).

    Returns:
        ``zmp_multibody_outside_s``, ``zmp_multibody_min_margin_m`` and the time of the
        minimum, ``zmp_multibody_t_worst_s``, and ``zmp_multibody_support``
        (``"plan"``); all None for fewer samples than the stencil or a non-finite
        configuration (a walk cut short).
    """
    times = np.asarray(t, dtype=float)
    qs = np.asarray(q, dtype=float)
    stride = max(1, int(round(positive("stencil", stencil) / positive("dt", dt))))
    if len(times) < 2 * stride + 1 or len(qs) != len(times) or not np.all(np.isfinite(qs)):
        return dict.fromkeys(ZMP_MULTIBODY_KEYS)
    motion = finite_difference_motion(model, qs, dt, stride)
    zmp = multibody_zmp(model, motion.q, motion.v, motion.a, ground_heights(support, times))
    margins = zmp_margins_to_support(times, zmp, support, dt)
    return {
        "zmp_multibody_outside_s": margins.outside_s,
        "zmp_multibody_min_margin_m": margins.min_margin,
        "zmp_multibody_t_worst_s": margins.t_worst,
        "zmp_multibody_support": SUPPORT_PLAN,
    }


def contact_supports(
    T_world_soles: ArrayLike,
    feet_in_contact: ArrayLike,
    sole_points: Sequence[ArrayLike],
    stride: int = 0,
) -> list[SupportPolygon | None]:
    """The support polygon of each sample: the hull of the soles in contact.

    A sole counts at sample ``k`` when it touches anywhere in ``[k - stride, k +
    stride]`` (a sample's differenced acceleration spans that window: a
    touchdown's impact reaches back one stencil before the contact starts).

    Args:
        T_world_soles: Sole frames of each sample [m], shape (n, feet, 4, 4).
        feet_in_contact: Whether each sole touches the floor, shape (n, feet).
        sole_points: Per foot, where its sole can push on the floor, in the sole
            frame [m], shape (k, 2) (its box corners, or its contact spheres'
            centres).
        stride: Half-width of the window [samples].

    Returns:
        One polygon per sample, None where no sole is in contact.
    """
    soles = np.asarray(T_world_soles, dtype=float)
    touching = np.asarray(feet_in_contact, dtype=bool)
    n = len(soles)
    if soles.ndim != 4 or soles.shape[2:] != (4, 4):
        raise ShapeError("T_world_soles", (n, -1, 4, 4), soles.shape)
    if touching.shape != soles.shape[:2]:
        raise ShapeError("feet_in_contact", soles.shape[:2], touching.shape)
    points = [np.asarray(p, dtype=float).reshape(-1, 2) for p in sole_points]
    if len(points) != soles.shape[1]:
        raise InvalidParameterError(
            "sole_points", len(points), f"needs one array per foot ({soles.shape[1]})"
        )
    padded = np.pad(touching, ((stride, stride), (0, 0)))
    window = np.lib.stride_tricks.sliding_window_view(padded, 2 * stride + 1, axis=0)
    in_window: NDArray[np.bool_] = np.asarray(window.any(axis=-1))  # (n, feet)
    polygons: list[SupportPolygon | None] = []
    last_key, last = b"", None  # the soles in contact rarely move: reuse the last hull
    for k in range(n):
        on = np.flatnonzero(in_window[k])
        if on.size == 0:
            polygons.append(None)
            continue
        key = on.tobytes() + soles[k, on].tobytes()
        if last is None or key != last_key:
            corners = [points[i] @ soles[k, i, :2, :2].T + soles[k, i, :2, 3] for i in on]
            last_key, last = key, SupportPolygon(convex_hull(np.concatenate(corners)))
        polygons.append(last)
    return polygons


def sole_support_points(foot: FootSpec) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Where each sole (left, right) can push on the floor, in its sole frame [m],
    shape (k, 2): its collision spheres' centres (G1's reach 5 mm past its spec
    rectangle at the toe), else the corners of its support rectangle (box soles)."""
    points = []
    for side, rectangle in zip(("left", "right"), foot.rectangles, strict=True):
        centers = getattr(foot.collision_of(side), "centers", None)
        if centers is not None:
            points.append(np.asarray(centers, dtype=float)[:, :2])
            continue
        half = 0.5 * np.array([rectangle.length, rectangle.width])
        signs = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
        points.append(signs * half + np.asarray(rectangle.offset, dtype=float))
    return points[0], points[1]


def contact_walk_zmp_metrics(
    model: pin.Model,
    t: ArrayLike,
    q: ArrayLike,
    T_world_soles: ArrayLike,
    feet_in_contact: ArrayLike,
    sole_points: Sequence[ArrayLike],
    dt: float,
    *,
    stencil: float = DEFAULT_STENCIL,
) -> dict[str, float | str | None]:
    """Multibody-ZMP summary keys of a walk on a rigid-body plant (MuJoCo).

    ``v`` and ``a`` come from central differences of the recorded ``q`` over
    ``stencil`` (:func:`finite_difference_motion`; MuJoCo's own accelerations hold
    the contact impacts of single ticks); the ground is at the mean height of the
    soles in contact. Each sample is judged against the hull of the soles in
    contact within its stencil (:func:`contact_supports`). A sample with no sole
    in contact (a fall) has no support: it counts as outside and is left out of the
    smallest margin.

    Args:
        model: The Pinocchio model of the robot.
        t: Sample times [s], shape (n,), every ``dt``.
        q: Configurations, shape (n, nq) (Pinocchio's order).
        T_world_soles: Measured sole frames [m], shape (n, feet, 4, 4).
        feet_in_contact: Whether each sole touches the floor, shape (n, feet).
        sole_points: Per foot, its support points in the sole frame [m], (k, 2).
        dt: Sample period [s].
        stencil: Span of the difference stencil [s] (rounded to whole samples).

    Returns:
        The keys of :func:`kinematic_walk_zmp_metrics`, ``zmp_multibody_support``
        ``"contact"``; all None for fewer samples than the stencil, a non-finite
        configuration, or no sample with a sole in contact.
    """
    times = np.asarray(t, dtype=float)
    qs = np.asarray(q, dtype=float)
    stride = max(1, int(round(positive("stencil", stencil) / positive("dt", dt))))
    if len(times) < 2 * stride + 1 or len(qs) != len(times) or not np.all(np.isfinite(qs)):
        return dict.fromkeys(ZMP_MULTIBODY_KEYS)
    soles = np.asarray(T_world_soles, dtype=float)
    touching = np.asarray(feet_in_contact, dtype=bool)
    polygons = contact_supports(soles, touching, sole_points, stride)
    supported = np.array([p is not None for p in polygons])
    if not np.any(supported):
        return dict.fromkeys(ZMP_MULTIBODY_KEYS)
    heights = np.array(
        [
            float(np.mean(s[c, 2, 3])) if np.any(c) else 0.0
            for s, c in zip(soles, touching, strict=True)
        ]
    )
    motion = finite_difference_motion(model, qs, dt, stride)
    zmp = multibody_zmp(model, motion.q, motion.v, motion.a, heights)
    margins = np.full(len(times), -math.inf)
    for k in np.flatnonzero(supported):
        polygon = polygons[k]
        assert polygon is not None
        margin = polygon.margin(zmp[k])
        margins[k] = margin if math.isfinite(margin) else -math.inf  # NaN: f_z <= 0
    outside = margins < -ZMP_MULTIBODY_TOLERANCE
    judged = np.where(supported, margins, math.inf)
    k = int(np.argmin(judged))
    return {
        "zmp_multibody_outside_s": float(np.count_nonzero(outside)) * positive("dt", dt),
        "zmp_multibody_min_margin_m": float(margins[k]) if math.isfinite(margins[k]) else None,
        "zmp_multibody_t_worst_s": float(times[k]),
        "zmp_multibody_support": SUPPORT_CONTACT,
    }
