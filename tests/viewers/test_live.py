"""LiveViewer against a real meshcat server subprocess (no browser needed)."""

from __future__ import annotations

import base64
import re
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

from udewalk.errors import InvalidParameterError
from udewalk.viewers import LiveViewer


def _server_transforms(viewer: LiveViewer) -> dict[str, np.ndarray]:
    """The ``set_transform`` matrices the server holds, by path (its static page)."""
    html = viewer._vis.window.get_scene()
    out = {}
    for blob in re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html):
        cmd = umsgpack.unpackb(base64.b64decode(blob))
        if cmd["type"] == "set_transform":
            out[cmd["path"]] = np.array(cmd["matrix"]).reshape(4, 4).T  # column-major
    return out


def _q(toy: Any, x: float, arm: float) -> np.ndarray:
    q = pin.neutral(toy.model)
    q[0], q[7] = x, arm
    return q


def _expected(toy: Any, q: np.ndarray, name: str) -> np.ndarray:
    data, geom_data = toy.model.createData(), toy.visual_model.createData()
    pin.forwardKinematics(toy.model, data, q)
    pin.updateGeometryPlacements(toy.model, data, toy.visual_model, geom_data)
    gid = toy.visual_model.getGeometryId(name)
    scale = toy.visual_model.geometryObjects[gid].meshScale
    return geom_data.oMg[gid].homogeneous @ np.diag([*scale, 1.0])


@pytest.fixture
def live(toy: Any) -> Any:
    viewer = LiveViewer(toy.model, toy.visual_model, rate=25.0)
    yield viewer
    viewer.close()


def test_url_and_server_lifetime(toy: Any, capsys: Any) -> None:
    with LiveViewer(toy.model, toy.visual_model) as first:
        assert re.fullmatch(r"http://127\.0\.0\.1:\d+/static/", first.url)
        assert first.url in capsys.readouterr().out  # meshcat prints it
        server = first.server_process
        assert server is not None and server.poll() is None
        # A second viewer at the same time gets its own server on other ports.
        with LiveViewer(toy.model, toy.visual_model) as second:
            assert second.url != first.url
            second_server = second.server_process
        assert second_server.poll() is not None  # ended by close()
        assert server.poll() is None
    assert server.poll() is not None


def test_show_sends_poses_at_most_at_the_rate(toy: Any, live: LiveViewer) -> None:
    q_a, q_b = _q(toy, 0.1, 0.3), _q(toy, 0.5, -0.7)
    mirrored = "/meshcat/robot/visuals/arm_0"
    live.show(0.0, q_a, p_world_com=np.array([0.1, 0.0, 0.9]))
    live.show(0.02, q_b)  # < 1/25 s after the last drawing: skipped
    sent = _server_transforms(live)
    np.testing.assert_allclose(sent[mirrored], _expected(toy, q_a, "arm_0"), atol=1e-12)
    np.testing.assert_allclose(sent["/meshcat/com/current"][:3, 3], [0.1, 0.0, 0.9])
    live.show(0.04, q_b)
    sent = _server_transforms(live)
    np.testing.assert_allclose(sent[mirrored], _expected(toy, q_b, "arm_0"), atol=1e-12)
    # The hidden collision group is gone from the server's scene as well.
    assert not [p for p in sent if "collision" in p]


def test_play_ends_on_the_last_sample(toy: Any, live: LiveViewer) -> None:
    times = np.linspace(0.0, 0.2, 21)
    qs = np.stack([_q(toy, 0.0, a) for a in np.linspace(0.0, 1.0, 21)], axis=1)
    live.play(times, qs, speed=4.0)
    sent = _server_transforms(live)
    expected = _expected(toy, qs[:, -1], "ball_0")
    np.testing.assert_allclose(sent["/meshcat/robot/visuals/ball_0"], expected, atol=1e-12)


def test_show_rejects_a_wrong_configuration(toy: Any, live: LiveViewer) -> None:
    with pytest.raises(InvalidParameterError, match="q"):
        live.show(0.0, np.zeros(3))


def _connect_websocket(url: str) -> Any:
    """A websocket client of the viewer page's server, as a browser tab opens it."""
    import asyncio

    import tornado.websocket

    async def connect() -> Any:
        return await tornado.websocket.websocket_connect(url)

    loop = asyncio.new_event_loop()
    return loop, loop.run_until_complete(connect())


def test_wait_for_browser_returns_once_a_page_connects(toy: Any, live: LiveViewer) -> None:
    import threading

    done = threading.Event()
    thread = threading.Thread(target=lambda: (live.wait_for_browser(poll=0.05), done.set()))
    thread.start()
    assert not done.wait(timeout=1.0)  # no browser yet: still waiting
    port = re.search(r":(\d+)/static/", live.url).group(1)  # type: ignore[union-attr]
    loop, ws = _connect_websocket(f"ws://127.0.0.1:{port}/")
    try:
        assert done.wait(timeout=30.0)
        thread.join(timeout=5.0)
        # The server answers requests again: the scene gets new poses.
        q = _q(toy, 0.7, 0.2)
        live.show(0.0, q)
        sent = _server_transforms(live)
        expected = _expected(toy, q, "ball_0")
        np.testing.assert_allclose(sent["/meshcat/robot/visuals/ball_0"], expected, atol=1e-12)
    finally:
        ws.close()
        loop.close()


def test_a_running_server_is_used_and_outlives_the_viewer(toy: Any, live: LiveViewer) -> None:
    zmq_url = live._vis.window.zmq_url
    with LiveViewer(toy.model, toy.visual_model, zmq_url=zmq_url) as guest:
        assert guest.server_process is None
        assert guest.url == live.url
        q = _q(toy, -0.3, 0.5)
        guest.show(0.0, q)
        guest.hold()  # returns at once: not this viewer's server
    assert live.server_process.poll() is None
    sent = _server_transforms(live)
    np.testing.assert_allclose(
        sent["/meshcat/robot/visuals/arm_0"], _expected(toy, q, "arm_0"), atol=1e-12
    )


def test_hold_keeps_the_server_until_it_ends(toy: Any) -> None:
    import threading

    viewer = LiveViewer(toy.model, toy.visual_model)
    try:
        thread = threading.Thread(target=viewer.hold, kwargs={"poll": 0.05})
        thread.start()
        thread.join(timeout=0.5)
        assert thread.is_alive() and viewer.server_process.poll() is None
        viewer.server_process.kill()  # what Ctrl-C on the process group does to it
        thread.join(timeout=10.0)
        assert not thread.is_alive()
    finally:
        viewer.close()


def test_a_zmq_url_without_a_server_is_refused(toy: Any) -> None:
    with pytest.raises(InvalidParameterError, match="no meshcat-server answered"):
        LiveViewer(toy.model, toy.visual_model, zmq_url="tcp://127.0.0.1:1")
    with pytest.raises(InvalidParameterError, match="not a zmq address"):
        LiveViewer(toy.model, toy.visual_model, zmq_url="nonsense")


def test_the_server_ends_when_its_parent_is_killed() -> None:
    """A process that started a server and dies by SIGKILL (no atexit) leaves no server."""
    import os
    import signal
    import subprocess
    import sys
    import time

    import psutil

    parent = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import time; from udewalk.viewers._meshcat_server import start_server; "
            "s = start_server(); print(s.process.pid, s.web_url, flush=True); time.sleep(600)",
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert parent.stdout is not None
        pid_text, web_url = parent.stdout.readline().split()
        server = psutil.Process(int(pid_text))
        assert server.ppid() == parent.pid and re.fullmatch(r"http://.+/static/", web_url)
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait(timeout=10)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            if not server.is_running() or server.status() == psutil.STATUS_ZOMBIE:
                break
            time.sleep(0.05)
        else:
            server.kill()
            raise AssertionError("the meshcat server outlived its parent")
    finally:
        parent.kill()
        parent.wait()
