"""Native noise on fd 2 is dropped, other native messages still reach stderr."""

from __future__ import annotations

import subprocess
import sys

_FILTER = """
import os
from udewalk._native_stderr import dropped_stderr_lines
with dropped_stderr_lines(("WARNING: noise",)):
    os.write(2, b"WARNING: noise one\\nERROR: real\\nWARNING: noise two\\n")
os.write(2, b"after\\n")
"""

_PLACO = """
from udewalk.robots import load_robot
load_robot("small_humanoid").make_placo_robot()
print("built")
"""


def _run(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_only_the_named_lines_are_dropped() -> None:
    out = _run(_FILTER)
    assert out.returncode == 0, out.stderr
    assert out.stderr == "ERROR: real\nafter\n"


def test_placo_robot_is_built_without_its_frame_warnings() -> None:
    out = _run(_PLACO)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "built"
    assert "WARNING" not in out.stderr and "frames" not in out.stderr
