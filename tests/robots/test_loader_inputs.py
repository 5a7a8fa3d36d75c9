"""The loader refuses values that are not robots with the package's error."""

from __future__ import annotations

import pytest

from udewalk.errors import InvalidParameterError
from udewalk.robots import load_robot, load_spec


@pytest.mark.parametrize("value", [123, None, "", 1.5, ["talos"]])
def test_load_robot_and_spec_refuse_non_names(value: object) -> None:
    with pytest.raises(InvalidParameterError, match="must be a robot's name or the path"):
        load_robot(value)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="must be a robot's name or the path"):
        load_spec(value)  # type: ignore[arg-type]
