"""The LIPM plant against the closed form, an ODE solver, and its ZMP clamp."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from udewalk.control import ComController
from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.model import LipmParameters
from udewalk.planning import SupportPolygon
from udewalk.plants.lipm_plant import LipmPlant
from udewalk.plants.push import Push, PushSchedule

PARAMS = LipmParameters(mass=30.0, com_height=0.7)
W = PARAMS.omega


def _sole(length=0.2, width=0.1) -> SupportPolygon:
    return SupportPolygon.of_feet([np.eye(4)], length, width)


def test_matches_the_closed_form_over_many_ticks():
    """Constant ZMP: c(t) = p + (c0 - p) cosh(wt) + v0/w sinh(wt), whatever dt."""
    c0, v0, p = np.array([0.02, -0.01]), np.array([-0.05, 0.08]), np.array([0.01, 0.0])
    for dt in (1e-3, 7e-3):
        plant = LipmPlant(PARAMS, c0, v0, dt=dt)
        n = int(round(1.4 / dt))
        for _ in range(n):
            plant.step(p)
        t = n * dt
        c = p + (c0 - p) * math.cosh(W * t) + v0 / W * math.sinh(W * t)
        v = (c0 - p) * W * math.sinh(W * t) + v0 * math.cosh(W * t)
        m = plant.measure_com()
        np.testing.assert_allclose(m.p_world_com[:2], c, rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(m.v_world_com[:2], v, rtol=1e-11, atol=1e-13)
        assert m.p_world_com[2] == PARAMS.com_height and m.v_world_com[2] == 0.0
        assert plant.t == pytest.approx(t, abs=1e-12)


def test_pushes_not_aligned_with_ticks_match_an_ode_solver():
    """A push starting and ending inside ticks, against RK45 at tight tolerance."""
    push = Push(np.array([12.0, -30.0, 5.0]), start=0.0123, duration=0.1337)
    dt, p = 2e-3, np.array([0.0, 0.01])
    plant = LipmPlant(PARAMS, [0.0, 0.0], dt=dt, pushes=PushSchedule((push,)))
    impulse = np.zeros(2)
    for _ in range(100):
        impulse += plant.step(p).push_acceleration * dt * PARAMS.mass

    def rhs(t, s):
        f = push.force_in_world[:2] if push.is_active(t) else np.zeros(2)
        return [*s[2:], *(W**2 * (s[:2] - p) + f / PARAMS.mass)]

    sol = solve_ivp(rhs, (0.0, 0.2), [0, 0, 0, 0], rtol=1e-11, atol=1e-13, max_step=1e-3)
    m = plant.measure_com()
    np.testing.assert_allclose(m.p_world_com[:2], sol.y[:2, -1], atol=1e-9)
    np.testing.assert_allclose(m.v_world_com[:2], sol.y[2:, -1], atol=1e-8)
    # The logged push acceleration integrates to the push's impulse (z is not modelled).
    np.testing.assert_allclose(impulse, push.force_in_world[:2] * push.duration, rtol=1e-12)


def test_applied_acceleration_is_the_tick_average_of_omega2_c_minus_p():
    """omega^2 (mean c - p), mean c from the integral of the closed form."""
    c0, v0, p, dt = np.array([0.03, 0.0]), np.array([0.1, -0.2]), np.array([0.0, 0.02]), 0.01
    force = np.array([20.0, 10.0, 0.0])
    plant = LipmPlant(PARAMS, c0, v0, dt=dt, pushes=PushSchedule((Push(force, 0.0, 1.0),)))
    step = plant.step(p)
    u = p - force[:2] / (PARAMS.mass * W**2)
    mean_c = (
        u + (c0 - u) * math.sinh(W * dt) / (W * dt) + v0 * (math.cosh(W * dt) - 1) / (W**2 * dt)
    )
    np.testing.assert_allclose(step.acceleration_applied, W**2 * (mean_c - p), rtol=1e-9)
    np.testing.assert_allclose(step.push_acceleration, force[:2] / PARAMS.mass, rtol=1e-12)


def test_zmp_outside_the_support_is_clamped_to_its_nearest_point():
    sole = _sole()
    clamped = LipmPlant(PARAMS, [0.0, 0.0], dt=1e-3, support=sole)
    direct = LipmPlant(PARAMS, [0.0, 0.0], dt=1e-3)
    step = clamped.step([0.3, 0.02])
    assert step.clamped
    np.testing.assert_allclose(step.zmp_applied, [0.1, 0.02])
    np.testing.assert_allclose(step.zmp_commanded, [0.3, 0.02])
    direct.step([0.1, 0.02])
    np.testing.assert_array_equal(
        clamped.measure_com().p_world_com, direct.measure_com().p_world_com
    )
    inside = clamped.step([0.05, -0.01])
    assert not inside.clamped
    np.testing.assert_array_equal(inside.zmp_applied, [0.05, -0.01])


def test_double_support_clamps_to_the_hull_of_both_soles():
    left, right = np.eye(4), np.eye(4)
    left[1, 3], right[1, 3] = 0.1, -0.1
    hull = SupportPolygon.of_feet([left, right], 0.2, 0.1)
    plant = LipmPlant(PARAMS, [0.0, 0.0], support=hull)
    between = plant.step([0.0, 0.0])  # between the feet: inside the hull
    assert not between.clamped
    beyond = plant.step([0.0, -0.4])
    np.testing.assert_allclose(beyond.zmp_applied, [0.0, -0.15])


def test_ude_estimate_is_exact_when_told_the_applied_acceleration():
    """UDE+SFC on the plant under a constant push, the ZMP saturated at the sole's
    edge: with the applied acceleration reported, d_hat converges to F/m exactly
    (no wind-up, no bias), as eq. (17) predicts for a constant d."""
    dt = 1e-3
    force = np.array([0.0, 60.0, 0.0])  # needs a ZMP 8.4 cm off: beyond the 5 cm half-width
    plant = LipmPlant(
        PARAMS, [0.0, 0.0], dt=dt, pushes=PushSchedule((Push(force, 0.0, 10.0),)), support=_sole()
    )
    ctrl = ComController.create("ude-sfc", PARAMS, settling_time=0.3, dt=dt)
    zero = np.zeros(2)
    clamped = 0
    for _ in range(300):
        m = plant.measure_com()
        cmd = ctrl.step(m.p_world_com[:2], m.v_world_com[:2], zero, zero, zero)
        step = plant.step(cmd.zmp)
        ctrl.report_applied(step.acceleration_applied)
        clamped += step.clamped
    assert clamped > 250  # saturated nearly throughout
    np.testing.assert_allclose(cmd.d_hat, force[:2] / PARAMS.mass, atol=1e-9)


def test_bad_input_raises():
    with pytest.raises(ShapeError):
        LipmPlant(PARAMS, [0.0, 0.0, 0.0, 0.0])
    with pytest.raises(InvalidParameterError, match="dt"):
        LipmPlant(PARAMS, [0.0, 0.0], dt=0.0)
    with pytest.raises(InvalidParameterError, match="p_world_zmp"):
        LipmPlant(PARAMS, [0.0, 0.0]).step([np.nan, 0.0])
