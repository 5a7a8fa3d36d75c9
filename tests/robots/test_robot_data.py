"""Finding the shipped robot files and example-robot-data's models."""

from __future__ import annotations

import sys
import types
from pathlib import Path

import pytest

from udewalk.errors import RobotSpecError
from udewalk.robots._data import example_robot_data_path, robots_dir

TALOS = "talos_data/robots/talos_reduced.urdf"


def test_robots_dir_holds_the_specs_and_our_urdf() -> None:
    folder = robots_dir()
    assert (folder / "small_humanoid.urdf").is_file()
    assert {p.stem for p in folder.glob("*.toml")} == {"g1", "small_humanoid", "talos"}


def test_finds_example_robot_data_without_its_loaders(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "example_robot_data", None)  # import fails
    path = example_robot_data_path(TALOS)
    assert path.is_file() and path.is_absolute()
    assert path.parts[-4:] == ("robots", "talos_data", "robots", "talos_reduced.urdf")
    assert path.parent.parent.parent.parent.name == "example-robot-data"


def test_uses_get_model_path_when_installed(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    (tmp_path / "talos_data" / "robots").mkdir(parents=True)
    (tmp_path / TALOS).write_text("<robot name='t'/>")
    fake = types.ModuleType("example_robot_data")
    fake.getModelPath = lambda subpath, verbose=False: str(tmp_path)  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "example_robot_data", fake)
    assert example_robot_data_path(TALOS) == tmp_path / TALOS


def test_missing_model_lists_the_folders_tried(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "example_robot_data", None)
    with pytest.raises(RobotSpecError, match="'nao/nao.urdf' not found in example-robot-data") as e:
        example_robot_data_path("nao/nao.urdf")
    assert "example-robot-data/robots/nao/nao.urdf" in str(e.value)
