"""The ``udewalk walk`` command line: JSON on stdout, progress on stderr, exit codes."""

import json

import pytest

from udewalk.cli import main


def _walk(capsys, *args):
    status = main(["walk", *args])
    out, err = capsys.readouterr()
    return status, out, err


def test_json_summary_on_stdout_and_progress_on_stderr(capsys, tmp_path):
    status, out, err = _walk(
        capsys,
        "--robot",
        "small_humanoid",
        "--controller",
        "sfc",
        "--steps",
        "2",
        "--step-length",
        "0.05",
        "--push",
        "t=1.5,fy=1,duration=0.1",
        "--out",
        str(tmp_path),
        "--json",
        "--no-replay",
        "--no-plots",
    )
    assert status == 0
    summary = json.loads(out)  # nothing but the summary on stdout
    assert summary["robot"] == "small_humanoid" and summary["controller"] == "sfc"
    assert summary["steps"] == 2 and summary["step_length_m"] == 0.05
    assert summary["distance_m"] == pytest.approx(0.05, abs=1e-3)
    assert summary["pushes"][0]["force_in_world"] == [0.0, 1.0, 0.0]
    assert "walk small_humanoid sfc" not in err  # progress is drawn only on a terminal
    assert json.loads((tmp_path / "summary.json").read_text())["outcome"] == "completed"


def test_robot_failure_exits_1_with_the_summary_written(capsys, tmp_path):
    status, out, _ = _walk(
        capsys,
        "--robot",
        "small_humanoid",
        "--steps",
        "4",
        "--push",
        "t=2.0,fy=40,duration=0.2",
        "--out",
        str(tmp_path),
        "--json",
        "--no-replay",
        "--no-plots",
    )
    assert status == 1
    assert json.loads(out)["outcome"] == "ik_diverged"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--robot", "asimo"], "robot='asimo': unknown robot"),
        (["--robot", "talos", "--step-length", "0.5"], "step_length=0.5: longer than talos's"),
        (["--robot", "talos", "--steps", "0"], "steps=0: must be a positive integer"),
        (["--robot", "talos", "--steps", "-2"], "steps=-2: must be a positive integer"),
        (["--robot", "g1", "--steps", "2", "--push", "t=20,fy=5"], "push[0]="),
        (["--robot", "talos", "--push", "t=1,fy=x"], "push="),
    ],
)
def test_bad_input_exits_2_with_one_line(capsys, tmp_path, args, message):
    status, out, err = _walk(capsys, *args, "--out", str(tmp_path / "out"))
    assert status == 2
    assert out == ""
    assert err.count("\n") == 1 and message in err, err
    assert not (tmp_path / "out").exists()


def test_unknown_controller_is_an_argparse_error(capsys):
    with pytest.raises(SystemExit) as info:
        main(["walk", "--robot", "talos", "--controller", "pid"])
    assert info.value.code == 2
    assert "invalid choice: 'pid'" in capsys.readouterr().err
