"""Walking parameters shared by the footstep planner and the CoM/ZMP generator."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

from udewalk._validation import finite, non_negative, positive
from udewalk.errors import InvalidParameterError

if TYPE_CHECKING:
    import placo

#: Weight of the ZMP-to-foot-centre term of PlaCo's jerk QP. PlaCo's default (0.1)
#: lets the planned ZMP leave the stance foot after every lift-off
#: (PLATFORM.md); a tiny weight leaves the support constraints in charge.
DEFAULT_ZMP_REFERENCE_WEIGHT = 1e-5
#: Largest yaw change between successive footsteps [rad] unless the spec says
#: otherwise (PlaCo's repetitive planner allows pi/4; about 17 degrees keeps a
#: 22 cm Talos sole's toe 3 cm from the other sole's when turning).
DEFAULT_MAX_STEP_TURN = 0.3
#: PlaCo's footstep planners grow both soles by this much [m] and shrink a step
#: while they overlap (``clipped_opposite_footstep``).
FOOTSTEP_OVERLAP_MARGIN = 0.01


@dataclass(frozen=True)
class GaitParameters:
    """Timing, posture and foot geometry of a walk (the subset of PlaCo's
    ``HumanoidParameters`` this package sets).

    Attributes:
        com_height: Constant CoM height of the walk (LIPM ``z_c``) [m].
        feet_spacing: Lateral distance between the sole centres [m].
        foot_length: Sole length [m] (support polygon).
        foot_width: Sole width [m] (support polygon).
        max_step_length: Largest forward step, sole to sole [m].
        single_support_duration: Duration of a single support [s].
        single_support_timesteps: Generator samples per single support; the
            generator's period is ``single_support_duration / single_support_timesteps``.
        double_support_ratio: Double-support duration over single-support duration.
        startend_double_support_ratio: Same for the first and last double supports.
        foot_height: Apex height of the swing foot [m].
        foot_rise_ratio: Fraction of the swing spent at the apex plateau.
        trunk_pitch: Trunk pitch during the walk [rad].
        zmp_margin: Distance the planned ZMP keeps from the polygon edges at the
            generator's samples [m].
        zmp_reference_weight: Weight of PlaCo's ZMP-to-foot-centre term.
        max_lateral_step: Largest lateral step offset [m].
        max_step_turn: Largest yaw change between successive footsteps [rad]
            (a velocity command's turn per step, :mod:`udewalk.planning.steering`).
    """

    com_height: float
    feet_spacing: float
    foot_length: float
    foot_width: float
    max_step_length: float
    single_support_duration: float = 0.8
    single_support_timesteps: int = 16
    double_support_ratio: float = 0.25
    startend_double_support_ratio: float = 1.5
    foot_height: float = 0.05
    foot_rise_ratio: float = 0.2
    trunk_pitch: float = 0.0
    zmp_margin: float = 0.02
    zmp_reference_weight: float = DEFAULT_ZMP_REFERENCE_WEIGHT
    max_lateral_step: float = 0.05
    max_step_turn: float = DEFAULT_MAX_STEP_TURN

    def __post_init__(self) -> None:
        for name in (
            "com_height",
            "feet_spacing",
            "foot_length",
            "foot_width",
            "max_step_length",
            "single_support_duration",
            "double_support_ratio",
            "startend_double_support_ratio",
            "zmp_reference_weight",
        ):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        for name in (
            "foot_height",
            "foot_rise_ratio",
            "zmp_margin",
            "max_lateral_step",
            "max_step_turn",
        ):
            object.__setattr__(self, name, non_negative(name, getattr(self, name)))
        object.__setattr__(self, "trunk_pitch", finite("trunk_pitch", self.trunk_pitch))
        n = self.single_support_timesteps
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise InvalidParameterError("single_support_timesteps", n, "must be an int >= 2")
        if self.foot_rise_ratio >= 1.0:
            raise InvalidParameterError("foot_rise_ratio", self.foot_rise_ratio, "must be < 1")
        if self.feet_spacing <= self.foot_width + 2.0 * FOOTSTEP_OVERLAP_MARGIN:
            raise InvalidParameterError(
                "feet_spacing",
                self.feet_spacing,
                f"must exceed foot_width + {2 * FOOTSTEP_OVERLAP_MARGIN} m = "
                f"{self.foot_width + 2 * FOOTSTEP_OVERLAP_MARGIN} m: PlaCo shrinks every "
                "step whose soles, grown by 1 cm, overlap",
            )
        if 2.0 * self.zmp_margin >= min(self.foot_length, self.foot_width):
            raise InvalidParameterError(
                "zmp_margin", self.zmp_margin, "leaves no room inside the sole"
            )
        for name in ("double_support_ratio", "startend_double_support_ratio"):
            steps = getattr(self, name) * n
            if abs(steps - round(steps)) > 1e-6:
                raise InvalidParameterError(
                    name,
                    getattr(self, name),
                    f"times single_support_timesteps={n} must be a whole number of samples",
                )

    @property
    def dt(self) -> float:
        """Sampling period of the CoM/ZMP generator [s]."""
        return self.single_support_duration / self.single_support_timesteps

    @property
    def double_support_duration(self) -> float:
        """Duration of a double support between two steps [s]."""
        return self.double_support_ratio * self.single_support_duration

    @property
    def startend_double_support_duration(self) -> float:
        """Duration of the first and the last double support [s]."""
        return self.startend_double_support_ratio * self.single_support_duration

    def walk_duration(self, steps: int) -> float:
        """Duration [s] of a walk of ``steps`` single supports."""
        return (
            2.0 * self.startend_double_support_duration
            + steps * self.single_support_duration
            + max(steps - 1, 0) * self.double_support_duration
        )

    def with_changes(self, **changes: object) -> GaitParameters:
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)  # type: ignore[arg-type]

    def to_placo(self, planned_timesteps: int) -> placo.HumanoidParameters:
        """PlaCo's ``HumanoidParameters`` for this gait.

        Args:
            planned_timesteps: Horizon of the generator in samples (one window of
                the walk: :class:`~udewalk.planning.placo_planner.WindowedTrajectory`).
        """
        import placo

        p = placo.HumanoidParameters()
        p.single_support_duration = self.single_support_duration
        p.single_support_timesteps = self.single_support_timesteps
        p.double_support_ratio = self.double_support_ratio
        p.startend_double_support_ratio = self.startend_double_support_ratio
        p.planned_timesteps = int(planned_timesteps)
        p.walk_com_height = self.com_height
        p.walk_foot_height = self.foot_height
        p.walk_trunk_pitch = self.trunk_pitch
        p.walk_foot_rise_ratio = self.foot_rise_ratio
        p.foot_length = self.foot_length
        p.foot_width = self.foot_width
        p.feet_spacing = self.feet_spacing
        p.zmp_margin = self.zmp_margin
        p.zmp_reference_weight = self.zmp_reference_weight
        p.foot_zmp_target_x = 0.0
        p.foot_zmp_target_y = 0.0
        # PlaCo clips steps to these; we validate before so clipping never happens.
        p.walk_max_dx_forward = self.max_step_length * (1.0 + 1e-9)
        p.walk_max_dx_backward = self.max_step_length * (1.0 + 1e-9)
        p.walk_max_dy = self.max_lateral_step * (1.0 + 1e-9)
        p.walk_max_dtheta = math.pi / 4.0
        return p
