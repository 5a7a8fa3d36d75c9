"""Strict JSON: what ``json`` accepts with ``allow_nan=False``, NaN and inf as null."""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from enum import Enum
from pathlib import PurePath
from typing import Any

import numpy as np


def to_strict_json(obj: Any) -> Any:
    """``obj`` made of JSON types only, every non-finite float replaced by None.

    Converts numpy arrays (to nested lists) and scalars, tuples and sets (to
    lists; sets sorted), dataclass instances (to dicts of their fields), paths
    (to strings), enums (to their value) and mapping keys (to strings).

    Raises:
        TypeError: An object with none of these types.
    """
    if obj is None or isinstance(obj, (bool, str)):
        return obj
    if isinstance(obj, int):
        return int(obj)
    if isinstance(obj, float):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.ndarray):
        return to_strict_json(obj.tolist())
    if isinstance(obj, np.generic):
        return to_strict_json(obj.item())
    if isinstance(obj, Mapping):
        return {_key(k): to_strict_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_strict_json(v) for v in obj]
    if isinstance(obj, (set, frozenset)):
        return [to_strict_json(v) for v in sorted(obj)]
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: to_strict_json(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, PurePath):
        return str(obj)
    if isinstance(obj, Enum):
        return to_strict_json(obj.value)
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def dumps_strict(obj: Any, *, indent: int | None = 2) -> str:
    """``json.dumps`` of :func:`to_strict_json` ``(obj)`` with ``allow_nan=False``."""
    return json.dumps(to_strict_json(obj), indent=indent, allow_nan=False)


def _key(key: Any) -> str:
    if isinstance(key, str):
        return key
    if isinstance(key, np.generic):
        key = key.item()
    if isinstance(key, Enum):
        key = key.value
    return str(key)
