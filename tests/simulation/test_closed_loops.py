"""The exact and sampled closed loops against independent integrations."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from udewalk.control import FeedbackGains, UdeSfcAxis
from udewalk.errors import InvalidParameterError
from udewalk.model import LipmParameters
from udewalk.simulation import DiscreteClosedLoop, ExactClosedLoop, SinusoidalDisturbance

PARAMS = LipmParameters()
TAU = 0.005
GAINS = FeedbackGains.from_settling_time(0.05, 1.0)


@pytest.mark.parametrize("axis", ["x", "y"])
def test_exact_loop_matches_eq21_in_torque_form(axis):
    """Integrate the plant (2) or (3) under the UDE+SFC torque law (21) with RK45."""
    a, b, k1, k2 = PARAMS.a, PARAMS.b, GAINS.k1, GAINS.k2
    sign = 1.0 if axis == "x" else -1.0  # eq. (3) has -b u_y
    d = (
        SinusoidalDisturbance.sine(200.0, 4.0)
        if axis == "x"
        else SinusoidalDisturbance.cosine(200.0, 4.0)
    )
    x0, v0 = (0.151, -0.467) if axis == "x" else (0.05, 0.467)
    w = PARAMS.omega

    def ref(t):
        return x0 * np.cosh(w * t) + v0 / w * np.sinh(w * t), x0 * w * np.sinh(
            w * t
        ) + v0 * np.cosh(w * t)

    def rhs(t, s):
        x, v, int_nu = s
        xr, vr = ref(t)
        nu = a * xr + k1 * (xr - x) + k2 * (vr - v)
        u_model = -a * x - v / TAU + nu + int_nu / TAU  # bracket of eq. (21)
        u = sign * u_model / b  # the torque of eq. (21), with the y-axis sign
        return [v, a * x + sign * b * u + float(d(t)), nu]

    t = np.linspace(0, 0.5, 201)
    sol = solve_ivp(rhs, (0, 0.5), [x0, v0, 0.0], t_eval=t, rtol=1e-11, atol=1e-13, method="DOP853")
    # Eq. (20) with the integral from 0 starts the estimate at x'(0) / tau.
    loop = ExactClosedLoop(PARAMS, GAINS, estimator=True, filter_time_constant=TAU)
    exact = loop.simulate(x0, v0, d, t, initial_estimate=v0 / TAU)
    np.testing.assert_allclose(exact.x, sol.y[0], atol=1e-9)
    np.testing.assert_allclose(exact.d_hat, (sol.y[1] - sol.y[2]) / TAU, atol=1e-5)


def test_sampled_loop_converges_to_exact_as_dt_shrinks():
    d = SinusoidalDisturbance.sine(200.0, 4.0)
    exact = ExactClosedLoop(PARAMS, GAINS, True, TAU)
    gaps = []
    for dt in (1e-3, 1e-4):
        n = round(0.5 / dt)
        disc = DiscreteClosedLoop(PARAMS, UdeSfcAxis(GAINS, TAU, dt)).simulate(0.151, -0.467, d, n)
        ref = exact.simulate(0.151, -0.467, d, disc.t)
        gaps.append(np.max(np.abs(disc.x - ref.x)))
    # First-order hold error: ten times smaller step, about ten times closer.
    assert gaps[1] < gaps[0] / 5
    assert gaps[1] < 1e-4


def test_bad_simulation_input():
    loop = ExactClosedLoop(PARAMS, GAINS, False)
    d = SinusoidalDisturbance.constant(1.0)
    with pytest.raises(InvalidParameterError, match="times"):
        loop.simulate(0.0, 0.0, d, [])
    with pytest.raises(InvalidParameterError, match="initial_position"):
        loop.simulate(float("nan"), 0.0, d, [0.0, 0.1])
    with pytest.raises(InvalidParameterError, match="n_samples"):
        DiscreteClosedLoop(PARAMS, UdeSfcAxis(GAINS)).simulate(0.0, 0.0, d, 0)
    with pytest.raises(InvalidParameterError, match="frequency"):
        SinusoidalDisturbance(1.0, -2.0)
