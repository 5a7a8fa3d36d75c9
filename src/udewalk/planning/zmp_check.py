"""Dense check that a planned ZMP stays in the support polygon at every instant.

PlaCo's generator constrains the ZMP only at its samples (every
``single_support_duration / single_support_timesteps``); between samples the
CoM is a cubic and the ZMP ``c - c'' / omega^2`` a cubic too, free to leave the
foot, and the lift-off instant is constrained only by the preceding double
support. So the check samples every phase densely on its closed interval, with
that phase's polygon: the planner's (PlaCo's one rectangle centred on the sole
frame for both feet), or, given each foot's own rectangle (``rectangles``, a
spec's ``foot.rectangle(side)``), the hull of the phase's soles with their own.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from udewalk._validation import non_negative, positive
from udewalk.errors import PlanningError
from udewalk.planning.base import SupportPhase, WalkReference
from udewalk.planning.support_polygon import Rectangle, SupportPolygon

#: Default period of the dense check [s] (the control period).
DEFAULT_CHECK_DT = 1e-3


@dataclass(frozen=True, eq=False)
class ZmpSupportCheck:
    """Result of :func:`check_zmp_in_support`.

    Attributes:
        min_margin: Smallest signed distance of the ZMP to its polygon's edges
            [m]; negative when it leaves the polygon.
        t_worst: Time of ``min_margin`` [s].
        p_worst: ZMP at ``t_worst`` [m], shape (2,).
        time_outside: Total time the ZMP spends outside [s] (to the check's resolution).
        check_dt: Largest spacing between checked instants [s].
        samples: Number of instants checked.
        tolerance: How far outside still counts as inside [m].
    """

    min_margin: float
    t_worst: float
    p_worst: NDArray[np.float64]
    time_outside: float
    check_dt: float
    samples: int
    tolerance: float

    @property
    def ok(self) -> bool:
        """Whether the ZMP is inside at every checked instant."""
        return self.min_margin >= -self.tolerance


def check_zmp_in_support(
    reference: WalkReference,
    check_dt: float = DEFAULT_CHECK_DT,
    tolerance: float = 1e-9,
    rectangles: Mapping[str, Rectangle] | None = None,
) -> ZmpSupportCheck:
    """Sample the reference ZMP every ``check_dt`` and measure its support margin.

    Each phase is sampled on its closed interval ``[t_start, t_end]`` (both ends
    included) so the instant a foot lifts off is checked against the stance foot.

    Args:
        reference: The planned walk.
        check_dt: Largest spacing between checked instants [s].
        tolerance: How far outside [m] still counts as inside.
        rectangles: Each foot's own rectangle by side (``"left"``, ``"right"``);
            None checks against the phases' polygons (the planner's rectangle).
    """
    dt = positive("check_dt", check_dt)
    tol = non_negative("tolerance", tolerance)
    phase_times: list[NDArray[np.float64]] = []
    for phase in reference.phases:
        n = max(1, math.ceil(phase.duration / dt - 1e-9))
        times = np.linspace(phase.t_start, phase.t_end, n + 1)
        # Evaluate the end just inside the phase: PlaCo's part lookup is ambiguous there.
        times[-1] -= 1e-9
        phase_times.append(times)
    all_zmps = reference.zmps(np.concatenate(phase_times))  # all at once (PlaCo's: per interval)
    min_margin = math.inf
    t_worst = reference.t_start
    p_worst = np.zeros(2)
    time_outside = 0.0
    samples = 0
    for phase, times in zip(reference.phases, phase_times, strict=True):
        zmps = all_zmps[samples : samples + len(times)]
        margins = _polygon(phase, rectangles).margins(zmps)
        i = int(np.argmin(margins))
        if margins[i] < min_margin:
            min_margin = float(margins[i])
            t_worst = float(times[i])
            p_worst = zmps[i]
        time_outside += float(np.count_nonzero(margins < -tol)) * phase.duration / (len(times) - 1)
        samples += len(times)
    return ZmpSupportCheck(min_margin, t_worst, p_worst, time_outside, dt, samples, tol)


def _polygon(phase: SupportPhase, rectangles: Mapping[str, Rectangle] | None) -> SupportPolygon:
    """The phase's polygon, or the hull of its soles with their own rectangles."""
    if rectangles is None:
        return phase.polygon
    return SupportPolygon.of_soles(
        [f.T_world_sole for f in phase.footsteps], [rectangles[f.side] for f in phase.footsteps]
    )


def require_zmp_in_support(
    reference: WalkReference,
    check_dt: float = DEFAULT_CHECK_DT,
    tolerance: float = 1e-9,
    rectangles: Mapping[str, Rectangle] | None = None,
) -> ZmpSupportCheck:
    """:func:`check_zmp_in_support`, raising :class:`PlanningError` on a violation."""
    check = check_zmp_in_support(reference, check_dt, tolerance, rectangles)
    if not check.ok:
        phase = reference.phase_at(check.t_worst)
        raise PlanningError(
            f"planned ZMP leaves the support polygon ({phase.stance} support "
            f"[{phase.t_start:.3f}, {phase.t_end:.3f}] s): {-check.min_margin * 1e3:.2f} mm "
            f"outside at t={check.t_worst:.4f} s, {check.time_outside * 1e3:.0f} ms outside "
            f"in total (dense check every {check.check_dt * 1e3:g} ms; the generator "
            f"constrains it only every {reference.sample_dt * 1e3:g} ms)"
        )
    return check
