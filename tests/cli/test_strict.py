"""``--strict``: a run with a limit violation or a multibody ZMP excursion exits 1."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from udewalk.cli._strict import STRICT_COUNTS, apply, note, violations

from .conftest import run_cli

# Two fast steps of the small humanoid on the kinematic plant: its whole-body ZMP
# leaves the soles (measured: 76 ms), with no joint limit violation.
_FAST_WALK = (
    "walk", "--robot", "small_humanoid", "--steps", "2", "--step-length", "0.1",
    "--single-support", "0.2", "--double-support", "0.1", "--no-plots", "--no-replay",
)  # fmt: skip


def test_violations_counts_only_measured_non_zero_keys() -> None:
    summary = {
        "joint_position_violations": 3,
        "joint_velocity_violations": 0,
        "torque_limit_violations": None,  # not measured (kinematic plant)
        "friction_cone_violations": 2,
        "zmp_multibody_outside_s": 0.076,
        "fell": True,
    }
    assert violations(summary) == {
        "joint_position_violations": 3,
        "friction_cone_violations": 2,
        "zmp_multibody_outside_s": 0.076,
    }
    line = note(violations(summary), strict=False)
    assert line == (
        "violations: 3 joint position limit, 2 friction cone, 0.076 multibody ZMP outside "
        "the soles [s]: not a failure without --strict"
    )
    assert note({}, strict=True) == ""
    assert apply(summary, strict=True) and summary["strict_failed"]
    assert not apply({k: 0 for k in STRICT_COUNTS}, strict=True)


def test_strict_walk_with_a_zmp_excursion_exits_1(tmp_path: Path) -> None:
    loose = run_cli(*_FAST_WALK, "--out", str(tmp_path / "loose"))
    assert loose.returncode == 0, loose.stderr
    assert "violations: " in loose.stdout and "multibody ZMP outside the soles" in loose.stdout
    assert "not a failure without --strict" in loose.stdout
    strict = run_cli(*_FAST_WALK, "--strict", "--out", str(tmp_path / "strict"), "--json")
    assert strict.returncode == 1, strict.stderr
    summary = json.loads(strict.stdout)
    assert summary["outcome"] == "completed"  # the walk itself completed
    assert summary["strict_failed"] is True
    assert summary["violations"]["zmp_multibody_outside_s"] > 0.0
    on_disk = json.loads((tmp_path / "strict" / "summary.json").read_text())
    assert on_disk["strict_failed"] is True


def test_strict_walk_without_violations_exits_0(tmp_path: Path) -> None:
    result = run_cli(
        "walk", "--robot", "small_humanoid", "--steps", "2", "--no-plots", "--no-replay",
        "--out", str(tmp_path / "w"), "--json", "--strict",
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["violations"] == {} and summary["strict_failed"] is False


def test_strict_push_with_velocity_violations_exits_1(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import sys

    from udewalk.cli import main
    from udewalk.robots.spec_init import starter_spec

    sys.path.insert(0, str(Path(__file__).parents[1] / "robots"))
    from onboarding_urdf import biped_urdf

    monkeypatch.setenv("UDEWALK_CACHE", str(tmp_path / "cache"))
    urdf = biped_urdf(tmp_path)
    spec = tmp_path / "biped.toml"
    spec.write_text(starter_spec(urdf, spec_dir=tmp_path).text)
    # Hips and ankles limited to 0.05 rad/s: a 20 N push (bound ~43 N) is recovered,
    # with the joints faster than that (measured: 626 ticks x joints).
    biped_urdf(tmp_path, velocity_limit=0.05)
    push = ["push", "--robot", str(spec), "--force", "20", "--duration", "0.1"]
    assert main(push) == 0
    printed = capsys.readouterr().out
    assert "recovered" in printed and "joint velocity limit: not a failure without" in printed
    assert main([*push, "--strict", "--json"]) == 1
    summary = json.loads(capsys.readouterr().out)
    assert summary["outcome"] == "recovered" and summary["strict_failed"] is True
    assert summary["violations"]["joint_velocity_violations"] > 0
    assert summary["joint_position_violations"] == 0
