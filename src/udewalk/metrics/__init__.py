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

__all__ = [
    "BalanceCriteria",
    "BalanceOutcome",
    "BalanceSignals",
    "BalanceWatch",
    "FootTrack",
    "LimitCheck",
    "PushBounds",
    "StaticContactCheck",
    "balance_summary",
    "capture_point",
    "check_static_contact",
    "classify_balance",
    "dcm_margin",
    "distance_to_edge",
    "exact_push_bound",
    "impulsive_push_bound",
    "position_limit_check",
    "push_bounds",
    "standing_push_bounds",
    "velocity_limit_check",
]
