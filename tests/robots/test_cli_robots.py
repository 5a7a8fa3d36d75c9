"""``udewalk robots``: lists every spec, JSON on request, bad names exit 2."""

from __future__ import annotations

import json

import pytest

from udewalk.cli import main


def test_lists_every_robot(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert "mass [kg]" in lines[0] and "nq/nv" in lines[0]
    assert [line.split()[0] for line in lines[1:]] == ["g1", "small_humanoid", "talos"]
    talos = next(line for line in lines if line.startswith("talos"))
    assert "90.272" in talos and "39/38" in talos and "0.220 x 0.134" in talos


def test_json_output(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["robots", "--json", "small_humanoid"]) == 0
    (row,) = json.loads(capsys.readouterr().out)
    assert row["name"] == "small_humanoid"
    assert row["mass"] == pytest.approx(4.39964, rel=1e-6)
    assert row["com_height_q0"] == pytest.approx(row["com_height_nominal"], rel=1e-5)
    assert (row["nq"], row["nv"], row["n_joints"]) == (25, 24, 18)
    assert (row["foot_length"], row["foot_width"]) == (0.13, 0.07)


def test_unknown_robot_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["robots", "nao"]) == 2
    err = capsys.readouterr().err
    assert "unknown robot 'nao'" in err and "talos" in err
    assert len(err.strip().splitlines()) == 1


def test_unknown_option_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["robots", "--robot", "talos"])
    assert info.value.code == 2
    assert "--robot" in capsys.readouterr().err
