"""The gait fields of a robot spec: optional, validated, named in errors."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from udewalk.errors import InvalidParameterError, RobotSpecError
from udewalk.robots import load_spec
from udewalk.robots.spec import GaitOverrides, GaitSpec

ROBOTS = ("g1", "small_humanoid", "talos")


@pytest.mark.parametrize("name", ROBOTS)
def test_shipped_specs_leave_the_gait_to_the_defaults(name: str) -> None:
    # but their speed tables (velocity-command walks only) and G1's and Talos' lateral-step
    # limits (G1: 5 cm side steps need a planned ZMP outside its 5 cm soles; Talos: 0.1 m
    # side steps measured feasible; robots/g1.toml, robots/talos.toml)
    gait = load_spec(name).gait
    assert gait.gait_by_speed
    expected = {"g1": {"max_lateral_step": 0.025}, "talos": {"max_lateral_step": 0.1}}.get(name, {})
    assert gait.given() == expected
    assert dataclasses.replace(gait, gait_by_speed=(), **dict.fromkeys(expected)) == GaitSpec()


def test_walking_table_gait_fields_are_read(write_spec: Callable[..., Path]) -> None:
    gait = {
        "single_support_duration": 0.6,
        "double_support_duration": 0.2,
        "startend_double_support_duration": 0.9,
        "feet_spacing": 0.12,
        "swing_height": 0.03,
        "trunk_pitch": 0.05,
        "max_lateral_step": 0.04,
        "zmp_margin": 0.01,
    }

    def edit(data: dict[str, Any]) -> None:
        data["walking"].update(gait)

    spec = load_spec(write_spec(edit))
    assert spec.gait.given() == gait
    assert spec.com_height == 0.35289  # the required fields stay where they were


@pytest.mark.parametrize(
    ("field", "value", "reason"),
    [
        ("single_support_duration", 0.0, "must be > 0"),
        ("double_support_duration", -0.1, "must be > 0"),
        ("startend_double_support_duration", 6.0, "must be <= 5.0 s"),
        ("feet_spacing", 0.0, "must be > 0"),
        ("swing_height", -0.02, "must be > 0"),
        ("trunk_pitch", 1.0, "must be within"),
        ("max_lateral_step", -0.01, "must be >= 0"),
        ("zmp_margin", -0.01, "must be >= 0"),
    ],
)
def test_bad_gait_field_in_a_spec_names_file_field_and_value(
    write_spec: Callable[..., Path], field: str, value: float, reason: str
) -> None:
    def edit(data: dict[str, Any]) -> None:
        data["walking"][field] = value

    path = write_spec(edit)
    with pytest.raises(RobotSpecError) as info:
        load_spec(path)
    message = str(info.value)
    assert message.startswith(f"{path}: walking.{field}: {reason}"), message
    assert repr(value) in message


def test_gait_field_of_the_wrong_type_is_named(write_spec: Callable[..., Path]) -> None:
    def edit(data: dict[str, Any]) -> None:
        data["walking"]["swing_height"] = "high"

    with pytest.raises(RobotSpecError, match="walking.swing_height: expected int or float"):
        load_spec(write_spec(edit))


def test_a_typo_in_the_walking_table_is_refused(write_spec: Callable[..., Path]) -> None:
    def edit(data: dict[str, Any]) -> None:
        data["walking"]["swing_hieght"] = 0.03

    with pytest.raises(RobotSpecError, match="walking.swing_hieght: unknown field"):
        load_spec(write_spec(edit))


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("single_support_duration", math.nan),
        ("single_support_duration", math.inf),
        ("single_support_duration", True),
        ("double_support_duration", "0.2"),
        ("feet_spacing", -0.2),
        ("swing_height", 0.0),
        ("trunk_pitch", -math.pi / 4),
        ("zmp_margin", -1e-3),
        ("com_height", 0.0),
        ("max_step_length", -0.1),
    ],
)
def test_overrides_raise_the_named_parameter_error(field: str, value: Any) -> None:
    with pytest.raises(InvalidParameterError) as info:
        GaitOverrides(**{field: value})
    assert info.value.name == field
    assert info.value.value is value or info.value.value == value


def test_overrides_from_a_table_refuse_unknown_keys() -> None:
    with pytest.raises(InvalidParameterError, match="unknown gait parameter") as info:
        GaitOverrides.from_mapping({"step_width": 0.1})
    assert info.value.name == "gait.step_width"


def test_merged_takes_the_overrides_field_by_field() -> None:
    spec_gait = GaitSpec(single_support_duration=0.6, swing_height=0.03)
    merged = spec_gait.merged(GaitOverrides(swing_height=0.02, com_height=0.3))
    assert merged == GaitOverrides(single_support_duration=0.6, swing_height=0.02, com_height=0.3)
    assert spec_gait.merged(GaitSpec()) == GaitOverrides(**spec_gait.given())


def test_robots_readme_documents_every_gait_field() -> None:
    """The [walking] block of robots/README.md lists exactly the spec's walking fields."""
    import re
    import tomllib

    readme = (Path(__file__).parents[2] / "robots" / "README.md").read_text()
    block = re.search(r"^\[walking\]\n(.*?)\n\n", readme, re.S | re.M)
    assert block is not None
    walking = tomllib.loads(block.group(1))
    assert set(walking) == {"com_height", "max_step_length", *GaitSpec.fields()}
    GaitSpec(**{k: v for k, v in walking.items() if k in GaitSpec.fields()})  # valid values
