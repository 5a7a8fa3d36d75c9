"""Walk planning: PlaCo footsteps, the CoM/ZMP reference, and its dense ZMP-in-support check."""

from udewalk.planning.base import (
    STANCE_CODES,
    ReferenceSample,
    Stance,
    SupportPhase,
    WalkReference,
)
from udewalk.planning.dynamics_filter import (
    ComCorrection,
    CorrectedWalkReference,
    DynamicsFilterResult,
    DynamicsFilterSettings,
    MultibodyZmpOf,
    WholeBodyPass,
    dynamics_filter,
    shrink,
    support_margins,
    support_violation,
    zmp_error_correction,
)
from udewalk.planning.footsteps import (
    FOOTSTEP_PLANNERS,
    Footstep,
    FootstepPlan,
    Side,
    plan_footsteps,
)
from udewalk.planning.gait import (
    DEFAULT_ZMP_REFERENCE_WEIGHT,
    FOOTSTEP_OVERLAP_MARGIN,
    GaitParameters,
)
from udewalk.planning.placo_planner import (
    PlacoWalkPlanner,
    PlacoWalkReference,
    WindowedTrajectory,
)
from udewalk.planning.steering import (
    CommandFootsteps,
    CommandSchedule,
    GaitTable,
    GaitTiming,
    StepLimits,
    VelocityCommand,
    WalkTiming,
    footsteps_from_command,
)
from udewalk.planning.support_polygon import SupportPolygon, convex_hull, foot_rectangle
from udewalk.planning.zmp_check import (
    DEFAULT_CHECK_DT,
    ZmpSupportCheck,
    check_zmp_in_support,
    require_zmp_in_support,
)

__all__ = [
    "CommandFootsteps",
    "CommandSchedule",
    "GaitTable",
    "GaitTiming",
    "StepLimits",
    "VelocityCommand",
    "WalkTiming",
    "WindowedTrajectory",
    "footsteps_from_command",
    "ComCorrection",
    "CorrectedWalkReference",
    "DynamicsFilterResult",
    "DynamicsFilterSettings",
    "MultibodyZmpOf",
    "WholeBodyPass",
    "DEFAULT_CHECK_DT",
    "DEFAULT_ZMP_REFERENCE_WEIGHT",
    "FOOTSTEP_OVERLAP_MARGIN",
    "FOOTSTEP_PLANNERS",
    "STANCE_CODES",
    "Footstep",
    "FootstepPlan",
    "GaitParameters",
    "PlacoWalkPlanner",
    "PlacoWalkReference",
    "ReferenceSample",
    "Side",
    "Stance",
    "SupportPhase",
    "SupportPolygon",
    "WalkReference",
    "ZmpSupportCheck",
    "check_zmp_in_support",
    "convex_hull",
    "dynamics_filter",
    "foot_rectangle",
    "plan_footsteps",
    "require_zmp_in_support",
    "shrink",
    "support_margins",
    "support_violation",
    "zmp_error_correction",
]
