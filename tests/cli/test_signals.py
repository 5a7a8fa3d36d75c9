"""Whatever stops ``udewalk walk``, ``summary.json`` ends with a final outcome.

Runs the CLI as a user does (a subprocess) on a LIPM walk of the small humanoid
and sends it SIGINT once, twice in quick succession, SIGTERM, or SIGINT the
moment the first summary appears; a bad push body found only when the plant is
built ends the summary with ``error``.
"""

from __future__ import annotations

import json
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from .conftest import run_cli, start_cli, strict_loads

#: Long enough (about 15 s simulated, a few seconds of wall time) to be interrupted.
STEPS = "20"


def _wait_for_running(summary: Path, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if json.loads(summary.read_text())["outcome"] == "running":
                return
        except (OSError, ValueError, KeyError):
            pass
        time.sleep(0.01)
    raise AssertionError(f"{summary} never said running")


def _check_folder_after_interrupt(out: Path, *, before_the_loop: bool) -> dict[str, Any]:
    names = sorted(p.name for p in out.iterdir())
    summary: dict[str, Any] = strict_loads((out / "summary.json").read_text())
    assert summary["outcome"] == "interrupted"
    if before_the_loop and names == ["summary.json"]:
        return summary  # stopped while the plant was built: nothing recorded yet
    assert names == ["summary.json", "trajectory.npz"], names  # no temporaries left
    with np.load(out / "trajectory.npz") as data:
        assert len(data["t"]) == summary["ticks"]
    return summary


@pytest.mark.parametrize(
    "signals",
    [
        pytest.param([(0.3, signal.SIGINT)], id="sigint"),
        pytest.param([(0.3, signal.SIGINT), (0.05, signal.SIGINT)], id="sigint-twice"),
        pytest.param([(0.3, signal.SIGINT), (0.0, signal.SIGTERM)], id="sigint-then-sigterm"),
        pytest.param([(0.3, signal.SIGTERM)], id="sigterm"),
        pytest.param([(0.0, signal.SIGINT)], id="sigint-at-first-summary"),
    ],
)
def test_a_signal_leaves_a_final_summary(
    tmp_path: Path, small_walk_args: list[str], signals: list[tuple[float, int]]
) -> None:
    out = tmp_path / "run"
    proc = start_cli(*small_walk_args, "--steps", STEPS)
    try:
        _wait_for_running(out / "summary.json")
        for delay, signum in signals:
            time.sleep(delay)
            proc.send_signal(signum)
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert stderr.rstrip().endswith("udewalk walk: interrupted")
    at_once = signals[0][0] == 0.0
    summary = _check_folder_after_interrupt(out, before_the_loop=at_once)
    # The summary names the signal that stopped the run: the first one, or either of two
    # sent at once (each may reach another thread first; Python then handles that one).
    sent_first = {signal.Signals(signals[0][1]).name}
    sent_first |= {signal.Signals(signum).name for delay, signum in signals[1:] if delay == 0.0}
    named = summary["failure"]["signal"]
    assert named in sent_first
    assert summary["failure"]["message"] == f"interrupted by {named}"
    if not at_once:
        assert 0 < summary["ticks"] < 15_000  # stopped during the walk
        assert 0.0 < summary["failure"]["t"] == pytest.approx(summary["t_end_s"])


def test_bad_push_body_found_late_ends_the_summary_with_error(tmp_path: Path) -> None:
    out = tmp_path / "run"
    result = run_cli(
        "walk",
        "--robot",
        "small_humanoid",
        "--plant",
        "mujoco",
        "--steps",
        "2",
        "--push",
        "t=1,fy=10,body=nosuchbody",
        "--no-plots",
        "--no-replay",
        "--out",
        str(out),
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "nosuchbody" in result.stderr.splitlines()[-1]
    summary = strict_loads((out / "summary.json").read_text())
    assert summary["outcome"] == "error"
    assert summary["failure"]["type"] == "InvalidParameterError"
    assert "nosuchbody" in summary["failure"]["message"]
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]
