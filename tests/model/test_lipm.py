"""The 3D-LIPM: torque and ZMP forms, conversions, natural response."""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.model import Lipm, LipmParameters


def test_table1_defaults():
    p = LipmParameters()
    assert p.mass == 4.39964
    assert p.com_height == 0.35289
    np.testing.assert_allclose(p.omega, math.sqrt(9.81 / 0.35289), rtol=1e-15)
    np.testing.assert_allclose(p.b, 1 / (4.39964 * 0.35289), rtol=1e-15)


@pytest.mark.parametrize("name", ["mass", "com_height", "gravity"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf")])
def test_parameters_reject_bad_values(name, value):
    with pytest.raises(InvalidParameterError, match=name) as info:
        LipmParameters(**{name: value})
    assert info.value.name == name


def test_y_axis_sign_as_printed():
    """Eq. (2): a positive u_x accelerates +x; eq. (3): a positive u_y accelerates -y."""
    lipm = Lipm()
    b = lipm.params.b
    acc = lipm.acceleration_from_torque([0.0, 0.0], [1.0, 1.0])
    np.testing.assert_allclose(acc, [b, -b], rtol=1e-14)


def test_torque_and_zmp_forms_agree():
    rng = np.random.default_rng(0)
    lipm = Lipm(LipmParameters(mass=30.0, com_height=0.6))
    for _ in range(20):
        c, p = rng.normal(size=2) * 0.1, rng.normal(size=2) * 0.1
        u = lipm.torque_from_zmp(p)
        np.testing.assert_allclose(
            lipm.acceleration_from_torque(c, u), lipm.acceleration_from_zmp(c, p), atol=1e-12
        )
        np.testing.assert_allclose(lipm.zmp_from_torque(u), p, atol=1e-15)
        acc = rng.normal(size=2)
        np.testing.assert_allclose(
            lipm.acceleration_from_torque(c, lipm.torque_from_acceleration(c, acc)),
            acc,
            atol=1e-12,
        )
        np.testing.assert_allclose(
            lipm.acceleration_from_zmp(c, lipm.zmp_from_acceleration(c, acc)), acc, atol=1e-12
        )


def test_zmp_torque_is_weight_times_lever_arm():
    """u_x = -m g p_x: the ground reaction (m g) acting at the ZMP about the pivot."""
    lipm = Lipm()
    m, g = lipm.params.mass, lipm.params.gravity
    np.testing.assert_allclose(lipm.torque_from_zmp([0.02, 0.03]), [-m * g * 0.02, m * g * 0.03])


def test_natural_response_matches_matrix_exponential():
    lipm = Lipm()
    w2 = lipm.params.a
    A = np.array([[0.0, 1.0], [w2, 0.0]])
    t = np.linspace(0.0, 0.7, 15)
    state = lipm.natural_response([0.151, 0.05], [-0.467, 0.467], t)
    for i, (x0, v0) in enumerate([(0.151, -0.467), (0.05, 0.467)]):
        expected = np.array([expm(A * tj) @ [x0, v0] for tj in t])
        np.testing.assert_allclose(state.position[:, i], expected[:, 0], rtol=1e-12)
        np.testing.assert_allclose(state.velocity[:, i], expected[:, 1], rtol=1e-12)
    np.testing.assert_allclose(state.acceleration, w2 * state.position, rtol=1e-14)


def test_bad_arrays_are_named():
    lipm = Lipm()
    with pytest.raises(ShapeError, match=r"position.*expected shape \(2,\)"):
        lipm.acceleration_from_torque([0.0, 0.0, 0.0], [0.0, 0.0])
    with pytest.raises(InvalidParameterError, match="torque.*finite"):
        lipm.acceleration_from_torque([0.0, 0.0], [np.nan, 0.0])
    with pytest.raises(InvalidParameterError, match="torque=.ab.: must be an array"):
        lipm.zmp_from_torque("ab")
