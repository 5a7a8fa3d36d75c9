"""A saved walk read back: capture point, geometry round trip, `udewalk plot` and `replay`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from udewalk.cli import main
from udewalk.errors import InvalidParameterError
from udewalk.experiments.saved_run import (
    WalkGeometry,
    capture_point,
    footstep_sides,
    load_run,
    pushes_from_summary,
)

G = 9.81


def test_capture_point_of_the_lipm_modes() -> None:
    """c = a e^{omega t}: xi = 2 c (diverging mode); c = a e^{-omega t}: xi = 0."""
    h = 0.8
    omega = np.sqrt(G / h)
    t = np.linspace(0.0, 0.5, 5001)
    for sign, expected_factor in ((1.0, 2.0), (-1.0, 0.0)):
        c = np.zeros((t.size, 3))
        c[:, 0] = 0.01 * np.exp(sign * omega * t)
        c[:, 1] = -0.02 * np.exp(sign * omega * t)
        c[:, 2] = h
        xi = capture_point(t, c, gravity=G)
        np.testing.assert_allclose(xi[1:-1], expected_factor * c[1:-1, :2], atol=2e-7)


def test_capture_point_refuses_a_com_below_the_ground() -> None:
    with pytest.raises(InvalidParameterError, match="z > z_0"):
        capture_point([0.0, 1.0], np.zeros((2, 3)))


def test_footstep_sides_follow_the_initial_soles() -> None:
    T = np.repeat(np.eye(4)[None], 4, axis=0)
    T[:, 1, 3] = [-0.1, 0.1, -0.1, 0.1]  # right sole flies first
    assert footstep_sides(T) == ["right", "left", "right", "left"]


@pytest.fixture(scope="module")
def saved_walk(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("walk") / "run"
    status = main(
        [
            "walk",
            "--robot",
            "small_humanoid",
            "--steps",
            "3",
            "--push",
            "t=1.5,fx=0,fy=3,duration=0.2",
            "--out",
            str(out),
        ]
    )
    assert status == 0
    return out


def test_geometry_and_pushes_round_trip(saved_walk: Path) -> None:
    run = load_run(saved_walk)
    geometry = WalkGeometry.from_arrays(run.data)
    assert [f.side for f in geometry.footsteps] == [str(s) for s in run.data["footstep_sides"]]
    (push,) = pushes_from_summary(run.summary)
    np.testing.assert_allclose(push.force_in_world, [0.0, 3.0, 0.0])
    assert (push.start, push.duration) == (1.5, 0.2)
    # The phases read back are the plan's: same times, polygons around their soles.
    assert len(geometry.phases) == len(run.data["phases"])
    for phase, row in zip(geometry.phases, run.data["phases"], strict=True):
        assert (phase.t_start, phase.t_end) == (row[0], row[1])
        assert len(phase.vertices) >= 4
    np.testing.assert_allclose(
        np.array([f.T_world_sole for f in geometry.footsteps]), run.data["footsteps"]
    )


def test_plot_rebuilds_every_plot(saved_walk: Path, tmp_path: Path, capsys: Any) -> None:
    written = {p.name for p in saved_walk.glob("*.png")}
    assert main(["plot", str(saved_walk), "--to", str(tmp_path)]) == 0
    printed = capsys.readouterr().out.split()
    assert {Path(p).name for p in printed} == {p.name for p in tmp_path.glob("*.png")} == written
    for name in ("capture_point.png", "com_height.png", "base_orientation.png", "joints.png"):
        assert name in written, name


def test_replay_rebuilds_the_page(saved_walk: Path, tmp_path: Path) -> None:
    from udewalk.viewers._offline import commands_from_html, overlay_from_html

    out = tmp_path / "again.html"
    assert main(["replay", str(saved_walk), "--to", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    overlay = overlay_from_html(text)
    run = load_run(saved_walk)
    assert overlay["duration"] == pytest.approx(run.data["t"][-1] - run.data["t"][0])
    assert [p[2].startswith("push 3 N") for p in overlay["pushes"]] == [True]
    (animation,) = [c for c in commands_from_html(text) if c["type"] == "set_animation"]
    zmp = {a["path"]: a["clip"] for a in animation["animations"]}["/meshcat/zmp/current"]
    (track,) = zmp["tracks"]
    values = np.frombuffer(track["values"].data, dtype=np.float32).reshape(-1, 3)
    np.testing.assert_allclose(values[0, :2], run.data["zmp"][0], atol=1e-6)
    np.testing.assert_allclose(values[-1, :2], run.data["zmp"][-1], atol=1e-6)


def test_plot_of_a_folder_without_a_run_is_bad_input(tmp_path: Path, capsys: Any) -> None:
    assert main(["plot", str(tmp_path)]) == 2
    assert "has no summary.json" in capsys.readouterr().err


def test_every_saved_key_is_documented(saved_walk: Path) -> None:
    import udewalk.experiments.saved_run as schema

    assert schema.__doc__ is not None
    keys = load_run(saved_walk).data
    assert [k for k in keys if f"``{k}``" not in schema.__doc__] == []
    doc = (Path(__file__).parents[2] / "docs" / "trajectory.md").read_text(encoding="utf-8")
    assert [k for k in keys if f"`{k}`" not in doc] == []
