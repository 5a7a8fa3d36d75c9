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

__all__ = [
    "BalanceCriteria",
    "BalanceOutcome",
    "BalanceSignals",
    "BalanceWatch",
    "FootTrack",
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
    "push_bounds",
    "standing_push_bounds",
]
