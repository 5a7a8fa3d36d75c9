"""CLI conventions: --version, ``python -m udewalk``, the top-level help, progress only on a tty."""

from __future__ import annotations

import io
import subprocess
import sys
from dataclasses import dataclass
from typing import Any

import udewalk
from udewalk.cli._progress import ProgressBar


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "udewalk", *args], capture_output=True, text=True, timeout=120
    )


def test_version_and_python_dash_m() -> None:
    out = _run("--version")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"udewalk {udewalk.__version__}"


def test_top_level_help_is_for_users() -> None:
    out = _run("--help")
    assert out.returncode == 0, out.stderr
    assert "register" not in out.stdout and "``" not in out.stdout
    assert "--version" in out.stdout and "walk" in out.stdout


@dataclass
class _Progress:
    t: float
    t_end: float


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_is_drawn_only_on_a_terminal() -> None:
    piped = io.StringIO()
    bar = ProgressBar("walk", piped)
    for t in (0.0, 1.0, 2.0):
        bar(_Progress(t, 2.0))
    bar.close()
    assert piped.getvalue() == ""

    tty = _Tty()
    bar = ProgressBar("walk", tty, period=0.0)
    for t in (0.0, 1.0, 2.5):  # past t_end: the bar stretches
        bar(_Progress(t, 2.0))
    assert "t=2.50/2.50 s" in tty.getvalue()
    bar.close()


def test_every_option_of_every_command_says_what_it_is_and_its_default() -> None:
    import argparse

    from udewalk.cli import build_parser

    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    missing = []
    for name, command in sub.choices.items():
        formatter = command._get_formatter()
        for action in command._actions:
            if not action.option_strings or action.dest == "help":
                continue
            text = formatter._get_help_string(action) % {"default": action.default}
            if not (action.help or "").strip():  # not only the "(default: X)" appended
                missing.append(f"{name} {action.option_strings[0]}: no help")
            has_default = action.default not in (None, False, []) and not isinstance(
                action, argparse._StoreTrueAction
            )
            if has_default and "default" not in text:
                missing.append(f"{name} {action.option_strings[0]}: default not shown")
    assert not missing, missing


def test_a_walk_draws_its_progress_bar_on_a_terminal_only(tmp_path: Any) -> None:
    import fcntl
    import os
    import pty
    import struct
    import termios

    args = ["walk", "--robot", "small_humanoid", "--steps", "1", "--no-plots", "--no-replay"]
    piped = _run(*args, "--out", str(tmp_path / "piped"))
    assert piped.returncode == 0, piped.stderr
    assert "t=" not in piped.stderr and "\r" not in piped.stderr

    master, slave = pty.openpty()
    # A terminal of 24 x 100 characters (a fresh pty has 0 columns: tqdm draws nothing).
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    try:
        proc = subprocess.Popen(
            [sys.executable, "-m", "udewalk", *args, "--out", str(tmp_path / "tty")],
            stdout=subprocess.DEVNULL,
            stderr=slave,
        )
        os.close(slave)
        chunks = []
        while True:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            chunks.append(chunk)
        assert proc.wait(timeout=120) == 0
    finally:
        os.close(master)
    drawn = b"".join(chunks).decode("utf-8", errors="replace")
    assert "walk small_humanoid ude-sfc:" in drawn and "t=" in drawn


def test_trials_bar_counts_finished_trials_on_a_terminal_only() -> None:
    from udewalk.cli._progress import TrialsBar

    @dataclass
    class _Trial:
        force: float
        outcome: str

    piped = io.StringIO()
    bar = TrialsBar("push --find-max", piped)
    bar(_Trial(10.0, "recovered"))
    bar.close()
    assert piped.getvalue() == ""

    tty = _Tty()
    bar = TrialsBar("push --find-max", tty, period=0.0)
    bar(_Trial(10.0, "recovered"))
    bar(_Trial(20.0, "fell"))
    assert "2 trials" in tty.getvalue() and "last 20 N: fell" in tty.getvalue()
    bar.close()
