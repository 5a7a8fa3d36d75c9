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

__all__ = [
    "BalanceCriteria",
    "BalanceOutcome",
    "BalanceSignals",
    "BalanceWatch",
    "FootTrack",
    "StaticContactCheck",
    "balance_summary",
    "capture_point",
    "check_static_contact",
    "classify_balance",
    "dcm_margin",
]
