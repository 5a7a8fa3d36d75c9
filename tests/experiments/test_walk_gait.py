"""Your own robot: a spec path walks like a shipped name, gait parameters from the spec,
a walk file and the command line take effect, bad ones are named."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from udewalk.cli import main
from udewalk.errors import InvalidParameterError, RobotSpecError
from udewalk.experiments.push import PushSetup, run_push
from udewalk.experiments.walk import WalkConfig, run_walk
from udewalk.experiments.walk_file import read_walk_file, walk_config
from udewalk.experiments.walk_tuning import default_tuning
from udewalk.robots import load_robot
from udewalk.robots._data import robots_dir
from udewalk.robots.spec import GaitOverrides

STEPS = 3
#: A push the robot balanced ("survived": the push loop's name before the shared names).
BALANCED = ("recovered", "survived")


def _copy_small_humanoid(folder: Path, extra_walking: str = "") -> Path:
    """The small humanoid's spec and URDF copied to ``folder``, renamed ``my_bot``,
    with ``extra_walking`` lines appended to its ``[walking]`` table."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copy(robots_dir() / "small_humanoid.urdf", folder / "small_humanoid.urdf")
    text = (robots_dir() / "small_humanoid.toml").read_text()
    text = text.replace('name = "small_humanoid"', 'name = "my_bot"')
    text = text.replace("[walking]\n", f"[walking]\n{extra_walking}")
    path = folder / "my_bot.toml"
    path.write_text(text)
    return path


@pytest.fixture
def my_bot(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("UDEWALK_CACHE", str(tmp_path / "cache"))
    return _copy_small_humanoid(tmp_path / "my_bot")


def _walk(robot: str, **changes: Any) -> dict[str, Any]:
    config = WalkConfig(robot=robot, steps=STEPS, write_plots=False, write_replay=False, **changes)
    result = run_walk(config)
    assert result.outcome == "completed", result.summary["failure"]
    soles = np.array(result.reference.footstep_plan.T_world_soles)
    return {"summary": result.summary, "data": {**result.data, "footsteps": soles}}


def test_a_copied_spec_walks_exactly_like_the_shipped_robot(my_bot: Path) -> None:
    shipped = _walk("small_humanoid")
    copied = _walk(str(my_bot))
    assert copied["summary"]["robot"] == "my_bot"
    for key in ("t", "q", "com", "com_ref", "zmp", "support", "footsteps"):
        np.testing.assert_array_equal(copied["data"][key], shipped["data"][key], err_msg=key)
    for key in ("com_tracking_rms_m", "com_tracking_max_m", "single_support_s", "feet_spacing_m"):
        assert copied["summary"][key] == shipped["summary"][key], key


def test_shipped_robots_keep_todays_gait() -> None:
    """Today's hard-coded rules (walk_tuning's docstring): single support 2.5/omega to
    10 ms, double supports 0.5 and 1.5 of it, swing apex 6 % of z_c."""
    for name, single, samples in (("small_humanoid", 0.47, 16), ("talos", 0.75, 16)):
        gait = default_tuning(load_robot(name)).gait
        assert gait.single_support_duration == single
        assert gait.single_support_timesteps == samples
        assert gait.double_support_ratio == 0.5 and gait.startend_double_support_ratio == 1.5
        assert gait.foot_height == round(0.06 * gait.com_height, 3)
        assert gait.trunk_pitch == 0.0
        # Talos' spec sets the 0.1 m side step measured feasible (robots/talos.toml)
        assert gait.max_lateral_step == (0.1 if name == "talos" else 0.05)


def test_overridden_gait_is_walked(my_bot: Path) -> None:
    """Durations, step width and swing apex measured on the walk: the summary's
    duration, the footstep plan and the soles' forward kinematics of the recorded q."""
    gait = GaitOverrides(
        single_support_duration=0.6,
        double_support_duration=0.2,
        startend_double_support_duration=0.8,
        feet_spacing=0.12,
        swing_height=0.03,
    )
    walk = _walk(str(my_bot), gait=gait)
    s, data = walk["summary"], walk["data"]
    assert s["duration_s"] == pytest.approx(2 * 0.8 + STEPS * 0.6 + (STEPS - 1) * 0.2, abs=1e-9)
    assert (s["single_support_s"], s["feet_spacing_m"], s["swing_height_m"]) == (0.6, 0.12, 0.03)
    assert s["double_support_s"] == pytest.approx(0.2, abs=1e-12)
    lateral = np.abs(np.diff(data["footsteps"][:, 1, 3]))
    np.testing.assert_allclose(lateral, 0.12, atol=1e-9)
    robot = load_robot(str(my_bot))
    z = {
        side: np.array([robot.frame_placement(side, q).translation[2] for q in data["q"][::5]])
        for side in ("left_foot", "right_foot")
    }
    for side, heights in z.items():
        assert heights.max() - heights.min() == pytest.approx(0.03, abs=5e-4), side
    assert s["com_tracking_max_m"] < 2e-4 and s["joint_position_violations"] == 0


def test_the_spec_gait_is_used_and_an_override_beats_it(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("UDEWALK_CACHE", str(tmp_path / "cache"))
    path = _copy_small_humanoid(tmp_path, "single_support_duration = 0.6\nswing_height = 0.025\n")
    robot = load_robot(str(path))
    gait = default_tuning(robot).gait
    assert (gait.single_support_duration, gait.foot_height) == (0.6, 0.025)
    assert gait.double_support_duration == pytest.approx(0.3)  # still half a single support
    gait = default_tuning(robot, GaitOverrides(swing_height=0.02)).gait
    assert (gait.single_support_duration, gait.foot_height) == (0.6, 0.02)


def test_defaults_scale_from_an_overridden_com_height() -> None:
    z_c = 0.33
    tuning = default_tuning(load_robot("small_humanoid"), GaitOverrides(com_height=z_c))
    omega = math.sqrt(9.81 / z_c)
    assert tuning.gait.com_height == z_c
    assert tuning.gait.single_support_duration == round(2.5 / omega, 2)
    assert tuning.gait.foot_height == round(0.06 * z_c, 3)
    assert tuning.settling_time == round(4.0 / (3.0 * omega), 3)


def test_double_supports_get_whole_generator_samples() -> None:
    gait = default_tuning(
        load_robot("small_humanoid"),
        GaitOverrides(single_support_duration=0.75, double_support_duration=0.2),
    ).gait
    n = gait.single_support_timesteps
    assert n >= 16
    for ratio in (gait.double_support_ratio, gait.startend_double_support_ratio):
        assert ratio * n == pytest.approx(round(ratio * n), abs=1e-6)


@pytest.mark.parametrize(
    ("overrides", "name", "message"),
    [
        ({"swing_height": 0.5}, "swing_height", "below the CoM height"),
        ({"feet_spacing": 0.08}, "feet_spacing", "must exceed foot_width"),
        ({"zmp_margin": 0.04}, "zmp_margin", "leaves no room"),
        ({"double_support_duration": 0.1234}, "double_support_duration", "must be a multiple"),
        (
            {"startend_double_support_duration": 0.4321},
            "startend_double_support_duration",
            "must be a multiple",
        ),
    ],
)
def test_inconsistent_gait_names_the_parameter(overrides, name, message) -> None:
    with pytest.raises(InvalidParameterError, match=message) as info:
        default_tuning(load_robot("small_humanoid"), GaitOverrides(**overrides))
    assert info.value.name == name


def test_walk_file_values_and_flags_over_them(tmp_path: Path, my_bot: Path) -> None:
    file = my_bot.parent / "walk.toml"
    file.write_text(
        'robot = "my_bot.toml"\ncontroller = "sfc"\nsteps = 2\nstep_length = 0.05\n'
        'pushes = ["t=1.5,fy=1,duration=0.1"]\n'
        "[gait]\nsingle_support_duration = 0.6\nswing_height = 0.03\n"
    )
    kwargs = read_walk_file(file)
    assert kwargs["robot"] == str(my_bot)  # relative to the file's folder
    assert kwargs["gait"] == GaitOverrides(single_support_duration=0.6, swing_height=0.03)
    config = walk_config(file, steps=4, gait=GaitOverrides(swing_height=0.02), controller=None)
    assert (config.steps, config.controller, config.step_length) == (4, "sfc", 0.05)
    assert config.gait == GaitOverrides(single_support_duration=0.6, swing_height=0.02)
    assert config.pushes[0].start == 1.5


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ("robots = 'talos'\n", "robots"),
        ("robot = 'talos'\n[gait]\nstep_width = 0.2\n", "gait.step_width"),
        ("robot = 'talos'\n[gait]\nswing_height = -1\n", "swing_height"),
        ("robot = 'talos'\npushes = 't=1,fy=2'\n", "pushes"),
        ("robot = 'talos'\ngait = 3\n", "gait"),
        ("robot = = 'talos'\n", "config"),
        ("steps = 3\n", "robot"),
    ],
)
def test_bad_walk_file_names_the_key(tmp_path: Path, text: str, name: str) -> None:
    file = tmp_path / "walk.toml"
    file.write_text(text)
    with pytest.raises(InvalidParameterError) as info:
        walk_config(file)
    assert info.value.name == name


def test_cli_walk_of_a_spec_path_with_a_walk_file_and_gait_flags(
    capsys, tmp_path: Path, my_bot: Path
) -> None:
    file = tmp_path / "walk.toml"
    file.write_text(f'robot = "{my_bot}"\nsteps = 2\n[gait]\nswing_height = 0.03\n')
    status = main(
        ["walk", "--config", str(file), "--single-support", "0.6", "--double-support", "0.2"]
        + ["--step-width", "0.12", "--out", str(tmp_path / "out"), "--json", "--no-plots"]
        + ["--no-replay"]
    )
    out, err = capsys.readouterr()
    assert status == 0, err
    s = json.loads(out)
    assert s["robot"] == "my_bot" and s["steps"] == 2
    assert (s["single_support_s"], s["feet_spacing_m"], s["swing_height_m"]) == (0.6, 0.12, 0.03)
    assert s["duration_s"] == pytest.approx(2 * 0.9 + 2 * 0.6 + 0.2, abs=1e-9)
    assert "walk my_bot" not in err  # progress is drawn only on a terminal


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--swing-height", "-0.01"], "swing_height=-0.01: must be > 0"),
        (["--single-support", "0"], "single_support_duration=0.0: must be > 0"),
        (["--double-support", "9"], "double_support_duration=9.0: must be <= 5.0 s"),
        (["--step-width", "0.05"], "feet_spacing=0.05: must exceed foot_width"),
        (["--trunk-pitch", "2"], "trunk_pitch=2.0: must be within"),
        (["--com-height", "-1"], "com_height=-1.0: must be > 0"),
        (["--config", "nowhere.toml"], "config='nowhere.toml': cannot read"),
    ],
)
def test_cli_bad_gait_exits_2_with_one_line(capsys, tmp_path: Path, args, message) -> None:
    status = main(["walk", "--robot", "small_humanoid", *args, "--out", str(tmp_path / "o")])
    out, err = capsys.readouterr()
    assert status == 2
    assert out == ""
    assert err.count("\n") == 1 and message in err, err


def test_cli_walk_without_a_robot_exits_2(capsys) -> None:
    assert main(["walk", "--steps", "2"]) == 2
    assert "robot=None" in capsys.readouterr().err


def test_cli_walk_of_a_missing_spec_file_exits_2(capsys, tmp_path: Path) -> None:
    assert main(["walk", "--robot", str(tmp_path / "none.toml")]) == 2
    assert "spec file not found" in capsys.readouterr().err


def test_cli_robots_takes_a_spec_path(capsys, my_bot: Path) -> None:
    assert main(["robots", str(my_bot), "--json"]) == 0
    assert "my_bot" in capsys.readouterr().out


def test_standing_push_of_a_spec_path(my_bot: Path) -> None:
    setup: dict[str, Any] = {"force": 3.0, "direction_deg": 90.0}
    copied = run_push(PushSetup(robot=str(my_bot), **setup))
    shipped = run_push(PushSetup(robot="small_humanoid", **setup))
    assert copied.outcome == shipped.outcome and copied.outcome in BALANCED
    assert copied.max_com_deviation == shipped.max_com_deviation


@pytest.mark.slow
def test_walking_push_of_a_spec_path(my_bot: Path) -> None:
    result = run_push(
        PushSetup(robot=str(my_bot), phase="walking", steps=2, force=3.0, direction_deg=90.0)
    )
    assert result.outcome in BALANCED, result.fall
    np.testing.assert_allclose(result.force_estimate, result.push_force, atol=0.15 * 3.0)


def test_spec_errors_still_name_the_file(tmp_path: Path) -> None:
    path = _copy_small_humanoid(tmp_path, "swing_height = -0.03\n")
    with pytest.raises(RobotSpecError, match="walking.swing_height: must be > 0"):
        run_walk(WalkConfig(robot=str(path), steps=1))
