"""Gains from settling time and damping, and the closed-loop poles of eq. (31)."""

import math

import numpy as np
import pytest

from udewalk.control import FeedbackGains
from udewalk.errors import InvalidParameterError
from udewalk.model import LipmParameters
from udewalk.simulation import ExactClosedLoop, SinusoidalDisturbance


@pytest.mark.parametrize("settling_time", [0.01, 0.05, 0.3, 1.0])
@pytest.mark.parametrize("damping_ratio", [0.5, 0.7, 1.0, 1.5])
def test_gains_give_requested_damping_and_envelope(settling_time, damping_ratio):
    g = FeedbackGains.from_settling_time(settling_time, damping_ratio)
    np.testing.assert_allclose(g.damping_ratio, damping_ratio, rtol=1e-12)
    # The error envelope exp(-zeta omega_n t) is at e^-4 < 2 % at t = t_s.
    np.testing.assert_allclose(
        math.exp(-damping_ratio * g.natural_frequency * settling_time), math.exp(-4), rtol=1e-12
    )


def _paper_error_matrix(params, gains):
    """A_p - B_p K_p of eq. (27), built from eq. (23) and the K_p of eq. (25)."""
    a, b = params.a, params.b
    A_p = np.array([[0.0, 1.0], [a, 0.0]])
    B_p = np.array([[0.0], [b]])
    K_p = np.array([[(gains.k1 + a) / b, gains.k2 / b]])
    return A_p - B_p @ K_p


@pytest.mark.parametrize("settling_time,damping_ratio", [(0.01, 1.0), (0.05, 0.8), (0.4, 1.2)])
def test_closed_loop_poles_eq31(settling_time, damping_ratio):
    params = LipmParameters()
    gains = FeedbackGains.from_settling_time(settling_time, damping_ratio)
    tau = 0.005
    wn, z = gains.natural_frequency, damping_ratio
    expected_error_poles = np.roots([1.0, 2 * z * wn, wn * wn])
    # Eq. (31): |sI - (A_p - B_p K_p)| |s + 1/tau| = 0.
    poles = np.linalg.eigvals(_paper_error_matrix(params, gains))
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(expected_error_poles))
    # The implemented closed loop has those poles, -1/tau, and the exogenous ones
    # (reference +-omega, disturbance +-4j and 0) that the error dynamics do not see.
    loop = ExactClosedLoop(params, gains, estimator=True, filter_time_constant=tau)
    eig = np.linalg.eigvals(loop.system_matrix(SinusoidalDisturbance.sine(1.0, 4.0)))
    w = params.omega
    expected = np.concatenate([expected_error_poles, [-1 / tau, w, -w, 4j, -4j, 0.0]])
    for lam in expected:
        # A double pole (zeta = 1) is defective: its eigenvalues split by ~sqrt(eps).
        assert np.min(np.abs(eig - lam)) < 1e-5 * max(1.0, abs(lam)), (lam, eig)


@pytest.mark.parametrize("value", [0.0, -0.01, float("nan"), float("inf")])
def test_bad_settling_time_and_damping(value):
    with pytest.raises(InvalidParameterError, match="settling_time"):
        FeedbackGains.from_settling_time(value, 1.0)
    with pytest.raises(InvalidParameterError, match="damping_ratio"):
        FeedbackGains.from_settling_time(0.1, value)
