"""``udewalk push --out DIR`` and ``--push SPEC``, driven as a user does (a subprocess).

A standing push of the small humanoid writes what a walk writes (strict
``summary.json``, ``trajectory.npz``, the plots, ``replay.html``), the saved run
rebuilds with ``udewalk plot`` / ``udewalk replay``, a rerun without plots leaves
none of the old ones, and a SIGINT leaves a summary naming it. ``--push`` takes the
syntax of ``udewalk walk --push`` and means what the polar flags mean.
"""

from __future__ import annotations

import json
import math
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from udewalk.cli import build_parser
from udewalk.cli.push import push_arguments

from .conftest import run_cli, start_cli, strict_loads

#: A push the small humanoid recovers from (its bound is ~19 N), 0.5 s into the run.
PUSH = ("--robot", "small_humanoid", "--push", "fy=5,duration=0.1", "--recovery", "1.5")
FORCE_Y, START, DURATION = 5.0, 0.5, 0.1  # [N], [s], [s]


@pytest.mark.slow
def test_push_out_writes_a_run_folder_that_reloads(tmp_path: Path) -> None:
    out = tmp_path / "push"
    result = run_cli("push", *PUSH, "--out", str(out), timeout=300)
    assert result.returncode == 0, result.stderr
    assert f"written to {out}" in result.stdout
    summary = strict_loads((out / "summary.json").read_text())
    assert summary["outcome"] == "recovered" and summary["failure"] is None
    assert summary["setup"]["force"] == FORCE_Y
    assert summary["setup"]["direction_deg"] == pytest.approx(90.0)
    assert "strict" in summary  # the CLI's verdict is in the folder's summary too
    plots = {
        "com", "zmp", "zmp_top", "disturbance", "capture_point", "com_height",
        "base_orientation", "joints", "contact_forces", "cop", "torques",
    }  # fmt: skip
    assert set(summary["files"]) == {"summary", "trajectory", "replay"} | plots
    assert sorted(p.name for p in out.iterdir()) == sorted(
        Path(f).name for f in summary["files"].values()
    )
    with np.load(out / "trajectory.npz") as npz:
        data = {k: npz[k] for k in npz.files}
    t = data["t"]
    assert len(t) == summary["timing"]["ticks"]
    pushing = (t >= START + 1e-6) & (t < START + DURATION - 1e-6)
    expected = np.tile([0.0, FORCE_Y, 0.0], (int(pushing.sum()), 1))
    np.testing.assert_allclose(data["push_force"][pushing], expected, atol=1e-9)
    assert not np.any(data["push_force"][~((t >= START - 1e-6) & (t < START + DURATION + 1e-6))])
    mass = summary["capture_point_bound"]["mass"]
    np.testing.assert_allclose(data["d"][pushing, 1], FORCE_Y / mass)  # d = F / m
    assert data["q"].shape[1] == 7 + len(data["joint_names"]) == 7 + data["tau"].shape[1]
    assert data["joint_position_limits"].shape == (2, len(data["joint_names"]))
    assert data["phases"].shape[1] == 3 and data["footsteps"].shape[1:] == (4, 4)
    assert (out / "replay.html").stat().st_size < 5e6

    again = tmp_path / "again"
    rebuilt = run_cli("plot", str(out), "--to", str(again))
    assert rebuilt.returncode == 0, rebuilt.stderr
    assert {Path(line).stem for line in rebuilt.stdout.split()} == plots
    replayed = run_cli("replay", str(out), "--to", str(again / "replay.html"))
    assert replayed.returncode == 0, replayed.stderr

    # The same folder again without plots and replay: none of the old ones stay.
    bare = run_cli("push", *PUSH, "--no-plots", "--no-replay", "--out", str(out), timeout=300)
    assert bare.returncode == 0, bare.stderr
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "trajectory.npz"]


@pytest.mark.slow
def test_an_interrupted_push_names_the_signal_in_its_summary(tmp_path: Path) -> None:
    out = tmp_path / "push"
    # balance must hold 20 s to count as recovered: the run lasts long enough to stop
    proc = start_cli("push", *PUSH[:-1], "30", "--hold-time", "20", "--out", str(out))
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline:
            try:
                if json.loads((out / "summary.json").read_text())["outcome"] == "running":
                    break
            except (OSError, ValueError, KeyError):
                pass
            time.sleep(0.05)
        time.sleep(3.0)  # into the run loop
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    summary = strict_loads((out / "summary.json").read_text())
    assert summary["outcome"] == "interrupted"
    assert summary["failure"]["signal"] == "SIGTERM"
    assert summary["failure"]["message"] == "interrupted by SIGTERM"
    assert "replay.html" not in {p.name for p in out.iterdir()}  # skipped when interrupted
    with np.load(out / "trajectory.npz") as npz:
        assert npz["t"][-1] == pytest.approx(summary["failure"]["t"])


def _push_args(*argv: str) -> tuple[Any, ...]:
    return push_arguments(build_parser().parse_args(["push", *argv]))


@pytest.mark.parametrize(
    ("spec", "flags"),
    [
        ("fy=30", ("--force", "30", "--direction", "90")),
        ("fx=3,fy=-3,duration=0.25", ("--force", str(math.hypot(3, 3)), "--direction", "-45",
                                      "--duration", "0.25")),
        ("t=1.5,fx=-40,body=torso", ("--force", "40", "--direction", "180", "--start", "1.5",
                                     "--body", "torso")),
    ],
)  # fmt: skip
def test_push_spec_means_what_the_polar_flags_mean(spec: str, flags: tuple[str, ...]) -> None:
    from_spec, from_flags = _push_args("--push", spec), _push_args(*flags)
    assert from_spec[:3] == pytest.approx(from_flags[:3])  # force, direction, duration
    assert from_spec[3:] == from_flags[3:]  # body, start


def test_push_defaults_without_spec_or_flags() -> None:
    assert _push_args() == (100.0, 0.0, 0.1, "trunk", None)


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (("--push", "fy=30", "--force", "20"), "not both"),
        (("--push", "fy=30", "--push", "fx=1"), "give --push once"),
        (("--push", "fy=30,fz=-10"), "horizontal"),
        (("--push", "fy=30,speed=2"), "unknown keys"),
        (("--push", "duration=0.2", "--find-max"), "direction"),
        (("--push", "fy=30", "--find-max", "--out", "x"), "--find-max writes no folder"),
    ],
)
def test_bad_push_specs_give_one_line_and_exit_2(
    tmp_path: Path, argv: tuple[str, ...], says: str
) -> None:
    result = run_cli("push", "--robot", "small_humanoid", *argv, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert says in result.stderr.strip().splitlines()[-1]
    assert not (tmp_path / "x").exists()


@pytest.mark.slow
def test_an_interrupted_push_without_a_folder_exits_130() -> None:
    proc = start_cli("push", *PUSH[:-1], "30", "--hold-time", "20")
    try:
        time.sleep(8.0)  # robot loaded, the loop under way (it lasts > 20 s simulated)
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert stderr.rstrip().endswith("udewalk push: interrupted")
    assert "Traceback" not in stderr
