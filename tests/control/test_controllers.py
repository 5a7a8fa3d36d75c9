"""SFC and UDE+SFC against closed-form responses."""

import math

import numpy as np
import pytest

from udewalk.control import ComController, FeedbackGains, SfcAxis, UdeSfcAxis
from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.model import Lipm, LipmParameters
from udewalk.simulation import DiscreteClosedLoop, ExactClosedLoop, SinusoidalDisturbance

PARAMS = LipmParameters()
GAINS = FeedbackGains.from_settling_time(0.2, 0.7)
TAU = 0.02


def _last_period_amplitude(traj, signal, w):
    period = 2 * math.pi / w
    tail = traj.t >= traj.t[-1] - period
    return float(np.max(np.abs(signal[tail])))


def test_sfc_sinusoid_steady_state_amplitude():
    """e'' + k2 e' + k1 e = -d, so |e| = A / |k1 - w^2 + j k2 w| in steady state."""
    A, w = 1.5, 10.0
    d = SinusoidalDisturbance.sine(A, w)
    t = np.arange(0, 3.0, 1e-3)
    expected = A / abs(GAINS.k1 - w * w + 1j * GAINS.k2 * w)
    exact = ExactClosedLoop(PARAMS, GAINS, estimator=False).simulate(0.0, 0.0, d, t)
    np.testing.assert_allclose(_last_period_amplitude(exact, exact.error, w), expected, rtol=1e-3)
    disc = DiscreteClosedLoop(PARAMS, SfcAxis(GAINS, 1e-3)).simulate(0.0, 0.0, d, t.size)
    np.testing.assert_allclose(_last_period_amplitude(disc, disc.error, w), expected, rtol=0.02)


def test_ude_estimate_is_first_order_filter_of_disturbance():
    """d_hat = d / (1 + tau s): closed form for d = A sin(w t) from rest."""
    A, w = 2.0, 15.0
    d = SinusoidalDisturbance.sine(A, w)
    t = np.arange(0, 1.0, 1e-3)
    tw = TAU * w
    expected = A / (1 + tw**2) * (np.sin(w * t) - tw * np.cos(w * t) + tw * np.exp(-t / TAU))
    loop = ExactClosedLoop(PARAMS, GAINS, estimator=True, filter_time_constant=TAU)
    exact = loop.simulate(0.0, 0.0, d, t)
    np.testing.assert_allclose(exact.d_hat, expected, atol=1e-9 * A)
    # Steady-state estimation error amplitude |1 - G(jw)| A = A tau w / sqrt(1 + (tau w)^2).
    err_amp = A * tw / math.sqrt(1 + tw**2)
    np.testing.assert_allclose(
        _last_period_amplitude(exact, exact.d - exact.d_hat, w), err_amp, rtol=1e-3
    )
    # The 1 kHz estimator measures the disturbance averaged over the last tick and
    # filters it exactly: it may differ from the continuous one by at most the
    # disturbance's change over one tick, A w dt.
    dt = 1e-3
    disc = DiscreteClosedLoop(PARAMS, UdeSfcAxis(GAINS, TAU, dt)).simulate(0.0, 0.0, d, t.size)
    disc_amp = _last_period_amplitude(disc, disc.d - disc.d_hat, w)
    assert abs(disc_amp - err_amp) < A * w * dt


@pytest.mark.parametrize("d0", [-3.0, 5.0])
def test_constant_disturbance_rejected_by_ude_not_by_sfc(d0):
    d = SinusoidalDisturbance.constant(d0)
    t = np.arange(0, 4.0, 1e-3)
    sfc = ExactClosedLoop(PARAMS, GAINS, estimator=False).simulate(0.0, 0.0, d, t)
    ude = ExactClosedLoop(PARAMS, GAINS, True, TAU).simulate(0.0, 0.0, d, t)
    np.testing.assert_allclose(sfc.error[-1], -d0 / GAINS.k1, rtol=1e-6)
    assert abs(ude.error[-1]) < 1e-9
    np.testing.assert_allclose(ude.d_hat[-1], d0, rtol=1e-9)
    n = t.size
    sfc_d = DiscreteClosedLoop(PARAMS, SfcAxis(GAINS, 1e-3)).simulate(0.0, 0.0, d, n)
    ude_d = DiscreteClosedLoop(PARAMS, UdeSfcAxis(GAINS, TAU, 1e-3)).simulate(0.0, 0.0, d, n)
    np.testing.assert_allclose(sfc_d.error[-1], -d0 / GAINS.k1, rtol=1e-6)
    # The sampled loop holds the ZMP while the pendulum moves, a model error the
    # UDE absorbs: what is left is far below the SFC's offset.
    assert abs(ude_d.error[-1]) < 1e-6 * abs(d0 / GAINS.k1)


def _saturated_run(report: bool, d: float = 3.0, a_max: float = 2.0, n: int = 3000):
    """A plant that can only produce |a| <= a_max, with a constant disturbance."""
    dt = 1e-3
    axis = UdeSfcAxis(GAINS, TAU, dt)
    x = v = 0.0
    for _ in range(n):
        cmd = axis.step(x, v, 0.0, 0.0, 0.0)
        a_applied = float(np.clip(cmd.acceleration, -a_max, a_max))
        if report:
            axis.report_applied(a_applied)
        acc = a_applied + d
        x, v = x + v * dt + 0.5 * acc * dt * dt, v + acc * dt
    return axis.d_hat


def test_reporting_applied_acceleration_prevents_windup():
    """Saturated by 1 m/s^2: told what was applied, the UDE still sees d = 3."""
    assert abs(_saturated_run(report=True) - 3.0) < 1e-6
    # Told nothing, it attributes the unrealized command to the disturbance.
    assert abs(_saturated_run(report=False) - 3.0) > 1.0


def test_torque_and_zmp_outputs_reproduce_commanded_acceleration():
    ctrl = ComController.create("ude-sfc", PARAMS, settling_time=0.3)
    lipm = Lipm(PARAMS)
    rng = np.random.default_rng(1)
    for _ in range(10):
        c, v, pivot = rng.normal(size=2) * 0.05, rng.normal(size=2) * 0.2, rng.normal(size=2) * 0.1
        cmd = ctrl.step(c, v, c + 0.01, v, [0.1, -0.2], pivot=pivot)
        np.testing.assert_allclose(
            lipm.acceleration_from_torque(c - pivot, cmd.ankle_torque), cmd.acceleration, atol=1e-10
        )
        np.testing.assert_allclose(
            lipm.acceleration_from_zmp(c, cmd.zmp), cmd.acceleration, atol=1e-10
        )


def test_reset_repeats_the_run():
    ctrl = ComController.create("ude-sfc", PARAMS)
    seq = [(np.array([0.01 * k, 0.0]), np.array([0.1, 0.02 * k])) for k in range(5)]
    first = [ctrl.step(c, v, [0, 0], [0, 0], [0, 0]).acceleration for c, v in seq]
    ctrl.reset()
    second = [ctrl.step(c, v, [0, 0], [0, 0], [0, 0]).acceleration for c, v in seq]
    np.testing.assert_array_equal(first, second)


def test_bad_input_names_the_parameter():
    ctrl = ComController.create("sfc", PARAMS)
    z = np.zeros(2)
    with pytest.raises(InvalidParameterError, match="p_com.*finite"):
        ctrl.step([np.nan, 0.0], z, z, z, z)
    with pytest.raises(InvalidParameterError, match="v_ref"):
        ctrl.step(z, z, z, [np.inf, 0.0], z)
    with pytest.raises(ShapeError, match=r"v_com.*\(3,\).*expected shape \(2,\)"):
        ctrl.step(z, np.zeros(3), z, z, z)
    with pytest.raises(InvalidParameterError, match="kind='pid'"):
        ComController.create("pid", PARAMS)
    with pytest.raises(InvalidParameterError, match="filter_time_constant"):
        ComController.create("ude-sfc", PARAMS, filter_time_constant=0.0)
    with pytest.raises(InvalidParameterError, match="dt"):
        ComController.create("ude-sfc", PARAMS, dt=-1e-3)
    with pytest.raises(InvalidParameterError, match="feedforward"):
        SfcAxis(GAINS, 1e-3, "jerk")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="x="):
        SfcAxis(GAINS).step(float("nan"), 0.0, 0.0, 0.0, 0.0)
