"""Helpers of the command-line tests: the ``udewalk`` console script run as a user runs it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

#: The CLI in a fresh interpreter (the venv's, so the installed package is used).
UDEWALK = [sys.executable, "-c", "import sys; from udewalk.cli import main; sys.exit(main())"]


def cli_env() -> dict[str, str]:
    """The environment of a CLI subprocess: one BLAS thread, no Python warnings noise."""
    env = dict(os.environ)
    env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    return env


def run_cli(
    *args: str, timeout: float = 120.0, cwd: Path | None = None
) -> subprocess.CompletedProcess[str]:
    """Run ``udewalk *args`` to completion; text stdout and stderr."""
    return subprocess.run(
        [*UDEWALK, *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=cli_env(),
        cwd=cwd,
        check=False,
    )


def start_cli(*args: str, cwd: Path | None = None) -> subprocess.Popen[str]:
    """Start ``udewalk *args`` in the background (stdout and stderr piped)."""
    return subprocess.Popen(
        [*UDEWALK, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=cli_env(),
        cwd=cwd,
    )


def strict_loads(text: str) -> Any:
    """``json.loads`` that fails on NaN, Infinity and -Infinity."""

    def refuse(name: str) -> None:
        raise AssertionError(f"not strict JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def last_error_line(stderr: str) -> str:
    """The stderr lines that are not library warnings (PlaCo prints some), joined."""
    lines = [ln for ln in stderr.splitlines() if ln.strip() and not ln.startswith("WARNING")]
    return "\n".join(ln for ln in lines if "\r" not in ln and not ln.startswith("walk "))


@pytest.fixture
def small_walk_args(tmp_path: Path) -> list[str]:
    """A quick LIPM walk of the small humanoid into ``tmp_path/run``, no plots or replay."""
    return [
        "walk",
        "--robot",
        "small_humanoid",
        "--no-plots",
        "--no-replay",
        "--out",
        str(tmp_path / "run"),
    ]
