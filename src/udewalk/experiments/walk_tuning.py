"""Per-robot defaults of a walk: gait timing and CoM controller gains, scaled by the LIPM.

A robot's spec (its ``[walking]`` table) and an experiment may set any gait
parameter themselves (:class:`~udewalk.robots.spec.GaitSpec`); the rules below
fill in the others.

Everything is scaled by the pendulum's time constant ``1 / omega = sqrt(z_c / g)``
so one rule serves Talos (``z_c`` 0.88 m), G1 (0.65 m) and the small humanoid
(0.35 m):

- single support of ``2.5 / omega`` (0.75 s on Talos, 0.47 s on the small
  humanoid), double supports of half of that (one and a half single
  supports at the start and the end);
- swing apex at 6 % of the CoM height;
- feet at their initial spacing, widened if needed to keep 1 cm between the
  soles grown by PlaCo's 1 cm overlap margin (the small humanoid's 9 cm
  becomes 10 cm);
- planned-ZMP margin of 20 % of the narrower sole dimension;
- generator samples fine enough for the lift-off instant (and, for a
  robot whose spec or experiment sets its own double supports, so many that
  they last whole samples). PlaCo constrains the
  ZMP at its samples only, and the lift-off instant belongs to the double
  support, whose polygon is the hull of both soles: the ZMP, crossing from sole
  to sole at about ``feet_spacing / double_support_duration``, may still be
  outside the stance sole when the other foot lifts, by up to that speed times
  the sample period. Asking for less than the margin gives
  ``single_support_timesteps >= feet_spacing / (zmp_margin * double_support_ratio)``
  (rounded up to a multiple of 4, at least 16): 16 on Talos and the small
  humanoid, 48 on G1, whose 5 cm wide soles stand 24 cm apart;
- settling time ``4 / (KAPPA omega)`` with ``KAPPA = 3``, i.e. a closed-loop
  natural frequency ``omega_n = 3 omega`` (Talos 0.39 s, G1 0.34 s, small
  humanoid 0.25 s).

Why ``omega_n = 3 omega``: the SFC's ZMP is ``p = c - nu / omega^2`` with
``nu = a* + k1 e + k2 e'``, so a CoM error ``e`` moves the ZMP by about
``(omega_n / omega)^2 e`` beyond the feed-forward: 9 e here. A 5 mm error then
asks for 4.5 cm, about the room the sole leaves around the planned ZMP; the
paper's 0.01 s settling time (``omega_n`` = 400 rad/s, 120 omega on Talos) would
ask for 70 m, so the clamp would saturate on every sub-millimetre error. Much
softer gains (``omega_n`` below ``omega``) fail the other way: the ZMP rides on
the CoM (``p = c - ...``), so a slowly corrected error carries the ZMP out of
the foot. The UDE filter keeps the paper's 5 ms (five control ticks).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from udewalk._validation import positive
from udewalk.errors import InvalidParameterError
from udewalk.planning.gait import (
    DEFAULT_MAX_STEP_TURN,
    FOOTSTEP_OVERLAP_MARGIN,
    GaitParameters,
)
from udewalk.robots import Robot
from udewalk.robots.spec import GaitOverrides, GaitSpec

#: Closed-loop natural frequency over the pendulum's ``omega``.
KAPPA = 3.0
#: Gravity [m/s^2].
GRAVITY = 9.81
#: UDE filter time constant ``tau`` [s] (Table 1).
FILTER_TIME_CONSTANT = 0.005
#: Largest lateral step offset [m] unless the gait says otherwise.
DEFAULT_MAX_LATERAL_STEP = 0.05
#: Most generator samples per single support a gait's timing may need.
MAX_SINGLE_SUPPORT_TIMESTEPS = 200


@dataclass(frozen=True)
class WalkTuning:
    """Gait and CoM-controller settings of one robot.

    Attributes:
        gait: Gait parameters.
        settling_time: 2 % settling time of the CoM tracking error [s].
        damping_ratio: Damping ratio of the tracking error.
        filter_time_constant: UDE filter time constant ``tau`` [s].
    """

    gait: GaitParameters
    settling_time: float
    damping_ratio: float = 1.0
    filter_time_constant: float = FILTER_TIME_CONSTANT

    def __post_init__(self) -> None:
        object.__setattr__(self, "settling_time", positive("settling_time", self.settling_time))
        object.__setattr__(self, "damping_ratio", positive("damping_ratio", self.damping_ratio))
        object.__setattr__(
            self,
            "filter_time_constant",
            positive("filter_time_constant", self.filter_time_constant),
        )


def feet_spacing(robot: Robot) -> float:
    """Distance between the sole centres at the robot's initial posture [m]."""
    p_left = robot.frame_placement("left_foot").translation
    p_right = robot.frame_placement("right_foot").translation
    return float(np.linalg.norm((p_left - p_right)[:2]))


def default_tuning(
    robot: Robot, overrides: GaitSpec | None = None, *, speed: float | None = None
) -> WalkTuning:
    """The module's scaling rules applied to ``robot``'s spec.

    The spec's ``[walking]`` gait fields (:class:`~udewalk.robots.spec.GaitSpec`),
    then, for a walk at ``speed``, the timing of the spec's
    ``[[walking.gait_by_speed]]`` row for it, then ``overrides`` (e.g. a
    :class:`~udewalk.robots.spec.GaitOverrides` from an experiment file or the
    command line), replace the rules' values; the rules then scale from the
    resulting CoM height.

    Args:
        robot: The robot.
        overrides: Gait fields the experiment sets.
        speed: Fastest commanded planar speed of a velocity-command walk [m/s];
            None (a walk of given steps) ignores the speed table.

    Raises:
        InvalidParameterError: A gait parameter out of its range, named with its value.
    """
    spec = robot.spec
    given = overrides if overrides is not None else GaitSpec()
    row = spec.gait.gait_for_speed(speed) if speed is not None else None
    if row is not None:
        timing = GaitOverrides(
            single_support_duration=row.single_support_duration,
            double_support_duration=row.double_support_duration,
            swing_height=row.swing_height,
            com_height=row.com_height,
        )
        gait_spec = spec.gait.merged(timing).merged(given)
    else:
        gait_spec = spec.gait.merged(given)
    com_height = _given(gait_spec.com_height, spec.com_height)
    max_step_length = _given(gait_spec.max_step_length, spec.max_step_length)
    omega = math.sqrt(GRAVITY / com_height)
    foot = spec.foot
    # PlaCo's sole polygon is centred on the sole frame: keep the part of the
    # spec's rectangle that is symmetric about it.
    length = foot.length - 2.0 * abs(foot.offset[0])
    width = foot.width - 2.0 * abs(foot.offset[1])
    spacing = _given(
        gait_spec.feet_spacing,
        max(feet_spacing(robot), width + 3.0 * FOOTSTEP_OVERLAP_MARGIN),
    )
    margin = _given(gait_spec.zmp_margin, round(0.2 * min(length, width), 4))
    single = _given(gait_spec.single_support_duration, round(2.5 / omega, 2))
    ratio = _ratio(gait_spec.double_support_duration, single, 0.5)
    startend_ratio = _ratio(gait_spec.startend_double_support_duration, single, 1.5)
    swing_height = _given(gait_spec.swing_height, round(0.06 * com_height, 3))
    if swing_height >= com_height:
        raise InvalidParameterError(
            "swing_height", swing_height, f"must be below the CoM height of {com_height} m"
        )
    # (a zero margin asks for no room: PlaCo's samples then need not be finer)
    shortest = max(16, 4 * math.ceil(spacing / (margin * ratio) / 4.0)) if margin > 0.0 else 16
    gait = GaitParameters(
        com_height=com_height,
        feet_spacing=spacing,
        foot_length=length,
        foot_width=width,
        max_step_length=max_step_length,
        single_support_duration=single,
        single_support_timesteps=_timesteps(
            min(shortest, MAX_SINGLE_SUPPORT_TIMESTEPS), ratio, startend_ratio, gait_spec
        ),
        double_support_ratio=ratio,
        startend_double_support_ratio=startend_ratio,
        foot_height=swing_height,
        trunk_pitch=_given(gait_spec.trunk_pitch, 0.0),
        max_lateral_step=_given(gait_spec.max_lateral_step, DEFAULT_MAX_LATERAL_STEP),
        max_step_turn=_given(gait_spec.max_step_turn, DEFAULT_MAX_STEP_TURN),
        zmp_margin=margin,
    )
    return WalkTuning(gait=gait, settling_time=round(4.0 / (KAPPA * omega), 3))


def _given(value: float | None, default: float) -> float:
    return default if value is None else value


def _ratio(duration: float | None, single: float, default: float) -> float:
    """A double support's duration over the single support's (``default`` when not given)."""
    return default if duration is None else duration / single


def _timesteps(shortest: int, ratio: float, startend_ratio: float, gait: GaitSpec) -> int:
    """Generator samples per single support: at least ``shortest``, and so many that
    both double supports last a whole number of samples."""
    for n in range(shortest, MAX_SINGLE_SUPPORT_TIMESTEPS + 1):
        if all(abs(r * n - round(r * n)) < 1e-6 for r in (ratio, startend_ratio)):
            return n
    given = gait.given()
    name = (
        "double_support_duration"
        if "double_support_duration" in given
        else "startend_double_support_duration"
    )
    raise InvalidParameterError(
        name,
        given.get(name),
        f"must be a multiple of single_support_duration / n for some n from {shortest} to "
        f"{MAX_SINGLE_SUPPORT_TIMESTEPS} (the generator's samples per single support; "
        "both double supports must last whole samples), e.g. a quarter or a fifth of it",
    )
