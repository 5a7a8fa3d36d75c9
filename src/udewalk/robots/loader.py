"""The one way every layer gets a robot: ``load_spec``, ``list_specs``, ``load_robot``."""

from __future__ import annotations

import os
import threading
from pathlib import Path

from udewalk.errors import InvalidParameterError, RobotSpecError
from udewalk.robots._data import example_robot_data_path, robots_dir
from udewalk.robots.robot import Robot
from udewalk.robots.spec import RobotSpec

_cache: dict[tuple[str, RobotSpec], Robot] = {}
_cache_lock = threading.Lock()


def list_specs() -> list[str]:
    """Names of the robots shipped with udewalk (the spec files in ``robots/``), sorted."""
    return sorted(p.stem for p in robots_dir().glob("*.toml"))


def load_spec(name_or_path: str | Path) -> RobotSpec:
    """Read and validate a robot spec.

    Args:
        name_or_path: A shipped robot's name (see :func:`list_specs`), or the path
            of a TOML spec file (anything ending in ``.toml`` or containing a path
            separator is taken as a path).

    Raises:
        RobotSpecError: Unknown name (the message lists the known ones), missing
            file, or a missing or bad field (the message names file and field).
        InvalidParameterError: ``name_or_path`` is neither a string nor a path.
    """
    if isinstance(name_or_path, os.PathLike) and not isinstance(name_or_path, Path):
        name_or_path = Path(os.fspath(name_or_path))
    if not isinstance(name_or_path, (str, Path)) or not str(name_or_path):
        raise InvalidParameterError(
            "robot", name_or_path, "must be a robot's name or the path of a .toml spec file"
        )
    if isinstance(name_or_path, Path) or _looks_like_path(name_or_path):
        return RobotSpec.from_toml(Path(name_or_path))
    known = list_specs()
    if name_or_path not in known:
        raise RobotSpecError(
            f"unknown robot {name_or_path!r}; known robots: {', '.join(known)} "
            "(or give the path of a .toml spec file)"
        )
    return RobotSpec.from_toml(robots_dir() / f"{name_or_path}.toml")


def load_robot(name_or_spec: str | Path | RobotSpec) -> Robot:
    """Load a robot's models, once per process for a given spec.

    Args:
        name_or_spec: A shipped robot's name, a spec file's path, or a spec.

    Returns:
        The :class:`Robot`; the same instance for equal specs (treat it as read-only).

    Raises:
        RobotSpecError: Bad spec, URDF not found, or Pinocchio cannot load it.
        InvalidParameterError: ``name_or_spec`` is none of the three.
    """
    spec = name_or_spec if isinstance(name_or_spec, RobotSpec) else load_spec(name_or_spec)
    source_urdf, package_dirs = _resolve_urdf(spec)
    # The URDF's modification time is in the key: editing the file reloads it.
    key = (f"{source_urdf}@{source_urdf.stat().st_mtime_ns}", spec)
    with _cache_lock:
        robot = _cache.get(key)
        if robot is None:
            robot = Robot(spec, source_urdf, package_dirs)
            _cache[key] = robot
    return robot


def _resolve_urdf(spec: RobotSpec) -> tuple[Path, list[str]]:
    """The source URDF's path and the folders its ``package://`` URIs refer to."""
    where = f"{spec.source}: " if spec.source else ""
    if spec.urdf.file is not None:
        path = spec.urdf.file
        if not path.is_file():
            raise RobotSpecError(f"{where}urdf.file: URDF not found at {path}")
        return path.resolve(), [str(path.resolve().parent)]
    assert spec.urdf.example_robot_data is not None  # UrdfSource guarantees one of the two
    try:
        path = example_robot_data_path(spec.urdf.example_robot_data)
    except RobotSpecError as exc:
        raise RobotSpecError(f"{where}{exc}") from None
    # .../share/example-robot-data/robots/<relative>: package:// URIs start at share/.
    robots = path
    for _ in Path(spec.urdf.example_robot_data.strip("/")).parts:
        robots = robots.parent
    share = robots.parent.parent
    return path, [str(share)]


def _looks_like_path(name: str) -> bool:
    return name.endswith(".toml") or "/" in name or "\\" in name
