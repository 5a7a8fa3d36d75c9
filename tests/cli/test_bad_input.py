"""Bad input to any command: one line on stderr, exit status 2, before any work.

The table runs through :func:`udewalk.cli.main` in-process (the same code path as
the console script, milliseconds per row); a few rows also run as a subprocess,
as a user types them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from udewalk.cli import main
from udewalk.robots._data import robots_dir

from .conftest import run_cli

_SMALL = ["--robot", "small_humanoid"]


def _spec_with(tmp_path: Path, *, urdf_old: str = "", urdf_new: str = "", **walking: float) -> str:
    """A copy of the small humanoid's spec (and URDF), edited."""
    urdf = (robots_dir() / "small_humanoid.urdf").read_text()
    (tmp_path / "robot.urdf").write_text(urdf.replace(urdf_old, urdf_new, 1) if urdf_old else urdf)
    spec = (robots_dir() / "small_humanoid.toml").read_text()
    spec = spec.replace('file = "small_humanoid.urdf"', f'file = "{tmp_path / "robot.urdf"}"')
    for key, value in walking.items():
        lines = spec.splitlines()
        lines = [f"{key} = {value}" if ln.startswith(f"{key} =") else ln for ln in lines]
        spec = "\n".join(lines) + "\n"
    path = tmp_path / "robot.toml"
    path.write_text(spec)
    return str(path)


# Each row: a function of tmp_path giving the arguments, and what the one line says.
ROWS: list[tuple[str, Callable[[Path], list[str]], str]] = [
    # sizes, bounded before anything is allocated
    (
        "walk-steps-1e9",
        lambda p: ["walk", *_SMALL, "--steps", "1000000000"],
        "steps=1000000000: must be <= 100",
    ),
    (
        "walk-steps-1e5",
        lambda p: ["walk", *_SMALL, "--steps", "100000"],
        "steps=100000: must be <= 100",
    ),
    (
        "walk-steps-0",
        lambda p: ["walk", *_SMALL, "--steps", "0"],
        "steps=0: must be a positive integer",
    ),
    (
        "push-start-1e6",
        lambda p: ["push", *_SMALL, "--start", "1e6"],
        "start=1000000.0: must be <= 600",
    ),
    (
        "push-recovery",
        lambda p: ["push", *_SMALL, "--recovery", "1e9"],
        "recovery=1000000000.0: must be <= 600",
    ),
    (
        "push-horizon",
        lambda p: ["push", *_SMALL, "--start", "400", "--recovery", "300"],
        "start + duration + recovery=700.1",
    ),
    (
        "push-resolution",
        lambda p: ["push", *_SMALL, "--find-max", "--resolution", "1e-14"],
        "resolution=1e-14: must be >= 0.01 N",
    ),
    (
        "push-walking-steps",
        lambda p: ["push", *_SMALL, "--phase", "walking", "--steps", "100000"],
        "steps=100000: must be <= 100",
    ),
    # pushes
    ("push-twice-t", lambda p: ["walk", *_SMALL, "--push", "t=1,t=3,fy=10"], "t is given twice"),
    # output folders
    (
        "walk-out-file",
        lambda p: ["walk", *_SMALL, "--out", str(_file(p))],
        "is an existing file, not a folder",
    ),
    (
        "walk-out-in-file",
        lambda p: ["walk", *_SMALL, "--out", str(_file(p) / "sub")],
        "which is a file, not a folder",
    ),
    (
        "walk-out-proc",
        lambda p: ["walk", *_SMALL, "--out", "/proc/udewalk-x"],
        "out='/proc/udewalk-x': cannot be written",
    ),
    ("walk-out-sys", lambda p: ["walk", *_SMALL, "--out", "/sys/udewalk-x"], "Permission denied"),
    (
        "paper-out-file",
        lambda p: ["paper", "--out", str(_file(p))],
        "is an existing file, not a folder",
    ),
    (
        "paper-out-in-file",
        lambda p: ["paper", "--out", str(_file(p) / "a" / "b")],
        "which is a file, not a folder",
    ),
    ("paper-out-proc", lambda p: ["paper", "--out", "/proc/udewalk-x"], "cannot be written"),
    # robot models checked at load
    (
        "robots-nan-inertial",
        lambda p: [
            "robots",
            _spec_with(p, urdf_old='xyz="0 0 0.0283759"', urdf_new='xyz="nan 0 0.0283759"'),
        ],
        "inertial origin xyz='nan 0 0.0283759' must be 3 finite numbers",
    ),
    (
        "robots-negative-mass",
        lambda p: ["robots", _spec_with(p, urdf_old='value="2.09964"', urdf_new='value="-2.7"')],
        "link 'torso': mass '-2.7' must be a finite number >= 0",
    ),
    (
        "robots-com-height",
        lambda p: ["robots", _spec_with(p, com_height=0.5)],
        "walking.com_height = 0.5 m, but the CoM of the model at the initial posture is 0.3529 m",
    ),
    (
        "push-com-height",
        lambda p: ["push", "--robot", _spec_with(p, com_height=1.5)],
        "walking.com_height = 1.5 m",
    ),
]


def _file(tmp_path: Path) -> Path:
    path = tmp_path / "a_file"
    path.write_text("not a folder")
    return path


@pytest.mark.parametrize(("make_args", "message"), [r[1:] for r in ROWS], ids=[r[0] for r in ROWS])
def test_bad_input_is_one_line_and_exit_2(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    make_args: Callable[[Path], list[str]],
    message: str,
) -> None:
    args = make_args(tmp_path)
    status = main(args)
    out, err = capsys.readouterr()
    assert status == 2
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"udewalk {args[0]}: error: ")
    assert message in lines[0]
    assert not (tmp_path / "a_file").is_dir()
    assert sorted(p.name for p in tmp_path.iterdir()) in (
        [],
        ["a_file"],
        ["robot.toml", "robot.urdf"],
    )  # nothing written, no folder made


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["walk", *_SMALL, "--steps", "1000000000"], "must be <= 100"),
        (["push", *_SMALL, "--start", "1e6"], "must be <= 600"),
        (["paper", "--out", "/proc/udewalk-x"], "cannot be written"),
    ],
    ids=["walk-steps", "push-start", "paper-out"],
)
def test_bad_input_as_a_user_types_it(args: list[str], message: str) -> None:
    result = run_cli(*args)
    assert result.returncode == 2
    assert result.stdout == ""
    assert "Traceback" not in result.stderr
    assert message in result.stderr.splitlines()[-1]


def test_a_nan_inertial_is_one_line_without_urdfdoms_complaints(tmp_path: Path) -> None:
    spec = _spec_with(tmp_path, urdf_old='xyz="0 0 0.0283759"', urdf_new='xyz="nan 0 0.0283759"')
    result = run_cli("robots", spec)
    assert result.returncode == 2
    assert result.stderr.splitlines() == [
        f"udewalk robots: error: urdf: {tmp_path / 'robot.urdf'}: link 'torso': inertial "
        "origin xyz='nan 0 0.0283759' must be 3 finite numbers"
    ]
