"""Closed-loop walks on the MuJoCo plant: physical outcomes and the checks of the summary.

Bounds asserted on every walk here (the default walks; measured values in the
comments are those of this machine, MuJoCo runs repeat bit for bit):

- no fall, the walk completed;
- CoM against the plan: RMS <= 1 mm, max <= 2 mm (Talos 0.03 / 0.05 mm, the
  small humanoid 0.02 / 0.04 mm; the target on Talos is 1 cm RMS);
- zero joint position and velocity violations, zero torque-limit violations,
  zero friction-cone violations.

Each check is also shown to count on the same recorded data when its bound is
tightened (a cone of a tenth of the friction coefficient, effort limits below
the peak torque).
"""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.experiments.walk import WalkConfig, run_walk
from udewalk.metrics.walk_metrics import friction_cone_check, torque_limit_check
from udewalk.plants.push import Push

GRAVITY = 9.81
COM_RMS_BOUND = 1e-3  # [m]
COM_MAX_BOUND = 2e-3  # [m]


def _walk(robot, out=None, **kwargs):
    config = WalkConfig(robot=robot, plant="mujoco", write_replay=False, **kwargs)
    return run_walk(config, out)


@pytest.fixture(scope="module")
def small_walk(tmp_path_factory):
    """Six default steps of the small humanoid, with the outputs written."""
    out = tmp_path_factory.mktemp("small_walk")
    return _walk("small_humanoid", out, steps=6), out


def _assert_clean_walk(summary):
    assert summary["outcome"] == "completed", summary["failure"]
    assert summary["fell"] is False and summary["fall_time_s"] is None
    assert summary["distance_m"] == pytest.approx(summary["planned_distance_m"], rel=0.02)
    assert summary["com_tracking_rms_m"] <= COM_RMS_BOUND
    assert summary["com_tracking_max_m"] <= COM_MAX_BOUND
    assert summary["joint_position_violations"] == 0
    assert summary["joint_velocity_violations"] == 0
    assert summary["torque_limit_violations"] == 0
    assert summary["friction_cone_violations"] == 0


def _assert_contact_impulse_is_the_weight(result, mass):
    """Over a walk that starts and ends at rest, the floor's impulse is m g T upward
    and ~0 horizontally (the CoM's momentum changes by ~0): a check of the recorded
    MuJoCo contact forces (frame, sign, both feet) that knows nothing of the controller."""
    force = result.data["contact_force"].sum(axis=1)  # both feet, (T, 3)
    weight = mass * GRAVITY
    mean = force.mean(axis=0)
    assert mean[2] == pytest.approx(weight, rel=0.01)
    assert np.all(np.abs(mean[:2]) < 0.01 * weight)


def test_small_humanoid_walks_six_steps_cleanly(small_walk):
    result, _ = small_walk
    _assert_clean_walk(result.summary)
    assert result.summary["cop_outside_sole_ticks"] == 0  # box soles
    _assert_contact_impulse_is_the_weight(result, result.summary["mass_kg"])


def test_small_humanoid_walk_records_and_plots_the_dynamics(small_walk):
    result, out = small_walk
    s, data = result.summary, result.data
    n, nu = s["ticks"], 18
    assert data["tau"].shape == (n, nu) and data["tau_limit"].shape == (nu,)
    assert data["contact_force"].shape == (n, 2, 3) and data["touching"].shape == (n, 2)
    assert data["cop_in_sole"].shape == (n, 2, 2) and data["push_force"].shape == (n, 3)
    np.testing.assert_array_equal(data["push_force"], 0.0)
    # A swing foot is in the air: in mid single support on the left, the right is.
    mid_left = [(p.t_start + p.t_end) / 2 for p in result.reference.phases if p.stance == "left"]
    k = np.searchsorted(data["t"], mid_left)
    assert not np.any(data["touching"][k, 1]) and np.all(data["touching"][k, 0])
    assert np.all(np.isnan(data["cop_in_sole"][k, 1]))
    # The measured single support lasts about as long as the planned ones.
    planned = sum(p.t_end - p.t_start for p in result.reference.phases if p.stance != "double")
    assert s["single_support_measured_s"] == pytest.approx(planned, rel=0.15)
    # Timing: the medians are positive, the loop ran at some finite speed.
    assert s["ctrl_ms_median"] > 0.0 and s["plant_ms_median"] > 0.0
    assert s["real_time_factor"] > 0.0
    # UDE+SFC without a push: m d_hat against zero, small against m g (43 N).
    assert 0.0 <= s["push_force_rms_error_n"] < 0.5
    for name in ("contact_forces", "cop", "torques"):
        assert (out / f"{name}.png").stat().st_size > 10_000
    saved = np.load(out / "trajectory.npz")
    np.testing.assert_array_equal(saved["tau"], data["tau"])
    np.testing.assert_array_equal(saved["contact_force"], data["contact_force"])


def test_the_checks_count_on_the_recorded_walk_when_tightened(small_walk):
    """The same data fail a cone of a tenth of the floor's friction, and effort limits
    just below the peak torque: the counters see real forces and torques, not zeros."""
    result, _ = small_walk
    data = result.data
    mu = float(data["friction"])
    assert friction_cone_check(data["contact_force"], data["touching"], mu).violations == 0
    assert friction_cone_check(data["contact_force"], data["touching"], 0.1 * mu).violations > 0
    names = tuple(f"joint {i}" for i in range(data["tau"].shape[1]))
    limit = data["tau_limit"]
    peak = torque_limit_check(data["tau"], limit, names).max_ratio  # 0.25 on this walk
    assert 0.0 < peak <= 1.0
    assert torque_limit_check(data["tau"], 0.9 * peak * limit, names).violations > 0


def test_small_humanoid_lateral_push_while_walking_is_measured_and_estimated():
    """2 N lateral for 0.3 s during the second single support (UDE+SFC): the plant's
    recorded push is the schedule, m d_hat follows it (RMS error over the window
    within 20 % of F, the 5 ms filter lag included), and the walk stays clean."""
    # Start between ticks: the walk's clock (k dt) and MuJoCo's (a sum of dt) may
    # round a start on a tick to either side of it.
    push = Push(np.array([0.0, 2.0, 0.0]), start=1.9005, duration=0.3)
    result = _walk("small_humanoid", steps=6, pushes=(push,))
    _assert_clean_walk(result.summary)
    data = result.data
    inside = (data["t"] >= push.start) & (data["t"] < push.end)
    np.testing.assert_allclose(data["push_force"][inside], np.tile(push.force_in_world, (300, 1)))
    np.testing.assert_array_equal(data["push_force"][~inside], 0.0)
    assert result.summary["push_force_rms_error_n"] < 0.2 * 2.0


@pytest.mark.slow
def test_talos_walks_six_steps_cleanly():
    result = _walk("talos", steps=6, step_length=0.15, write_plots=False)
    _assert_clean_walk(result.summary)
    assert result.summary["cop_outside_sole_ticks"] == 0
    _assert_contact_impulse_is_the_weight(result, result.summary["mass_kg"])


@pytest.mark.slow
def test_g1_walks_six_default_steps_with_its_torso_held():
    """G1's default 0.2 m steps. The waist roll is the reaction wheel the QP borrows
    from in every single support; with the walking gains it stays within 0.2 rad
    (with the standing torso stiffness it reaches its 0.52 rad limit in three steps)."""
    from udewalk.robots import load_robot

    result = _walk("g1", steps=6, write_plots=False)
    _assert_clean_walk(result.summary)
    g1 = load_robot("g1")
    waist_roll = result.data["q"][:, 7 + g1.joint_names.index("waist_roll_joint")]
    assert np.max(np.abs(waist_roll)) < 0.2
    _assert_contact_impulse_is_the_weight(result, result.summary["mass_kg"])
