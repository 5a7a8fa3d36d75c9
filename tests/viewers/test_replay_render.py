"""replay.html of Talos rendered in real headless Chromium (PLATFORM.md's flags).

The page is opened from disk (no server), the test waits until the scene's mesh count
is stable, then captures the canvas with the meshcat viewer's ``capture_image()`` with
grid, axes and background hidden: only robot pixels are opaque. The front view of
Talos with its arms out is left/right symmetric; the mirrored-mesh bug (meshcat
0.3.2's animation quaternion on Talos' negative-scale right limbs) breaks that
symmetry, which the same check shows on a page written the naive way.
"""

from __future__ import annotations

import base64
import io
import shutil
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from udewalk.viewers import HEADLESS_CHROMIUM_FLAGS, PushMarker, ReplayPhase, write_replay_html

CHROMIUM = shutil.which("chromium")
FLAGS = list(HEADLESS_CHROMIUM_FLAGS)
TIMEOUT_MS = 60_000  # every browser wait is bounded by this
VIEWPORT = {"width": 600, "height": 800}
T_PUSH = 1.25  # [s] the push acts on [1.0, 1.5)
T_STILL = 2.0  # [s] base sway sin(pi t) is zero: the robot is centred

pytestmark = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.skipif(CHROMIUM is None, reason="needs chromium (make system-deps)"),
]

_COUNT_MESHES_WHEN_STABLE = """() => {
  if (typeof viewer === "undefined" || viewer === null) return false;
  let n = 0;
  viewer.scene.traverse(o => { if (o.isMesh) n++; });
  const s = window.__mesh_poll || {n: -1, same: 0};
  s.same = (n === s.n && n > 0) ? s.same + 1 : 0;
  s.n = n;
  window.__mesh_poll = s;
  return s.same >= 4 ? n : false;
}"""

# Front view of the robot's start position (the base sways about y = 0).
_CAPTURE = """([t, hidden]) => {
  udewalk_player.pause();
  udewalk_player.seek(t);
  udewalk_set_camera([0, 0, 0.85], [2.6, 0, 0.85]);
  for (const path of [["Grid"], ["Axes"], ["Background"], ...hidden])
    viewer.set_property(path, "visible", false);
  const png = viewer.capture_image();
  for (const path of hidden) viewer.set_property(path, "visible", true);
  return png;
}"""

_GROUND = [["meshcat", name] for name in ("footsteps", "support", "zmp", "capture_point")]
_MARKERS = [["meshcat", name] for name in ("com", "com_ref", "pushes")] + _GROUND


def _talos_sway(talos: Any, duration: float = 3.0) -> tuple[np.ndarray, np.ndarray]:
    times = np.arange(round(duration * 500) + 1) / 500.0  # 500 Hz
    qs = np.repeat(talos.q0[:, None], times.size, axis=1)
    qs[1] = 0.04 * np.sin(np.pi * times)  # base sways sideways [m]
    return times, qs


def _write(talos: Any, path: Path) -> Any:
    times, qs = _talos_sway(talos)
    feet = []
    for y in (0.085, -0.085):
        T = np.eye(4)
        T[1, 3] = y
        feet.append(T)
    push = PushMarker(1.0, 0.5, np.array([0.0, 80.0, 0.0]), frame="torso_2_link")
    ground = np.vstack([np.zeros(times.size), qs[1]])  # under the base [m]
    square = np.array([[-0.1, -0.2], [0.1, -0.2], [0.1, 0.2], [-0.1, 0.2]])
    phases = [ReplayPhase(0.0, 1.5, "double support", square), ReplayPhase(1.5, 3.0, "rest")]
    return write_replay_html(
        path,
        talos.model,
        talos.visual_model,
        times,
        qs,
        footsteps=feet,
        footstep_sides=["left", "right"],
        pushes=[push],
        zmp=ground,
        capture_point=ground,
        phases=phases,
    )


def _rgba(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGBA"))


def _silhouette_metrics(rgba: np.ndarray) -> dict[str, float]:
    """Opaque fraction, bounding-box aspect, mirror symmetry and arm balance."""
    mask = rgba[..., 3] > 0
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    box = mask[rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    height, width = box.shape
    mirrored = box[:, ::-1]
    # Shoulder-to-hand band, outer thirds: the right arm left, the left arm right.
    band = box[int(0.2 * height) : int(0.5 * height)]
    right_arm, left_arm = band[:, : width // 3].sum(), band[:, -(width // 3) :].sum()
    return {
        "opaque_fraction": float(mask.mean()),
        "aspect": height / width,
        "mirror_iou": float((box & mirrored).sum() / (box | mirrored).sum()),
        "right_arm_fraction": float(right_arm / box.sum()),
        "left_arm_fraction": float(left_arm / box.sum()),
    }


def _push_pixels(rgba: np.ndarray) -> int:
    """Opaque crimson pixels (the arrow; Talos' orange parts have almost no blue)."""
    r, g, b, a = (rgba[..., k].astype(int) for k in range(4))
    return int(np.sum((a > 0) & (r > 100) & (g < 0.35 * r) & (b > 0.15 * r)))


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    from playwright.sync_api import sync_playwright

    assert CHROMIUM is not None
    with sync_playwright() as p, tempfile.TemporaryDirectory() as user_data_dir:
        context = p.chromium.launch_persistent_context(
            user_data_dir,
            executable_path=CHROMIUM,
            headless=True,
            args=FLAGS,
            viewport=VIEWPORT,
            timeout=TIMEOUT_MS,
        )
        context.set_default_timeout(TIMEOUT_MS)
        try:
            yield context
        finally:
            context.close()


def _open(browser: Any, html: Path) -> tuple[Any, list[str], int]:
    """Open the page, wait until its mesh count is stable; return page, errors, count."""
    page = browser.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.goto(html.as_uri(), wait_until="load", timeout=TIMEOUT_MS)
    handle = page.wait_for_function(_COUNT_MESHES_WHEN_STABLE, polling=250, timeout=TIMEOUT_MS)
    return page, errors, int(handle.json_value())


def _capture(page: Any, t: float, hidden: list[list[str]]) -> bytes:
    data_url = page.evaluate(_CAPTURE, [t, hidden])
    assert data_url.startswith("data:image/png;base64,")
    return base64.b64decode(data_url.split(",", 1)[1])


def test_talos_replay_renders_with_both_arms(
    talos: Any, browser: Any, tmp_path_factory: pytest.TempPathFactory
) -> None:
    out = tmp_path_factory.mktemp("render")
    start = time.monotonic()
    result = _write(talos, out / "replay.html")
    page, errors, n_meshes = _open(browser, result.path)
    loaded = time.monotonic() - start

    # Robot meshes plus 2 footsteps, the CoM, ZMP and capture-point spheres and the
    # arrow's shaft and head.
    assert n_meshes == len(talos.visual_model.geometryObjects) + 7
    robot_png = _capture(page, T_STILL, _MARKERS)
    (out / "talos_front.png").write_bytes(robot_png)
    m = _silhouette_metrics(_rgba(robot_png))
    print(f"\nreplay {result.size_bytes / 1e6:.2f} MB, loaded in {loaded:.1f} s, {m}, {out}")

    assert 0.03 < m["opaque_fraction"] < 0.5
    assert m["aspect"] > 1.1  # a humanoid with its arms out is still taller than wide
    assert m["mirror_iou"] > 0.9
    for side in ("right", "left"):
        assert m[f"{side}_arm_fraction"] > 0.03, side
    assert 0.8 < m["right_arm_fraction"] / m["left_arm_fraction"] < 1.25

    # The push arrow shows while the push acts, and only then.
    with_push = _capture(page, T_PUSH, [])
    (out / "talos_push.png").write_bytes(with_push)
    assert _push_pixels(_rgba(with_push)) > 300
    assert _push_pixels(_rgba(_capture(page, T_STILL, _GROUND))) < 20
    assert not errors, errors


_PLAYER = """() => ({
  time: udewalk_player.time, playing: udewalk_player.playing, loops: udewalk_player.loops,
  duration: udewalk_player.duration, meshes_at_start: udewalk_player.meshes_at_start,
  slider: parseFloat(document.getElementById("udewalk-slider").value),
  text: document.getElementById("udewalk-overlay").innerText,
})"""
# World y of Talos' base mesh after a seek (nodes sit in meshcat's z-up root).
_BASE_Y_AT = """(t) => {
  udewalk_player.seek(t);
  return viewer.scene_tree.find(["meshcat", "robot", "visuals", "base_link_0"]).object.position.y;
}"""


def test_replay_waits_for_its_meshes_then_plays_and_loops(
    talos: Any, browser: Any, tmp_path_factory: pytest.TempPathFactory
) -> None:
    """The player starts at t = 0 once the scene is built, advances, then loops."""
    result = _write(talos, tmp_path_factory.mktemp("player") / "replay.html")
    page, errors, n_meshes = _open(browser, result.path)
    page.wait_for_function("() => udewalk_player.started", polling=100)
    first = page.evaluate(_PLAYER)
    assert first["playing"] and first["loops"] == 0
    assert first["duration"] == pytest.approx(3.0, abs=1e-6)
    # The clock started with every mesh of the scene there.
    assert first["meshes_at_start"] == n_meshes == len(talos.visual_model.geometryObjects) + 7
    page.wait_for_function(f"() => udewalk_player.time > {first['time'] + 0.3}", polling=100)
    later = page.evaluate(_PLAYER)
    assert later["slider"] == pytest.approx(later["time"], abs=0.011)
    assert "/ 3.00 s" in later["text"]
    # The overlay names the phase, the push while it acts, and the markers.
    page.evaluate("() => (udewalk_player.pause(), udewalk_player.seek(1.25))")
    text = page.evaluate(_PLAYER)["text"]
    assert "double support" in text and "push 80 N (0, 80, 0)" in text
    for label in ("CoM", "ZMP", "capture point", "support polygon", "left footsteps"):
        assert label in text, label
    page.evaluate("() => udewalk_player.seek(2.0)")
    text = page.evaluate(_PLAYER)["text"]
    assert "rest" in text and "push 80" not in text
    # The pose follows the player's time: the base sways y = 0.04 sin(pi t) [m].
    for t_seek in (0.5, 1.0, 1.5):
        y = page.evaluate(_BASE_Y_AT, t_seek)
        assert y == pytest.approx(0.04 * np.sin(np.pi * t_seek), abs=1e-4), t_seek
    # The camera follows the CoM: the sway's 0.04 m in y moves its target by as much.
    target_y = """(t) => (udewalk_player.seek(t), -viewer.controls.target.z)"""
    assert page.evaluate(target_y, 0.5) - page.evaluate(target_y, 1.0) == pytest.approx(
        0.04, abs=2e-3
    )
    page.evaluate("() => udewalk_player.play()")
    # Played from near the end, it holds the last frame, then starts again at 0.
    page.evaluate("() => udewalk_player.seek(2.9)")
    page.wait_for_function("() => udewalk_player.loops >= 1", polling=100)
    looped = page.evaluate(_PLAYER)
    assert looped["playing"] and looped["time"] < 2.0
    page.evaluate("() => udewalk_player.pause()")
    paused = page.evaluate(_PLAYER)["time"]
    page.wait_for_timeout(500)
    assert page.evaluate(_PLAYER)["time"] == paused
    assert result.size_bytes < 5e6
    assert not errors, errors


def test_the_check_catches_the_mirrored_mesh_bug(
    talos: Any,
    browser: Any,
    tmp_path_factory: pytest.TempPathFactory,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Tracks built like meshcat's ``Animation`` (no split, no scale) break symmetry."""
    from meshcat.animation import js_position, js_quaternion

    from udewalk.viewers import replay

    def naive_pose_tracks(self: Any, path: str, times: np.ndarray, Ts: np.ndarray) -> None:
        positions = np.array([js_position(T) for T in Ts])
        quaternions = np.array([js_quaternion(T) for T in Ts])
        self._add(path, self._keyed("position", "vector3", times, self._float32(positions)))
        self._add(path, self._keyed("quaternion", "quaternion", times, self._float32(quaternions)))

    monkeypatch.setattr(replay._Animation, "add_pose_tracks", naive_pose_tracks)
    out = tmp_path_factory.mktemp("naive")
    result = _write(talos, out / "naive.html")
    page, _, _ = _open(browser, result.path)
    png = _capture(page, T_STILL, _MARKERS)
    (out / "talos_naive.png").write_bytes(png)
    assert _silhouette_metrics(_rgba(png))["mirror_iou"] < 0.85
