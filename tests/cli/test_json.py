"""Every JSON the CLI prints or writes is strict (no NaN/Infinity; non-finite values are null)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from .conftest import UDEWALK, cli_env, run_cli, strict_loads

# A push of 1e9 N throws the robot away at once: metrics over no samples are NaN.
_HUGE_WALK_PUSH = ("--push", "t=0,fz=-1e9,duration=0.01")
_SMALL = ("--robot", "small_humanoid")


def _has_null(obj: object) -> bool:
    if obj is None:
        return True
    if isinstance(obj, dict):
        return any(_has_null(v) for v in obj.values())
    if isinstance(obj, list):
        return any(_has_null(v) for v in obj)
    return False


@pytest.mark.parametrize(
    ("args", "expects_null"),
    [
        pytest.param(("paper", "--json", "--no-figures"), False, id="paper"),
        pytest.param(("robots", "small_humanoid", "--json"), False, id="robots"),
        pytest.param(
            ("push", *_SMALL, "--recovery", "0.3", "--force", "1e9", "--json"), True, id="push-huge"
        ),
        pytest.param(
            ("push", *_SMALL, "--recovery", "0.3", "--find-max", "--resolution", "40", "--json"),
            False,
            id="push-find-max",
        ),
    ],
)
def test_printed_json_is_strict(args: tuple[str, ...], expects_null: bool) -> None:
    result = run_cli(*args)
    assert result.returncode in (0, 1), result.stderr
    data = strict_loads(result.stdout)
    if expects_null:  # the non-finite metrics became null
        assert _has_null(data)


def test_walk_json_and_summary_are_strict(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ("walk", *_SMALL, "--plant", "mujoco", "--steps", "1", *_HUGE_WALK_PUSH)
    result = run_cli(*args, "--json", "--no-plots", "--no-replay", "--out", str(out))
    assert result.returncode == 1, result.stderr  # the robot fell
    printed = strict_loads(result.stdout)
    written = strict_loads((out / "summary.json").read_text())
    assert printed == written
    assert written["outcome"] not in ("completed", "running")


@pytest.mark.parametrize(
    "args",
    [
        pytest.param(("robots", "--json"), id="robots"),
        pytest.param(("paper", "--json", "--no-figures"), id="paper"),
    ],
)
def test_closed_stdout_is_quiet(args: tuple[str, ...]) -> None:
    """``udewalk ... --json | head``: no traceback, status 0."""
    proc = subprocess.Popen(
        [*UDEWALK, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=cli_env(),
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader goes away before anything is written (`| head -0`)
    stderr = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, stderr
    assert "Traceback" not in stderr and "BrokenPipe" not in stderr
