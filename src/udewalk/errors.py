"""Exceptions raised by udewalk.

Every error the package raises derives from :class:`UdewalkError`, so callers can
catch the package's failures without catching unrelated ones. Errors of PlaCo,
Pinocchio, MuJoCo and the QP solvers are wrapped into these classes.
"""

from __future__ import annotations

from typing import Any


class UdewalkError(Exception):
    """Base class of every exception raised by udewalk."""


class InvalidParameterError(UdewalkError, ValueError):
    """A parameter has a value outside its domain.

    Attributes:
        name: Name of the parameter, as the caller spelled it.
        value: The value that was received.
        reason: What the value should have been.
    """

    def __init__(self, name: str, value: Any, reason: str) -> None:
        self.name = name
        self.value = value
        self.reason = reason
        super().__init__(f"{name}={value!r}: {reason}")


class ShapeError(InvalidParameterError):
    """An array parameter has the wrong shape."""

    def __init__(self, name: str, expected: tuple[int, ...], got: tuple[int, ...]) -> None:
        super().__init__(name, f"array of shape {got}", f"expected shape {expected}")
        self.expected = expected
        self.got = got


class RobotSpecError(UdewalkError):
    """A robot specification file is missing, incomplete or inconsistent."""


class PlanningError(UdewalkError):
    """A footstep plan or CoM/ZMP reference could not be built."""


class SolverError(UdewalkError):
    """A QP of the whole-body layer failed (infeasible or numerically broken)."""


class QpInfeasibleError(SolverError):
    """The inverse-dynamics QP has no solution; ``constraint_group`` says which made it so.

    Attributes:
        constraint_group: The constraint group whose relaxation alone makes the QP
            feasible: ``"contact_wrench"``, ``"friction"``, ``"cop"``, ``"torque"``,
            ``"joint_position"``, ``"joint_velocity"``, or ``"unknown"``.
        t: Time of the failed tick [s] (NaN when not known).
    """

    def __init__(self, constraint_group: str, message: str, t: float = float("nan")) -> None:
        super().__init__(message)
        self.constraint_group = constraint_group
        self.t = t


class MissingOptionalDependencyError(UdewalkError, ImportError):
    """An optional dependency is needed for a feature and is not installed."""

    def __init__(self, package: str, feature: str) -> None:
        super().__init__(f"{feature} needs the `{package}` package: pip install {package}")
        self.package = package
        self.feature = feature
