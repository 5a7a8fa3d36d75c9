"""A rerun into the same ``--out``: the previous run's outputs this run does not rewrite go.

Policy (:class:`udewalk.io.RunFolder`, "remove-stale"): when a run starts, the
files of the folder a walk writes (and those the previous summary lists) are
removed; files udewalk does not write are kept.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from .conftest import run_cli, strict_loads

_WALK = ("walk", "--robot", "small_humanoid", "--steps", "1")


def test_a_rerun_without_plots_leaves_no_old_plots_or_replay(tmp_path: Path) -> None:
    out = tmp_path / "run"
    out.mkdir()
    old = ("com.png", "zmp.png", "capture_point.png", "joints.png", "stepping.png", "torques.png")
    for name in (*old, "replay.html", "trajectory.npz"):
        (out / name).write_text("from the previous run")
    (out / "extra_plot.png").write_text("listed by the previous summary")
    (out / "notes.txt").write_text("the user's own file")
    (out / ".udewalk-tmp.trajectory.npz.x1.tmp.npz").write_text("a killed run's temporary")
    previous = {"outcome": "completed", "files": {"extra": str(out / "extra_plot.png")}}
    (out / "summary.json").write_text(json.dumps(previous))
    result = run_cli(*_WALK, "--no-plots", "--no-replay", "--out", str(out))
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "summary.json", "trajectory.npz"]
    summary = strict_loads((out / "summary.json").read_text())
    assert summary["outcome"] == "completed"
    assert set(summary["files"]) == {"summary", "trajectory"}


@pytest.mark.slow
def test_plots_are_listed_in_the_last_summary_and_removed_by_a_rerun(tmp_path: Path) -> None:
    out = tmp_path / "run"
    first = run_cli(*_WALK, "--no-replay", "--out", str(out))
    assert first.returncode == 0, first.stderr
    summary = strict_loads((out / "summary.json").read_text())
    plots = {Path(f).name for f in summary["files"].values()} - {"summary.json", "trajectory.npz"}
    assert plots and all(name.endswith(".png") for name in plots)
    assert {p.name for p in out.iterdir()} == plots | {"summary.json", "trajectory.npz"}
    second = run_cli(*_WALK, "--no-plots", "--no-replay", "--out", str(out))
    assert second.returncode == 0, second.stderr
    assert sorted(p.name for p in out.iterdir()) == ["summary.json", "trajectory.npz"]
