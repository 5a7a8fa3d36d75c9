"""The step adjuster against the LIPM: an impulse, a sustained force, the reach limits.

The LIPM ``c'' = omega^2 (c - p) + d`` is integrated here with RK4 (independent of
the adjuster's closed form); the ZMP is held at the stance sole until touchdown and
at the landed sole afterwards.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.planning import step_adjuster
from udewalk.planning.step_adjuster import StepAdjuster, StepAdjusterConfig

Z_C = 0.88
OMEGA = math.sqrt(9.81 / Z_C)
MASS = 90.0
FOOT_LENGTH, FOOT_WIDTH = 0.2, 0.12
#: Landing point within 1 mm of the analytic capture point (the QP's own tolerance is
#: ~1e-6 m; the timing weight is what may move it).
TOLERANCE = 1e-3


def _adjuster(max_step_length: float = 0.35, **changes: object) -> StepAdjuster:
    # These cases hold the ZMP at the landed sole after touchdown (the LIPM below): the
    # reference's convergence to the feet's midpoint with a ratio near 0, so no step
    # lands outboard of its capture point (tests/planning/test_touchdown_aim.py).
    changes.setdefault("dcm_convergence_ratio", 0.01)
    config = StepAdjusterConfig.for_robot(max_step_length, FOOT_WIDTH, 0.2, **changes)
    return StepAdjuster(OMEGA, config, FOOT_LENGTH, FOOT_WIDTH)


def _lipm(c0, v0, p_of_t, d, duration, h=1e-4):
    """RK4 of the LIPM; returns c, v at ``duration``."""
    c, v = np.array(c0, float), np.array(v0, float)
    t = 0.0
    w2 = OMEGA**2
    n = int(round(duration / h))
    for _ in range(n):
        p = p_of_t(t)

        def f(c_, v_, p=p):
            return v_, w2 * (c_ - p) + d

        k1c, k1v = f(c, v)
        k2c, k2v = f(c + h / 2 * k1c, v + h / 2 * k1v)
        k3c, k3v = f(c + h / 2 * k2c, v + h / 2 * k2v)
        k4c, k4v = f(c + h * k3c, v + h * k3v)
        c = c + h / 6 * (k1c + 2 * k2c + 2 * k3c + k4c)
        v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        t += h
    return c, v


def _stance(y: float) -> np.ndarray:
    T = np.eye(4)
    T[1, 3] = y
    return T


def test_impulse_lands_on_the_analytic_capture_point() -> None:
    """After an impulse ``J`` the CoM moves at ``J / m``; the step lands on
    ``p + (xi0 - p) e^{omega T}`` and the LIPM then comes to rest over it."""
    adjuster = _adjuster(use_d_hat=False)
    stance = _stance(-0.1)  # right foot stance, left foot swings
    c0 = np.array([0.0, -0.05])
    v0 = np.array([25.0, 8.0]) / MASS  # impulse 25 N s forward, 8 N s left
    xi0 = adjuster.effective_dcm(c0, v0, np.zeros(2))
    T = 0.4
    nominal = np.array([0.0, 0.1])
    step = adjuster.adjust(0.0, xi0, stance, "left", nominal, T, (T, T))
    p = stance[:2, 3]
    analytic = p + (c0 + v0 / OMEGA - p) * math.exp(OMEGA * T)
    assert step.status == "optimal"
    assert step.t_touchdown == pytest.approx(T)
    np.testing.assert_allclose(step.p_world_landing, analytic, atol=TOLERANCE)
    assert step.captured and not step.clamped
    # Independent check: integrate to touchdown with the ZMP on the stance sole, then
    # with the ZMP on the new sole: the capture point stays on the sole, the CoM stops.
    c, v = _lipm(c0, v0, lambda t: p, np.zeros(2), T)
    np.testing.assert_allclose(c + v / OMEGA, step.p_world_landing, atol=TOLERANCE)
    c, v = _lipm(c, v, lambda t: step.p_world_landing, np.zeros(2), 1.5)
    assert np.linalg.norm(v) < 0.02
    assert np.linalg.norm(c - step.p_world_landing) < 0.01


def test_sustained_force_shifts_the_step_by_the_analytic_amount() -> None:
    """A force ``F`` held through the step moves the capture point at touchdown by
    ``F / (m omega^2) (sigma - 1)`` and the rest CoM by ``-F / (m omega^2)``: the step
    lands ``F / (m omega^2) sigma`` farther; without d_hat it does not move."""
    force = np.array([0.0, 60.0])
    d = force / MASS
    stance = _stance(-0.1)
    c0, v0 = np.array([0.0, -0.06]), np.array([0.05, 0.12])
    T = 0.4
    sigma = math.exp(OMEGA * T)
    steps = {}
    for use in (True, False):
        adjuster = _adjuster(use_d_hat=use)
        xi_e = adjuster.effective_dcm(c0, v0, d)
        steps[use] = adjuster.adjust(0.0, xi_e, stance, "left", [0.0, 0.1], T, (T, T))
    shift = steps[True].p_world_landing - steps[False].p_world_landing
    np.testing.assert_allclose(shift, d / OMEGA**2 * sigma, atol=TOLERANCE)
    # With the force on through touchdown and after, the LIPM comes to rest over the
    # step that used d_hat (CoM leaning d / omega^2 against the force), and does not
    # over the one that did not.
    p = stance[:2, 3]
    for use, expect_rest in ((True, True), (False, False)):
        u = steps[use].p_world_landing
        c, v = _lipm(c0, v0, lambda t: p, d, T)
        c, v = _lipm(c, v, lambda t, u=u: u, d, 1.5)
        at_rest = np.linalg.norm(v) < 0.02 and np.linalg.norm(c - (u - d / OMEGA**2)) < 0.01
        assert at_rest == expect_rest


def test_a_step_beyond_the_reach_is_clamped_and_recorded() -> None:
    adjuster = _adjuster(use_d_hat=False, max_step_length=0.3)
    stance = _stance(-0.1)
    xi0 = np.array([0.4, -0.05])  # far ahead: the capture step is ~1 m
    step = adjuster.adjust(0.0, xi0, stance, "left", [0.0, 0.1], 0.4, (0.25, 0.7))
    assert step.status == "optimal"
    assert step.clamped and not step.captured
    assert step.p_world_landing[0] == pytest.approx(0.3, abs=1e-5)
    # The timing is at its shortest limit (the capture point runs away: land early).
    assert step.timing_clamped
    assert step.t_touchdown == pytest.approx(0.25, abs=1e-4)


def test_no_crossing_the_lateral_reach_holds() -> None:
    """A push toward the stance side cannot make the swing foot cross over."""
    adjuster = _adjuster(use_d_hat=False)
    stance = _stance(-0.1)
    xi0 = np.array([0.0, -0.2])  # capture point beyond the right (stance) foot
    step = adjuster.adjust(0.0, xi0, stance, "left", [0.0, 0.1], 0.4, (0.25, 0.7))
    assert step.clamped and not step.captured
    lateral = step.p_world_landing[1] - stance[1, 3]
    assert lateral == pytest.approx(adjuster.config.min_width, abs=1e-5)


def test_trigger_compares_with_the_nominal_capture_point() -> None:
    adjuster = _adjuster()
    R = np.eye(4)
    half = adjuster.capture_region()
    assert not adjuster.needs_step([0.1 + 0.9 * half[0], 0.0], [0.1, 0.0], R)
    assert adjuster.needs_step([0.1, 1.1 * half[1]], [0.1, 0.0], R)


def test_config_rejects_inconsistent_limits() -> None:
    with pytest.raises(InvalidParameterError):
        StepAdjusterConfig(min_width=0.3, max_width=0.2)
    with pytest.raises(InvalidParameterError):
        StepAdjusterConfig(step_duration=0.9, max_step_duration=0.7)


def test_ankle_zmp_is_the_nearest_point_of_the_sole_less_the_margin() -> None:
    adjuster = _adjuster(zmp_margin=0.03)
    T = np.eye(4)
    T[:2, 3] = (0.1, -0.1)
    c, s = math.cos(0.3), math.sin(0.3)
    T[:2, :2] = [[c, -s], [s, c]]
    half = np.array([FOOT_LENGTH / 2 - 0.03, FOOT_WIDTH / 2 - 0.03])
    # Far ahead and to the left in the sole's axes: the front-left corner of the room.
    xi = T[:2, 3] + T[:2, :2] @ np.array([0.5, 0.2])
    np.testing.assert_allclose(adjuster.ankle_zmp(xi, T), T[:2, 3] + T[:2, :2] @ half, atol=1e-12)
    # Inside the room: the capture point itself (the ankle holds it still).
    inside = T[:2, 3] + T[:2, :2] @ np.array([0.02, -0.01])
    np.testing.assert_allclose(adjuster.ankle_zmp(inside, T), inside, atol=1e-12)


def test_the_ankle_zmp_shortens_the_step_by_the_analytic_amount() -> None:
    """With the ZMP held at ``z`` on the stance sole the capture point at touchdown
    is ``z + (xi0 - z) e^{omega T}`` (checked by integrating the LIPM with the ZMP
    held at ``z``): the step is shorter than with the ZMP at the sole centre by
    ``(z - p)(sigma - 1)``."""
    adjuster = _adjuster(use_d_hat=False)
    stance = _stance(-0.1)
    c0, v0 = np.array([0.02, 0.0]), np.array([0.3, 0.1])
    xi0 = adjuster.effective_dcm(c0, v0, np.zeros(2))
    T = 0.3
    z = adjuster.ankle_zmp(xi0, stance)
    assert z[0] == pytest.approx(FOOT_LENGTH / 2 - adjuster.config.zmp_margin)
    centre = adjuster.adjust(0.0, xi0, stance, "left", [0.0, 0.1], T, (T, T))
    ankle = adjuster.adjust(0.0, xi0, stance, "left", [0.0, 0.1], T, (T, T), p_world_zmp=z)
    assert ankle.status == centre.status == "optimal"
    assert ankle.captured and not ankle.clamped and not centre.clamped
    sigma = math.exp(OMEGA * T)
    np.testing.assert_allclose(ankle.p_world_landing, z + (xi0 - z) * sigma, atol=TOLERANCE)
    shortening = centre.p_world_landing - ankle.p_world_landing
    np.testing.assert_allclose(shortening, (z - stance[:2, 3]) * (sigma - 1.0), atol=TOLERANCE)
    c, v = _lipm(c0, v0, lambda t: z, np.zeros(2), T)
    np.testing.assert_allclose(c + v / OMEGA, ankle.p_world_landing, atol=TOLERANCE)


def test_standing_trigger_fires_within_the_margin_of_the_edge() -> None:
    from udewalk.planning.support_polygon import SupportPolygon

    adjuster = _adjuster(standing_trigger_margin=0.02)
    polygon = SupportPolygon.of_feet([_stance(0.1), _stance(-0.1)], FOOT_LENGTH, FOOT_WIDTH)
    front = FOOT_LENGTH / 2
    assert not adjuster.standing_needs_step([front - 0.03, 0.0], polygon)
    assert adjuster.standing_needs_step([front - 0.01, 0.0], polygon)
    assert adjuster.standing_needs_step([front + 0.05, 0.0], polygon)
    # After a recovery step the capture point rests near the edge by design.
    assert not adjuster.standing_needs_step([front - 0.01, 0.0], polygon, outside_only=True)
    assert adjuster.standing_needs_step([front + 0.01, 0.0], polygon, outside_only=True)


def test_min_width_from_the_leg_gap() -> None:
    """The legs 5 cm apart at a 0.2 m spacing: the soles may come 4 cm closer (1 cm
    clearance kept); legs closer than the clearance: no inward step at all; a gap so
    large that the soles would overlap: the soles' own 2 cm gap bounds it."""
    from udewalk.planning.step_adjuster import LEG_GAP_CLEARANCE

    spacing = 0.2
    wide = StepAdjusterConfig.for_robot(0.3, FOOT_WIDTH, spacing, leg_gap=0.05)
    assert wide.min_width == pytest.approx(spacing - (0.05 - LEG_GAP_CLEARANCE))
    touching = StepAdjusterConfig.for_robot(0.3, FOOT_WIDTH, spacing, leg_gap=0.005)
    assert touching.min_width == pytest.approx(spacing)
    far = StepAdjusterConfig.for_robot(0.3, FOOT_WIDTH, spacing, leg_gap=0.5)
    assert far.min_width == pytest.approx(FOOT_WIDTH + 0.02)
    assert far.max_width == pytest.approx(spacing + 0.3)
    # The lateral reach of the QP holds the leg-gap bound.
    adjuster = StepAdjuster(OMEGA, wide, FOOT_LENGTH, FOOT_WIDTH)
    # The capture point over the stance sole asks for a landing on it: clamped.
    step = adjuster.adjust(0.0, [0.0, 0.0], _stance(0.0), "left", [0.0, 0.2], 0.4, (0.3, 0.7))
    assert step.p_world_landing[1] >= wide.min_width - 1e-5
    assert step.clamped


def test_unload_timing_brings_the_capture_point_to_the_target() -> None:
    """The ZMP held at the near sole's outer point brings the capture point back in
    the computed time (RK4 of the LIPM from rest at the capture point); a ZMP not
    beyond the capture point never does (None)."""
    adjuster = _adjuster()
    xi0, p, target = 0.08, 0.122, 0.0425
    t = adjuster.unload_timing(xi0, p, target)
    assert t == pytest.approx(math.log((p - target) / (p - xi0)) / OMEGA)
    c, v = _lipm([xi0], [0.0], lambda _t: np.array([p]), 0.0, t, h=t / 4000)
    assert float(c[0] + v[0] / OMEGA) == pytest.approx(target, abs=1e-6)
    # Mirror image (a push to the right).
    assert adjuster.unload_timing(-xi0, -p, -target) == pytest.approx(t)
    assert adjuster.unload_timing(0.13, p, target) is None
    assert adjuster.unload_timing(0.03, p, target) is None
    with pytest.raises(InvalidParameterError, match="unload_target"):
        StepAdjusterConfig(unload_target=1.0)


def test_the_swing_travel_bound_holds_and_a_clamped_step_is_not_delayed() -> None:
    """The rear foot 0.3 m behind the stance sole, a capture point that asks for a
    landing far ahead, 0.2-0.3 s left: the landing is at most ``max_swing_speed``
    times the time left from the swing sole (the QP's chord of ln(sigma) / omega
    lies below it: never more travel than the time gives), the step is clamped and
    not captured, and it is not given a longer swing than the nominal one."""
    v_max = 1.0
    adjuster = _adjuster(0.35, max_swing_speed=v_max)
    swing_now = np.array([-0.3, 0.2])
    xi = np.array([0.12, 0.05])
    step = adjuster.adjust(
        0.0, xi, _stance(0.0), "left", [0.2, 0.2], 0.25, (0.2, 0.3), p_world_swing=swing_now
    )
    assert step.status == "optimal"
    travel = float(np.linalg.norm(step.p_world_landing - swing_now))
    # The circumscribed octagon allows 1/cos(pi/8) of the disc at most.
    assert travel <= v_max * step.t_touchdown / math.cos(math.pi / 8) + 1e-6
    assert step.p_world_landing[0] - swing_now[0] <= v_max * step.t_touchdown + 1e-6
    assert step.travel_clamped and not step.captured
    assert step.t_touchdown <= step.t_touchdown_nominal + 1e-6
    # Without the bound the same QP asks for more travel than the swing has.
    free = adjuster.adjust(0.0, xi, _stance(0.0), "left", [0.2, 0.2], 0.25, (0.2, 0.3))
    assert free.p_world_landing[0] - swing_now[0] > v_max * free.t_touchdown
    # A swing delay (a standing lift-off) takes from the travel time.
    late = adjuster.adjust(
        0.0,
        xi,
        _stance(0.0),
        "left",
        [0.2, 0.2],
        0.25,
        (0.2, 0.3),
        p_world_swing=swing_now,
        swing_delay=0.1,
    )
    assert late.p_world_landing[0] - swing_now[0] <= v_max * (late.t_touchdown - 0.1) + 1e-6
    # A sole that cannot reach the reach box even in the longest swing: the travel
    # rows are dropped, the step stays feasible.
    lost = adjuster.adjust(
        0.0, xi, _stance(0.0), "left", [0.2, 0.2], 0.25, (0.2, 0.3), p_world_swing=[-2.0, 0.2]
    )
    assert lost.status == "optimal" and not lost.travel_clamped


# ---------------------------------------------------------------- the solver call
def _qpsolvers_solution(P, q, G, h, A, b, lb, ub):
    """qpsolvers' ProxQP (the problem :func:`solve_proxqp` poses without it)."""
    qpsolvers = pytest.importorskip("qpsolvers")
    return qpsolvers.solve_qp(P, q, G=G, h=h, A=A, b=b, lb=lb, ub=ub, solver="proxqp")


def test_the_direct_proxqp_call_matches_qpsolvers_on_random_feasible_problems() -> None:
    rng = np.random.default_rng(10)
    workspace = step_adjuster.ProxQPWorkspace()  # one for all: re-initialised per problem
    for k in range(200):
        n = 5
        P = np.diag(rng.uniform(0.01, 1e4, n))
        q = rng.normal(0.0, 10.0, n)
        lb = -rng.uniform(0.1, 2.0, n)
        ub = rng.uniform(0.1, 2.0, n)
        if k % 4 == 0:
            lb[3:], ub[3:] = -np.inf, np.inf  # the adjuster's free offset
        x0 = rng.uniform(np.maximum(lb, -2.0), np.minimum(ub, 2.0))  # a feasible point
        A = rng.normal(size=(2, n))
        b = A @ x0
        G = h = None
        if k % 2 == 0:
            G = rng.normal(size=(8, n))
            h = G @ x0 + rng.uniform(0.0, 0.5, 8)
        ours = step_adjuster.solve_proxqp(P, q, G, h, A, b, lb, ub, workspace)
        theirs = _qpsolvers_solution(P, q, G, h, A, b, lb, ub)
        assert ours is not None and theirs is not None
        np.testing.assert_allclose(ours, theirs, rtol=0.0, atol=1e-8)
        fresh = step_adjuster.solve_proxqp(P, q, G, h, A, b, lb, ub)
        np.testing.assert_array_equal(ours, fresh)  # a reused workspace changes nothing


def test_the_direct_proxqp_call_reports_an_infeasible_problem_as_none() -> None:
    n = 5
    lb, ub = np.full(n, -1.0), np.full(n, 1.0)
    A, b = np.ones((1, n)), np.array([10.0])  # sum(x) = 10 outside the box
    P, q = np.eye(n), np.zeros(n)
    assert step_adjuster.solve_proxqp(P, q, None, None, A, b, lb, ub) is None
    assert _qpsolvers_solution(P, q, None, None, A, b, lb, ub) is None


@pytest.mark.parametrize(
    "case",
    [
        test_impulse_lands_on_the_analytic_capture_point,
        test_sustained_force_shifts_the_step_by_the_analytic_amount,
        test_a_step_beyond_the_reach_is_clamped_and_recorded,
        test_no_crossing_the_lateral_reach_holds,
        test_the_ankle_zmp_shortens_the_step_by_the_analytic_amount,
        test_the_swing_travel_bound_holds_and_a_clamped_step_is_not_delayed,
    ],
)
def test_the_direct_proxqp_call_matches_qpsolvers_on_the_cases(
    case: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    problems: list[tuple[Any, ...]] = []
    solve = step_adjuster.solve_proxqp

    def spy(*problem: Any) -> Any:
        problems.append(problem)
        return solve(*problem)

    monkeypatch.setattr(step_adjuster, "solve_proxqp", spy)
    case()
    assert problems
    for problem in problems:
        ours, theirs = solve(*problem[:8]), _qpsolvers_solution(*problem[:8])
        assert (ours is None) == (theirs is None)
        if ours is not None:
            np.testing.assert_allclose(ours, theirs, rtol=0.0, atol=1e-8)


def test_an_adjuster_pickles_and_adjusts_the_same() -> None:
    import pickle

    adjuster = _adjuster()
    args = (0.0, np.array([0.12, 0.05]), _stance(-0.1), "left", np.array([0.0, 0.1]), 0.4)
    first = adjuster.adjust(*args, (0.3, 0.7), p_world_swing=np.array([0.0, 0.1]))
    copy = pickle.loads(pickle.dumps(adjuster))
    again = copy.adjust(*args, (0.3, 0.7), p_world_swing=np.array([0.0, 0.1]))
    np.testing.assert_array_equal(again.p_world_landing, first.p_world_landing)
    assert again.t_touchdown == first.t_touchdown


def test_a_qp_out_of_iterations_is_a_failed_qp_not_a_stall(monkeypatch: pytest.MonkeyPatch) -> None:
    """ProxQP's iterations are capped (``PROXQP_MAX_ITER``): a problem that needs more is
    reported as no solution, and the adjuster still answers with a step (recorded),
    instead of the unbounded solve its default allows. With a cap of one iteration a
    problem whose optimum has active inequalities is out of iterations."""
    n = 5
    P, q = np.eye(n), np.full(n, -10.0)  # unconstrained optimum x = 10, outside the box
    lb, ub = np.full(n, -1.0), np.full(n, 1.0)
    A, b = np.zeros((0, n)), np.zeros(0)
    assert step_adjuster.solve_proxqp(P, q, None, None, A, b, lb, ub) is not None
    monkeypatch.setattr(step_adjuster, "PROXQP_MAX_ITER", 1)
    assert step_adjuster.solve_proxqp(P, q, None, None, A, b, lb, ub) is None
    adjuster = _adjuster()
    result = adjuster.adjust(
        0.0,
        np.array([0.12, 0.05]),
        _stance(-0.1),
        "left",
        np.array([0.0, 0.1]),
        0.4,
        (0.3, 0.7),
        p_world_swing=np.array([0.0, 0.1]),
    )
    assert result.status != "optimal" and np.isfinite(result.p_world_landing).all()
