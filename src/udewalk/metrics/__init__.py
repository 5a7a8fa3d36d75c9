"""Metrics computed from recorded arrays: balance outcomes, capture-point bounds, multibody ZMP."""

from udewalk.metrics.balance import (
    BalanceCriteria,
    BalanceOutcome,
    BalanceSignals,
    BalanceWatch,
    FootTrack,
    StaticContactCheck,
    balance_summary,
    capture_point,
    check_static_contact,
    classify_balance,
    dcm_margin,
)
from udewalk.metrics.capture_bounds import (
    PushBounds,
    distance_to_edge,
    exact_push_bound,
    impulsive_push_bound,
    push_bounds,
    standing_push_bounds,
)
from udewalk.metrics.limits import LimitCheck, position_limit_check, velocity_limit_check
from udewalk.metrics.multibody_zmp import (
    MultibodyMotion,
    ZmpMargins,
    finite_difference_motion,
    ground_heights,
    kinematic_walk_zmp_metrics,
    multibody_zmp,
    zmp_margins_to_support,
)

__all__ = [
    "BalanceCriteria",
    "BalanceOutcome",
    "BalanceSignals",
    "BalanceWatch",
    "FootTrack",
    "MultibodyMotion",
    "LimitCheck",
    "PushBounds",
    "StaticContactCheck",
    "ZmpMargins",
    "balance_summary",
    "capture_point",
    "check_static_contact",
    "classify_balance",
    "dcm_margin",
    "distance_to_edge",
    "exact_push_bound",
    "finite_difference_motion",
    "ground_heights",
    "impulsive_push_bound",
    "kinematic_walk_zmp_metrics",
    "multibody_zmp",
    "position_limit_check",
    "push_bounds",
    "standing_push_bounds",
    "zmp_margins_to_support",
    "velocity_limit_check",
]
