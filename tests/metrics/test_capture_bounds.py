"""Exact capture-point bounds against an integrated LIPM and static tipping."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from udewalk.errors import InvalidParameterError
from udewalk.metrics import (
    distance_to_edge,
    exact_push_bound,
    impulsive_push_bound,
    push_bounds,
)
from udewalk.planning import SupportPolygon

G = 9.81


def dcm_at_rest_after_push(
    m: float, z_c: float, d: float, force: float, duration: float, h: float
) -> float:
    """Integrate the pendulum, ZMP held at the edge e = 0, pushed at height h.

    Returns the capture point minus the edge at the push end. The equation of motion
    is the moment balance about the ZMP of a point mass at height z_c with the push at
    height h (gravity m g lever x - e, push lever h), not the bound's DCM form.
    """

    def rhs(t: float, s: np.ndarray) -> list[float]:
        x, xd = s
        push = force if t <= duration else 0.0
        return [xd, (m * G * x + h * push) / (m * z_c)]

    sol = solve_ivp(rhs, (0.0, duration), [-d, 0.0], rtol=1e-12, atol=1e-14)
    x, xd = sol.y[:, -1]
    return float(x + xd / math.sqrt(G / z_c))


@pytest.mark.parametrize(
    ("m", "z_c", "d", "T", "h"),
    [
        (90.3, 0.88, 0.1, 0.1, None),
        (90.3, 0.88, 0.1, 0.1, 1.02),
        (35.0, 0.68, 0.06, 0.3, 0.9),
        (10.0, 0.4, 0.03, 2.0, 0.3),
    ],
)
def test_exact_bound_puts_the_dcm_exactly_on_the_edge(
    m: float, z_c: float, d: float, T: float, h: float | None
) -> None:
    F = exact_push_bound(m, z_c, d, T, h)
    height = z_c if h is None else h
    assert dcm_at_rest_after_push(m, z_c, d, F, T, height) == pytest.approx(0.0, abs=1e-9)
    # Just below the bound the DCM ends inside (captured), just above it outside.
    assert dcm_at_rest_after_push(m, z_c, d, 0.999 * F, T, height) < -1e-6 * d
    assert dcm_at_rest_after_push(m, z_c, d, 1.001 * F, T, height) > 1e-6 * d


def test_exact_bound_closed_form_and_limits() -> None:
    m, z_c, d = 90.3, 0.88, 0.1
    omega = math.sqrt(G / z_c)
    T = 0.1
    exact = exact_push_bound(m, z_c, d, T)
    assert exact == pytest.approx(m * omega**2 * d / (1 - math.exp(-omega * T)), rel=1e-12)
    impulsive = impulsive_push_bound(m, z_c, d, T)
    assert impulsive == pytest.approx(m * omega * d / T, rel=1e-12)
    # +18 % at omega T ~ 0.33 (Talos, 0.1 s), as issue 7 states.
    assert exact / impulsive == pytest.approx(1.18, abs=0.01)
    # Short push: the impulsive limit; long push: static tipping F h = m g d.
    assert exact_push_bound(m, z_c, d, 1e-6) == pytest.approx(
        impulsive_push_bound(m, z_c, d, 1e-6), rel=1e-5
    )
    assert exact_push_bound(m, z_c, d, 50.0, push_height=1.02) == pytest.approx(
        m * G * d / 1.02, rel=1e-9
    )
    # A push higher than the CoM is weaker by z_c / h (-14 % for Talos' trunk).
    assert exact_push_bound(m, z_c, d, T, 1.02) / exact == pytest.approx(0.88 / 1.02)
    assert exact_push_bound(m, z_c, -0.01, T) == 0.0


def sole(x: float, y: float) -> np.ndarray:
    T = np.eye(4)
    T[:2, 3] = (x, y)
    return T


def test_distance_to_edge_of_double_and_single_support() -> None:
    both = SupportPolygon.of_feet([sole(0, 0.1), sole(0, -0.1)], 0.2, 0.1)
    assert distance_to_edge(both, [0.0, 0.0], [1.0, 0.0]) == pytest.approx(0.1)
    assert distance_to_edge(both, [0.0, 0.0], [0.0, 1.0]) == pytest.approx(0.15)
    assert distance_to_edge(both, [0.02, 0.0], [-1.0, 0.0]) == pytest.approx(0.12)
    # Diagonal: the corner region of a rectangle x<=0.1, y<=0.15 hit at x = 0.1 first.
    u = np.array([1.0, 1.0]) / math.sqrt(2)
    assert distance_to_edge(both, [0.0, 0.0], u) == pytest.approx(0.1 * math.sqrt(2))
    left = SupportPolygon.of_feet([sole(0, 0.1)], 0.2, 0.1)
    assert distance_to_edge(left, [0.0, 0.0], [0.0, 1.0]) == pytest.approx(-0.05)


def test_push_bounds_walking_measures_from_the_moving_capture_point() -> None:
    stance = SupportPolygon.of_feet([sole(0, 0)], 0.2, 0.1)
    z_c = 0.8
    omega = math.sqrt(G / z_c)
    # CoM at the sole centre moving forward at 0.2 m/s: DCM 0.2 / omega ahead.
    walk = push_bounds(
        mass=30.0,
        p_world_com=[0.0, 0.0, z_c],
        v_world_com=[0.2, 0.0, 0.0],
        polygon=stance,
        direction_deg=0.0,
        duration=0.1,
        support="single",
    )
    assert walk.edge_distance == pytest.approx(0.1 - 0.2 / omega)
    assert walk.exact == pytest.approx(exact_push_bound(30.0, z_c, 0.1 - 0.2 / omega, 0.1))
    backward = push_bounds(
        mass=30.0,
        p_world_com=[0.0, 0.0, z_c],
        v_world_com=[0.2, 0.0, 0.0],
        polygon=stance,
        direction_deg=180.0,
        duration=0.1,
        push_height=1.0,
    )
    assert backward.edge_distance == pytest.approx(0.1 + 0.2 / omega)
    assert backward.exact == pytest.approx(backward.exact_at_com * z_c / 1.0)
    assert backward.impulsive == pytest.approx(30.0 * omega * backward.edge_distance / 0.1)


def test_walking_bounds_in_single_support_measure_from_the_planned_zmp() -> None:
    """Mid single support the planned capture point may lie outside a narrow stance
    sole (G1's, 5 cm wide; the next step catches it). The ankle's room is from the
    planned ZMP to the edge: the capture point's deviation from its plan grows like
    the pendulum's about that ZMP, so the bound puts it exactly on the edge."""
    from types import SimpleNamespace

    from udewalk.metrics import walking_push_bounds

    z_c, m, T = 0.67, 33.0, 0.1
    stance = SupportPolygon.of_feet([sole(0, 0)], 0.17, 0.05)
    phase = SimpleNamespace(
        is_double=False, polygon=stance, footsteps=[SimpleNamespace(T_world_sole=sole(0, 0))]
    )
    sample = SimpleNamespace(
        p_world_com=np.array([0.0, 0.03, z_c]),
        v_world_com=np.array([0.3, 0.1, 0.0]),  # capture point ~4 cm outside the sole
        p_world_zmp=np.array([0.01, 0.005]),
        phase=phase,
    )
    reference = SimpleNamespace(sample=lambda t: sample)
    forward = walking_push_bounds(reference, m, 1.0, 0.0, T)
    assert forward.support == "single"
    assert forward.edge_distance == pytest.approx(0.085 - 0.01)
    assert dcm_at_rest_after_push(m, z_c, 0.075, forward.exact, T, z_c) == pytest.approx(
        0.0, abs=1e-9
    )
    left = walking_push_bounds(reference, m, 1.0, 90.0, T)
    assert left.edge_distance == pytest.approx(0.025 - 0.005)
    assert left.exact > 0.0


def test_stepping_bound_hand_derived_case() -> None:
    """g = z_c = 1 (omega = 1), m = 1, T = ln 2, the ZMP at -0.05 until touchdown
    at ln 4 from xi0 = 0: without the push xi(ln 4) = -0.05 + 0.05 * 4 = 0.15; the push
    adds F (e^T - 1) e^(ln 4 - T) = 2 F; a limit of 0.45 gives F = 0.15 N."""
    from udewalk.metrics.capture_bounds import ZmpHold, stepping_push_bound

    force = stepping_push_bound(
        1.0, 1.0, math.log(2.0), [ZmpHold(math.log(4.0), -0.05)], 0.45, gravity=1.0
    )
    assert force == pytest.approx(0.15, rel=1e-12)
    # A push at twice the CoM height acts twice as hard.
    force2 = stepping_push_bound(
        1.0,
        1.0,
        math.log(2.0),
        [ZmpHold(math.log(4.0), -0.05)],
        0.45,
        push_height=2.0,
        gravity=1.0,
    )
    assert force2 == pytest.approx(0.075, rel=1e-12)


def test_stepping_bound_with_one_hold_at_the_edge_is_the_ankle_bound() -> None:
    from udewalk.metrics.capture_bounds import ZmpHold, stepping_push_bound

    m, z_c, d, T = 90.3, 0.88, 0.12, 0.1
    for t_n in (0.1, 0.4, 2.0):
        force = stepping_push_bound(m, z_c, T, [ZmpHold(t_n, d)], d, push_height=1.02)
        assert force == pytest.approx(exact_push_bound(m, z_c, d, T, 1.02), rel=1e-9)
    with pytest.raises(InvalidParameterError, match="before the push ends"):
        stepping_push_bound(m, z_c, 0.2, [ZmpHold(0.1, d)], d)
    with pytest.raises(InvalidParameterError, match="increase"):
        stepping_push_bound(m, z_c, T, [ZmpHold(0.3, d), ZmpHold(0.2, d)], d)


def test_lateral_one_step_bound_against_an_integrated_lipm() -> None:
    """The one-step bound puts the integrated pendulum's capture point exactly on
    the landed sole's outer edge at touchdown (ZMP on the near sole's outer edge
    until lift-off, then on the stance sole's inner edge)."""
    from udewalk.metrics.capture_bounds import lateral_step_push_bounds

    m, z_c, T, h = 90.0, 0.88, 0.1, 1.0
    s, w, W, t_l, T_s = 0.17, 0.134, 0.47, 0.05, 0.3
    bounds = lateral_step_push_bounds(
        mass=m,
        com_height=z_c,
        duration=T,
        feet_spacing=s,
        foot_width=w,
        max_width=W,
        min_width=s,
        swing_time=T_s,
        lift_off_time=t_l,
        push_height=h,
    )
    omega = math.sqrt(G / z_c)

    def xi_at_touchdown(force: float) -> float:
        def rhs(t: float, x: np.ndarray) -> list[float]:
            p = s / 2 + w / 2 if t < t_l else -s / 2 + w / 2
            push = force if t <= T else 0.0
            return [x[1], (m * G * (x[0] - p) + h * push) / (m * z_c)]

        sol = solve_ivp(rhs, (0.0, t_l + T_s), [0.0, 0.0], rtol=1e-11, atol=1e-13, max_step=1e-3)
        return float(sol.y[0, -1] + sol.y[1, -1] / omega)

    edge = -s / 2 + W + w / 2
    assert xi_at_touchdown(bounds.one_step) == pytest.approx(edge, abs=2e-6)
    assert xi_at_touchdown(1.01 * bounds.one_step) > edge
    # The ankle bound is the module's exact bound; two steps with the far foot
    # stepping in to the same spacing hold less (a swing lost to no gain in reach).
    assert bounds.ankle == pytest.approx(exact_push_bound(m, z_c, s / 2 + w / 2, T, h))
    assert bounds.two_steps < bounds.one_step
    assert bounds.best == max(bounds.ankle, bounds.one_step)
