"""The meshcat server of a :class:`~udewalk.viewers.LiveViewer`, which ends with its parent.

meshcat starts its server in a new session (Ctrl-C in the terminal does not reach
it) and ends it at the parent's exit (``atexit``), so a parent killed by SIGKILL,
or one that crashes in native code, leaves the server running and its ports taken.
This module runs meshcat's server with a watchdog thread that ends it as soon as
its parent process is gone (the server is reparented: ``os.getppid()`` changes).

Run as ``python -m udewalk.viewers._meshcat_server PARENT_PID [meshcat-server
arguments]``; :func:`start_server` does it and reads the addresses the server prints.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from typing import IO, Any

#: How often the watchdog checks that the parent is alive [s].
PARENT_POLL = 0.2


@dataclass(frozen=True)
class MeshcatServer:
    """A started server: its process and the addresses it printed.

    Attributes:
        process: The server (``subprocess.Popen``).
        zmq_url: Where it takes commands (``tcp://127.0.0.1:<port>``).
        web_url: Its page (``http://127.0.0.1:<port>/static/``).
    """

    process: Any
    zmq_url: str
    web_url: str


def start_server() -> MeshcatServer:
    """Start a meshcat server that ends when this process ends, however it ends.

    Raises:
        RuntimeError: The server exited before printing its addresses.
    """
    process = subprocess.Popen(
        [sys.executable, "-u", "-m", __name__, str(os.getpid())],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,  # it logs every page opened and closed there
        stdin=subprocess.DEVNULL,
        start_new_session=True,  # Ctrl-C in the terminal is this process's to handle
    )
    stdout: IO[bytes] = process.stdout  # type: ignore[assignment]  # stdout=PIPE
    urls: dict[str, str] = {}
    while len(urls) < 2:
        raw = stdout.readline()
        if not raw:  # the end of its output: it exited
            process.kill()
            status = process.wait()
            raise RuntimeError(f"the meshcat server exited before it started (status {status})")
        key, sep, value = raw.decode("utf-8", "replace").strip().partition("=")
        if sep and key in ("zmq_url", "web_url"):
            urls[key] = value
    # Drain what it prints later, so a full pipe never blocks it.
    threading.Thread(target=stdout.read, name="meshcat-server-stdout", daemon=True).start()
    return MeshcatServer(process, urls["zmq_url"], urls["web_url"])


def _watch_parent(parent_pid: int) -> None:
    """End this process once ``parent_pid`` is no longer its parent (it died)."""
    while os.getppid() == parent_pid:
        time.sleep(PARENT_POLL)
    os._exit(0)


def main(argv: list[str] | None = None) -> None:
    """Run meshcat's server, watched: ``PARENT_PID [meshcat-server arguments]``."""
    args = sys.argv[1:] if argv is None else argv
    parent_pid = int(args[0])
    threading.Thread(
        target=_watch_parent, args=(parent_pid,), name="parent-watchdog", daemon=True
    ).start()
    from meshcat.servers.zmqserver import main as meshcat_main

    sys.argv = [sys.argv[0], *args[1:]]
    meshcat_main()


if __name__ == "__main__":
    main()
