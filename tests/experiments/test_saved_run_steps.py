"""Footsteps as the plots and the replay draw them: each with its own yaw, and the
footsteps a recovery step moved (issue 10) against the plan's."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from udewalk.cli import main
from udewalk.experiments.saved_run import (
    GeometryFootstep,
    WalkGeometry,
    abandoned_footsteps,
    adjusted_footsteps,
    load_run,
)


def _pose(x: float, y: float, yaw: float) -> np.ndarray:
    T = np.eye(4)
    T[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    T[:2, 3] = [x, y]
    return T


def _footstep(side: str, T: np.ndarray, offset: float = 0.01) -> GeometryFootstep:
    """A 0.2 x 0.1 m sole whose rectangle sits ``offset`` ahead of its frame."""
    local = np.array([[0.1, -0.05], [0.1, 0.05], [-0.1, 0.05], [-0.1, -0.05]]) + [offset, 0]
    return GeometryFootstep(side, T, local @ T[:2, :2].T + T[:2, 3])


def _yaw(T: np.ndarray) -> float:
    return float(np.arctan2(T[1, 0], T[0, 0]))


def test_a_recovery_step_replaces_its_plan_footstep_and_keeps_its_rectangle() -> None:
    plan = [
        _footstep("left", _pose(0.0, 0.1, 0.0)),
        _footstep("right", _pose(0.0, -0.1, 0.0)),
        _footstep("left", _pose(0.2, 0.12, 0.3)),
        _footstep("right", _pose(0.4, 0.0, 0.6)),
        _footstep("left", _pose(0.5, 0.25, 0.9)),
    ]
    geometry = WalkGeometry((), tuple(plan))
    stepping = {
        "steps": [
            # 5 mm from plan step 2 (a right step 3 is nearer in x but of the other side)
            {"t": 1.3, "swing": "left", "kind": "walking", "nominal": [0.203, 0.116],
             "planned": [0.26, 0.2], "yaw": 0.4, "landed": [0.261, 0.199]},
            # a closing step with no plan footstep near; no yaw recorded (older summary)
            {"t": 1.7, "swing": "right", "kind": "closing", "nominal": [0.3, -0.2],
             "planned": [0.3, -0.15], "landed": None},
        ]
    }  # fmt: skip
    first, second = adjusted_footsteps(stepping, geometry)
    assert (first.side, first.kind, first.replaced) == ("left", "walking", 2)
    np.testing.assert_allclose(first.T_world_nominal, plan[2].T_world_sole)
    assert _yaw(first.T_world_adjusted) == pytest.approx(0.4)
    np.testing.assert_allclose(first.T_world_adjusted[:2, 3], [0.26, 0.2])
    # The adjusted rectangle is the nominal one, offset included, at the adjusted pose.
    in_sole = (first.corners_adjusted - [0.26, 0.2]) @ first.T_world_adjusted[:2, :2]
    np.testing.assert_allclose(in_sole, (plan[0].corners - plan[0].T_world_sole[:2, 3]), atol=1e-12)
    assert first.shift_m == pytest.approx(np.hypot(0.06, 0.08))
    np.testing.assert_allclose(first.landed, [0.261, 0.199])
    assert second.replaced is None and second.landed is None
    assert _yaw(second.T_world_adjusted) == pytest.approx(0.0)  # no yaw, no plan step: 0
    np.testing.assert_allclose(np.ptp(second.corners_adjusted, axis=0), [0.2, 0.1], atol=1e-12)
    # The walk stands after the recovery: plan steps 2, 3, 4 are left at 1.3 s.
    assert abandoned_footsteps((first, second), len(plan)) == {2: 1.3, 3: 1.3, 4: 1.3}
    assert adjusted_footsteps({"enabled": False, "steps": []}, geometry) == ()
    assert adjusted_footsteps(None, geometry) == ()


def test_without_a_recorded_yaw_the_step_keeps_its_plan_footsteps() -> None:
    plan = [_footstep("left", _pose(0.0, 0.1, 0.0)), _footstep("right", _pose(0.1, -0.1, 0.5))]
    step = {"t": 0.5, "swing": "right", "nominal": [0.1, -0.1], "planned": [0.1, -0.3]}
    (only,) = adjusted_footsteps({"steps": [step]}, WalkGeometry((), tuple(plan)))
    assert only.replaced == 1
    assert _yaw(only.T_world_adjusted) == pytest.approx(0.5)
    # a standing step replaces an initial sole; the other initial sole stays
    assert abandoned_footsteps((only,), 2) == {1: 0.5}


@pytest.fixture(scope="module")
def turning_push(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Any]:
    """Talos on the LIPM plant turning 0.2 rad/s, pushed sideways in the third single
    support (3.05-3.75 s): the left step is moved, a closing step follows."""
    import udewalk.experiments.walk as walk

    out = tmp_path_factory.mktemp("turn") / "run"
    results: list[walk.WalkResult] = []
    original = walk.run_walk

    def run_walk(*args: Any, **kwargs: Any) -> walk.WalkResult:
        results.append(original(*args, **kwargs))
        return results[-1]

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(walk, "run_walk", run_walk)
        status = main(
        [
            "walk", "--robot", "talos", "--vx", "0.2", "--yaw-rate", "0.2", "--steps", "8",
            "--single-support", "0.7", "--double-support", "0.3",  # the push: mid-step
            "--push", "t=3.5,fy=250,duration=0.1", "--out", str(out),
        ]
        )  # fmt: skip
    assert status == 0
    (result,) = results
    return out, result


def _replay(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any], dict[str, Any]]:
    """The page's transforms by node, animation tracks by node, and overlay."""
    from udewalk.viewers._offline import commands_from_html, overlay_from_html

    text = path.read_text(encoding="utf-8")
    commands = commands_from_html(text)
    matrices = {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in commands
        if c["type"] == "set_transform"
    }
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    tracks = {
        a["path"]: {t["name"]: t for t in a["clip"]["tracks"]} for a in animation["animations"]
    }
    return matrices, tracks, overlay_from_html(text)


@pytest.mark.slow
def test_a_turning_walks_replay_has_the_plans_yaws_and_its_recovery_step(
    turning_push: tuple[Path, Any], tmp_path: Path
) -> None:
    folder, _ = turning_push
    run = load_run(folder)
    plan = run.data["footsteps"]
    assert np.ptp([_yaw(T) for T in plan]) > 1.0  # the walk turns
    (step, *_) = run.summary["stepping"]["steps"]
    assert step["kind"] == "walking"
    rebuilt = tmp_path / "again.html"
    assert main(["replay", str(folder), "--to", str(rebuilt)]) == 0
    for page in (folder / "replay.html", rebuilt):
        matrices, tracks, overlay = _replay(page)
        for k, T in enumerate(plan):  # each footstep box: the plan's own yaw and place
            box = matrices[f"/meshcat/footsteps/{k}"]
            assert _yaw(box) == pytest.approx(_yaw(T), abs=1e-9)
            np.testing.assert_allclose(box[:2, 3], T[:2, 3], atol=1e-9)
        moved = matrices["/meshcat/adjusted_footsteps/0/sole"]
        np.testing.assert_allclose(moved[:2, 3], step["planned"], atol=1e-9)
        assert _yaw(moved) == pytest.approx(step["yaw"], abs=1e-9)
        shown = tracks["/meshcat/adjusted_footsteps/0"][".visible"]
        assert shown["values"][:2] == [False, True]
        t_shown = np.frombuffer(shown["times"].data, dtype=np.float32)[1] / 25.0
        assert t_shown == pytest.approx(step["t"] - run.data["t"][0], abs=1e-4)
        # the plan's footstep it replaced: its box hidden then, its outline shown
        (replaced,) = [
            k for k, T in enumerate(plan) if np.linalg.norm(T[:2, 3] - step["nominal"]) < 1e-9
        ]
        assert tracks[f"/meshcat/footsteps/{replaced}"][".visible"]["values"][:2] == [True, False]
        assert f"/meshcat/footsteps_left/{replaced}" in tracks
        shift = np.linalg.norm(np.subtract(step["planned"], step["nominal"]))
        label = overlay["steps"][0][2]
        assert label.startswith("recovery step 1 (walking, left foot)")
        assert f"{100 * shift:.1f} cm from the plan" in label
        # after the recovery the overlay names the supports the walk followed
        assert any(p[2].endswith("(recovery)") for p in overlay["phases"])
    assert main(["plot", str(folder), "--to", str(tmp_path)]) == 0
    assert (tmp_path / "zmp_top.png").is_file()


@pytest.mark.slow
def test_a_walk_that_stepped_returns_the_reference_it_followed_last(
    turning_push: tuple[Path, Any],
) -> None:
    """WalkResult.followed: what stepping.png draws the final support of (a walking
    push's folder gets its stepping.png from it). This walk steps, then resumes its
    plan from the landed feet, so it ends on the resumed walk, not the plan."""
    from udewalk.planning.recovery_reference import ResumedWalkReference

    folder, result = turning_push
    stepping = result.summary["stepping"]
    assert stepping["steps_taken"] >= 1 and stepping["walk_resumed_at"]
    # Each resume asked for its plan a fixed latency before it switched to it.
    resumes = stepping["resume"]
    assert [r["t_switch"] for r in resumes] == stepping["walk_resumed_at"]
    assert all(r["t_request"] < r["t_switch"] and not r["failed"] for r in resumes)
    assert stepping["resume_failures"] == []
    assert isinstance(result.followed, ResumedWalkReference)
    assert result.followed is not result.reference
    assert "stepping" in result.summary["files"] or (folder / "stepping.png").is_file()


def test_after_a_recovery_step_the_supports_are_the_runs_not_the_plans() -> None:
    from udewalk.experiments.saved_run import AdjustedFootstep, GeometryPhase, followed_geometry

    left, right = _footstep("left", _pose(0.0, 0.1, 0.0)), _footstep("right", _pose(0.0, -0.1, 0.0))
    square = np.array([[-0.1, -0.15], [0.1, -0.15], [0.1, 0.15], [-0.1, 0.15]])
    plan = WalkGeometry(
        (GeometryPhase(0.0, 0.5, "double", square), GeometryPhase(0.5, 1.0, "right", square)),
        (left, right),
    )
    t = np.round(np.arange(11) * 0.1, 10)
    soles = np.repeat(np.stack([left.T_world_sole, right.T_world_sole])[None], 11, axis=0)
    soles[:, 1] = _pose(0.05, -0.2, 0.3)  # the right foot measured elsewhere, turned
    data = {"t": t, "support": np.array([0, 0, 0, 2, 2, 2, 0, 0, 0, 0, 0]), "T_world_soles": soles}
    step = AdjustedFootstep(
        0.25, "left", "standing", np.eye(4), np.eye(4), square, square, None, None
    )
    assert followed_geometry(plan, data, ()) is plan
    phases = followed_geometry(plan, data, (step,)).phases
    assert [(p.t_start, p.t_end, p.stance) for p in phases] == [
        (0.0, 0.25, "double"),  # the plan's, cut at the recovery step
        (pytest.approx(0.3), pytest.approx(0.6), "right"),
        (pytest.approx(0.6), pytest.approx(1.0), "double"),
    ]
    # right stance: the plan's right rectangle (1 cm ahead of its frame) at the measured pose
    in_sole = right.corners - right.T_world_sole[:2, 3]  # the plan's frame is not turned
    expected = in_sole @ soles[4, 1][:2, :2].T + soles[4, 1][:2, 3]
    got = phases[1].vertices
    assert len(got) == 4
    for corner in expected:
        assert np.min(np.linalg.norm(got - corner, axis=1)) < 1e-12
    assert len(phases[2].vertices) >= 6  # both soles' hull
