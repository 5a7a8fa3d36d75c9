"""Every script of ``examples/`` runs as a user runs it (a subprocess) and prints a
physically right result."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: Each example must finish well within a minute.
TIMEOUT = 120.0


def _run(name: str, *args: str) -> dict[str, dict[str, str]]:
    """Run ``examples/name`` and parse its ``label: key=value ...`` lines: a dict of
    labels (the text before ``:``, or ``""``) to their key-value pairs."""
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        check=False,
    )
    assert done.returncode == 0, done.stderr[-2000:]
    lines: dict[str, dict[str, str]] = {}
    for line in done.stdout.splitlines():
        label, _, rest = line.partition(": ") if ": " in line.split("=")[0] else ("", "", line)
        pairs = dict(token.split("=", 1) for token in rest.split() if "=" in token)
        lines.setdefault(label, {}).update(pairs)
    return lines


def test_examples_folder_is_flat_and_every_script_is_tested() -> None:
    scripts = {p.name for p in EXAMPLES.glob("*.py")}
    assert all(p.is_file() for p in EXAMPLES.iterdir() if not p.name.startswith(".")), "flat"
    tested = {"lipm_controller.py", "walk_own_robot.py", "push_experiment.py", "mujoco_loop.py"}
    assert scripts == tested, scripts ^ tested


def test_lipm_controller_sfc_offset_and_ude_rejection() -> None:
    """SFC: eq. (9)'s steady offset d / k1; UDE+SFC: d_hat = d and no offset."""
    out = _run("lipm_controller.py")
    sfc, ude = out["sfc"], out["ude-sfc"]
    expected = float(sfc["expected_sfc_offset_m"])
    assert float(sfc["final_offset_y_m"]) == pytest.approx(expected, rel=1e-3)
    assert float(sfc["d_hat_y"]) == 0.0
    assert abs(float(ude["final_offset_y_m"])) < 1e-3 * expected
    assert float(ude["d_hat_y"]) == pytest.approx(float(ude["d_y"]), rel=1e-3)


def test_walk_own_robot_walks_its_own_gait(tmp_path: Path) -> None:
    out = _run("walk_own_robot.py", "--folder", str(tmp_path), "--steps", "3")
    walk = out[""]
    assert (tmp_path / "my_bot.toml").is_file() and (tmp_path / "my_bot.urdf").is_file()
    assert (tmp_path / "walk" / "summary.json").is_file()
    assert walk["outcome"] == "completed" and walk["robot"] == "my_bot"
    assert float(walk["distance_m"]) == pytest.approx(float(walk["expected_m"]), abs=1e-3)
    assert float(walk["com_tracking_max_m"]) < 2e-4
    assert float(walk["single_support_s"]) == 0.5  # the spec's own, not the 0.47 s default
    assert float(walk["swing_apex_m"]) == pytest.approx(0.025, abs=5e-4)


def test_push_experiment_estimates_the_push_and_plots(tmp_path: Path) -> None:
    out = _run("push_experiment.py", "--folder", str(tmp_path))
    sfc, ude = out["sfc"], out["ude-sfc"]
    expected = float(out[""]["expected_sfc_offset_m"])
    # "survived" is the push loop's name before it moves to the shared outcome names
    assert sfc["outcome"] == ude["outcome"] and sfc["outcome"] in ("recovered", "survived")
    assert float(sfc["offset_y_m"]) == pytest.approx(expected, rel=0.15)  # eq. (9)
    assert abs(float(ude["offset_y_m"])) < float(sfc["offset_y_m"]) / 20.0
    assert float(ude["force_estimate_y_n"]) == pytest.approx(float(ude["push_y_n"]), rel=0.1)
    plot = tmp_path / "push_experiment.png"
    assert plot.is_file() and plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_mujoco_loop_walks_under_a_push_in_the_users_own_loop() -> None:
    """The controller in a hand-written MuJoCo loop: the plan's distance is walked,
    the base stays up, the CoM follows the plan, and m d_hat meets the push."""
    walk = _run("mujoco_loop.py")[""]
    assert float(walk["distance_m"]) == pytest.approx(float(walk["planned_m"]), abs=0.01)
    assert float(walk["base_height_m"]) > 0.9 * float(walk["initial_base_height_m"])
    assert float(walk["com_error_max_m"]) < 5e-3
    assert float(walk["push_estimate_n"]) == pytest.approx(float(walk["push_n"]), rel=0.1)
