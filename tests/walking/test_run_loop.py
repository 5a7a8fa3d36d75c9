"""The one run loop: scenario length, balance outcomes, what is recorded; walk metrics."""

import numpy as np
import pytest

from udewalk.metrics.balance import BalanceCriteria
from udewalk.metrics.walk_metrics import walk_summary
from udewalk.plants import KinematicPlant, Push, PushSchedule
from udewalk.robots import load_robot
from udewalk.runner import Scenario, run
from udewalk.walking import StandingReference, WalkingConfig, WalkingController


@pytest.fixture(scope="module")
def small():
    return load_robot("small_humanoid")


def _standing(robot, pushes=None):
    controller = WalkingController(robot, WalkingConfig(mode="kinematic", settling_time=0.25))
    return controller, KinematicPlant(robot, controller.initial_q, pushes)


def test_without_a_balance_decision_the_run_lasts_its_duration(small):
    controller, plant = _standing(small)
    result = run(controller, plant, Scenario(duration=0.2))
    data = result.recorder.arrays()
    assert result.outcome == "completed" and result.balance is None
    assert len(data["t"]) == 201
    np.testing.assert_allclose(np.diff(data["t"]), 1e-3, atol=1e-12)
    assert data["q"].shape == (201, small.nq)
    # Both soles measured on the floor, standing.
    assert np.all(data["feet_in_contact"])


def test_a_small_push_is_recovered_and_the_run_stops_at_the_decision(small):
    force = 0.05 * small.mass * 9.81
    pushes = PushSchedule.of([Push(np.array([force, 0.0, 0.0]), 0.1, 0.1)])
    controller, plant = _standing(small, pushes)
    criteria = BalanceCriteria(hold_time=0.3, horizon=2.0)
    result = run(controller, plant, Scenario(duration=0.2, balance_from=0.2, criteria=criteria))
    assert result.outcome == "recovered"
    balance = result.balance
    assert balance is not None and balance.time_to_settle is not None
    # It stopped once balance had held 0.3 s, not at the horizon.
    t_end = result.recorder.arrays()["t"][-1]
    assert t_end == pytest.approx(0.2 + balance.time_to_settle + 0.3, abs=2e-3)
    data = result.recorder.arrays()
    pushed = (data["t"] >= 0.1) & (data["t"] < 0.2)
    np.testing.assert_allclose(data["d"][pushed, 0], force / small.mass)
    np.testing.assert_allclose(data["d"][~pushed], 0.0)


def test_a_push_the_lipm_cannot_capture_ends_the_run(small):
    """Twice the sole's reach: the ZMP saturates at the edge, the CoM runs away."""
    force = 3.0 * small.mass * 9.81
    pushes = PushSchedule.of([Push(np.array([force, 0.0, 0.0]), 0.1, 0.3)])
    controller, plant = _standing(small, pushes)
    result = run(controller, plant, Scenario(duration=0.4, balance_from=0.4))
    assert result.outcome in ("ik_diverged", "not_settled", "fell")
    assert result.outcome != "recovered"


def test_walk_summary_counts_zmp_outside_the_support(small):
    """Constructed data: a ZMP 1 cm outside the double-support hull for 5 ticks."""
    T_left, T_right = np.eye(4), np.eye(4)
    T_left[1, 3], T_right[1, 3] = 0.05, -0.05
    reference = StandingReference(np.array([0, 0, 0.3]), T_left, T_right, np.eye(3), 0.1, 0.05)
    n, dt = 100, 1e-3
    zmp = np.zeros((n, 2))
    zmp[10:15, 0] = 0.05 + 0.01  # front edge at x = 0.05
    data = {
        "t": np.arange(n) * dt,
        "com": np.zeros((n, 3)),
        "com_ref": np.zeros((n, 3)),
        "zmp": zmp,
        "clamped": np.zeros(n, dtype=bool),
        "wholebody_com_error": np.zeros(n),
        "wholebody_solve_time": np.zeros(n),
        "q": np.zeros((n, 7)),
        "d_hat": np.zeros((n, 2)),
        "d": np.zeros((n, 2)),
        "feet_in_contact": np.ones((n, 2), dtype=bool),
    }
    summary = walk_summary(
        data,
        reference,
        dt=dt,
        mass=1.0,
        joint_names=(),
        position_lower=np.zeros(0),
        position_upper=np.zeros(0),
        velocity_limit=np.ones(0),
        pushes=(),
        estimates_disturbance=True,
        loop_wall=1.0,
        joints=False,
    )
    assert summary["zmp_outside_support_s"] == pytest.approx(5 * dt)
    assert summary["zmp_min_margin_m"] == pytest.approx(-0.01)
    assert summary["single_support_measured_s"] == 0.0
