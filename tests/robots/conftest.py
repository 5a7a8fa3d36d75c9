"""Fixtures of the robot tests: spec files written on the fly, an isolated cache."""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from udewalk.robots._data import robots_dir

ROBOTS = ("small_humanoid", "talos", "g1")


def small_humanoid_spec_data() -> dict[str, Any]:
    """The shipped small humanoid spec as a dict, its URDF path made absolute."""
    data = tomllib.loads((robots_dir() / "small_humanoid.toml").read_text())
    data["urdf"]["file"] = str(robots_dir() / data["urdf"]["file"])
    return data


def dump_toml(data: dict[str, Any]) -> str:
    """Enough of a TOML writer for spec files (tables of scalars and lists; a list of
    tables, e.g. ``[[walking.gait_by_speed]]``, as a list of inline tables)."""
    lines: list[str] = []

    def value(v: Any) -> str:
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + "}"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list | tuple):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)

    def table(prefix: str, d: dict[str, Any]) -> None:
        scalars = {k: v for k, v in d.items() if not isinstance(v, dict)}
        if prefix:
            lines.append(f"[{prefix}]")
        lines.extend(f"{k} = {value(v)}" for k, v in scalars.items())
        for k, v in d.items():
            if isinstance(v, dict):
                table(f"{prefix}.{k}" if prefix else k, v)

    table("", data)
    return "\n".join(lines) + "\n"


@pytest.fixture
def isolated_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Generated URDFs of this test go to a temporary folder."""
    cache = tmp_path / "cache"
    monkeypatch.setenv("UDEWALK_CACHE", str(cache))
    return cache


@pytest.fixture
def write_spec(tmp_path: Path, isolated_cache: Path) -> Callable[..., Path]:
    """Write a variant of the small humanoid's spec: ``write_spec(edit)`` with
    ``edit(data)`` changing the dict in place; returns the file's path."""
    counter = iter(range(1000))

    def write(edit: Callable[[dict[str, Any]], None] | None = None) -> Path:
        data = small_humanoid_spec_data()
        if edit is not None:
            edit(data)
        path = tmp_path / f"spec_{next(counter)}.toml"
        path.write_text(dump_toml(data))
        return path

    return write
