"""``--strict`` for ``walk`` and ``push``: a run with any limit violation is a failure.

The counts come from the run's summary (:mod:`udewalk.metrics.walk_metrics`):
joint position, joint velocity and torque limit violations (ticks x joints),
friction-cone violations (ticks x feet) and the time the multibody ZMP spent
outside the soles. A key the run does not measure (None, e.g. torques on the
LIPM plant, the multibody ZMP on MuJoCo) does not count. Without ``--strict`` the
summary line names the non-zero counts; with it they make the exit status 1.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any

#: Summary keys ``--strict`` reads, and how the summary line names them.
STRICT_COUNTS = {
    "joint_position_violations": "joint position limit",
    "joint_velocity_violations": "joint velocity limit",
    "torque_limit_violations": "torque limit",
    "friction_cone_violations": "friction cone",
    "zmp_multibody_outside_s": "multibody ZMP outside the soles [s]",
}


def add_strict_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--strict`` to a subcommand's parser."""
    parser.add_argument(
        "--strict",
        action="store_true",
        help=(
            "fail (exit 1) on any joint position, velocity or torque limit violation, "
            "friction-cone violation or multibody ZMP excursion"
        ),
    )


def violations(summary: Mapping[str, Any]) -> dict[str, float]:
    """The non-zero counts of :data:`STRICT_COUNTS` in ``summary``, by key."""
    found = {}
    for key in STRICT_COUNTS:
        value = summary.get(key)
        if isinstance(value, int | float) and not isinstance(value, bool) and value > 0:
            found[key] = value
    return found


def note(found: Mapping[str, float], strict: bool) -> str:
    """One line naming the violations ("" when there are none)."""
    if not found:
        return ""
    parts = ", ".join(
        f"{value:g} {STRICT_COUNTS[key]}" if key.endswith("_s") else f"{value} {STRICT_COUNTS[key]}"
        for key, value in found.items()
    )
    verdict = "failure (--strict)" if strict else "not a failure without --strict"
    return f"violations: {parts}: {verdict}"


def apply(summary: dict[str, Any], strict: bool) -> bool:
    """Record the strict verdict in ``summary``; True when the run fails by it.

    Adds ``strict`` (the flag), ``violations`` (the non-zero counts) and
    ``strict_failed``.
    """
    found = violations(summary)
    summary["strict"] = strict
    summary["violations"] = found
    summary["strict_failed"] = bool(strict and found)
    return summary["strict_failed"]
