"""replay.html written without a browser: content checked against forward kinematics."""

from __future__ import annotations

import gzip
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.plants.push import Push
from udewalk.viewers import PushMarker, ReplayRecorder, write_replay_html
from udewalk.viewers._offline import commands_from_html
from udewalk.viewers._transforms import Decomposition, compose


def _trajectory(toy: Any, duration: float = 2.0, dt: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    times = np.arange(round(duration / dt) + 1) * dt
    qs = np.empty((toy.model.nq, times.size))
    for k, t in enumerate(times):
        q = pin.neutral(toy.model)
        q[:3] = [0.3 * t, 0.05 * np.sin(2 * t), 1.0]
        q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(0.1 * t, 0.0, 0.4 * t)).coeffs()
        q[7] = np.sin(3 * t)
        qs[:, k] = q
    return times, qs


def _floats(ext: Any) -> np.ndarray:
    assert ext.type == 0x17  # Float32Array
    return np.frombuffer(ext.data, dtype=np.float32).astype(float)


def _tracks(commands: list[dict[str, Any]]) -> tuple[float, dict[str, dict[str, Any]]]:
    """fps and ``{node path: {track name: track}}`` of the page's animation."""
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    fps = {clip["fps"] for clip in clips.values()}
    assert len(fps) == 1
    return fps.pop(), {p: {t["name"]: t for t in c["tracks"]} for p, c in clips.items()}


class _Tags(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.tags: list[tuple[str, dict[str, str | None]]] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.append((tag, dict(attrs)))


@pytest.fixture(scope="module")
def replay(toy: Any, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    times, qs = _trajectory(toy)
    path = tmp_path_factory.mktemp("replay") / "replay.html"
    feet = [np.eye(4), pin.SE3(np.eye(3), np.array([0.3, -0.2, 0.0])).homogeneous]
    pushes = [
        PushMarker(0.5, 0.3, np.array([0.0, 50.0, 0.0]), frame="base"),
        PushMarker.from_push(Push(np.array([-20.0, 0.0, 0.0]), 1.2, 0.01, body="arm_link")),
    ]
    result = write_replay_html(
        path, toy.model, toy.visual_model, times, qs, footsteps=feet, pushes=pushes, fps=25.0
    )
    text = path.read_text(encoding="utf-8")
    return {"result": result, "text": text, "commands": commands_from_html(text), "qs": qs}


def test_file_is_self_contained_html(replay: dict[str, Any]) -> None:
    text = replay["text"]
    assert text.startswith("<!DOCTYPE html>")
    parser = _Tags()
    parser.feed(text)
    tags = parser.tags
    assert [t for t, _ in tags][:2] == ["html", "head"]
    scripts = [attrs for tag, attrs in tags if tag == "script"]
    assert scripts and all("src" not in attrs for attrs in scripts)
    assert not [t for t, attrs in tags if t in ("link", "img", "iframe") or "href" in attrs]
    for server_reference in ("127.0.0.1", "localhost", "viewer.connect(", 'fetch("data:'):
        assert server_reference not in text
    assert replay["result"].size_bytes == len(text.encode("utf-8"))


def test_result_reports_frames_and_duration(replay: dict[str, Any]) -> None:
    result = replay["result"]
    assert (result.n_frames, result.fps, result.duration) == (51, 25.0, pytest.approx(2.0))


def test_no_collision_group_and_one_animated_node_per_visual(
    replay: dict[str, Any], toy: Any
) -> None:
    paths = {c.get("path", "") for c in replay["commands"]}
    assert not [p for p in paths if "collision" in p]
    _, tracks = _tracks(replay["commands"])
    visuals = {p for p in tracks if p.startswith("/meshcat/robot/visuals/")}
    assert visuals == {f"/meshcat/robot/visuals/{g.name}" for g in toy.visual_model.geometryObjects}


def test_animated_poses_match_forward_kinematics(replay: dict[str, Any], toy: Any) -> None:
    """Each keyframe, composed as three.js does, equals oMg @ diag(meshScale)."""
    fps, tracks = _tracks(replay["commands"])
    qs = replay["qs"]
    data, geom_data = toy.model.createData(), toy.visual_model.createData()
    for gid, g in enumerate(toy.visual_model.geometryObjects):
        track = tracks[f"/meshcat/robot/visuals/{g.name}"]
        times = _floats(track[".position"]["times"]) / fps
        positions = _floats(track[".position"]["values"]).reshape(-1, 3)
        quaternions = _floats(track[".quaternion"]["values"]).reshape(-1, 4)
        scale = _floats(track[".scale"]["values"]).reshape(-1, 3)[0]
        np.testing.assert_allclose(times, np.arange(51) * 0.04, atol=1e-6)
        np.testing.assert_allclose(np.abs(scale), np.abs(g.meshScale))
        for k, t in enumerate(times):
            i = round(t * 1000)
            pin.forwardKinematics(toy.model, data, qs[:, i])
            pin.updateGeometryPlacements(toy.model, data, toy.visual_model, geom_data)
            expected = geom_data.oMg[gid].homogeneous @ np.diag([*g.meshScale, 1.0])
            shown = compose(Decomposition(positions[k], quaternions[k], scale))
            np.testing.assert_allclose(shown, expected, atol=2e-6)


def test_pushes_follow_their_frame_and_show_only_while_acting(
    replay: dict[str, Any], toy: Any
) -> None:
    fps, tracks = _tracks(replay["commands"])
    base = tracks["/meshcat/pushes/0"]
    keys = list(
        zip(_floats(base[".visible"]["times"]) / fps, base[".visible"]["values"], strict=True)
    )
    np.testing.assert_allclose([k[0] for k in keys], [0.0, 0.5, 0.8, 2.0], atol=1e-6)
    assert [k[1] for k in keys] == [False, True, False, False]
    # The root frame's origin is q[:3]: the arrow tip follows it.
    positions = _floats(base[".position"]["values"]).reshape(-1, 3)
    np.testing.assert_allclose(positions, replay["qs"][:3, ::40].T, atol=1e-6)
    # A 10 ms push is still shown for one frame (1 / fps).
    arm = tracks["/meshcat/pushes/1"]
    np.testing.assert_allclose(
        _floats(arm[".visible"]["times"]) / fps, [0, 1.2, 1.24, 2], atol=1e-6
    )


def test_arrow_points_along_the_force(replay: dict[str, Any]) -> None:
    by_path = {c["path"]: c for c in replay["commands"] if c["type"] == "set_transform"}
    T = np.array(by_path["/meshcat/pushes/0"]["matrix"]).reshape(4, 4).T  # column-major
    np.testing.assert_allclose(T[:3, :3] @ [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)
    T = np.array(by_path["/meshcat/pushes/1"]["matrix"]).reshape(4, 4).T
    np.testing.assert_allclose(T[:3, :3] @ [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], atol=1e-12)


def test_com_sphere_follows_the_computed_com(replay: dict[str, Any], toy: Any) -> None:
    fps, tracks = _tracks(replay["commands"])
    positions = _floats(tracks["/meshcat/com/current"][".position"]["values"]).reshape(-1, 3)
    data = toy.model.createData()
    for k, i in enumerate(range(0, 2001, 40)):
        expected = pin.centerOfMass(toy.model, data, replay["qs"][:, i])
        np.testing.assert_allclose(positions[k], expected, atol=1e-6)


def _viewer_js() -> bytes:
    from importlib import resources

    return resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_bytes()


def test_mesh_files_are_written_once_and_gzipped(talos: Any, tmp_path: Path) -> None:
    """Talos' right limbs reuse the left limbs' STL files; the page stores each once."""
    mesh_paths = [
        Path(g.meshPath) for g in talos.visual_model.geometryObjects if Path(g.meshPath).is_file()
    ]
    every = sum(p.stat().st_size for p in mesh_paths)
    unique = set(mesh_paths)
    assert sum(p.stat().st_size for p in unique) < 0.8 * every  # many files are shared
    gzipped = sum(len(gzip.compress(p.read_bytes(), compresslevel=6, mtime=0)) for p in unique)
    times = np.arange(6) * 0.04
    qs = np.repeat(talos.q0[:, None], times.size, axis=1)
    result = write_replay_html(tmp_path / "talos.html", talos.model, talos.visual_model, times, qs)
    # meshcat's main.min.js (0.85 MB), gzipped and in base64 [bytes]
    viewer_js = len(gzip.compress(_viewer_js(), compresslevel=9, mtime=0)) * 4 / 3
    base64 = 4 / 3
    assert gzipped * base64 < result.size_bytes < (gzipped * base64 + viewer_js) * 1.05 + 20e3
    # Read back, every node has its own file's bytes.
    commands = commands_from_html(result.path.read_text(encoding="utf-8"))
    meshes = {
        c["path"]: c["object"]["geometries"][0]["data"]
        for c in commands
        if c["type"] == "set_object" and c["object"]["geometries"][0].get("format") == "stl"
    }
    for g in talos.visual_model.geometryObjects:
        if Path(g.meshPath).is_file():
            assert meshes[f"/meshcat/robot/visuals/{g.name}"] == Path(g.meshPath).read_bytes()


def test_bad_inputs_raise_the_package_errors(toy: Any, tmp_path: Path) -> None:
    times, qs = _trajectory(toy, duration=0.1)
    out = tmp_path / "r.html"
    with pytest.raises(ShapeError, match=r"expected shape \(8, 101\)"):
        write_replay_html(out, toy.model, toy.visual_model, times, qs[:, :-1])
    with pytest.raises(ShapeError, match="com"):
        write_replay_html(out, toy.model, toy.visual_model, times, qs, com=np.zeros((3, 5)))
    with pytest.raises(InvalidParameterError, match="not a frame of the model"):
        write_replay_html(
            out, toy.model, toy.visual_model, times, qs, pushes=[Push(np.ones(3), 0.0, 0.1)]
        )
    with pytest.raises(InvalidParameterError, match="exactly one of frame and p_world_point"):
        PushMarker(0.0, 0.1, np.ones(3))
    with pytest.raises(InvalidParameterError, match="strictly increasing"):
        write_replay_html(out, toy.model, toy.visual_model, times[::-1], qs)
    assert not out.exists()


def test_recorder_keeps_samples_at_the_frame_rate(toy: Any, tmp_path: Path) -> None:
    times, qs = _trajectory(toy, duration=1.0)
    recorder = ReplayRecorder(toy.model, toy.visual_model, fps=20.0)
    for k, t in enumerate(times):
        recorder.show(float(t), qs[:, k], p_world_com=qs[:3, k])
    assert recorder.n_samples == 21
    result = recorder.write(tmp_path / "rec.html")
    assert result.n_frames == 21
    fps, tracks = _tracks(commands_from_html(result.path.read_text(encoding="utf-8")))
    positions = _floats(tracks["/meshcat/com/current"][".position"]["values"]).reshape(-1, 3)
    np.testing.assert_allclose(positions, qs[:3, ::50].T, atol=1e-6)


def test_importing_the_viewers_does_not_import_meshcat() -> None:
    code = "import sys, udewalk.viewers; print('meshcat' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "False"


def test_replay_of_a_robot_from_the_loader(tmp_path: Path) -> None:
    """``load_robot``'s models go straight in; a plant push on "trunk" finds its frame."""
    from udewalk.robots import load_robot

    robot = load_robot("talos")
    times = np.arange(26) * 0.04
    qs = np.repeat(np.asarray(robot.q0)[:, None], times.size, axis=1)
    push = Push(np.array([0.0, 50.0, 0.0]), 0.2, 0.4, body="trunk")
    result = write_replay_html(
        tmp_path / "r.html", robot.model, robot.visual_model, times, qs, pushes=[push]
    )
    _, tracks = _tracks(commands_from_html(result.path.read_text(encoding="utf-8")))
    tip = _floats(tracks["/meshcat/pushes/0"][".position"]["values"]).reshape(-1, 3)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, qs[:, 0])
    np.testing.assert_allclose(
        tip[0], data.oMf[robot.model.getFrameId("trunk")].translation, atol=1e-6
    )


def test_overlay_markers_and_phases_follow_the_inputs(toy: Any, tmp_path: Path) -> None:
    from udewalk.viewers import ReplayPhase
    from udewalk.viewers._offline import overlay_from_html

    times, qs = _trajectory(toy, duration=1.0)
    zmp = np.vstack([0.1 * times, -0.05 * times])
    xi = np.vstack([0.2 * times, 0.0 * times])
    square = np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.1], [0.0, 0.1]])
    phases = [
        ReplayPhase(0.0, 0.4, "double support", square),
        ReplayPhase(0.4, 1.0, "single support: left", square[:3]),
    ]
    feet = [np.eye(4), np.eye(4)]
    result = write_replay_html(
        tmp_path / "r.html",
        toy.model,
        toy.visual_model,
        times,
        qs,
        footsteps=feet,
        footstep_sides=["left", "right"],
        zmp=zmp,
        capture_point=xi,
        phases=phases,
        pushes=[PushMarker(0.2, 0.1, np.array([30.0, 40.0, 0.0]), frame="base")],
        ground_height=0.01,
        fps=20.0,
    )
    text = result.path.read_text(encoding="utf-8")
    overlay = overlay_from_html(text)
    assert overlay["phases"] == [
        [0.0, 0.4, "double support"],
        [0.4, 1.0, "single support: left"],
    ]
    assert overlay["pushes"] == [[0.2, pytest.approx(0.3), "push 50 N (30, 40, 0) for 0.10 s"]]
    labels = [label for label, _ in overlay["legend"]]
    for label in ("ZMP", "capture point", "support polygon", "left footsteps", "push"):
        assert label in labels, label
    commands = commands_from_html(text)
    fps, tracks = _tracks(commands)
    for node, xy in (("zmp", zmp), ("capture_point", xi)):
        points = _floats(tracks[f"/meshcat/{node}/current"][".position"]["values"]).reshape(-1, 3)
        np.testing.assert_allclose(points[:, :2], xy[:, ::50].T, atol=1e-6)
        np.testing.assert_allclose(points[:, 2], 0.013, atol=1e-6)  # on the ground
    single = tracks["/meshcat/support/1"][".visible"]
    np.testing.assert_allclose(_floats(single["times"]) / fps, [0.0, 0.4, 1.0], atol=1e-6)
    assert single["values"] == [False, True, True]
    colors = {
        c["path"]: c["object"]["materials"][0]["color"]
        for c in commands
        if c["type"] == "set_object" and c["path"].startswith("/meshcat/footsteps/")
    }
    assert colors == {"/meshcat/footsteps/0": 0x1F77B4, "/meshcat/footsteps/1": 0xD62728}


def _yaw_pose(x: float, y: float, yaw: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = pin.rpy.rpyToMatrix(0.0, 0.0, yaw)
    T[:2, 3] = [x, y]
    return T


def test_an_adjusted_footstep_shows_from_its_adjustment_and_the_plan_step_it_left_outlined(
    toy: Any, tmp_path: Path
) -> None:
    from udewalk.viewers import ReplayStep
    from udewalk.viewers._offline import overlay_from_html

    times, qs = _trajectory(toy, duration=1.0)
    feet = [_yaw_pose(0.0, 0.1, 0.0), _yaw_pose(0.0, -0.1, 0.0), _yaw_pose(0.3, 0.12, 0.5)]
    adjusted = _yaw_pose(0.35, 0.25, 0.7)
    result = write_replay_html(
        tmp_path / "r.html",
        toy.model,
        toy.visual_model,
        times,
        qs,
        footsteps=feet,
        footstep_sides=["left", "right", "left"],
        foot_length=0.2,
        foot_width=0.1,
        adjusted_footsteps=[ReplayStep(0.4, "left", adjusted, "recovery step 1")],
        footsteps_left={2: 0.4},
        fps=20.0,
    )
    text = result.path.read_text(encoding="utf-8")
    commands = commands_from_html(text)
    matrices = {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in commands
        if c["type"] == "set_transform"
    }
    # Each box has its own footstep's yaw; its top face 1 mm above the sole.
    for path, T in (
        ("/meshcat/footsteps/2", feet[2]),
        ("/meshcat/adjusted_footsteps/0/sole", adjusted),
    ):
        np.testing.assert_allclose(matrices[path][:3, :3], T[:3, :3], atol=1e-12)
        np.testing.assert_allclose(matrices[path][:2, 3], T[:2, 3], atol=1e-12)
    fps, tracks = _tracks(commands)
    shown = tracks["/meshcat/adjusted_footsteps/0"][".visible"]
    np.testing.assert_allclose(_floats(shown["times"]) / fps, [0.0, 0.4, 1.0], atol=1e-6)
    assert shown["values"] == [False, True, True]
    planned = tracks["/meshcat/footsteps/2"][".visible"]
    np.testing.assert_allclose(_floats(planned["times"]) / fps, [0.0, 0.4, 1.0], atol=1e-6)
    assert planned["values"] == [True, False, False]
    outline = tracks["/meshcat/footsteps_left/2"][".visible"]
    assert outline["values"] == [False, True, True]
    assert "/meshcat/footsteps/0" not in tracks  # the soles walked stay
    # The outline is the left plan step's rectangle, rotated by its yaw.
    (line,) = [
        c
        for c in commands
        if c["type"] == "set_object" and c["path"] == "/meshcat/footsteps_left/2"
    ]
    points = _floats(line["object"]["geometries"][0]["data"]["attributes"]["position"]["array"])
    corners = points.reshape(-1, 3)[:4, :2]
    in_sole = (corners - feet[2][:2, 3]) @ feet[2][:2, :2]
    np.testing.assert_allclose(np.abs(in_sole), [[0.1, 0.05]] * 4, atol=1e-6)
    overlay = overlay_from_html(text)
    assert overlay["steps"] == [[pytest.approx(0.4), pytest.approx(2.0), "recovery step 1"]]
    labels = [label for label, _ in overlay["legend"]]
    assert "adjusted footsteps (recovery)" in labels
    assert "planned footsteps not walked (outlines)" in labels
