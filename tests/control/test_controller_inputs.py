"""Controllers refuse wrong parameters when they are built, not at their first step."""

from __future__ import annotations

import pytest

from udewalk.control import ComController
from udewalk.errors import InvalidParameterError, ShapeError


def test_create_refuses_a_robot_name_for_the_parameters() -> None:
    with pytest.raises(InvalidParameterError, match="params='talos': must be LipmParameters"):
        ComController.create("sfc", "talos")  # type: ignore[arg-type]


def test_create_refuses_an_unknown_kind() -> None:
    with pytest.raises(InvalidParameterError, match="kind='pid'"):
        ComController.create("pid")


def test_report_applied_checks_the_acceleration_whatever_its_form() -> None:
    import math

    import numpy as np

    from udewalk.model import LipmParameters

    controller = ComController.create("ude-sfc", LipmParameters(mass=30.0, com_height=0.6))
    controller.report_applied(np.array([0.25, -0.5]))
    assert [axis._a_applied_prev for axis in controller.axes] == [0.25, -0.5]  # type: ignore[attr-defined]
    controller.report_applied([0.5, 1.0])
    controller.report_applied(np.array([0.5, 1.0], dtype=np.float32))
    assert [axis._a_applied_prev for axis in controller.axes] == [0.5, 1.0]  # type: ignore[attr-defined]
    for bad in (np.array([math.nan, 0.0]), np.array([0.0, math.inf]), [0.0, math.nan]):
        with pytest.raises(InvalidParameterError, match="acceleration.*finite"):
            controller.report_applied(bad)
    with pytest.raises(ShapeError, match="acceleration"):
        controller.report_applied(np.zeros(3))
