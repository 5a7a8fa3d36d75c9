"""Walks steered by velocity commands: CLI flags and command files, bad values, the
summary's velocities against the command, clamping, and a MuJoCo turning walk."""

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from udewalk.cli import main
from udewalk.experiments.walk import WalkConfig, prepare_walk, run_walk
from udewalk.experiments.walk_tuning import default_tuning
from udewalk.planning import CommandSchedule, VelocityCommand
from udewalk.robots import load_robot
from udewalk.robots.spec import GaitOverrides


def _walk(capsys, *args):
    status = main(["walk", *args])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (["--vx", "nan"], "vx"),
        (["--yaw-rate", "inf"], "yaw_rate"),
        (["--vx", "0.1", "--step-length", "0.05"], "step_length"),
        (["--command", "/nonexistent/c.toml"], "command"),
        (["--command", "/nonexistent/c.toml", "--vy", "0.1"], "command"),
    ],
)
def test_bad_commands_give_one_line_and_exit_2(capsys, tmp_path, args, name) -> None:
    status, out, err = _walk(capsys, "--robot", "small_humanoid", *args, "--out", str(tmp_path))
    assert status == 2
    assert err.count("\n") == 1 and name in err
    assert not (tmp_path / "summary.json").exists()  # refused before any work


def test_a_command_file_walk_reports_each_segment(capsys, tmp_path) -> None:
    """--command: forward, then a left turn in place; the summary lists the schedule
    and compares the steady steps' velocities with the commands in force."""
    robot = load_robot("small_humanoid")
    gait = default_tuning(robot, speed=0.05).gait
    period = gait.single_support_duration + gait.double_support_duration
    lift_off = gait.startend_double_support_duration
    path = tmp_path / "c.toml"
    t_turn = lift_off + 3 * period  # the fourth step on turns
    path.write_text(f"[[command]]\nt = 0\nvx = 0.05\n[[command]]\nt = {t_turn}\nyaw_rate = 0.3\n")
    status, out, _ = _walk(
        capsys,
        *("--robot", "small_humanoid", "--steps", "8", "--command", str(path)),
        *("--out", str(tmp_path / "w"), "--json", "--no-replay", "--no-plots"),
    )
    assert status == 0
    summary = json.loads(out)
    assert summary["command"] == CommandSchedule.from_toml(path).as_list()
    assert summary["warnings"] == []
    # steady steps 2..7 (6 intervals: steps 2, 3 forward, 4..7 turning)
    assert summary["steady_steps"] == 6
    assert summary["commanded_velocity_m_s"] == pytest.approx([0.05 * 2 / 6, 0.0])
    assert summary["commanded_yaw_rate_rad_s"] == pytest.approx(0.3 * 4 / 6)
    assert summary["planned_velocity_m_s"] == pytest.approx([0.05 * 2 / 6, 0.0], abs=1e-9)
    assert summary["planned_yaw_rate_rad_s"] == pytest.approx(0.3 * 4 / 6)
    assert summary["mean_velocity_m_s"] == pytest.approx([0.05 * 2 / 6, 0.0], abs=2e-3)
    assert summary["mean_yaw_rate_rad_s"] == pytest.approx(0.3 * 4 / 6, abs=2e-3)
    forward, turn = summary["command_segments"]
    assert (forward["t"], forward["vx"], forward["steps"]) == (0.0, 0.05, 2)
    assert forward["mean_velocity_m_s"] == pytest.approx([0.05, 0.0], abs=2e-3)
    assert forward["mean_yaw_rate_rad_s"] == pytest.approx(0.0, abs=2e-3)
    assert (turn["yaw_rate"], turn["steps"]) == (0.3, 4)
    assert turn["planned_yaw_rate_rad_s"] == pytest.approx(0.3)
    assert turn["mean_yaw_rate_rad_s"] == pytest.approx(0.3, abs=2e-3)
    assert turn["mean_velocity_m_s"] == pytest.approx([0.0, 0.0], abs=2e-3)


def test_a_command_beyond_the_limits_is_clamped_and_walked(tmp_path) -> None:
    """vx = 1 m/s is beyond the small humanoid's fastest gait measured feasible (its last
    walking.gait_by_speed row, 0.13 m/s): it is clamped to 0.13 m/s, the walk completes
    at 0.13 m/s on that row's timing, and the summary says so."""
    result = run_walk(
        WalkConfig(
            robot="small_humanoid",
            steps=5,
            command=VelocityCommand(vx=1.0),
            write_plots=False,
            write_replay=False,
        ),
        tmp_path,
    )
    summary = result.summary
    assert result.outcome == "completed"
    fastest = load_robot("small_humanoid").spec.gait.gait_by_speed[-1]
    assert fastest.speed == 0.13
    assert summary["warnings"] == [
        "command clamped: |v|=1 m/s is beyond small_humanoid's fastest gait measured "
        "feasible, 0.13 m/s (walking.gait_by_speed): clamped to 0.13 m/s"
    ]
    period = summary["single_support_s"] + summary["double_support_s"]
    assert summary["single_support_s"] == fastest.single_support_duration
    assert summary["double_support_s"] == fastest.double_support_duration
    assert summary["commanded_velocity_m_s"] == [1.0, 0.0]
    assert summary["planned_velocity_m_s"] == pytest.approx([0.13, 0.0])
    assert summary["mean_velocity_m_s"] == pytest.approx([0.13, 0.0], abs=2e-3)
    assert summary["step_length_m"] == pytest.approx(0.13 * period)
    assert summary["planned_distance_m"] == pytest.approx(4 * 0.13 * period)
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["warnings"] == summary["warnings"]


def test_a_command_beyond_the_fastest_gait_with_a_timing_override_is_walked_and_warned() -> None:
    """With the gait timing overridden (here the single support), the speed table's
    bound is only a warning: vx = 0.2 m/s is walked up to the 0.1 m step-length limit
    (0.2 m/s x 0.65 s = 0.13 m asked); without the override it is clamped to 0.13 m/s."""
    command = VelocityCommand(vx=0.2)
    overridden = prepare_walk(
        WalkConfig(
            robot="small_humanoid",
            steps=4,
            command=command,
            gait=GaitOverrides(single_support_duration=0.45),
        )
    ).controller.command_footsteps
    assert overridden is not None
    np.testing.assert_allclose(overridden.increments[:3, 0], 0.1)
    (warning,) = overridden.warnings
    assert "|v|=0.2 m/s is beyond small_humanoid's fastest gait measured feasible" in warning
    assert "(walking.gait_by_speed)" in warning and "not clamped" in warning
    assert "walking.max_step_length" in warning
    clamped = prepare_walk(
        WalkConfig(robot="small_humanoid", steps=4, command=command)
    ).controller.command_footsteps
    assert clamped is not None
    np.testing.assert_allclose(clamped.increments[:3, 0], 0.13 * (0.45 + 0.2))


@pytest.mark.slow
def test_a_mujoco_turning_walk_keeps_every_feasibility_count_at_zero(tmp_path) -> None:
    """The small humanoid (the cheapest robot to simulate) walking a tight left turn in
    MuJoCo: no joint-position, joint-velocity, torque or friction-cone violation."""
    result = run_walk(
        WalkConfig(
            robot="small_humanoid",
            plant="mujoco",
            steps=6,
            command=VelocityCommand(vx=0.05, yaw_rate=0.3),
            write_plots=False,
            write_replay=False,
        ),
        tmp_path,
    )
    s = result.summary
    assert result.outcome == "completed", s["failure"]
    for key in (
        "joint_position_violations",
        "joint_velocity_violations",
        "torque_limit_violations",
        "friction_cone_violations",
    ):
        assert s[key] == 0, key
    assert s["warnings"] == []
    assert s["mean_yaw_rate_rad_s"] == pytest.approx(0.3, abs=0.03)  # 0.286 measured
    assert s["mean_velocity_m_s"][0] == pytest.approx(0.05, abs=0.01)


def test_a_fast_turning_command_is_clamped_to_the_swing_envelope() -> None:
    """Talos, 0.25 m/s with 0.3 rad/s (1 s steps: 0.25 m and 0.3 rad, each within its
    own limit): the swing sole would pass 21 mm into the stance sole; the walk is
    planned with its steps scaled down together until the swing keeps 1 cm, and says so."""
    from udewalk.planning.steering import SWING_GAP

    footsteps = prepare_walk(
        WalkConfig(robot="talos", steps=6, command=VelocityCommand(vx=0.25, yaw_rate=0.3))
    ).controller.command_footsteps
    assert footsteps is not None
    assert min(footsteps.swing_gaps) >= SWING_GAP - 1e-9
    dx, dy, dtheta = footsteps.increments[1]
    assert dx < 0.25 and dtheta / dx == pytest.approx(0.3 / 0.25)
    assert any("swing clearance" in w for w in footsteps.warnings)


def _completed_in_mujoco(
    tmp_path: Path, steps: int, command: VelocityCommand | CommandSchedule
) -> dict[str, Any]:
    """The summary of a Talos command walk in MuJoCo, checked completed with zero joint
    position, velocity, torque, friction-cone and CoP-outside-the-foot counts."""
    result = run_walk(
        WalkConfig(
            robot="talos",
            plant="mujoco",
            steps=steps,
            command=command,
            write_plots=False,
            write_replay=False,
        ),
        tmp_path,
    )
    s = result.summary
    assert result.outcome == "completed", s["failure"]
    for key in (
        "joint_position_violations",
        "joint_velocity_violations",
        "torque_limit_violations",
        "friction_cone_violations",
        "cop_outside_sole_ticks",
    ):
        assert s[key] == 0, key
    return s


@pytest.mark.slow
def test_talos_fast_turn_clamped_walks_in_mujoco(tmp_path) -> None:
    """The clamped 0.25 m/s + 0.3 rad/s command in MuJoCo (it fell before the clamp, the
    swing foot hitting the stance foot): completed, the legs apart, every count zero."""
    # the second step is the one whose swing hit the stance heel
    s = _completed_in_mujoco(tmp_path, 3, VelocityCommand(vx=0.25, yaw_rate=0.3))
    assert s["min_leg_distance_m"] > 0.005  # 8.7 mm measured over 10 steps


# --- gait timing per command segment ------------------------------------------------


def _singles(reference) -> list[float]:  # noqa: ANN001
    return [round(p.duration, 9) for p in reference.phases if not p.is_double]


def test_each_segment_of_a_schedule_walks_its_own_row() -> None:
    """Talos, 0.2 m/s (row 0.25: 0.7 / 0.3 s) until 5 s, then 0.3 m/s (row 0.30: 0.6 /
    0.2 s): steps 1-4 lift off at 1.05, 2.05, 3.05, 4.05 s (slow), 5.05 s on fast; the
    CoM height is the walk's (the spec's, all Talos rows)."""
    schedule = CommandSchedule((0.0, 5.0), (VelocityCommand(vx=0.2), VelocityCommand(vx=0.3)))
    prepared = prepare_walk(WalkConfig(robot="talos", steps=12, command=schedule))
    reference = prepared.reference
    assert _singles(reference) == [0.7] * 4 + [0.6] * 8
    doubles = [round(p.duration, 9) for p in reference.phases[2:-1:2]]
    assert doubles == [0.3] * 4 + [0.2] * 7
    assert reference.phases[0].duration == pytest.approx(1.05)
    assert reference.phases[-1].duration == pytest.approx(0.9)
    xs = [f.p_world_sole[0] for f in reference.footstep_plan.footsteps]
    np.testing.assert_allclose(np.diff(xs[1:-1]), [0.2] * 4 + [0.24] * 7, atol=1e-9)
    heights = {round(float(reference.com(t)[2]), 12) for t in np.linspace(0, reference.t_end, 50)}
    assert heights == {prepared.tuning.gait.com_height}
    from udewalk.experiments.walk import gait_segments

    segments = gait_segments(prepared)
    assert [(s["first_step"], s["last_step"], s["single_support_s"]) for s in segments] == [
        (1, 4, 0.7),
        (5, 12, 0.6),
    ]


def test_a_constant_command_walks_one_row_as_before() -> None:
    """One command, one row: every support the row's (the walk's gait), as before the
    per-segment timing (whose plans are bit for bit the one-timing ones)."""
    prepared = prepare_walk(WalkConfig(robot="talos", steps=6, command=VelocityCommand(vx=0.3)))
    gait = prepared.tuning.gait
    assert _singles(prepared.reference) == [gait.single_support_duration] * 6
    assert prepared.reference.t_end == pytest.approx(gait.walk_duration(6))


def test_set_command_walks_the_new_commands_row_from_the_next_double_support() -> None:
    """Online: 0.2 m/s (0.7 / 0.3 s), then ``set_command(vx=0.3)`` at 2.5 s: the plan is
    the same until the next double support (2.75 s), the steps after it 0.6 / 0.2 s;
    across it the CoM position and velocity are continuous (|p(t+e) - p(t-e) - 2 e v|
    <= J e^3 / 3, |v(t+e) - v(t-e) - 2 e a| <= J e^2, J the largest jerk) and both feet
    stand still."""
    prepared = prepare_walk(WalkConfig(robot="talos", steps=10, command=VelocityCommand(vx=0.2)))
    controller = prepared.controller
    old = controller.reference
    t_replan = controller.set_command(VelocityCommand(vx=0.3), t=2.5)
    assert t_replan == pytest.approx(2.75)
    new = controller.reference
    assert _singles(new) == [0.7] * 2 + [0.6] * 8
    for t in np.linspace(0.0, t_replan - 1e-3, 40):
        np.testing.assert_array_equal(old.sample(t).p_world_com, new.sample(t).p_world_com)
    ts = np.arange(t_replan - 0.3, t_replan + 0.3, 1e-3)
    J = max(np.abs(new.trajectory_at(t).get_j_world_CoM(t)[:2]).max() for t in ts)
    e = 1e-5
    before, at, after = new.sample(t_replan - e), new.sample(t_replan), new.sample(t_replan + e)
    r = after.p_world_com - before.p_world_com - 2 * e * at.v_world_com
    assert np.abs(r).max() <= J * e**3 / 3 + 1e-12
    r = after.v_world_com - before.v_world_com - 2 * e * at.a_world_com
    assert np.abs(r).max() <= J * e**2 + 1e-12
    for name in ("T_world_left", "T_world_right"):  # a swing lands at rest: within e of
        # its touchdown it moves e^2 |a| / 2 at most (~1e-10 m here); a jump would be mm
        np.testing.assert_allclose(getattr(after, name), getattr(before, name), atol=1e-8)
    assert controller.command_footsteps.timing is not None  # kept by set_command


@pytest.mark.slow
def test_a_talos_schedule_of_two_speeds_is_feasible_in_mujoco(tmp_path) -> None:
    """Talos in MuJoCo, 0.2 m/s then 0.3 m/s from 4 s (the fourth step on), each at its
    row's timing: completed, every count zero, the multibody ZMP inside the soles in
    contact, each segment at its speed."""
    schedule = CommandSchedule((0.0, 4.0), (VelocityCommand(vx=0.2), VelocityCommand(vx=0.3)))
    s = _completed_in_mujoco(tmp_path, 10, schedule)
    assert s["zmp_multibody_outside_s"] == 0.0
    assert [g["single_support_s"] for g in s["gait_segments"]] == [0.7, 0.6]
    assert s["stepping"]["steps_taken"] == 0


def test_a_walk_takes_its_balance_criteria_or_names_a_bad_one() -> None:
    from udewalk.errors import InvalidParameterError
    from udewalk.metrics.balance import BalanceCriteria

    criteria = BalanceCriteria(hold_time=2.0)
    assert WalkConfig(robot="talos", balance=criteria).balance is criteria
    with pytest.raises(InvalidParameterError, match="balance"):
        WalkConfig(robot="talos", balance=2.0)  # type: ignore[arg-type]


def test_the_gait_table_is_the_specs_rows_at_the_walks_com_height() -> None:
    """G1's rows up to 0.24 m/s keep the spec's CoM height, those above 0.62 m: at a walk's
    0.62 m every row's swing apex is 6 % of 0.62 m (none sets its own), and each row keeps
    its timing; a timing override gives the walk one timing (no table)."""
    from udewalk.experiments.walk import command_gaits

    robot = load_robot("g1")
    table = command_gaits(robot, GaitOverrides(), 0.62)
    rows = robot.spec.gait.gait_by_speed
    assert table is not None and table.speeds == tuple(r.speed for r in rows)
    for row, timing in zip(rows, table.timings, strict=True):
        assert timing.single_support_duration == row.single_support_duration
        expected = 0.037 if row.swing_height is None else row.swing_height
        assert timing.swing_height == pytest.approx(expected)
    assert command_gaits(robot, GaitOverrides(single_support_duration=0.5), 0.62) is None
    assert command_gaits(robot, GaitOverrides(com_height=0.6), 0.6) is None
