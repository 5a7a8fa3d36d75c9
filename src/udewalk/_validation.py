"""Input checks shared by the package (raise :class:`InvalidParameterError`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from udewalk.errors import InvalidParameterError, ShapeError


def positive(name: str, value: Any) -> float:
    """Return ``value`` as a float, raising unless it is finite and > 0."""
    x = finite(name, value)
    if x <= 0.0:
        raise InvalidParameterError(name, value, "must be > 0")
    return x


def non_negative(name: str, value: Any) -> float:
    """Return ``value`` as a float, raising unless it is finite and >= 0."""
    x = finite(name, value)
    if x < 0.0:
        raise InvalidParameterError(name, value, "must be >= 0")
    return x


def finite(name: str, value: Any) -> float:
    """Return ``value`` as a float, raising unless it is a finite real number."""
    if isinstance(value, bool):
        raise InvalidParameterError(name, value, "must be a real number, not a bool")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InvalidParameterError(name, value, "must be a real number") from None
    if not math.isfinite(x):
        raise InvalidParameterError(name, value, "must be finite")
    return x


def finite_array(name: str, value: Any, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Return ``value`` as a float array of ``shape``, raising on NaN, inf or shape."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameterError(name, value, "must be an array of real numbers") from None
    if arr.shape != shape:
        raise ShapeError(name, shape, arr.shape)
    if not np.isfinite(arr).all():  # the method: no dispatch through np.all (~1 us a call)
        raise InvalidParameterError(name, arr.tolist(), "must be finite (no NaN or inf)")
    return arr


# --- bounds on sizes, checked before anything is allocated ----------------------

#: Most steps of one walk. The plan is made window by window (PlaCo's generator
#: over 8 steps, keeping 4: ``udewalk.planning.placo_planner.WindowedTrajectory``),
#: so its time and memory grow linearly: a 200-step Talos walk plans in a few
#: seconds and 0.15 GB (before windows, one QP: 100 steps took 112 s and 2.5 GB,
#: 400 failed).
#: The run's duration bound (:data:`MAX_RUN_DURATION`) usually binds first: 1000
#: steps take 470 s (small humanoid) to 1130 s (Talos).
MAX_STEPS = 1000
#: Longest simulated run [s] (walk, push start, recovery): the logs are
#: preallocated per tick (at 1 kHz, 600 s are 6e5 ticks, ~200 MB for Talos' q).
MAX_RUN_DURATION = 600.0
#: Longest control period [s]: the loop samples a plan whose phases last 0.1-0.8 s
#: and a LIPM whose time constant ``1/omega`` is 0.2-0.3 s; 10 ms still resolves both.
MAX_DT = 0.01
#: Finest force resolution [N] of a push search: below it the bisection costs a
#: run per halving for nothing a force sensor could tell apart.
MIN_FORCE_RESOLUTION = 0.01


def count(name: str, value: Any, *, maximum: int, why: str = "") -> int:
    """Return ``value`` as an int, raising unless it is an integer in [1, maximum]."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value <= 0:
        raise InvalidParameterError(name, value, "must be a positive integer")
    if value > maximum:
        reason = f"must be <= {maximum}" + (f" ({why})" if why else "")
        raise InvalidParameterError(name, value, reason)
    return int(value)


def at_most(name: str, value: float, maximum: float, why: str = "") -> float:
    """Return ``value``, raising when it exceeds ``maximum`` (``value`` already finite)."""
    if value > maximum:
        reason = f"must be <= {maximum:g}" + (f" ({why})" if why else "")
        raise InvalidParameterError(name, value, reason)
    return value
