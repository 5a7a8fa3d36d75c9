"""PlaCo footsteps and CoM/ZMP reference: geometry, timing, LIPM consistency, errors."""

import math

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError, PlanningError
from udewalk.planning import GaitParameters, PlacoWalkPlanner, WindowedTrajectory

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


# --- gait timing per command segment ------------------------------------------------

T_FAST = 2.5  # [s] the small humanoid's fourth step (lift-off 2.82 s) is the first fast one


@pytest.fixture(scope="module")
def timed(small_start):
    """The small humanoid, 10 steps: 0.05 m/s (row 0.09: 0.47 / 0.235 s, 21 mm swing)
    until T_FAST, then 0.12 m/s (row 0.13: 0.45 / 0.2 s, 12 mm swing); the walk's gait
    the fastest command's row, as ``prepare_walk`` makes it."""
    import placo

    from udewalk.experiments.walk import command_gaits
    from udewalk.experiments.walk_tuning import default_tuning
    from udewalk.planning import (
        CommandSchedule,
        StepLimits,
        VelocityCommand,
        footsteps_from_command,
    )
    from udewalk.robots.spec import GaitOverrides

    robot, _, placo_robot = small_start
    gait = default_tuning(robot, speed=0.12).gait
    table = command_gaits(robot, GaitOverrides(), gait.com_height)
    schedule = CommandSchedule((0.0, T_FAST), (VelocityCommand(vx=0.05), VelocityCommand(vx=0.12)))
    footsteps = footsteps_from_command(
        schedule,
        placo.flatten_on_floor(placo_robot.get_T_world_left()),
        placo.flatten_on_floor(placo_robot.get_T_world_right()),
        steps=10,
        step_period=gait.single_support_duration + gait.double_support_duration,
        first_lift_off=gait.startend_double_support_duration,
        feet_spacing=gait.feet_spacing,
        limits=StepLimits(gait.max_step_length, gait.max_lateral_step, gait.max_step_turn),
        sole=(gait.foot_length, gait.foot_width),
        gaits=table,
    )
    planner = PlacoWalkPlanner(placo_robot, gait)
    return gait, table, footsteps, planner.plan_along(footsteps.plan, timing=footsteps.timing)


def test_each_step_of_a_schedule_walks_its_segments_row(timed):
    gait, table, footsteps, reference = timed
    slow, fast = table.timings[0], table.timings[2]
    assert (slow.single_support_duration, slow.double_support_duration) == (0.47, 0.235)
    assert (fast.single_support_duration, fast.double_support_duration) == (0.45, 0.2)
    assert (slow.swing_height, fast.swing_height) == (0.021, 0.012)
    assert footsteps.timing.rows == (0,) * 3 + (2,) * 7
    phases = reference.phases
    singles = [p.duration for p in phases if not p.is_double]
    doubles = [p.duration for p in phases[2:-1:2]]
    np.testing.assert_allclose(singles, [0.47] * 3 + [0.45] * 7, atol=1e-9)
    np.testing.assert_allclose(doubles, [0.235] * 3 + [0.2] * 6, atol=1e-9)
    np.testing.assert_allclose(phases[0].duration, 1.5 * 0.47, atol=1e-9)
    np.testing.assert_allclose(phases[-1].duration, 1.5 * 0.45, atol=1e-9)
    assert reference.t_end == pytest.approx(footsteps.timing.duration, abs=1e-9)
    # each step moves v x its own period
    np.testing.assert_allclose(
        footsteps.increments[:-1, 0], [0.05 * 0.705] * 3 + [0.12 * 0.65] * 6, atol=1e-12
    )
    # the swing apex is the row's (PlaCo's swing plateau), the swing lands on its footstep
    plan = reference.footstep_plan.footsteps
    for k, phase in enumerate(p for p in phases if not p.is_double):
        side = plan[k + 2].side
        name = f"T_world_{side}"
        z = [
            getattr(reference.sample(t), name)[2, 3]
            for t in np.linspace(phase.t_start, phase.t_end, 201)
        ]
        assert max(z) == pytest.approx(footsteps.timing.swing_heights[k], abs=1e-9)
        landed = getattr(reference.sample(phase.t_end - 1e-9), name)
        np.testing.assert_allclose(landed[:3, 3], plan[k + 2].T_world_sole[:3, 3], atol=1e-6)


def test_the_references_flow_on_across_the_change_of_timing(timed):
    """At every phase boundary and window start: the CoM position and velocity are
    continuous. For a C^2 path of jerk at most J, p(t+e) - p(t-e) = 2 e v(t) + r with
    |r| <= J e^3 / 3 and v(t+e) - v(t-e) = 2 e a(t) + r' with |r'| <= J e^2; a velocity
    (acceleration) jump d would add e d. The swing foot's jump is at most 2 e V, V the
    fastest speed of PlaCo's rest-to-rest cubic swing: 1.5 x distance over duration
    (horizontally; vertically the apex over the rise, (1 - rise ratio) / 2 of it)."""
    gait, table, footsteps, reference = timed
    trajectory = reference.trajectory
    assert isinstance(trajectory, WindowedTrajectory)
    change = reference.phases[6].t_start  # the double support before the first fast step
    assert any(abs(s - change) < 1e-9 for s in trajectory.starts)  # its swing height's window
    ts = np.arange(reference.t_start, reference.t_end, 1e-3)
    J = max(np.abs(reference.trajectory_at(t).get_j_world_CoM(t)[:2]).max() for t in ts)
    e = 1e-5
    shortest = min(p.duration for p in reference.phases if not p.is_double)
    plan = reference.footstep_plan.footsteps
    distance = max(
        np.linalg.norm(plan[k].p_world_sole - plan[k - 2].p_world_sole) for k in range(2, len(plan))
    )
    V = (
        1.5
        * max(distance, 2.0 * max(footsteps.timing.swing_heights) / (1 - gait.foot_rise_ratio))
        / shortest
    )
    times = sorted({p.t_start for p in reference.phases[1:]} | set(trajectory.starts[1:]))
    for t in times:
        before, at, after = reference.sample(t - e), reference.sample(t), reference.sample(t + e)
        r = after.p_world_com - before.p_world_com - 2 * e * at.v_world_com
        assert np.abs(r).max() <= J * e**3 / 3 + 1e-12, t
        r = after.v_world_com - before.v_world_com - 2 * e * at.a_world_com
        assert np.abs(r).max() <= J * e**2 + 1e-12, t
        for name in ("T_world_left", "T_world_right"):
            jump = getattr(after, name)[:3, 3] - getattr(before, name)[:3, 3]
            assert np.linalg.norm(jump) <= 2 * e * V + 1e-12, (t, name)


def test_a_timing_of_the_gaits_own_durations_changes_nothing(small_start):
    """One row, the walk's own: the plan is bit for bit the one without a timing."""
    from udewalk.planning.steering import WalkTiming

    _, gait, placo_robot = small_start
    planner = PlacoWalkPlanner(placo_robot, gait)
    plain = planner.plan(4, LENGTH)
    steps = plain.footstep_plan.steps
    durations = [gait.startend_double_support_duration]
    for _ in range(steps):
        durations += [gait.single_support_duration, gait.double_support_duration]
    durations[-1] = gait.startend_double_support_duration
    timing = WalkTiming(tuple(durations), (gait.foot_height,) * steps)
    timed = planner.plan_along(plain.footstep_plan, timing=timing)
    for t in np.linspace(0.0, plain.t_end, 57):
        a, b = plain.sample(t), timed.sample(t)
        for name in ("p_world_com", "v_world_com", "a_world_com", "T_world_left", "T_world_right"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(
        plain.zmps(np.linspace(0, plain.t_end, 301)), timed.zmps(np.linspace(0, plain.t_end, 301))
    )
    with pytest.raises(InvalidParameterError, match="timing"):
        planner.plan_along(
            plain.footstep_plan, timing=WalkTiming(tuple(durations[:-2]), (0.02,) * (steps - 1))
        )


def test_the_zmp_of_stretched_supports_is_placos(timed):
    """``zmps`` on each phase's own samples equals PlaCo's ZMP at every time."""
    _, _, _, reference = timed
    ts = np.linspace(reference.t_start, reference.t_end - 1e-6, 997)
    expected = np.array([reference.zmp(t) for t in ts])
    np.testing.assert_allclose(reference.zmps(ts), expected, atol=1e-9)


def test_a_replan_walks_its_new_timing_and_swing_height(timed, small_start):
    """``replan_along`` at the double support after step 6 of the timed walk, back to the
    slow command: steps 7-10 at row 0.09 (0.47 s, 21 mm swing); the plan is unchanged
    before, the CoM continuous across (the bound of the test above)."""
    from udewalk.planning import CommandSchedule, StepLimits, VelocityCommand
    from udewalk.planning import footsteps_from_command as from_command

    gait, table, footsteps, reference = timed
    _, _, placo_robot = small_start
    t_replan = reference.phases[12].t_start  # the double support after step 6
    slow, fast = VelocityCommand(vx=0.05), VelocityCommand(vx=0.12)
    plan = reference.footstep_plan.footsteps
    by_side = {plan[0].side: plan[0], plan[1].side: plan[1]}
    new = from_command(
        CommandSchedule((0.0, T_FAST, t_replan), (slow, fast, slow)),
        by_side["left"].T_world_sole,
        by_side["right"].T_world_sole,
        steps=10,
        step_period=1.0,
        first_lift_off=1.0,
        feet_spacing=gait.feet_spacing,
        limits=StepLimits(gait.max_step_length, gait.max_lateral_step, gait.max_step_turn),
        first_swing=plan[0].side,
        sole=(gait.foot_length, gait.foot_width),
        gaits=table,
    )
    assert new.timing.rows == (0,) * 3 + (2,) * 3 + (0,) * 4
    replanned = PlacoWalkPlanner(placo_robot, gait).replan_along(
        reference, new.plan, t_replan, timing=new.timing
    )
    singles = [p.duration for p in replanned.phases if not p.is_double]
    np.testing.assert_allclose(singles, [0.47] * 3 + [0.45] * 3 + [0.47] * 4, atol=1e-9)
    for t in np.linspace(0.0, t_replan - 1e-3, 30):
        np.testing.assert_array_equal(
            reference.sample(t).p_world_com, replanned.sample(t).p_world_com
        )
    e = 1e-5
    ts = np.arange(t_replan - 0.2, t_replan + 0.2, 1e-3)
    J = max(np.abs(replanned.trajectory_at(t).get_j_world_CoM(t)[:2]).max() for t in ts)
    before, at, after = (replanned.sample(t_replan + d) for d in (-e, 0.0, e))
    r = after.p_world_com - before.p_world_com - 2 * e * at.v_world_com
    assert np.abs(r).max() <= J * e**3 / 3 + 1e-12
    r = after.v_world_com - before.v_world_com - 2 * e * at.a_world_com
    assert np.abs(r).max() <= J * e**2 + 1e-12
    steps = replanned.footstep_plan.footsteps
    apex = []
    for k, phase in enumerate(p for p in replanned.phases if not p.is_double):
        name = f"T_world_{steps[k + 2].side}"
        times = np.linspace(phase.t_start, phase.t_end, 201)
        apex.append(max(getattr(replanned.sample(t), name)[2, 3] for t in times))
    np.testing.assert_allclose(apex, [0.021] * 3 + [0.012] * 3 + [0.021] * 4, atol=1e-9)
