"""One trial of a sweep as plain data, and the key that identifies it in the store.

A :class:`TrialSetup` holds numbers and strings only: it travels to a worker
process (or another machine) as a dict, and the worker builds its models there
(PlaCo, Pinocchio and MuJoCo objects do not pickle). Its key (:func:`setup_key`)
hashes every field together with what else decides the result: the robot spec
file's contents (and a local URDF's), and the udewalk version. Two setups with
the same key are the same trial; a changed spec file is a new one.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, fields
from functools import cache
from pathlib import Path
from typing import Any

from udewalk._validation import finite, non_negative, positive
from udewalk.control import CONTROLLER_KINDS
from udewalk.errors import InvalidParameterError

#: Plants a trial can run on: the MuJoCo push trial, or the LIPM with its ZMP at
#: the support edge (cheap; its outcome switches at the exact capture-point bound).
TRIAL_PLANTS: tuple[str, ...] = ("mujoco", "lipm")
#: Push phases.
TRIAL_PHASES: tuple[str, ...] = ("standing", "walking")
#: Reactive stepping (:mod:`udewalk.walking.stepping`) off or on.
STEPPING: tuple[str, ...] = ("off", "on")


@dataclass(frozen=True)
class TrialSetup:
    """One push trial of a sweep.

    Attributes:
        robot: Shipped robot name or spec file path.
        controller: CoM controller (``CONTROLLER_KINDS``).
        stepping: Reactive stepping, ``"off"`` (ankle and upper body only) or ``"on"``.
        phase: ``"standing"`` or ``"walking"``.
        start: Push start [s] (time into the walk walking); None: the push
            trial's default (0.5 s standing, mid second single support walking).
        direction_deg: Push direction [deg], 0 forward, 90 left.
        force: Push magnitude [N].
        duration: Push duration [s].
        body: Body pushed.
        plant: ``"mujoco"`` or ``"lipm"`` (:data:`TRIAL_PLANTS`).
        recovery: Horizon after the push [s]; None: the push trial's default.
    """

    robot: str
    controller: str = "ude-sfc"
    stepping: str = "off"
    phase: str = "standing"
    start: float | None = None
    direction_deg: float = 0.0
    force: float = 0.0
    duration: float = 0.1
    body: str = "trunk"
    plant: str = "mujoco"
    recovery: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.robot, str) or not self.robot:
            raise InvalidParameterError("robot", self.robot, "must name a robot or a spec file")
        _choice("controller", self.controller, CONTROLLER_KINDS)
        _choice("stepping", self.stepping, STEPPING)
        _choice("phase", self.phase, TRIAL_PHASES)
        _choice("plant", self.plant, TRIAL_PLANTS)
        if self.plant == "lipm" and self.phase != "standing":
            raise InvalidParameterError("phase", self.phase, "the lipm plant runs standing only")
        if self.plant == "lipm" and self.stepping != "off":
            raise InvalidParameterError("stepping", self.stepping, "the lipm plant does not step")
        if self.start is not None:
            object.__setattr__(self, "start", non_negative("start", self.start))
        object.__setattr__(self, "direction_deg", finite("direction_deg", self.direction_deg))
        object.__setattr__(self, "force", non_negative("force", self.force))
        object.__setattr__(self, "duration", positive("duration", self.duration))
        if not isinstance(self.body, str) or not self.body:
            raise InvalidParameterError("body", self.body, "must name a body")
        if self.recovery is not None:
            object.__setattr__(self, "recovery", positive("recovery", self.recovery))

    def as_dict(self) -> dict[str, Any]:
        """The fields as a plain dict (what is sent to a worker)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrialSetup:
        """The setup of :meth:`as_dict` (unknown keys refused)."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise InvalidParameterError("setup", unknown, f"unknown fields; known: {sorted(names)}")
        return cls(**data)

    @property
    def group(self) -> tuple[Any, ...]:
        """The values of :data:`GROUP_FIELDS`: the trials one survival map shows."""
        return tuple(getattr(self, name) for name in GROUP_FIELDS)


#: Every field but direction and force: trials sharing these form one survival map.
GROUP_FIELDS: tuple[str, ...] = (
    "robot",
    "controller",
    "stepping",
    "phase",
    "start",
    "duration",
    "body",
    "plant",
    "recovery",
)


def _choice(name: str, value: Any, allowed: tuple[str, ...], why: str = "") -> None:
    if value not in allowed:
        raise InvalidParameterError(name, value, f"must be one of {list(allowed)} {why}".rstrip())


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@cache
def robot_digest(robot: str) -> str:
    """SHA-256 of the robot's spec file and, for a local URDF, the URDF's contents.

    Raises:
        RobotSpecError: Unknown robot or unreadable spec (the spec is read once).
    """
    from udewalk.robots import load_spec
    from udewalk.robots._data import robots_dir

    spec = load_spec(robot)
    source = Path(spec.source) if spec.source else robots_dir() / f"{robot}.toml"
    h = hashlib.sha256(_file_digest(source).encode())
    if spec.urdf.file is not None and Path(spec.urdf.file).is_file():
        h.update(_file_digest(Path(spec.urdf.file)).encode())
    return h.hexdigest()


def package_version() -> str:
    """The udewalk version that goes into every key."""
    from udewalk import __version__

    return str(__version__)


@cache
def source_digest() -> str:
    """SHA-256 of the udewalk package's Python sources, as this process sees them.

    Stored beside every row (not in the key: an unrelated edit must not discard a
    store), so a report can tell rows computed by different code apart.
    """
    import udewalk

    root = Path(udewalk.__file__).parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def identity(setup: TrialSetup) -> dict[str, Any]:
    """The setup's fields with the robot digest and the package version (what the key hashes)."""
    return {
        **setup.as_dict(),
        "robot_sha256": robot_digest(setup.robot),
        "udewalk_version": package_version(),
    }


def setup_key(setup: TrialSetup) -> str:
    """The trial's key: SHA-256 (hex) of its canonical :func:`identity` JSON."""
    ident = identity(setup)
    for name, value in ident.items():  # -0.0 and 0.0, 1 and 1.0 are the same trial
        if isinstance(value, float) and math.isfinite(value):
            ident[name] = float(repr(value + 0.0))
        elif isinstance(value, int) and not isinstance(value, bool):
            ident[name] = float(value)
    text = json.dumps(ident, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()
