"""Live meshcat view of a run (the ``--meshcat`` mode)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any
from urllib.parse import urlsplit

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from udewalk._validation import finite_array, positive
from udewalk.viewers._transforms import check_times, frame_indices
from udewalk.viewers.base import Viewer


def _check_server(zmq_url: str, timeout: float = 5.0) -> None:
    """Raise unless a meshcat server answers at ``zmq_url`` within ``timeout`` [s].

    meshcat's own connection waits forever for an answer.
    """
    import zmq

    from udewalk.errors import InvalidParameterError

    context: Any = zmq.Context.instance()
    socket = context.socket(zmq.REQ)
    socket.setsockopt(zmq.LINGER, 0)
    try:
        socket.connect(zmq_url)
        socket.send(b"url")
        if not socket.poll(timeout=round(1000 * timeout), flags=zmq.POLLIN):
            raise InvalidParameterError(
                "zmq_url", zmq_url, f"no meshcat-server answered in {timeout:g} s (start one)"
            )
        socket.recv()
    except zmq.ZMQError as e:
        raise InvalidParameterError("zmq_url", zmq_url, f"is not a zmq address ({e})") from None
    finally:
        socket.close(linger=0)


def _has_client(port: int | None) -> bool:
    """Whether a TCP connection to the local ``port`` is established (a browser tab)."""
    import psutil

    return any(
        c.status == psutil.CONN_ESTABLISHED and c.laddr and c.laddr.port == port
        for c in psutil.net_connections(kind="tcp")
    )


class LiveViewer(Viewer):
    """Shows the robot in a meshcat server, updated at most ``rate`` times per second.

    Constructing it starts meshcat's server as a subprocess (meshcat prints the URL,
    ``http://127.0.0.1:7000/static/`` unless that port is taken, then the next free
    one; the server ends with this process, even one killed by SIGKILL:
    :mod:`udewalk.viewers._meshcat_server`), or connects to a running server when
    ``zmq_url`` is given (``meshcat-server`` prints its ``zmq_url``; that server,
    and the scene, outlive this process).
    meshcat 0.3.2's ``Visualizer.close()`` raises, so :meth:`close` ends the server
    process itself; use the viewer as a context manager. A run shown live is over
    before a browser opens the page unless the caller first waits with
    :meth:`wait_for_browser`, and the page goes with the server: :meth:`hold` keeps
    the server up until Ctrl-C.

    Args:
        model: Robot model (free-flyer root).
        visual_model: Its visual geometry model.
        rate: Maximum display rate [1/s] in run time: :meth:`show` skips ticks closer
            than ``1 / rate`` to the last one drawn.
        zmq_url: Address of a running ``meshcat-server`` (e.g. ``tcp://127.0.0.1:6000``);
            None starts a new one, ended by :meth:`close`.
    """

    def __init__(
        self,
        model: pin.Model,
        visual_model: pin.GeometryModel,
        *,
        rate: float = 30.0,
        zmq_url: str | None = None,
    ) -> None:
        from udewalk.viewers._scene import RobotVisuals, import_meshcat

        meshcat = import_meshcat()
        self.rate = positive("rate", rate)
        self._last_drawn: float | None = None
        self._server: Any = None
        if zmq_url is not None:
            _check_server(zmq_url)
        else:  # our own server, which ends with this process even when it is killed
            from udewalk.viewers._meshcat_server import start_server

            started = start_server()
            self._server, zmq_url = started.process, started.zmq_url
        try:
            self._vis: Any = meshcat.Visualizer(zmq_url=zmq_url)
        except BaseException:
            self._end_server()
            raise
        try:
            self._robot = RobotVisuals(self._vis, model, visual_model)
        except BaseException:
            self.close()
            raise
        self._markers: set[str] = set()

    @property
    def url(self) -> str:
        """Address of the viewer page, ``http://127.0.0.1:<port>/static/``."""
        return str(self._vis.url())

    def wait_for_browser(self, poll: float = 0.2) -> None:
        """Block until a browser has the page open (Ctrl-C raises KeyboardInterrupt).

        A page holds a websocket to the server's web port; this waits for an
        established TCP connection to that port. (meshcat's own ``wait`` request
        leaves its 0.3.2 server deaf to further commands with pyzmq 27: the reply is
        sent outside the server's zmq stream callback.)

        Args:
            poll: How often the connections are checked [s].
        """
        poll = positive("poll", poll)
        port = urlsplit(self.url).port
        while not _has_client(port):
            if self._server is not None and self._server.poll() is not None:
                raise RuntimeError("the meshcat server ended while waiting for a browser")
            time.sleep(poll)

    def hold(self, poll: float = 0.2) -> None:
        """Keep the server (and the page) up until Ctrl-C or SIGTERM; returns then.

        Returns at once when the viewer is connected to a server it did not start
        (that one stays up anyway).
        """
        poll = positive("poll", poll)
        try:
            while self._server is not None and self._server.poll() is None:
                time.sleep(poll)
        except KeyboardInterrupt:
            return

    @property
    def server_process(self) -> Any:
        """The meshcat server subprocess (``subprocess.Popen``), None when connected."""
        return self._server

    def show(
        self,
        t: float,
        q: NDArray[np.float64],
        *,
        p_world_com: NDArray[np.float64] | None = None,
        p_world_com_ref: NDArray[np.float64] | None = None,
    ) -> None:
        """Draw the robot at ``q`` unless the last drawing is less than ``1/rate`` ago."""
        if self._last_drawn is not None and t < self._last_drawn + 1.0 / self.rate - 1e-9:
            return
        q = finite_array("q", q, (self._robot.model.nq,))
        self._robot.display(q)
        for name, p in (("com", p_world_com), ("com_ref", p_world_com_ref)):
            if p is not None:
                self._place_marker(name, finite_array(f"p_world_{name}", p, (3,)))
        self._last_drawn = float(t)

    def _place_marker(self, name: str, p: NDArray[np.float64]) -> None:
        from udewalk.viewers._scene import COM_COLOR, COM_REF_COLOR, add_sphere

        path = f"{name}/current"
        if path not in self._markers:
            add_sphere(self._vis, path, 0.03, COM_COLOR if name == "com" else COM_REF_COLOR)
            self._markers.add(path)
        T = np.eye(4)
        T[:3, 3] = p
        self._vis[path].set_transform(T)

    def show_footsteps(
        self,
        T_world_feet: Sequence[NDArray[np.float64]],
        foot_length: float = 0.22,
        foot_width: float = 0.13,
        sides: Sequence[str] = (),
    ) -> None:
        """Draw footsteps as thin flat boxes (replaces those drawn before).

        ``sides`` (``"left"``/``"right"`` per footstep) colours them blue/red.
        """
        from udewalk.viewers._scene import add_footsteps

        self._vis["footsteps"].delete()
        add_footsteps(
            self._vis,
            T_world_feet,
            positive("foot_length", foot_length),
            positive("foot_width", foot_width),
            sides,
        )

    def play(
        self, times: NDArray[np.float64], qs: NDArray[np.float64], *, speed: float = 1.0
    ) -> None:
        """Replay a recorded run at ``speed`` times real time, at ``rate`` frames/s.

        Args:
            times: Sample times [s], shape (T,).
            qs: Configurations, shape (nq, T).
            speed: Playback speed (1 is real time).
        """
        t = check_times(times)
        qs = finite_array("qs", qs, (self._robot.model.nq, t.size))
        speed = positive("speed", speed)
        wall_start = time.monotonic()
        self._last_drawn = None
        for i in frame_indices(t, self.rate):
            delay = (t[i] - t[0]) / speed - (time.monotonic() - wall_start)
            if delay > 0.0:
                time.sleep(delay)
            self.show(float(t[i]), qs[:, i])

    def close(self) -> None:
        """End the server subprocess (if this viewer started it) and the socket."""
        socket = getattr(self._vis.window, "zmq_socket", None)
        if socket is not None:
            socket.close(linger=0)
        self._end_server()

    def _end_server(self) -> None:
        if self._server is not None and self._server.poll() is None:
            self._server.kill()
            self._server.wait(timeout=10.0)
