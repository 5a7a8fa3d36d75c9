"""DCM-PI against the closed-form DCM response of the LIPM."""

import math

import numpy as np
import pytest

from udewalk.control import CONTROLLER_KINDS, ComController, DcmPiAxis, FeedbackGains
from udewalk.control.dcm_pi import DEFAULT_SATURATION_TOLERANCE
from udewalk.errors import InvalidParameterError
from udewalk.model import LipmParameters

PARAMS = LipmParameters(mass=30.0, com_height=0.7)
W = PARAMS.omega


def _lipm_tick(c, v, zmp, d, dt):
    """Exact LIPM over one tick, ZMP held, constant disturbance acceleration ``d``."""
    z = zmp - d / W**2  # c'' = w^2 (c - z) + d = w^2 (c - (z - d / w^2))
    ch, sh = math.cosh(W * dt), math.sinh(W * dt)
    return z + (c - z) * ch + v / W * sh, (c - z) * W * sh + v * ch


def _run(axis, c0, v0, d, t_end, dt, *, zmp_limit=math.inf, report=True, commands=None):
    """Regulate to rest at 0; returns t, DCM error, CoM, ZMP applied, integral per tick.

    ``commands``, a list, receives the commanded ZMP of every tick.
    """
    c, v = c0, v0
    out = []
    for k in range(int(round(t_end / dt))):
        cmd = axis.step(c, v, 0.0, 0.0, 0.0)
        zmp = c - cmd.acceleration / W**2
        applied = min(max(zmp, -zmp_limit), zmp_limit)
        if commands is not None:
            commands.append(zmp)
        if report:
            axis.report_applied(W**2 * (c - applied))
        out.append((k * dt, c + v / W, c, applied, axis.integral))
        c, v = _lipm_tick(c, v, applied, d, dt)
    return tuple(np.array(col) for col in zip(*out, strict=True))


@pytest.mark.parametrize("k_p", [1.5, 3.0, 8.0])
def test_proportional_dcm_error_decays_at_kp_minus_one_omega(k_p):
    """k_i = 0: e(t) = e0 exp(-(k_p - 1) omega t).

    Sampled with the ZMP held: e_{k+1} = e_k (k_p - (k_p - 1) e^{w dt}) exactly.
    """
    dt = 1e-3
    t, xi, *_ = _run(DcmPiAxis(W, k_p, 0.0, dt), 0.02, 0.05, 0.0, 1.0, dt)
    e0 = 0.02 + 0.05 / W
    ratio = k_p - (k_p - 1.0) * math.exp(W * dt)
    np.testing.assert_allclose(xi, e0 * ratio ** np.arange(t.size), rtol=1e-9, atol=1e-15)
    # Against the continuous law: the held ZMP lags by half a tick, a relative error
    # of about k_p omega dt / 2 on the decay.
    dt = 1e-4
    t, xi, *_ = _run(DcmPiAxis(W, k_p, 0.0, dt), 0.02, 0.05, 0.0, 1.0, dt)
    np.testing.assert_allclose(xi, e0 * np.exp(-(k_p - 1.0) * W * t), atol=k_p * W * dt * e0)


def test_constant_disturbance_leaves_offset_without_integral():
    """k_i = 0, from rest: e(t) = e_ss (1 - exp(-(k_p - 1) w t)), e_ss = d / (w^2 (k_p - 1))."""
    k_p, d, dt = 3.0, 0.8, 1e-4
    t, xi, c, zmp, _ = _run(DcmPiAxis(W, k_p, 0.0, dt), 0.0, 0.0, d, 4.0, dt)
    e_ss = d / (W**2 * (k_p - 1.0))
    expected = e_ss * (1.0 - np.exp(-(k_p - 1.0) * W * t))
    np.testing.assert_allclose(xi, expected, atol=2e-3 * e_ss)
    # The CoM follows the DCM (c' = w (xi - c)) to the same offset.
    np.testing.assert_allclose(c[-1], e_ss, rtol=1e-3)


def test_integral_rejects_constant_disturbance():
    """k_i > 0: e, c -> 0, integral -> d / (w^2 k_i), ZMP -> d / w^2."""
    k_p, k_i, d, dt = 4.0, 6.0, 0.8, 1e-4
    t, xi, c, zmp, integral = _run(DcmPiAxis(W, k_p, k_i, dt), 0.0, 0.0, d, 12.0, dt)
    np.testing.assert_allclose(integral[-1], d / (W**2 * k_i), rtol=1e-3)
    np.testing.assert_allclose(zmp[-1], d / W**2, rtol=1e-3)
    assert abs(xi[-1]) < 1e-5 and abs(c[-1]) < 1e-4
    # The transient: differentiating e' = -w (k_p - 1) e - w k_i integral + d / w gives
    # e'' + a e' + b e = 0 with e(0) = 0, e'(0) = d / w.
    a, b = W * (k_p - 1.0), W * k_i
    r1, r2 = np.roots([1.0, a, b])
    expected = np.real((d / W) * (np.exp(r1 * t) - np.exp(r2 * t)) / (r1 - r2))
    np.testing.assert_allclose(xi, expected, atol=2e-3 * np.max(np.abs(xi)))


def test_from_gains_dcm_error_obeys_eq9_polynomial():
    """k_p = 1 + k2 / w, k_i = k1 / w: a critically damped DCM error e0 (1 - w_n t) exp(-w_n t)."""
    gains = FeedbackGains.from_settling_time(0.5, 1.0)
    dt = 1e-4
    axis = DcmPiAxis.from_gains(gains, W, dt)
    np.testing.assert_allclose(
        [axis.dcm_gain, axis.integral_gain], [1 + gains.k2 / W, gains.k1 / W]
    )
    t, xi, *_ = _run(axis, 0.03, 0.0, 0.0, 1.5, dt)
    wn = gains.natural_frequency
    # e(0) = e0, e'(0) = -w (k_p - 1) e0 = -2 w_n e0 (the integral starts empty).
    np.testing.assert_allclose(xi, 0.03 * (1 - wn * t) * np.exp(-wn * t), atol=5e-3 * 0.03)


def test_anti_windup_stops_the_integral_while_saturated():
    """ZMP saturated at the edge: the integral does not grow; without reports it winds up."""
    k_p, k_i, dt, limit = 3.0, 5.0, 1e-3, 0.05
    # A disturbance beyond what the sole can hold: d / w^2 > limit, the DCM runs away.
    d = 1.5 * limit * W**2
    commands = []
    _, _, _, zmp, held = _run(
        DcmPiAxis(W, k_p, k_i, dt), 0.0, 0.0, d, 0.5, dt, zmp_limit=limit, commands=commands
    )
    *_, wound = _run(
        DcmPiAxis(W, k_p, k_i, dt), 0.0, 0.0, d, 0.5, dt, zmp_limit=limit, report=False
    )
    # Frozen from the first tick whose command passes the edge by more than the tolerance.
    excess = np.array(commands) - zmp
    saturated = np.flatnonzero(excess > DEFAULT_SATURATION_TOLERANCE)
    assert saturated.size > 0 and saturated[0] < zmp.size // 2
    assert np.all(excess[saturated[0] :] > DEFAULT_SATURATION_TOLERANCE)
    k_sat = int(saturated[0])
    np.testing.assert_allclose(held[k_sat:], held[k_sat - 1], rtol=0, atol=1e-15)
    assert wound[-1] > 10 * held[-1] > 0.0
    # Unsaturated (a disturbance the sole can hold) the reports change nothing.
    ok = _run(DcmPiAxis(W, k_p, k_i, dt), 0.0, 0.0, 0.3 * d, 3.0, dt, zmp_limit=limit)[-1]
    free = _run(DcmPiAxis(W, k_p, k_i, dt), 0.0, 0.0, 0.3 * d, 3.0, dt, report=False)[-1]
    np.testing.assert_allclose(ok, free, atol=1e-12)


def test_com_controller_creates_dcm_pi_on_both_axes():
    assert "dcm-pi" in CONTROLLER_KINDS
    ctrl = ComController.create("dcm-pi", PARAMS, settling_time=0.5)
    assert all(isinstance(a, DcmPiAxis) for a in ctrl.axes)
    # At rest on the reference the command is the reference ZMP: zero acceleration.
    cmd = ctrl.step([0.01, -0.02], [0.0, 0.0], [0.01, -0.02], [0.0, 0.0], [0.0, 0.0])
    np.testing.assert_allclose(cmd.acceleration, 0.0, atol=1e-12)
    np.testing.assert_allclose(cmd.zmp, [0.01, -0.02], atol=1e-12)
    np.testing.assert_allclose(cmd.d_hat, 0.0)
    # A DCM error of 1 cm ahead moves the ZMP k_p cm ahead of the reference ZMP.
    ctrl.reset()
    cmd = ctrl.step([0.01, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0])
    k_p, k_i = ctrl.axes[0].dcm_gain, ctrl.axes[0].integral_gain  # type: ignore[attr-defined]
    np.testing.assert_allclose(cmd.zmp[0], (k_p + k_i * ctrl.dt) * 0.01, rtol=1e-12)
    ctrl.report_applied([0.0, 0.0])


def test_dcm_pi_rejects_bad_gains():
    with pytest.raises(InvalidParameterError, match="dcm_gain"):
        DcmPiAxis(W, 1.0)
    with pytest.raises(InvalidParameterError, match="integral_gain"):
        DcmPiAxis(W, 2.0, -1.0)
    with pytest.raises(InvalidParameterError, match="omega"):
        DcmPiAxis(0.0, 2.0)
    with pytest.raises(InvalidParameterError, match="feedforward"):
        ComController.create("dcm-pi", PARAMS, feedforward="velocity")


def test_tick_mean_acceleration_reports_do_not_freeze_the_integral():
    """The kinematic walking loop reports a tick's mean acceleration (ZMP off by v dt / 2)."""
    k_p, k_i, dt, d = 3.0, 5.0, 1e-3, 0.5
    reported, silent = DcmPiAxis(W, k_p, k_i, dt), DcmPiAxis(W, k_p, k_i, dt)
    c, v = 0.0, 0.6  # fast: v dt / 2 = 0.3 mm, under the tolerance
    for _ in range(2000):
        cmd = reported.step(c, v, 0.0, 0.0, 0.0)
        silent.step(c, v, 0.0, 0.0, 0.0)
        c_next, v_next = _lipm_tick(c, v, c - cmd.acceleration / W**2, d, dt)
        reported.report_applied((v_next - v) / dt - d)  # the model part, without d
        c, v = c_next, v_next
    np.testing.assert_allclose(reported.integral, silent.integral, rtol=1e-12)
    np.testing.assert_allclose(reported.integral, d / (W**2 * k_i), rtol=0.05)
