"""A sweep's grid: the product of its axes, read from a TOML file or given in code.

A grid file has one ``[sweep]`` table; every axis is a list (a single value is
taken as a list of one)::

    [sweep]
    robot = ["small_humanoid"]
    controller = ["sfc", "ude-sfc", "dcm-pi"]
    stepping = ["off"]
    phase = ["standing"]            # or "walking" (with start = [...] in the walk)
    direction_deg = [0, 45, 90, 135, 180, 225, 270, 315]
    force = {start = 0, stop = 600, step = 20}   # or a list of forces [N]
    duration = [0.1]
    body = ["trunk"]
    plant = ["mujoco"]              # "lipm": the LIPM with its ZMP at the edge
    recovery = 5.0                  # optional horizon after the push [s]
"""

from __future__ import annotations

import itertools
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from udewalk.errors import InvalidParameterError
from udewalk.metrics.push_search import force_grid
from udewalk.sweeps.setup import GROUP_FIELDS, TrialSetup

#: Largest number of trials a grid may hold (a typo should not queue a billion tasks).
MAX_TRIALS = 200_000


@dataclass(frozen=True)
class SweepGrid:
    """The axes of a sweep; :meth:`setups` is their product.

    Attributes:
        robot, controller, stepping, phase, start, direction_deg, force,
        duration, body, plant: One tuple per :class:`TrialSetup` field.
        recovery: Horizon after the push [s] (None: the trial's default).
    """

    robot: tuple[str, ...]
    controller: tuple[str, ...] = ("ude-sfc",)
    stepping: tuple[str, ...] = ("off",)
    phase: tuple[str, ...] = ("standing",)
    start: tuple[float | None, ...] = (None,)
    direction_deg: tuple[float, ...] = (0.0,)
    force: tuple[float, ...] = (0.0,)
    duration: tuple[float, ...] = (0.1,)
    body: tuple[str, ...] = ("trunk",)
    plant: tuple[str, ...] = ("mujoco",)
    recovery: float | None = None

    def __post_init__(self) -> None:
        size = 1
        for f in fields(self):
            if f.name == "recovery":
                continue
            values = getattr(self, f.name)
            if isinstance(values, (str, bytes)) or not isinstance(values, (tuple, list)):
                values = (values,)
            values = tuple(dict.fromkeys(values))  # order kept, duplicates once
            if not values:
                raise InvalidParameterError(f.name, [], "needs at least one value")
            object.__setattr__(self, f.name, values)
            size *= len(values)
        if size > MAX_TRIALS:
            raise InvalidParameterError("grid", size, f"more than {MAX_TRIALS} trials")
        self.setups()  # every combination validated now, not on a worker

    def setups(self) -> list[TrialSetup]:
        """Every trial of the grid (product of the axes, forces innermost)."""
        axes = [name for name in GROUP_FIELDS if name != "recovery"]
        out = []
        for values in itertools.product(*(getattr(self, name) for name in axes)):
            common = dict(zip(axes, values, strict=True))
            for direction, force in itertools.product(self.direction_deg, self.force):
                out.append(
                    TrialSetup(
                        **common,
                        direction_deg=float(direction),
                        force=float(force),
                        recovery=self.recovery,
                    )
                )
        return out

    @classmethod
    def from_mapping(cls, data: Mapping[str, Any], where: str = "grid") -> SweepGrid:
        """A grid from a mapping of axes (the ``[sweep]`` table of a file)."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise InvalidParameterError(where, unknown, f"unknown keys; known: {sorted(names)}")
        if "robot" not in data:
            raise InvalidParameterError(where, None, "needs 'robot'")
        values: dict[str, Any] = {}
        for name, value in data.items():
            if name == "force" and isinstance(value, Mapping):
                value = _force_range(value, where)
            values[name] = value if name == "recovery" or isinstance(value, list) else [value]
            if name != "recovery":
                values[name] = tuple(values[name])
        return cls(**values)

    @classmethod
    def from_toml(cls, path: str | Path) -> SweepGrid:
        """A grid from a TOML file's ``[sweep]`` table (module docstring)."""
        return cls.from_mapping(read_grid_table(path), f"{Path(path).name} [sweep]")


def read_grid_table(path: str | Path) -> dict[str, Any]:
    """The ``[sweep]`` table of a grid file (the only table it may hold)."""
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InvalidParameterError("config", str(path), f"cannot be read ({exc})") from None
    table = data.get("sweep")
    if not isinstance(table, dict) or set(data) != {"sweep"}:
        raise InvalidParameterError("config", str(path), "needs one [sweep] table only")
    return dict(table)


def _force_range(spec: Mapping[str, Any], where: str) -> list[float]:
    if set(spec) - {"start", "stop", "step"} or "stop" not in spec:
        raise InvalidParameterError(
            f"{where} force", dict(spec), "a range needs stop (and optional start, step) [N]"
        )
    return list(
        force_grid(float(spec["stop"]), float(spec.get("step", 10.0)), float(spec.get("start", 0)))
    )
