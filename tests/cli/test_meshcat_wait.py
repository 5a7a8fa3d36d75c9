"""`udewalk walk --meshcat --wait`: the walk waits for a page, then the page stays up."""

from __future__ import annotations

import asyncio
import json
import re
import signal
import subprocess
import threading
import time
from pathlib import Path
from typing import Any

import pytest

from tests.cli.conftest import start_cli

pytestmark = pytest.mark.slow


def _read_lines(stream: Any, lines: list[str]) -> None:
    for line in stream:
        lines.append(line)


def _wait_for(lines: list[str], pattern: str, timeout: float) -> re.Match[str]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for line in list(lines):
            m = re.search(pattern, line)
            if m:
                return m
        time.sleep(0.05)
    raise AssertionError(f"{pattern!r} not printed in {timeout} s; stderr: {''.join(lines)}")


def test_walk_waits_for_a_browser_and_keeps_the_page_until_ctrl_c(tmp_path: Path) -> None:
    import tornado.websocket

    out = tmp_path / "run"
    proc = start_cli(
        "walk", "--robot", "small_humanoid", "--steps", "1", "--meshcat", "--wait",
        "--no-replay", "--no-plots", "--out", str(out),
    )  # fmt: skip
    err: list[str] = []
    reader = threading.Thread(target=_read_lines, args=(proc.stderr, err), daemon=True)
    reader.start()
    loop = asyncio.new_event_loop()
    try:
        port = _wait_for(err, r"meshcat: http://127\.0\.0\.1:(\d+)/static/", 120.0).group(1)
        _wait_for(err, "waiting for a browser", 30.0)
        time.sleep(1.0)
        assert proc.poll() is None and not out.exists()  # still waiting: no walk, no page

        async def connect() -> Any:
            return await tornado.websocket.websocket_connect(f"ws://127.0.0.1:{port}/")

        ws = loop.run_until_complete(connect())  # what a browser tab opens
        _wait_for(err, "stays up until Ctrl-C", 120.0)
        assert proc.poll() is None  # the walk is over, the page is still served
        assert json.loads((out / "summary.json").read_text())["outcome"] == "completed"
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=30) == 0  # Ctrl-C ends the viewing, not the walk's status
        ws.close()
    finally:
        if proc.poll() is None:  # SIGTERM unwinds like Ctrl-C: its meshcat server ends too
            proc.terminate()
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        loop.close()


def _ends_within(pid: int, timeout: float) -> bool:
    """Whether process ``pid`` is gone (or a zombie nobody reaps) within ``timeout`` [s]."""
    import psutil

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.05)
    return False


def _refuses_connections(port: int) -> bool:
    import socket

    try:
        socket.create_connection(("127.0.0.1", port), timeout=2.0).close()
    except OSError:
        return True
    return False


def test_a_walk_killed_by_sigkill_takes_its_meshcat_server_along(tmp_path: Path) -> None:
    import psutil

    proc = start_cli(
        "walk", "--robot", "small_humanoid", "--steps", "1", "--meshcat", "--wait",
        "--no-replay", "--no-plots", "--out", str(tmp_path / "run"),
    )  # fmt: skip
    err: list[str] = []
    threading.Thread(target=_read_lines, args=(proc.stderr, err), daemon=True).start()
    try:
        port = int(_wait_for(err, r"meshcat: http://127\.0\.0\.1:(\d+)/static/", 120.0).group(1))
        _wait_for(err, "waiting for a browser", 30.0)
        servers = [
            child
            for child in psutil.Process(proc.pid).children()
            if "udewalk.viewers._meshcat_server" in " ".join(child.cmdline())
        ]
        assert len(servers) == 1, servers
        assert not _refuses_connections(port)  # the page is served
        proc.kill()  # SIGKILL: no handler, no atexit, nothing of the walk's runs
        proc.wait(timeout=30)
        assert _ends_within(servers[0].pid, 10.0), "the meshcat server outlived its walk"
        assert _refuses_connections(port)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
