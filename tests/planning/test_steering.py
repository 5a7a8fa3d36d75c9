"""Velocity commands: footsteps against N analytic steps of (dx, dy, dtheta), clamping,
schedules, windowed planning of long walks, and replanning on a new command."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.planning import (
    CommandSchedule,
    PlacoWalkPlanner,
    StepLimits,
    VelocityCommand,
    WindowedTrajectory,
    footsteps_from_command,
    placo_planner,
)
from udewalk.planning.steering import GaitTable, GaitTiming, WalkTiming

SPACING = 0.2
PERIOD = 0.5
LIMITS = StepLimits(max_step_length=0.3, max_lateral_step=0.05, max_step_turn=0.3)


def _soles(spacing: float = SPACING) -> tuple[np.ndarray, np.ndarray]:
    left, right = np.eye(4), np.eye(4)
    left[1, 3], right[1, 3] = spacing / 2, -spacing / 2
    return left, right


def _plan(command: VelocityCommand | CommandSchedule, steps: int, **kw):  # noqa: ANN202
    left, right = _soles()
    return footsteps_from_command(
        command,
        left,
        right,
        steps=steps,
        step_period=PERIOD,
        first_lift_off=1.0,
        feet_spacing=SPACING,
        limits=kw.pop("limits", LIMITS),
        **kw,
    )


def _yaw(T: np.ndarray) -> float:
    return math.atan2(T[1, 0], T[0, 0])


def _rot(a: float) -> np.ndarray:
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def test_straight_command_is_n_steps_of_dx() -> None:
    plan = _plan(VelocityCommand(vx=0.4), steps=6).plan  # dx = 0.2 m
    steps = plan.footsteps[2:]
    assert [f.side for f in plan.footsteps] == ["left", "right"] + ["left", "right"] * 3
    for k, f in enumerate(steps[:-1], start=1):
        np.testing.assert_allclose(
            f.p_world_sole[:2], [0.2 * k, SPACING / 2 * (1 if k % 2 else -1)]
        )
    # the last step closes beside the one before; N steps walk (N - 1) dx
    np.testing.assert_allclose(steps[-1].p_world_sole[:2], [1.0, -SPACING / 2], atol=1e-12)
    assert plan.distance == pytest.approx(5 * 0.2)


def test_turning_command_follows_the_composed_headings() -> None:
    """A circle of (dx, 0, dtheta) steps: heading k at sum_j R(j dtheta) (dx, 0), yaw k dtheta."""
    vx, yaw_rate, n = 0.2, 0.4, 8
    dx, dtheta = vx * PERIOD, yaw_rate * PERIOD
    plan = _plan(VelocityCommand(vx=vx, yaw_rate=yaw_rate), steps=n).plan
    for k, f in enumerate(plan.footsteps[2:-1], start=1):
        heading = sum((_rot(j * dtheta) @ [dx, 0.0] for j in range(k)), np.zeros(2))
        side = 1.0 if f.side == "left" else -1.0
        expected = heading + _rot(k * dtheta) @ [0.0, side * SPACING / 2]
        np.testing.assert_allclose(f.p_world_sole[:2], expected, atol=1e-12)
        assert _yaw(f.T_world_sole) == pytest.approx(k * dtheta)
    # turning left: the left foot opens first
    assert plan.footsteps[2].side == "left"
    # the feet end side by side, both at (n - 1) dtheta
    last, before = plan.footsteps[-1], plan.footsteps[-2]
    assert _yaw(last.T_world_sole) == pytest.approx((n - 1) * dtheta)
    assert np.linalg.norm(last.p_world_sole - before.p_world_sole) == pytest.approx(SPACING)


def test_turning_in_place_rotates_the_feet_about_the_heading() -> None:
    plan = _plan(VelocityCommand(yaw_rate=-0.5), steps=5).plan  # dtheta = -0.25 rad
    assert plan.footsteps[2].side == "right"  # turning right: the right foot first
    for k, f in enumerate(plan.footsteps[2:-1], start=1):
        assert np.linalg.norm(f.p_world_sole[:2]) == pytest.approx(SPACING / 2)
        assert _yaw(f.T_world_sole) == pytest.approx(-0.25 * k)


def test_lateral_command_opens_then_closes_the_feet() -> None:
    """vy = 0.08 m/s: dy = 0.04 m per step; the feet open to spacing + 2 dy and close
    to spacing, the heading (their midpoint) moving dy per step."""
    dy, n = 0.04, 7
    plan = _plan(VelocityCommand(vy=dy / PERIOD), steps=n).plan
    feet = plan.footsteps
    assert feet[2].side == "left"  # stepping left: the left foot leads
    for k in range(1, n):
        new, other = feet[k + 1], feet[k]
        gap = new.p_world_sole[1] - other.p_world_sole[1]
        gap = gap if new.side == "left" else -gap
        assert gap == pytest.approx(SPACING + 2 * dy if new.side == "left" else SPACING)
        np.testing.assert_allclose(new.p_world_sole[0], 0.0, atol=1e-12)
    # after each right (closing) step the feet are at the spacing, centred on k dy
    for k in range(2, n, 2):
        mid = 0.5 * (feet[k + 1].p_world_sole[1] + feet[k].p_world_sole[1])
        assert mid == pytest.approx(k * dy)


def test_a_command_beyond_the_limits_is_clamped_and_reported() -> None:
    result = _plan(VelocityCommand(vx=2.0, vy=-1.0, yaw_rate=0.1), steps=4)
    np.testing.assert_allclose(result.increments[0], [0.3, -0.05, 0.05])
    assert len(result.warnings) == 1
    warning = result.warnings[0]
    for word in ("vx=2", "walking.max_step_length", "vy=-1", "walking.max_lateral_step"):
        assert word in warning
    assert "yaw_rate" not in warning  # within its limit
    feet = result.plan.footsteps
    assert feet[3].p_world_sole[0] - feet[2].p_world_sole[0] == pytest.approx(0.3, abs=0.02)
    assert not _plan(VelocityCommand(vx=0.5), steps=4).warnings


def test_a_command_faster_than_the_fastest_gait_is_clamped_to_its_speed() -> None:
    """|(vx, vy)| = 0.5 m/s beyond a 0.25 m/s fastest gait: each increment is 0.25 m/s x
    the period along the command's direction (0.6, 0.8), the yaw rate kept, and one
    warning names the command, the limit and its spec field."""
    wide = StepLimits(max_step_length=1.0, max_lateral_step=1.0, max_step_turn=1.0)
    limited = StepLimits(1.0, 1.0, 1.0, max_speed=0.25)
    result = _plan(VelocityCommand(vx=0.3, vy=0.4), steps=5, limits=limited, robot_name="r")
    step = 0.25 * PERIOD * np.array([0.6, 0.8])
    np.testing.assert_allclose(result.increments[:4], np.tile([*step, 0.0], (4, 1)), atol=1e-15)
    for k in range(5):  # straight: heading k at k increments
        np.testing.assert_allclose(result.headings[k][:2, 2], k * step, atol=1e-15)
    assert result.warnings == (
        "command clamped: |v|=0.5 m/s is beyond r's fastest gait measured feasible, "
        "0.25 m/s (walking.gait_by_speed): clamped to 0.25 m/s",
    )
    turning = _plan(VelocityCommand(vx=-0.5, yaw_rate=0.2), steps=3, limits=limited)
    np.testing.assert_allclose(turning.increments[0], [-0.25 * PERIOD, 0.0, 0.2 * PERIOD])
    # at the limit: nothing to clamp; without the bound the command is walked as asked
    assert not _plan(VelocityCommand(vx=0.25), steps=3, limits=limited).warnings
    free = _plan(VelocityCommand(vx=0.3, vy=0.4), steps=3, limits=wide)
    np.testing.assert_allclose(free.increments[0], [0.15, 0.2, 0.0])
    assert not free.warnings


def test_a_command_beyond_the_fastest_gait_with_overridden_timing_is_walked_and_warned() -> None:
    """clamp_speed=False (the walk overrides the gait timing the table was measured with):
    the increments are the command's, the step limits still clamp, and the warning says
    the command is beyond the fastest measured gait."""
    limits = StepLimits(0.3, 0.05, 0.3, max_speed=0.25, clamp_speed=False)
    result = _plan(VelocityCommand(vx=0.4), steps=3, limits=limits, robot_name="r")
    np.testing.assert_allclose(result.increments[0], [0.2, 0.0, 0.0])
    (warning,) = result.warnings
    assert warning.startswith("command beyond the measured gaits: |v|=0.4 m/s is beyond r's")
    assert "0.25 m/s (walking.gait_by_speed)" in warning and "not clamped" in warning
    both = _plan(VelocityCommand(vx=0.8), steps=3, limits=limits)
    np.testing.assert_allclose(both.increments[0], [0.3, 0.0, 0.0])
    (warning,) = both.warnings
    assert "walking.gait_by_speed" in warning and "walking.max_step_length" in warning
    with pytest.raises(InvalidParameterError, match="max_speed"):
        StepLimits(0.3, 0.05, 0.3, max_speed=0.0)


def test_a_schedule_is_read_at_each_lift_off(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text("[[command]]\nt = 0.0\nvx = 0.4\n[[command]]\nt = 2.0\nyaw_rate = 0.4\n")
    schedule = CommandSchedule.from_toml(path)
    assert schedule.at(1.99) == VelocityCommand(vx=0.4)
    assert schedule.at(2.0) == VelocityCommand(yaw_rate=0.4)
    result = _plan(schedule, steps=6)  # lift-offs at 1.0, 1.5, 2.0, 2.5, 3.0
    np.testing.assert_allclose(result.increments[:, 0], [0.2, 0.2, 0.0, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(result.increments[:, 2], [0.0, 0.0, 0.2, 0.2, 0.2, 0.0])
    assert CommandSchedule((1.0,), (VelocityCommand(vx=1.0),)).at(0.5) == VelocityCommand()


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ("[[command]]\nvx = 0.1\n", "command[0].t"),
        ("[[command]]\nt = 0\nvx = nan\n", "command[0].vx"),
        ("[[command]]\nt = 0\nspeed = 1\n", "command[0].speed"),
        ("[[command]]\nt = 1\n[[command]]\nt = 0.5\n", "command[1].t"),
        ("[[command]]\nt = -1\n", "command[0].t"),
        ("vx = 1\n", "vx"),
        ("[[command", "command"),
    ],
)
def test_bad_command_files_name_the_value(tmp_path: Path, text: str, name: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(InvalidParameterError) as info:
        CommandSchedule.from_toml(path)
    assert info.value.name == name


def test_bad_command_values() -> None:
    with pytest.raises(InvalidParameterError, match="yaw_rate"):
        VelocityCommand(yaw_rate=math.inf)
    with pytest.raises(InvalidParameterError, match="vx"):
        VelocityCommand(vx="fast")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="command"):
        CommandSchedule.of(0.3)  # type: ignore[arg-type]


def test_a_long_walk_is_planned_in_windows_of_bounded_size(small_start, monkeypatch) -> None:
    """30 steps: windows of 4 + 4 steps, each segment spanning at most one window's
    time; its CoM matches the single QP over the whole walk (7 um apart)."""
    _, gait, placo_robot = small_start
    planner = PlacoWalkPlanner(placo_robot, gait, dynamics_filter=None)
    windowed = planner.plan(30, 0.05)
    trajectory = windowed.trajectory
    assert isinstance(trajectory, WindowedTrajectory)
    window = placo_planner.WINDOW_STEPS + placo_planner.PREVIEW_STEPS
    assert len(trajectory.trajectories) == math.ceil((30 - window) / placo_planner.WINDOW_STEPS) + 1
    longest = gait.walk_duration(window) + 1e-6
    for start, segment in zip(trajectory.starts, trajectory.trajectories, strict=True):
        assert segment.t_end - start <= longest
    monkeypatch.setattr(placo_planner, "WINDOW_STEPS", 100)  # one QP
    single = planner.plan(30, 0.05)
    assert not isinstance(single.trajectory, WindowedTrajectory)
    t = np.arange(0.0, single.t_end, 0.01)
    error = max(np.linalg.norm(windowed.com(s) - single.com(s)) for s in t)
    assert error < 2e-5  # 7 um measured
    assert [p.stance for p in windowed.phases] == [p.stance for p in single.phases]


@pytest.mark.slow
def test_a_200_step_talos_walk_plans() -> None:
    """The whole plan of a 200-step LIPM walk (IK start pose, windows, dense ZMP check,
    dynamics filter): it took 16 s and 0.23 GB on a loaded 2-core machine."""
    from udewalk.experiments.walk import WalkConfig, prepare_walk

    prepared = prepare_walk(WalkConfig(robot="talos", steps=200, step_length=0.15))
    reference = prepared.reference
    assert len(reference.phases) == 2 * 200 + 1
    assert reference.footstep_plan.distance == pytest.approx(199 * 0.15, abs=1e-6)
    assert reference.zmp_check is not None and reference.zmp_check.ok  # type: ignore[attr-defined]


def test_tight_turns_keep_the_soles_apart() -> None:
    """Talos' 22 x 13.4 cm soles 17 cm apart, turning in place 0.3 rad a step: pivoting
    about the heading leaves 2.7 mm between toe and heel; the footsteps move outward
    until the soles keep 2 cm (PlaCo's margin), and only then."""
    from udewalk.planning.steering import SOLE_GAP, sole_gap

    sole = (0.22, 0.134)
    left, right = _soles(0.17)
    kwargs = dict(steps=8, step_period=1.0, first_lift_off=1.0, feet_spacing=0.17)
    plain = footsteps_from_command(
        VelocityCommand(yaw_rate=0.3), left, right, **kwargs, limits=LIMITS
    )
    kept = footsteps_from_command(
        VelocityCommand(yaw_rate=0.3), left, right, **kwargs, limits=LIMITS, sole=sole
    )
    gaps = [
        sole_gap(f.T_world_sole, g.T_world_sole, sole)
        for plan in (plain, kept)
        for f, g in zip(plan.plan.footsteps[1:], plan.plan.footsteps[:-1], strict=True)
    ]
    n = len(plain.plan.footsteps) - 1
    assert min(gaps[:n]) == pytest.approx(0.0027, abs=5e-4)
    assert min(gaps[n:]) >= SOLE_GAP - 1e-9
    for f, g in zip(plain.plan.footsteps, kept.plan.footsteps, strict=True):
        assert _yaw(f.T_world_sole) == pytest.approx(_yaw(g.T_world_sole))  # turns unchanged
    straight = footsteps_from_command(
        VelocityCommand(vx=0.2), left, right, **kwargs, limits=LIMITS, sole=sole
    )  # parallel soles 3.6 cm apart: untouched
    for f in straight.plan.footsteps[2:]:
        assert abs(f.p_world_sole[1]) == pytest.approx(0.085)


def test_a_command_after_the_walk_is_reported() -> None:
    """6 steps lift off at 1.0, 1.5, ..., 3.5 s; the fifth (3.0 s) is the last that moves
    the heading: a command from 3.2 s is never walked and the warning says so."""
    schedule = CommandSchedule((0.0, 3.0, 3.2), (VelocityCommand(vx=0.2),) * 3)
    warnings = _plan(schedule, steps=6).warnings
    assert len(warnings) == 1 and "t=3.2 s" in warnings[0] and "more steps" in warnings[0]


def _swing_clearance_brute(T_from, T_to, T_stance, sole, n=2001) -> float:  # noqa: ANN001
    """The swing clearance by dense sampling and the two-rectangle gap of ``sole_gap``."""
    from udewalk.planning.steering import sole_gap

    yaw_a, yaw_b = _yaw(T_from), _yaw(T_to)
    best = math.inf
    for s in np.linspace(0.0, 1.0, n):
        T = np.eye(4)
        T[:2, :2] = _rot(yaw_a + s * math.remainder(yaw_b - yaw_a, 2 * math.pi))
        T[:3, 3] = T_from[:3, 3] + s * (T_to[:3, 3] - T_from[:3, 3])
        best = min(best, sole_gap(T, T_stance, sole))
    return best


def test_swing_clearance_of_a_straight_step_is_the_gap_between_the_rows() -> None:
    """Parallel soles 17 cm apart (13.4 cm wide): a straight swing past the stance sole
    keeps 36 mm, the lateral gap, whatever its length; a swing that crosses
    the stance sole's line overlaps it by up to its width."""
    from udewalk.planning.steering import swing_clearance

    sole = (0.22, 0.134)
    stance = np.eye(4)
    stance[1, 3] = 0.085
    start, end = np.eye(4), np.eye(4)
    start[:2, 3], end[:2, 3] = (-0.25, -0.085), (0.25, -0.085)
    assert swing_clearance(start, end, stance, sole) == pytest.approx(0.036, abs=1e-12)
    across = end.copy()
    across[1, 3] = 0.085 + 0.3  # ends on the far side: passes through the stance sole
    assert swing_clearance(start, across, stance, sole) < -0.05


def test_swing_clearance_matches_dense_sampling_of_the_turning_swing() -> None:
    """Talos' 0.25 m, 0.3 rad steps: the right sole, turning 0.6 rad on its way past the
    left one, overlaps it by ~21 mm (dense sampling of the same path agrees to 0.1 mm)."""
    from udewalk.planning.steering import swing_clearance

    sole = (0.22, 0.134)
    left, right = _soles(0.17)
    kwargs = dict(steps=6, step_period=1.0, first_lift_off=1.0, feet_spacing=0.17)
    plan = footsteps_from_command(
        VelocityCommand(vx=0.25, yaw_rate=0.3), left, right, **kwargs, limits=LIMITS
    ).plan.footsteps
    for j in (2, 3, len(plan) - 1):  # first, steady, last
        args = (plan[j - 2].T_world_sole, plan[j].T_world_sole, plan[j - 1].T_world_sole, sole)
        assert swing_clearance(*args) == pytest.approx(_swing_clearance_brute(*args), abs=1e-4)
    worst = swing_clearance(plan[1].T_world_sole, plan[3].T_world_sole, plan[2].T_world_sole, sole)
    assert worst == pytest.approx(-0.021, abs=1e-3)


def test_a_long_turning_step_is_scaled_into_the_swing_envelope() -> None:
    """Talos, 0.25 m/s with 0.3 rad/s in 1 s steps: each within its own limit, together
    the swing foot hits the stance foot. The clamped steps keep the 1 cm swing
    clearance (checked by dense sampling), all three increments scaled by one factor
    (the turning radius kept) to the largest that does (1 % more breaks it), and the
    warning says so; a circle whose swings already clear is untouched."""
    from udewalk.planning.steering import SWING_GAP, _Layout

    sole = (0.22, 0.134)
    left, right = _soles(0.17)
    kwargs = dict(steps=10, step_period=1.0, first_lift_off=1.0, feet_spacing=0.17)
    asked = VelocityCommand(vx=0.25, yaw_rate=0.3)
    result = footsteps_from_command(asked, left, right, **kwargs, limits=LIMITS, sole=sole)
    steps = result.increments[:-1]
    scale = steps[0, 0] / 0.25
    assert 0.5 < scale < 0.95
    np.testing.assert_allclose(steps, np.tile([0.25 * scale, 0.0, 0.3 * scale], (9, 1)))
    footsteps = result.plan.footsteps
    for j in (2, 3, 4, len(footsteps) - 1):  # first, steady (both sides), last
        gap = _swing_clearance_brute(
            footsteps[j - 2].T_world_sole,
            footsteps[j].T_world_sole,
            footsteps[j - 1].T_world_sole,
            sole,
        )
        assert gap >= SWING_GAP - 2e-4
    assert min(result.swing_gaps) == pytest.approx(SWING_GAP, abs=5e-4)  # at the edge
    # 1 % longer steps leave the envelope
    layout = _Layout(left, right, "left", 0.17, sole, 0.02)
    wider, _ = layout.place(result.increments * np.array([[1.01]] * 9 + [[1.0]]))
    assert min(layout.swing_gaps(wider)) < SWING_GAP
    [warning] = result.warnings
    assert warning.startswith("command clamped: vx=0.25 m/s")
    assert "swing clearance" in warning and "same turning radius" in warning
    assert f"vx={0.25 * scale:.3f} m/s" in warning and f"yaw_rate={0.3 * scale:.3f}" in warning
    circle = footsteps_from_command(
        VelocityCommand(vx=0.2, yaw_rate=0.2), left, right, **kwargs, limits=LIMITS, sole=sole
    )
    assert circle.warnings == ()
    np.testing.assert_allclose(circle.increments[:-1], np.tile([0.2, 0.0, 0.2], (9, 1)))
    assert min(circle.swing_gaps) == pytest.approx(0.0136, abs=5e-4)


def test_the_swing_envelope_scales_only_the_command_that_leaves_it() -> None:
    """A schedule forward 0.3 m/s, then 0.25 m/s with 0.3 rad/s: the straight steps keep
    their length, the turning ones are scaled; every swing clears."""
    from udewalk.planning.steering import SWING_GAP

    sole = (0.22, 0.134)
    left, right = _soles(0.17)
    schedule = CommandSchedule(
        (0.0, 4.0), (VelocityCommand(vx=0.25), VelocityCommand(vx=0.25, yaw_rate=0.3))
    )
    result = footsteps_from_command(
        schedule,
        left,
        right,
        steps=12,
        step_period=1.0,
        first_lift_off=1.0,
        feet_spacing=0.17,
        limits=LIMITS,
        sole=sole,
    )
    straight = [k for k, c in enumerate(result.commands[:-1]) if c.yaw_rate == 0.0]
    turning = [k for k, c in enumerate(result.commands[:-1]) if c.yaw_rate != 0.0]
    assert straight and turning
    np.testing.assert_allclose(result.increments[straight], [[0.25, 0.0, 0.0]] * len(straight))
    assert np.all(result.increments[turning, 2] < 0.3)
    assert np.all(result.swing_gaps >= SWING_GAP - 1e-9)
    assert len(result.warnings) == 1 and "yaw_rate=0.3 rad/s" in result.warnings[0]


# --- gait timing per step (a GaitTable) ---------------------------------------------

SLOW = GaitTiming(0.7, 0.3, 1.05, 0.05)  # 1.0 s steps
FAST = GaitTiming(0.6, 0.2, 0.9, 0.03)  # 0.8 s steps
TABLE = GaitTable((0.25, 0.35), (SLOW, FAST))


def test_a_gait_table_serves_the_first_row_reaching_the_speed() -> None:
    assert [TABLE.row_for(v) for v in (0.0, 0.2, 0.25, 0.26, 0.35, 1.0)] == [0, 0, 0, 1, 1, 1]
    assert TABLE.for_speed(0.3) is FAST
    assert FAST.step_period == pytest.approx(0.8)
    with pytest.raises(InvalidParameterError, match=r"speeds\[1\]"):
        GaitTable((0.3, 0.2), (SLOW, FAST))
    with pytest.raises(InvalidParameterError, match="speeds"):
        GaitTable((0.3,), (SLOW, FAST))
    with pytest.raises(InvalidParameterError, match=r"timings\[0\]"):
        GaitTable((0.3,), ((0.7, 0.3, 1.05, 0.05),))  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError, match="single_support_duration"):
        GaitTiming(0.0, 0.3, 1.0, 0.05)
    with pytest.raises(InvalidParameterError, match="support_durations"):
        WalkTiming((1.0, 0.7), (0.05,))


def test_each_step_walks_the_row_of_its_command() -> None:
    """Slow (0.2 m/s, row 0: 1.0 s steps) then fast (0.3 m/s, row 1: 0.8 s steps) from
    t = 3.5 s: steps lift off at 1.05, 2.05, 3.05, 4.05 (the first fast one), 4.85, ...;
    each moves v x its own period: 0.2 m slow, 0.24 m fast."""
    schedule = CommandSchedule((0.0, 3.5), (VelocityCommand(vx=0.2), VelocityCommand(vx=0.3)))
    out = _plan(schedule, steps=7, gaits=TABLE)
    timing = out.timing
    assert timing is not None
    assert timing.rows == (0, 0, 0, 1, 1, 1, 1)
    np.testing.assert_allclose(timing.lift_offs, [1.05, 2.05, 3.05, 4.05, 4.85, 5.65, 6.45])
    expected = [1.05] + [0.7, 0.3] * 3 + [0.6, 0.2] * 3 + [0.6, 0.9]
    np.testing.assert_allclose(timing.support_durations, expected, atol=1e-12)
    assert timing.swing_heights == (0.05,) * 3 + (0.03,) * 4
    assert timing.duration == pytest.approx(sum(expected))
    np.testing.assert_allclose(out.increments[:, 0], [0.2] * 3 + [0.24] * 3 + [0.0], atol=1e-12)
    xs = [f.p_world_sole[0] for f in out.plan.footsteps]
    np.testing.assert_allclose(np.diff(xs[1:-1]), [0.2] * 3 + [0.24] * 3, atol=1e-12)


def test_the_first_double_support_is_the_row_of_the_command_at_the_start() -> None:
    """Standing (row 0) until 0.5 s, then fast: the first double support is row 0's
    1.05 s, and every step (lifting off from 1.05 s) row 1's."""
    schedule = CommandSchedule((0.5,), (VelocityCommand(vx=0.3),))
    timing = _plan(schedule, steps=3, gaits=TABLE).timing
    assert timing is not None
    np.testing.assert_allclose(timing.support_durations, [1.05, 0.6, 0.2, 0.6, 0.2, 0.6, 0.9])
    assert timing.rows == (1, 1, 1)


def test_a_one_row_walk_is_the_walk_of_that_step_period() -> None:
    """A constant command with a table: the footsteps of the row's one step period."""
    command = VelocityCommand(vx=0.3, yaw_rate=0.2)
    timed = _plan(command, steps=6, gaits=TABLE)
    left, right = _soles()
    plain = footsteps_from_command(
        command,
        left,
        right,
        steps=6,
        step_period=FAST.step_period,
        first_lift_off=FAST.startend_double_support_duration,
        feet_spacing=SPACING,
        limits=LIMITS,
    )
    for a, b in zip(timed.plan.footsteps, plain.plan.footsteps, strict=True):
        np.testing.assert_array_equal(a.T_world_sole, b.T_world_sole)
    assert plain.timing is None
    with pytest.raises(InvalidParameterError, match="gaits"):
        _plan(command, steps=2, gaits=(SLOW,))
