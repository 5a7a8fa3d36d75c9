"""Vectorised ZMP evaluation and support margins against the per-sample definitions."""

from __future__ import annotations

import numpy as np
import pytest

from udewalk.planning import (
    CorrectedWalkReference,
    PlacoWalkPlanner,
    WindowedTrajectory,
    check_zmp_in_support,
    shrink,
    support_margins,
    support_violation,
    zmp_error_correction,
)


def _times(reference, n: int = 3001) -> np.ndarray:
    """Times across the walk and beyond its ends, plus every phase boundary."""
    inside = np.linspace(reference.t_start - 0.3, reference.t_end + 0.3, n)
    return np.concatenate([inside, [p.t_start for p in reference.phases], [reference.t_end]])


def test_placo_zmps_equal_the_per_sample_zmp_across_windows(small_start) -> None:
    _, gait, placo_robot = small_start
    plan = PlacoWalkPlanner(placo_robot, gait, dynamics_filter=None).plan(14, 0.06)
    assert isinstance(plan.trajectory, WindowedTrajectory)  # 14 steps: two windows
    t = _times(plan)
    per_sample = np.array([plan.zmp(float(s)) for s in t])
    np.testing.assert_allclose(plan.zmps(t), per_sample, rtol=0.0, atol=1e-12)
    # and the generator's own ZMP is c - c'' / omega^2 of its CoM
    for s in (0.31, 2.0, plan.t_end / 2):
        sample = plan.sample(s)
        expected = sample.p_world_com[:2] - sample.a_world_com[:2] / plan.omega**2
        np.testing.assert_allclose(plan.zmps([s])[0], expected, atol=1e-12)


def test_corrected_zmps_equal_the_per_sample_zmp(small_start) -> None:
    _, gait, placo_robot = small_start
    plan = PlacoWalkPlanner(placo_robot, gait, dynamics_filter=None).plan(3, 0.06)
    dt = 0.004
    s = plan.t_start + dt * np.arange(int(round(plan.t_end / dt)) + 1)
    error = np.stack([0.01 * np.sin(3.0 * s), 0.005 * np.cos(2.0 * s)], axis=1)
    corrected = CorrectedWalkReference(plan, zmp_error_correction(error, plan.omega, dt))
    t = _times(corrected)
    per_sample = np.array([corrected.zmp(float(x)) for x in t])
    np.testing.assert_allclose(corrected.zmps(t), per_sample, rtol=0.0, atol=1e-12)
    dp, dv, da = corrected.correction.at_times(t)
    for k in (0, 500, len(t) - 1):
        for got, want in zip((dp, dv, da), corrected.correction.at(float(t[k])), strict=True):
            np.testing.assert_array_equal(got[k], want)


def test_dense_check_matches_a_per_sample_check(small_start) -> None:
    _, gait, placo_robot = small_start
    plan = PlacoWalkPlanner(placo_robot, gait, dynamics_filter=None).plan(4, 0.06)
    check = check_zmp_in_support(plan, 1e-3)
    # the same check by hand, one ZMP per instant
    worst = np.inf
    for phase in plan.phases:
        n = max(1, int(np.ceil(phase.duration / 1e-3 - 1e-9)))
        times = np.linspace(phase.t_start, phase.t_end, n + 1)
        times[-1] -= 1e-9
        margins = phase.polygon.margins(np.array([plan.zmp(float(x)) for x in times]))
        worst = min(worst, float(margins.min()))
    assert check.min_margin == pytest.approx(worst, abs=1e-12)


def test_support_margins_and_violation_per_phase(small_start) -> None:
    _, gait, placo_robot = small_start
    plan = PlacoWalkPlanner(placo_robot, gait, dynamics_filter=None).plan(4, 0.06)
    rng = np.random.default_rng(0)
    t = np.sort(rng.uniform(plan.t_start, plan.t_end, 400))
    zmp = plan.zmps(t) + rng.normal(0.0, 0.02, (len(t), 2))
    zmp[7] = np.nan
    zmp[11, 1] = np.inf
    margins = support_margins(plan, t, zmp)
    violation = support_violation(plan, t, zmp, margin=0.005)
    for k in range(len(t)):
        phase = plan.phase_at(float(t[k]))
        if not np.all(np.isfinite(zmp[k])):
            assert np.isnan(margins[k])
            np.testing.assert_array_equal(violation[k], 0.0)
            continue
        assert margins[k] == pytest.approx(phase.polygon.margin(zmp[k]), abs=1e-12)
        small = shrink(phase.polygon, 0.005)
        expected = zmp[k] - small.clamp(zmp[k]) if small.margin(zmp[k]) < 0 else np.zeros(2)
        np.testing.assert_array_equal(violation[k], expected)
    assert np.count_nonzero(np.any(violation != 0.0, axis=1)) > 20  # some are outside
