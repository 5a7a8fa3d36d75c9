"""Walks steered by velocity commands: CLI flags and command files, bad values, the
summary's velocities against the command, clamping, and a MuJoCo turning walk."""

import json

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


@pytest.mark.slow
def test_talos_fast_turn_clamped_walks_in_mujoco(tmp_path) -> None:
    """The clamped 0.25 m/s + 0.3 rad/s command in MuJoCo (it fell before the clamp, the
    swing foot hitting the stance foot): completed, the legs apart, every count zero."""
    result = run_walk(
        WalkConfig(
            robot="talos",
            plant="mujoco",
            steps=3,  # the second step is the one whose swing hit the stance heel
            command=VelocityCommand(vx=0.25, yaw_rate=0.3),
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
    assert s["min_leg_distance_m"] > 0.005  # 8.7 mm measured over 10 steps
