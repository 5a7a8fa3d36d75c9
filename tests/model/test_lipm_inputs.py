"""The LIPM refuses what it cannot compute, at once and with the package's error."""

from __future__ import annotations

import math

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.model import Lipm, LipmParameters


def test_natural_response_grows_as_cosh_then_refuses_overflow() -> None:
    lipm = Lipm()
    w = lipm.params.omega
    state = lipm.natural_response([0.01, 0.0], [0.0, 0.0], 100.0)  # e^527: still a float
    np.testing.assert_allclose(state.position, [0.01 * math.cosh(w * 100.0), 0.0], rtol=1e-12)
    with pytest.raises(InvalidParameterError, match=r"^t=1000000.0: .*overflows a float"):
        lipm.natural_response([0.01, 0.0], [0.0, 0.0], 1e6)
    with pytest.raises(InvalidParameterError, match="overflows"):
        lipm.natural_response([0.0, 0.0], [0.0, 1e-3], [0.0, 1.0, 1e6])


def test_natural_response_at_rest_on_the_pivot_stays_zero_at_any_time() -> None:
    state = Lipm().natural_response([0.0, 0.0], [0.0, 0.0], [0.0, 1e6])
    assert np.all(state.position == 0.0) and np.all(state.velocity == 0.0)


def test_lipm_refuses_parameters_of_the_wrong_type() -> None:
    with pytest.raises(InvalidParameterError, match="params='x': must be LipmParameters"):
        Lipm("x")  # type: ignore[arg-type]


def test_parameters_whose_input_gain_is_not_a_number_are_refused() -> None:
    with pytest.raises(InvalidParameterError, match=r"b = 1/\(m z_c\)"):
        LipmParameters(mass=1e-300, com_height=1e-300)
    with pytest.raises(InvalidParameterError, match="g / z_c"):
        LipmParameters(mass=1e300, com_height=1e-320)
    tiny = LipmParameters(mass=1e-150, com_height=1e-150)  # m z_c = 1e-300 still works
    assert tiny.b == pytest.approx(1e300)
