"""Joint position and velocity limits checked on recorded arrays.

A violation is one (tick, joint) sample beyond its limit by more than a
tolerance; the position tolerance is absolute [rad or m], the velocity
tolerance relative to the limit:

.. math::

    q_j < q_{min,j} - \\epsilon_q \\;\\lor\\; q_j > q_{max,j} + \\epsilon_q, \\qquad
    |v_j| > (1 + \\epsilon_v) \\, v_{max,j}.

The inverse dynamics bounds the velocity the QP predicts for the next tick
(``|v + dt qdd| <= v_max``); what MuJoCo then integrates differs from that
prediction by the model mismatch, a fraction of a percent
(:data:`MEASURED_VELOCITY_TOLERANCE` allows for it when checking measured
velocities).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from udewalk._validation import non_negative
from udewalk.errors import InvalidParameterError, ShapeError

#: Default absolute position tolerance [rad] (numerical noise only).
POSITION_TOLERANCE = 1e-6
#: Default relative velocity tolerance (numerical noise only).
VELOCITY_TOLERANCE = 1e-6
#: Relative velocity tolerance for velocities measured in MuJoCo: the QP bounds its
#: predicted next velocity; the simulated one overshoots it by a fraction of a
#: percent (0.06 % for the small humanoid's elbow swung at its limit).
MEASURED_VELOCITY_TOLERANCE = 0.01


@dataclass(frozen=True)
class LimitCheck:
    """Samples of a recorded joint signal against its limits.

    Attributes:
        violations: (tick, joint) samples beyond the limit by more than the tolerance.
        violations_per_joint: The same per joint name (only joints with violations).
        worst_joint: Joint of ``worst_excess`` (empty without samples).
        worst_excess: Largest excess over the limit: [rad] or [m] for positions
            (``<= 0`` when inside), ``|v| / v_max - 1`` for velocities.
        tolerance: The tolerance used.
    """

    violations: int
    violations_per_joint: dict[str, int]
    worst_joint: str
    worst_excess: float
    tolerance: float


def _samples(name: str, values: ArrayLike, n_joints: int) -> np.ndarray:
    x = np.asarray(values, dtype=float)
    if x.ndim == 1 and n_joints == x.size:
        x = x.reshape(1, -1)
    if x.ndim != 2 or x.shape[1] != n_joints:
        raise ShapeError(name, (-1, n_joints), x.shape)
    return x


def _names(joint_names: Sequence[str] | None, n: int) -> list[str]:
    if joint_names is None:
        return [str(j) for j in range(n)]
    names = [str(j) for j in joint_names]
    if len(names) != n:
        raise InvalidParameterError("joint_names", len(names), f"expected {n} names")
    return names


def _check(excess: np.ndarray, names: list[str], tolerance: float) -> LimitCheck:
    """``excess`` (T, n): amount past the limit (<= 0 inside)."""
    if excess.size == 0:
        return LimitCheck(0, {}, "", 0.0, tolerance)
    beyond = excess > tolerance
    per_joint = beyond.sum(axis=0)
    worst = np.unravel_index(int(np.argmax(excess)), excess.shape)
    return LimitCheck(
        violations=int(beyond.sum()),
        violations_per_joint={names[j]: int(c) for j, c in enumerate(per_joint) if c > 0},
        worst_joint=names[int(worst[1])],
        worst_excess=float(excess[worst]),
        tolerance=tolerance,
    )


def velocity_limit_check(
    v: ArrayLike,
    v_max: ArrayLike,
    joint_names: Sequence[str] | None = None,
    tolerance: float = VELOCITY_TOLERANCE,
) -> LimitCheck:
    """Count the samples of ``v`` (shape (T, n), joint velocities) with ``|v| > (1 + tol) v_max``.

    Args:
        v: Joint velocities [rad/s or m/s], one row per tick (not the base's).
        v_max: Velocity limits, shape (n,), positive.
        joint_names: Names of the n joints (indices when None).
        tolerance: Relative tolerance (``>= 0``).
    """
    limit = np.asarray(v_max, dtype=float).reshape(-1)
    if not np.all(limit > 0.0):
        raise InvalidParameterError("v_max", v_max, "must be positive")
    x = _samples("v", v, limit.size)
    tol = non_negative("tolerance", tolerance)
    return _check(np.abs(x) / limit - 1.0, _names(joint_names, limit.size), tol)


def position_limit_check(
    q: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
    joint_names: Sequence[str] | None = None,
    tolerance: float = POSITION_TOLERANCE,
) -> LimitCheck:
    """Count the samples of ``q`` (shape (T, n), joint positions) outside ``[lower, upper]``.

    Args:
        q: Joint positions [rad or m], one row per tick (not the base's).
        lower: Lower limits, shape (n,).
        upper: Upper limits, shape (n,), ``>= lower``.
        joint_names: Names of the n joints (indices when None).
        tolerance: Absolute tolerance [rad or m] (``>= 0``).
    """
    lo = np.asarray(lower, dtype=float).reshape(-1)
    hi = np.asarray(upper, dtype=float).reshape(-1)
    if lo.shape != hi.shape or np.any(hi < lo):
        raise InvalidParameterError("upper", upper, "must have lower's shape and be >= lower")
    x = _samples("q", q, lo.size)
    tol = non_negative("tolerance", tolerance)
    return _check(np.maximum(lo - x, x - hi), _names(joint_names, lo.size), tol)
