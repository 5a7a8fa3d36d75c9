"""PlaCo footsteps and CoM/ZMP reference: geometry, timing, LIPM consistency, errors."""

import math

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError, PlanningError
from udewalk.planning import GaitParameters, PlacoWalkPlanner

STEPS = 6
LENGTH = 0.06  # [m]


@pytest.fixture(scope="module")
def reference(small_start):
    _, gait, placo_robot = small_start
    return PlacoWalkPlanner(placo_robot, gait).plan(STEPS, LENGTH)


def test_footsteps_advance_by_the_step_length_and_close_side_by_side(reference, small_start):
    gait = small_start[1]
    steps = reference.footstep_plan.footsteps
    assert len(steps) == STEPS + 2
    assert [f.side for f in steps] == ["left", "right"] * (len(steps) // 2)
    for prev, new in zip(steps[1:-2], steps[2:-1], strict=True):
        np.testing.assert_allclose(new.p_world_sole[0] - prev.p_world_sole[0], LENGTH, atol=1e-9)
        assert abs(new.p_world_sole[1] - prev.p_world_sole[1]) == pytest.approx(gait.feet_spacing)
    np.testing.assert_allclose(steps[-1].p_world_sole[0], steps[-2].p_world_sole[0], atol=1e-9)
    # The feet mid-point travels (steps - 1) step lengths.
    assert reference.footstep_plan.distance == pytest.approx((STEPS - 1) * LENGTH, abs=1e-9)


def test_phases_alternate_with_the_gait_timing(reference, small_start):
    gait = small_start[1]
    phases = reference.phases
    assert len(phases) == 2 * STEPS + 1
    assert [p.is_double for p in phases] == [k % 2 == 0 for k in range(len(phases))]
    for k, phase in enumerate(phases):
        if k in (0, len(phases) - 1):
            expected = gait.startend_double_support_duration
        elif phase.is_double:
            expected = gait.double_support_duration
        else:
            expected = gait.single_support_duration
        assert phase.duration == pytest.approx(expected, abs=1e-9)
    assert reference.t_end == pytest.approx(gait.walk_duration(STEPS), abs=1e-9)
    # The stance foot of each single support is the footstep laid before the swing.
    singles = [p for p in phases if not p.is_double]
    footsteps = reference.footstep_plan.footsteps
    for k, phase in enumerate(singles):
        assert phase.footsteps[0].side == footsteps[k + 1].side
        np.testing.assert_allclose(phase.footsteps[0].T_world_sole, footsteps[k + 1].T_world_sole)


def test_reference_is_a_lipm_trajectory(reference):
    """Sampled values obey the LIPM: zmp = c - c'' / omega^2, v and a are derivatives of c."""
    h = 1e-4
    for t in np.linspace(0.3, reference.t_end - 0.3, 37):
        s = reference.sample(t)
        np.testing.assert_allclose(
            s.p_world_zmp, s.p_world_com[:2] - s.a_world_com[:2] / reference.omega**2, atol=1e-12
        )
        v_fd = (reference.com(t + h) - reference.com(t - h)) / (2 * h)
        np.testing.assert_allclose(s.v_world_com, v_fd, atol=1e-6)
        assert reference.omega == pytest.approx(math.sqrt(9.81 / s.p_world_com[2]))


def test_walk_starts_and_ends_at_rest_over_the_feet(reference):
    start, end = reference.sample(0.0), reference.sample(reference.t_end)
    steps = reference.footstep_plan.footsteps
    mid_end = 0.5 * (steps[-1].p_world_sole + steps[-2].p_world_sole)
    np.testing.assert_allclose(end.p_world_com[:2], mid_end[:2], atol=1e-4)
    np.testing.assert_allclose(end.v_world_com[:2], 0.0, atol=1e-4)
    np.testing.assert_allclose(start.v_world_com[:2], 0.0, atol=1e-9)


def test_swing_foot_lifts_and_stance_foot_stays(reference, small_start):
    gait = small_start[1]
    single = reference.phases[1]
    swing = "left" if single.stance == "right" else "right"
    mid = reference.sample(0.5 * (single.t_start + single.t_end))
    assert mid.T_world_foot(swing)[2, 3] == pytest.approx(gait.foot_height, rel=1e-6)
    stance_start = reference.sample(single.t_start + 1e-3).T_world_foot(single.stance)
    stance_end = reference.sample(single.t_end - 1e-3).T_world_foot(single.stance)
    np.testing.assert_allclose(stance_start, stance_end, atol=1e-12)


def test_planned_zmp_is_inside_the_support_polygon(reference):
    check = reference.zmp_check
    assert check is not None and check.ok
    assert check.min_margin > 0.0
    assert check.samples >= reference.t_end / 1e-3


def test_placo_default_zmp_weight_fails_the_dense_check(small_start):
    """PLATFORM.md: with PlaCo's default zmp_reference_weight (0.1) the planned ZMP
    leaves the stance foot after lift-off; the planner must refuse that plan."""
    _, gait, placo_robot = small_start
    planner = PlacoWalkPlanner(placo_robot, gait.with_changes(zmp_reference_weight=0.1))
    with pytest.raises(PlanningError, match="leaves the support polygon"):
        planner.plan(STEPS, LENGTH)


def test_bad_steps_and_step_lengths_raise(small_start):
    _, gait, placo_robot = small_start
    planner = PlacoWalkPlanner(placo_robot, gait)
    for steps in (0, -2, 2.5, True):
        with pytest.raises(InvalidParameterError, match=r"^steps="):
            planner.plan(steps, LENGTH)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match=r"^step_length=0\.2: exceeds .* 0\.1 m"):
        planner.plan(STEPS, 0.2)
    with pytest.raises(InvalidParameterError, match=r"^step_length=-0\.1"):
        planner.plan(STEPS, -0.1)


def test_gait_rejects_feet_that_placo_would_keep_together():
    with pytest.raises(InvalidParameterError, match=r"^feet_spacing=0\.09: must exceed"):
        GaitParameters(
            com_height=0.35,
            feet_spacing=0.09,
            foot_length=0.13,
            foot_width=0.07,
            max_step_length=0.1,
        )
    with pytest.raises(InvalidParameterError, match="single_support_timesteps"):
        GaitParameters(
            com_height=0.35,
            feet_spacing=0.12,
            foot_length=0.13,
            foot_width=0.07,
            max_step_length=0.1,
            single_support_timesteps=10,
            double_support_ratio=0.25,
        )


def test_sample_zmp_is_placos_bit_for_bit(reference):
    """The sample's ZMP, ``c - c'' (1 / omega^2)`` from its own CoM samples, is what
    PlaCo's ``get_p_world_ZMP`` returns (which evaluates the CoM again), on the tick grid."""
    for t in np.arange(0.0, reference.t_end, 1e-3)[::7]:
        s = reference.sample(float(t))
        tc = min(max(float(t), reference.t_start), reference.t_end - 1e-9)
        placo_zmp = np.asarray(reference.trajectory_at(tc).get_p_world_ZMP(tc, reference.omega))
        assert np.array_equal(s.p_world_zmp, placo_zmp), t
