"""Dynamics filter: correct the CoM reference from the multibody ZMP error (two-stage).

The walk pattern generator plans the CoM of the LIPM, whose ZMP
``p = c - c'' / omega^2`` stays in the support polygon. The whole body, moved by the
IK along that CoM, has a different ZMP ``p_mb``: the swing leg and the upper body
carry momentum the point mass does not. Kajita et al.'s two-stage scheme ("Biped
walking pattern generation by using preview control of zero-moment point", ICRA
2003, Sec. IV) moves the CoM by ``dc`` whose LIPM ZMP cancels the error
``e = p_mb - p``:

.. math::

    \\Delta c - \\frac{\\Delta \\ddot c}{\\omega^2} = -e .

To first order in ``dc`` the multibody ZMP moves with the LIPM's, so the corrected
motion's multibody ZMP returns to the planned ``p``. Kajita solves the second stage
with a preview controller; the whole walk is known here, so this module takes the
bounded (non-causal) solution of the same equation, the convolution with its
Green's function,

.. math::

    \\Delta c(t) = -\\frac{\\omega}{2} \\int e^{-\\omega |t - s|} \\, e(s) \\, ds,
    \\qquad
    \\Delta \\dot c(t) = -\\frac{\\omega^2}{2} \\int \\operatorname{sign}(s - t)
        e^{-\\omega |t - s|} \\, e(s) \\, ds,

computed by one forward and one backward exponential recursion; ``dc'' = omega^2 (dc
+ e)``. The fixed point is iterated: each pass runs the kinematic motion of the
corrected reference again and adds the correction of the remaining error.

Why a filter and not a wider planning margin: the error is up to 25 mm fore-aft
on G1 while its 5 cm wide sole leaves at most 25 mm of isotropic margin in PlaCo's
generator; and the filter measures the error of the actual gait (step length,
timing, arm posture) instead of guessing a margin for the worst one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import non_negative, positive
from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.planning.base import ReferenceSample, SupportPhase, WalkReference
from udewalk.planning.support_polygon import SupportPolygon
from udewalk.planning.zmp_check import ZmpSupportCheck

#: Default smoothing time constant of the ZMP error [s] (the finite differences of
#: the IK's 1 ms samples are noisy; the LIPM correction only needs the error's
#: content below ``omega``).
DEFAULT_ERROR_SMOOTHING = 0.01
#: Default period of the whole-body pass [s].
DEFAULT_PASS_DT = 0.004
#: Deepest violation the filter corrects by default [m].
DEFAULT_MAX_VIOLATION = 0.05
#: Default distance the multibody ZMP is to keep from the polygon edges [m].
DEFAULT_FILTER_MARGIN = 0.005
#: Default period of the coarse screening pass [s].
DEFAULT_SCREEN_DT = 0.02
#: Default allowance for the screening pass finding the ZMP further inside than the
#: pass at ``pass_dt`` [m] (measured: 0.2-5.6 mm at 20 ms; see the settings).
DEFAULT_SCREEN_TOLERANCE = 0.01


@dataclass(frozen=True)
class DynamicsFilterSettings:
    """Settings of :func:`dynamics_filter` as the planner runs it.

    The defaults make one whole-body pass with an over-relaxed correction: on G1's
    default ten-step walk the violation of the 5 mm-shrunk polygons drops from
    20 mm to 1.4 mm in one pass (to 8.4 mm with ``gain`` 1, so over-relaxing saves
    two more passes of the IK).

    Attributes:
        margin: Distance the multibody ZMP is to keep from the polygon edges [m].
        iterations: Whole-body passes, each followed by a correction.
        gain: Factor on each correction.
        smoothing: Time constant of the zero-phase low-pass on the violation [s].
        pass_dt: Period of the whole-body pass [s] (the IK tracks its targets
            within a tick, so a coarser pass samples the same motion; the
            planner's pass runs the IK at this period).
        max_violation: Deepest violation [m] the filter corrects; a sample beyond it
            (or without a ZMP) is left out of the correction.
        max_unusable_fraction: Above this fraction of such samples the whole-body
            motion is no small perturbation of the LIPM's and the plan is left as it
            is (the walk then shows its own failure).
        screen_dt: Period of a first, coarse whole-body pass [s] (None: none).
            Where its multibody ZMP keeps ``margin + screen_tolerance`` from every
            polygon edge, the plan needs no correction and the pass at
            ``pass_dt`` is not run (Talos' walks: 5-6 times fewer IK steps);
            otherwise the filter runs as without it.
        screen_tolerance: How much further inside [m] the coarse pass may find
            the multibody ZMP than the pass at ``pass_dt`` does. Measured at
            20 ms, the smallest margin of ten-step walks came out larger than at
            4 ms (1 ms) by 1.1 (1.7) mm on Talos' default walk, 5.6 (6.6) mm at
            0.3 m/s, 3.6 (4.5) mm at 0.15 m/s turning 0.3 rad/s, 0.2 (0.6) mm on
            the small humanoid and 3.4 (3.2) mm on G1: the coarse pass smooths
            the peaks.
    """

    margin: float = DEFAULT_FILTER_MARGIN
    iterations: int = 1
    gain: float = 2.0
    smoothing: float = DEFAULT_ERROR_SMOOTHING
    pass_dt: float = DEFAULT_PASS_DT
    max_violation: float = DEFAULT_MAX_VIOLATION
    max_unusable_fraction: float = 0.01
    screen_dt: float | None = DEFAULT_SCREEN_DT
    screen_tolerance: float = DEFAULT_SCREEN_TOLERANCE

    def __post_init__(self) -> None:
        object.__setattr__(self, "margin", non_negative("margin", self.margin))
        if isinstance(self.iterations, bool) or not isinstance(self.iterations, int):
            raise InvalidParameterError("iterations", self.iterations, "must be an integer >= 1")
        if self.iterations < 1:
            raise InvalidParameterError("iterations", self.iterations, "must be an integer >= 1")
        object.__setattr__(self, "gain", positive("gain", self.gain))
        object.__setattr__(self, "smoothing", non_negative("smoothing", self.smoothing))
        object.__setattr__(self, "pass_dt", positive("pass_dt", self.pass_dt))
        object.__setattr__(self, "max_violation", positive("max_violation", self.max_violation))
        fraction = non_negative("max_unusable_fraction", self.max_unusable_fraction)
        object.__setattr__(self, "max_unusable_fraction", fraction)
        if self.screen_dt is not None:
            object.__setattr__(self, "screen_dt", positive("screen_dt", self.screen_dt))
        tolerance = non_negative("screen_tolerance", self.screen_tolerance)
        object.__setattr__(self, "screen_tolerance", tolerance)


@dataclass(frozen=True, eq=False)
class ComCorrection:
    """A horizontal CoM correction sampled every ``dt`` from ``t0``.

    Attributes:
        t0: First sample time [s].
        dt: Sample period [s].
        p: Position correction [m], shape (n, 2).
        v: Velocity correction [m/s], shape (n, 2).
        a: Acceleration correction [m/s^2], shape (n, 2).
    """

    t0: float
    dt: float
    p: NDArray[np.float64]
    v: NDArray[np.float64]
    a: NDArray[np.float64]

    def __post_init__(self) -> None:
        for name in ("p", "v", "a"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.ndim != 2 or arr.shape[1] != 2 or len(arr) < 2:
                raise ShapeError(name, (-1, 2), arr.shape)
            object.__setattr__(self, name, arr)
        if not (len(self.p) == len(self.v) == len(self.a)):
            raise InvalidParameterError("v", len(self.v), f"needs {len(self.p)} samples")

    def __add__(self, other: ComCorrection) -> ComCorrection:
        if other.p.shape != self.p.shape or other.t0 != self.t0 or other.dt != self.dt:
            raise InvalidParameterError("other", "ComCorrection", "needs the same samples")
        return ComCorrection(self.t0, self.dt, self.p + other.p, self.v + other.v, self.a + other.a)

    def faded(self, t_from: float, duration: float) -> ComCorrection:
        """This correction times a weight going smoothly from 1 at ``t_from`` to 0
        ``duration`` later (a quintic: position, velocity and acceleration stay
        continuous), for a plan replaced from ``t_from`` on."""
        h = positive("duration", duration)
        t = self.t0 + self.dt * np.arange(len(self.p))
        s = np.clip((t - t_from) / h, 0.0, 1.0)[:, None]
        w = 1.0 - (10 * s**3 - 15 * s**4 + 6 * s**5)
        inside = (s > 0.0) & (s < 1.0)
        w1 = np.where(inside, -(30 * s**2 - 60 * s**3 + 30 * s**4) / h, 0.0)
        w2 = np.where(inside, -(60 * s - 180 * s**2 + 120 * s**3) / h**2, 0.0)
        p, v, a = self.p, self.v, self.a
        return ComCorrection(self.t0, self.dt, w * p, w * v + w1 * p, w * a + 2.0 * w1 * v + w2 * p)

    def at(self, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Linearly interpolated ``(dp, dv, da)`` at ``t`` [s] (held at the ends)."""
        x = (t - self.t0) / self.dt
        i = int(min(max(math.floor(x), 0), len(self.p) - 2))
        w = min(max(x - i, 0.0), 1.0)
        p, v, a = self.p, self.v, self.a
        return (
            (1.0 - w) * p[i] + w * p[i + 1],
            (1.0 - w) * v[i] + w * v[i + 1],
            (1.0 - w) * a[i] + w * a[i + 1],
        )

    def at_times(
        self, t: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`at` at each time of ``t`` [s]: ``(dp, dv, da)``, each of shape (n, 2)."""
        x = (np.asarray(t, dtype=float).reshape(-1) - self.t0) / self.dt
        i = np.clip(np.floor(x), 0, len(self.p) - 2).astype(int)
        w = np.clip(x - i, 0.0, 1.0)[:, None]
        p, v, a = self.p, self.v, self.a
        return (
            (1.0 - w) * p[i] + w * p[i + 1],
            (1.0 - w) * v[i] + w * v[i + 1],
            (1.0 - w) * a[i] + w * a[i + 1],
        )


def smooth(x: ArrayLike, dt: float, time_constant: float) -> NDArray[np.float64]:
    """Zero-phase first-order low-pass (forward then backward), rows of shape (n, k)."""
    arr = np.asarray(x, dtype=float)
    if time_constant <= 0.0:
        return arr.copy()
    alpha = 1.0 - math.exp(-positive("dt", dt) / time_constant)
    out = arr.copy()
    for order in (range(1, len(out)), range(len(out) - 2, -1, -1)):
        step = 1 if order.step == 1 else -1
        for k in order:
            out[k] = out[k - step] + alpha * (out[k] - out[k - step])
    return out


def zmp_error_correction(
    zmp_error: ArrayLike, omega: float, dt: float, t0: float = 0.0
) -> ComCorrection:
    """The bounded solution ``dc`` of ``dc - dc'' / omega^2 = -e`` (module docstring).

    The error is taken as zero before the first and after the last sample and
    linear between samples.

    Args:
        zmp_error: Multibody ZMP minus planned ZMP ``e`` every ``dt`` [m], shape (n, 2).
        omega: LIPM natural frequency [1/s].
        dt: Sample period [s].
        t0: Time of the first sample [s].
    """
    e = np.asarray(zmp_error, dtype=float)
    if e.ndim != 2 or e.shape[1] != 2 or len(e) < 2:
        raise ShapeError("zmp_error", (-1, 2), e.shape)
    w = positive("omega", omega)
    h = positive("dt", dt)
    u = -e
    n = len(u)
    decay = math.exp(-w * h)
    # Exact integrals of e^{-w (t_k - s)} u(s) over one interval, u linear in s:
    # weight of the far end (u_{k-1}) and of the near end (u_k).
    far = (1.0 - decay * (1.0 + w * h)) / (w * w * h)
    near = (w * h - 1.0 + decay) / (w * w * h)
    forward = np.zeros_like(u)  # int_{-inf}^{t_k} e^{-w (t_k - s)} u(s) ds
    backward = np.zeros_like(u)  # int_{t_k}^{inf} e^{-w (s - t_k)} u(s) ds
    for k in range(1, n):
        forward[k] = decay * forward[k - 1] + far * u[k - 1] + near * u[k]
    for k in range(n - 2, -1, -1):
        backward[k] = decay * backward[k + 1] + far * u[k + 1] + near * u[k]
    p = 0.5 * w * (forward + backward)
    v = 0.5 * w * w * (backward - forward)
    a = w * w * (p - u)
    return ComCorrection(float(t0), h, p, v, a)


class CorrectedWalkReference(WalkReference):
    """A walk reference whose horizontal CoM is shifted by a :class:`ComCorrection`.

    Phases, feet and trunk are the base reference's; the ZMP is the LIPM ZMP of the
    corrected CoM, ``p + dc - dc'' / omega^2``.

    Args:
        base: The planned reference.
        correction: The CoM correction.
    """

    def __init__(self, base: WalkReference, correction: ComCorrection) -> None:
        super().__init__(
            base.phases,
            base.footstep_plan,
            omega=base.omega,
            sample_dt=base.sample_dt,
            foot_length=base.foot_length,
            foot_width=base.foot_width,
        )
        self.base = base
        self.correction = correction
        self.zmp_check: ZmpSupportCheck | None = None
        self.filter_result: DynamicsFilterResult | None = None

    def com(self, t: float) -> NDArray[np.float64]:
        """CoM position [m], shape (3,)."""
        c = np.array(self.base.com(t), dtype=float)
        c[:2] += self.correction.at(t)[0]
        return c

    def zmp(self, t: float) -> NDArray[np.float64]:
        """LIPM ZMP of the corrected CoM [m], shape (2,)."""
        dp, _, da = self.correction.at(t)
        return np.asarray(self.base.zmp(t) + dp - da / self.omega**2)

    def zmps(self, t: ArrayLike) -> NDArray[np.float64]:
        """LIPM ZMP of the corrected CoM at each time of ``t`` [s], shape (n, 2)."""
        dp, _, da = self.correction.at_times(t)
        return np.asarray(self.base.zmps(t) + dp - da / self.omega**2)

    def sample(self, t: float) -> ReferenceSample:
        """The base sample with the corrected CoM and its ZMP."""
        s = self.base.sample(t)
        dp, dv, da = self.correction.at(t)
        p, v, a = (np.array(x, dtype=float) for x in (s.p_world_com, s.v_world_com, s.a_world_com))
        p[:2] += dp
        v[:2] += dv
        a[:2] += da
        return ReferenceSample(
            t=s.t,
            p_world_com=p,
            v_world_com=v,
            a_world_com=a,
            p_world_zmp=np.asarray(s.p_world_zmp + dp - da / self.omega**2),
            T_world_left=s.T_world_left,
            T_world_right=s.T_world_right,
            R_world_trunk=s.R_world_trunk,
            phase=s.phase,
        )


def shrink(polygon: SupportPolygon, margin: float) -> SupportPolygon:
    """``polygon`` with every edge moved inward by ``margin`` [m] (convex offset)."""
    d = non_negative("margin", margin)
    if d == 0.0:
        return polygon
    v = polygon.vertices
    edges = np.roll(v, -1, axis=0) - v
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    offsets = np.einsum("ij,ij->i", normals, v) + d  # inside iff n_i . p >= b_i
    # Vertex i of the shrunk polygon: intersection of edge lines i - 1 and i.
    prev_n, prev_b = np.roll(normals, 1, axis=0), np.roll(offsets, 1)
    vertices = np.array(
        [
            np.linalg.solve(np.stack([pn, n]), [pb, b])
            for pn, pb, n, b in zip(prev_n, prev_b, normals, offsets, strict=True)
        ]
    )
    try:
        return SupportPolygon(vertices)
    except InvalidParameterError:
        raise InvalidParameterError(
            "margin", margin, "leaves no room inside the support polygon"
        ) from None


def support_margins(reference: WalkReference, t: ArrayLike, zmp: ArrayLike) -> NDArray[np.float64]:
    """Signed distance [m] of each ZMP sample to its phase's polygon edges (> 0
    inside; NaN for a sample without a ZMP), shape (n,)."""
    p = np.asarray(zmp, dtype=float)
    out = np.full(len(p), np.nan)
    for phase, rows in _rows_by_phase(reference, t, p):
        out[rows] = phase.polygon.margins(p[rows])
    return out


def _rows_by_phase(
    reference: WalkReference, t: ArrayLike, p: NDArray[np.float64]
) -> Iterator[tuple[SupportPhase, NDArray[np.intp]]]:
    """Each phase with the indices of the samples at ``t`` in it whose ``p`` is finite."""
    index = reference.phase_indices(np.asarray(t, dtype=float))
    order = np.argsort(index, kind="stable")
    bounds = np.searchsorted(index[order], np.arange(len(reference.phases) + 1))
    finite = np.all(np.isfinite(p), axis=1)
    for i, phase in enumerate(reference.phases):
        rows = order[bounds[i] : bounds[i + 1]]
        rows = rows[finite[rows]]
        if len(rows):
            yield phase, rows


def support_violation(
    reference: WalkReference, t: ArrayLike, zmp: ArrayLike, margin: float = 0.0
) -> NDArray[np.float64]:
    """How far each ZMP sample lies outside its phase's polygon shrunk by ``margin``.

    Returns ``p - nearest point of the shrunk polygon`` [m], shape (n, 2): zero
    inside, pointing outward outside (NaN samples give zero).
    """
    p = np.asarray(zmp, dtype=float)
    out = np.zeros_like(p)
    for phase, rows in _rows_by_phase(reference, t, p):
        polygon = shrink(phase.polygon, margin)
        for k in rows[polygon.margins(p[rows]) < 0.0]:
            out[k] = p[k] - polygon.clamp(p[k])
    return out


#: Maps a reference to the multibody ZMP of its whole-body motion, sampled every
#: ``dt`` from ``reference.t_start`` to ``reference.t_end``: shape (n, 2).
MultibodyZmpOf = Callable[[WalkReference], NDArray[np.float64]]
#: Makes the :data:`MultibodyZmpOf` of a whole-body pass sampled every ``dt`` [s]
#: (the walking layer's: :func:`udewalk.walking.whole_body_pass.placo_multibody_zmp_of`
#: bound to the robot; planning does not run the whole body itself).
WholeBodyPass = Callable[[float], MultibodyZmpOf]


@dataclass(frozen=True, eq=False)
class DynamicsFilterResult:
    """The corrected reference and how the violation went down.

    Attributes:
        reference: The corrected reference.
        max_violation: Deepest multibody ZMP sample outside the polygons shrunk by
            the margin [m], of the planned reference, then after each correction
            pass but the last (and after the last with ``verify``).
        note: Why the reference was left uncorrected although it violates (too
            many samples without a ZMP or too deep for a first-order
            correction); empty otherwise.
        screen_margin: Smallest distance [m] of the screening pass's multibody
            ZMP to the polygon edges (-inf where it has no ZMP; None without a
            screen).
        screened: The screen found the plan inside (``screen_margin`` at least
            the margin plus the screen's tolerance): the reference is the
            planned one, no pass at ``pass_dt`` ran, ``max_violation`` is ``(0.0,)``.
    """

    reference: WalkReference
    max_violation: tuple[float, ...]
    note: str = ""
    screen_margin: float | None = None
    screened: bool = False


def dynamics_filter(
    reference: WalkReference,
    multibody_zmp_of: MultibodyZmpOf,
    dt: float,
    *,
    settings: DynamicsFilterSettings | None = None,
    verify: bool = False,
    screen: MultibodyZmpOf | None = None,
) -> DynamicsFilterResult:
    """Correct ``reference``'s CoM until its whole-body ZMP stays ``margin`` inside.

    The error ``e`` of the module's equation is the multibody ZMP's violation of the
    support polygons shrunk by ``margin`` (:func:`support_violation`), so the CoM
    moves only around the instants where the whole body would tip, and the LIPM's
    ZMP moves inward there (by ``-e``), never toward an edge.

    Args:
        reference: The planned walk.
        multibody_zmp_of: Runs the whole-body motion of a reference and returns its
            multibody ZMP every ``dt`` (e.g. the kinematic walk's IK, differentiated).
        dt: Sample period of ``multibody_zmp_of`` [s].
        settings: Margin, passes, gain and smoothing (a gain > 1 over-relaxes: the
            low-pass spreads a short violation and lowers its peak).
        verify: Measure the violation of the final reference too (one more run).
        screen: ``multibody_zmp_of`` sampled every ``settings.screen_dt`` (a
            coarse pass, :attr:`DynamicsFilterSettings.screen_dt`), run first;
            None runs none.
    """
    cfg = settings if settings is not None else DynamicsFilterSettings()
    screen_margin = None
    if screen is not None and cfg.screen_dt is not None:
        hs = cfg.screen_dt
        ns = int(round((reference.t_end - reference.t_start) / hs)) + 1
        zmp = np.asarray(screen(reference), dtype=float)
        if zmp.shape != (ns, 2):
            raise ShapeError("screening multibody ZMP", (ns, 2), zmp.shape)
        margins = support_margins(reference, reference.t_start + hs * np.arange(ns), zmp)
        screen_margin = -math.inf if np.isnan(margins).any() else float(np.min(margins))
        if screen_margin >= cfg.margin + cfg.screen_tolerance:
            return DynamicsFilterResult(reference, (0.0,), "", screen_margin, screened=True)
    h = positive("dt", dt)
    n = int(round((reference.t_end - reference.t_start) / h)) + 1
    times = reference.t_start + h * np.arange(n)
    current: WalkReference = reference
    correction: ComCorrection | None = None
    violations: list[float] = []

    def violation_of(ref: WalkReference) -> NDArray[np.float64]:
        zmp = np.asarray(multibody_zmp_of(ref), dtype=float)
        if zmp.shape != (n, 2):
            raise ShapeError("multibody ZMP", (n, 2), zmp.shape)
        e = support_violation(reference, times, zmp, cfg.margin)
        violations.append(float(np.max(np.linalg.norm(e, axis=1))))
        return e

    note = ""
    for _ in range(cfg.iterations):
        zmp = np.asarray(multibody_zmp_of(current), dtype=float)
        if zmp.shape != (n, 2):
            raise ShapeError("multibody ZMP", (n, 2), zmp.shape)
        # Samples without a ZMP (f_z <= 0, or after the IK diverged) or deeper than
        # max_violation carry no first-order information: a few (a touchdown's
        # impact, a solver's kink) are left out; many mean the plan is beyond repair.
        undefined = ~np.all(np.isfinite(zmp), axis=1)
        e = support_violation(reference, times, zmp, cfg.margin)
        depth = np.linalg.norm(e, axis=1)
        deep = depth > cfg.max_violation
        violations.append(float(np.max(depth[~undefined], initial=0.0)))
        unusable = undefined | deep
        if np.count_nonzero(unusable) > cfg.max_unusable_fraction * n:
            t_first = times[np.argmax(unusable)]
            note = (
                f"whole-body pass unusable at {np.count_nonzero(undefined)} samples (no ZMP: "
                f"f_z <= 0 or the IK diverged) and {np.count_nonzero(deep)} deeper than "
                f"{cfg.max_violation * 1e3:.0f} mm, from t={t_first:.3f} s: plan left as it is"
            )
            break
        e[unusable] = 0.0
        if not np.any(e):
            break
        error = cfg.gain * smooth(e, h, cfg.smoothing)
        step = zmp_error_correction(error, reference.omega, h, times[0])
        correction = step if correction is None else correction + step
        current = CorrectedWalkReference(reference, correction)
    else:
        if verify:
            violation_of(current)
    return DynamicsFilterResult(current, tuple(violations), note, screen_margin)
