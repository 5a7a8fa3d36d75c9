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
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(name, arr.tolist(), "must be finite (no NaN or inf)")
    return arr
