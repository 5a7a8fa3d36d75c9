"""Controllers refuse wrong parameters when they are built, not at their first step."""

from __future__ import annotations

import pytest

from udewalk.control import ComController
from udewalk.errors import InvalidParameterError


def test_create_refuses_a_robot_name_for_the_parameters() -> None:
    with pytest.raises(InvalidParameterError, match="params='talos': must be LipmParameters"):
        ComController.create("sfc", "talos")  # type: ignore[arg-type]


def test_create_refuses_an_unknown_kind() -> None:
    with pytest.raises(InvalidParameterError, match="kind='pid'"):
        ComController.create("pid")
