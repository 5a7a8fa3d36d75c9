"""Where the shipped robot files live, and where example-robot-data keeps its models."""

from __future__ import annotations

import importlib.resources
import os
import sys
import sysconfig
from pathlib import Path

from udewalk.errors import RobotSpecError

#: The repository's ``robots/`` folder (editable installs and source checkouts).
_REPO_ROBOTS_DIR = Path(__file__).resolve().parents[3] / "robots"


def robots_dir() -> Path:
    """The folder with the shipped spec files and URDFs.

    An installed package finds them as the package data ``udewalk.robot_data``;
    a source checkout (or an editable install that does not map that package)
    falls back to the repository's ``robots/`` folder.
    """
    try:
        files = importlib.resources.files("udewalk.robot_data")
    except ModuleNotFoundError:
        files = None
    if files is not None:
        path = Path(str(files))
        if path.is_dir() and any(path.glob("*.toml")):
            return path
    if _REPO_ROBOTS_DIR.is_dir():
        return _REPO_ROBOTS_DIR
    raise RobotSpecError(
        f"no robot data found: neither the package `udewalk.robot_data` nor {_REPO_ROBOTS_DIR}"
    )


def example_robot_data_path(relative: str) -> Path:
    """Absolute path of a file of example-robot-data's ``robots/`` folder.

    Uses ``example_robot_data.getModelPath`` (the ``example-robot-data-loaders``
    package) when it is installed; example-robot-data >= 4.4 ships only the models,
    so otherwise the same places are searched: ``<prefix>/share/example-robot-data/
    robots`` for the prefixes of ``sys.path`` (cmeel's ``cmeel.prefix``) and the
    environment.

    Raises:
        RobotSpecError: The file is in none of those folders.
    """
    relative = relative.strip("/")
    try:
        import example_robot_data
    except ImportError:
        pass
    else:
        try:
            return Path(example_robot_data.getModelPath(relative)) / relative
        except OSError:
            pass  # fall through to our own search, then report every folder tried
    candidates = [d / relative for d in _example_robot_data_dirs()]
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    tried = ", ".join(str(c) for c in candidates) or "(no example-robot-data folder found)"
    raise RobotSpecError(
        f"urdf.example_robot_data: {relative!r} not found in example-robot-data "
        f"(pip install example-robot-data); tried {tried}"
    )


def _example_robot_data_dirs() -> list[Path]:
    prefixes = [Path(p) / ".." / ".." / ".." for p in sys.path if p]
    prefixes += [Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix", Path(sys.prefix)]
    prefixes += [Path(p) for p in os.environ.get("CMAKE_PREFIX_PATH", "").split(os.pathsep) if p]
    dirs: list[Path] = []
    for prefix in prefixes:
        d = (prefix / "share" / "example-robot-data" / "robots").resolve()
        if d.is_dir() and d not in dirs:
            dirs.append(d)
    return dirs
