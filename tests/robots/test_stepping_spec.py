"""The spec's optional ``[stepping]`` table (the step adjuster's robot fields)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from udewalk.errors import RobotSpecError
from udewalk.robots import load_spec
from udewalk.robots.spec import RobotSpec, SteppingSpec

#: The spec files of this checkout (a shipped name resolves to the installed tree's).
ROBOTS = Path(__file__).resolve().parents[2] / "robots"


def _with_stepping(table: dict[str, object]) -> Callable[[dict], None]:
    def edit(data: dict) -> None:
        data["stepping"] = table

    return edit


def test_g1_swings_its_recovery_steps_faster_and_talos_keeps_the_default() -> None:
    g1 = RobotSpec.from_toml(ROBOTS / "g1.toml")
    talos = RobotSpec.from_toml(ROBOTS / "talos.toml")
    assert g1.stepping.min_step_duration == pytest.approx(0.22)
    assert g1.stepping.given() == {"min_step_duration": pytest.approx(0.22)}
    assert talos.stepping == SteppingSpec() and talos.stepping.given() == {}


def test_the_table_is_read(write_spec: Callable[..., Path]) -> None:
    spec = load_spec(write_spec(_with_stepping({"min_step_duration": 0.25})))
    assert spec.stepping.min_step_duration == pytest.approx(0.25)


@pytest.mark.parametrize(
    ("table", "field", "reason"),
    [
        ({"min_step_duration": -0.1}, "stepping.min_step_duration", "> 0"),
        ({"min_step_duration": "fast"}, "stepping.min_step_duration", "expected int or float"),
        ({"step_time": 0.2}, "stepping.step_time", "unknown field"),
    ],
)
def test_a_bad_field_is_named(
    write_spec: Callable[..., Path], table: dict[str, object], field: str, reason: str
) -> None:
    path = write_spec(_with_stepping(table))
    with pytest.raises(RobotSpecError) as info:
        load_spec(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {field}"), message
    assert reason in message
