"""The checks of a rigid-body walk on constructed data: each counts what it must."""

from __future__ import annotations

import math

import numpy as np
import pytest

from udewalk.metrics.walk_metrics import (
    FRICTION_TOLERANCE,
    TORQUE_TOLERANCE,
    SoleGeometry,
    dynamics_summary,
    friction_cone_check,
    push_force_rms_error,
    push_windows,
    torque_limit_check,
)
from udewalk.plants.push import Push

MU = 0.8


def _feet(*forces_per_tick):
    """Forces of shape (T, 2, 3) from ((left), (right)) per tick."""
    return np.array(forces_per_tick, dtype=float)


def test_friction_cone_counts_each_touching_foot_outside_per_tick():
    f_z = 100.0
    inside = [10.0, 20.0, f_z]  # |f_t| = 22.4 < 80
    on_cone = [MU * f_z * 0.6, MU * f_z * 0.8, f_z]  # |f_t| = mu f_z exactly
    outside = [MU * f_z * 1.01, 0.0, f_z]
    forces = _feet(
        [inside, inside],
        [on_cone, outside],
        [outside, outside],
        [outside, inside],
    )
    touching = np.ones((4, 2), dtype=bool)
    check = friction_cone_check(forces, touching, MU)
    assert check.violations == 4
    assert check.violations_per_foot == (2, 2)
    assert check.max_ratio == pytest.approx(1.01)
    assert check.friction == MU


def test_friction_cone_ignores_a_foot_in_the_air_but_not_one_pulling():
    outside = [50.0, 0.0, 10.0]
    pulling = [0.0, 0.0, -1.0]  # a touching foot cannot pull on the floor
    forces = _feet([outside, outside], [pulling, [0.0, 0.0, 300.0]])
    touching = np.array([[False, False], [True, True]])
    check = friction_cone_check(forces, touching, MU)
    assert check.violations == 1
    assert check.violations_per_foot == (1, 0)


def test_friction_cone_tolerance_is_relative_to_the_bound():
    f_z = 400.0
    just_inside = [MU * f_z * (1.0 + 0.5 * FRICTION_TOLERANCE), 0.0, f_z]
    just_outside = [MU * f_z * (1.0 + 3.0 * FRICTION_TOLERANCE), 0.0, f_z]
    touching = np.ones((1, 2), dtype=bool)
    assert friction_cone_check(_feet([just_inside, just_inside]), touching, MU).violations == 0
    assert friction_cone_check(_feet([just_outside, just_inside]), touching, MU).violations == 1


def test_torque_limit_check_counts_joints_per_tick_and_names_the_worst():
    limit = np.array([10.0, 100.0, 1.0])
    tau = np.array(
        [
            [10.0, -100.0, 1.0],  # at the limits: not violations
            [10.0 * (1.0 + 10 * TORQUE_TOLERANCE), 50.0, -1.5],
            [-12.0, 0.0, 0.0],
        ]
    )
    check = torque_limit_check(tau, limit, ("a", "b", "c"))
    assert check.violations == 3
    assert check.max_ratio == pytest.approx(1.5)
    assert check.worst_joint == "c"
    assert torque_limit_check(np.zeros((0, 3)), limit, ("a", "b", "c")).violations == 0


def test_push_force_rms_error_over_the_push_windows():
    t = np.arange(1024) / 1024.0  # binary fractions: window edges fall exactly on ticks
    mass = 4.0
    pushes = (
        Push(np.array([0.0, 2.0, 0.0]), 0.25, 0.125),
        Push(np.array([3.0, 0.0, 0.0]), 0.5, 0.25),
    )
    windows = push_windows(t, pushes)
    assert np.count_nonzero(windows) == 128 + 256
    force = np.zeros((t.size, 3))
    for push in pushes:
        force[(t >= push.start) & (t < push.end)] = push.force_in_world
    # An estimate that is exact except for a constant 0.25 N in x everywhere.
    d_hat = (force[:, :2] + np.array([0.25, 0.0])) / mass
    assert push_force_rms_error(t, d_hat, force, mass, pushes) == pytest.approx(0.25)
    # An estimate of zero: the RMS of the push itself over its windows.
    expected = math.sqrt((128 * 2.0**2 + 256 * 3.0**2) / 384)
    assert push_force_rms_error(t, np.zeros((t.size, 2)), force, mass, pushes) == pytest.approx(
        expected
    )
    # Without pushes the whole run counts.
    assert push_force_rms_error(t, d_hat * 0.0, force * 0.0, mass, ()) == 0.0


def test_sole_margins_in_the_sole_frame():
    sole = SoleGeometry(length=0.2, width=0.1, offset=(0.01, 0.0))
    np.testing.assert_allclose(sole.bounds(), [[-0.09, 0.11], [-0.05, 0.05]])
    cop = np.array([[0.01, 0.0], [0.10, 0.0], [0.0, -0.06], [np.nan, np.nan]])
    margins = sole.margins(cop)
    np.testing.assert_allclose(margins[:3], [0.05, 0.01, -0.01], atol=1e-12)
    assert math.isnan(margins[3])


def _arrays(n, tau, force):
    return {
        "tau": tau,
        "tau_limit": np.array([1.0, 2.0]),
        "contact_force": force,
        "cop_in_sole": np.zeros((n, 2, 2)),
        "touching": np.ones((n, 2), dtype=bool),
        "push_force": np.zeros((n, 3)),
        "ctrl_time": np.full(n, 2e-4),
        "plant_time": np.full(n, 1e-4),
        "friction": np.array(MU),
    }


def test_dynamics_summary_reports_counts_timing_and_no_estimate_for_sfc():
    n = 10
    tau = np.zeros((n, 2))
    tau[3] = [1.5, 0.0]  # one violation
    force = np.tile([0.0, 0.0, 50.0], (n, 2, 1))
    force[5, 1] = [45.0, 0.0, 50.0]  # one foot outside the cone
    common = dict(
        t=np.arange(n) * 1e-3,
        d_hat=np.zeros((n, 2)),
        mass=3.0,
        joint_names=("a", "b"),
        sole=SoleGeometry(0.1, 0.05),
        pushes=(),
        loop_wall=0.02,
        dt=1e-3,
    )
    ude = dynamics_summary(_arrays(n, tau, force), estimates_disturbance=True, **common)
    sfc = dynamics_summary(_arrays(n, tau, force), estimates_disturbance=False, **common)
    assert ude["torque_limit_violations"] == 1 and ude["max_torque_ratio_joint"] == "a"
    assert ude["friction_cone_violations"] == 1
    assert ude["friction_cone_violations_per_foot"] == {"left": 0, "right": 1}
    assert ude["push_force_rms_error_n"] == 0.0
    assert sfc["push_force_rms_error_n"] is None
    assert ude["ctrl_ms_median"] == pytest.approx(0.2)
    assert ude["plant_ms_median"] == pytest.approx(0.1)
    assert ude["real_time_factor"] == pytest.approx(0.5)  # 10 ms simulated in 20 ms
