"""Per-foot rectangles in specs, ``robot init`` and ``robot check``; velocity-limit
warnings (issue 15)."""

from __future__ import annotations

import math
import re
import sys
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from udewalk.cli import main
from udewalk.errors import RobotSpecError
from udewalk.experiments.robot_check import check_spec
from udewalk.metrics.capture_bounds import standing_push_bounds
from udewalk.robots import BoxCollision, FootRectangle, FootSpec, RobotSpec, load_robot, load_spec
from udewalk.robots.spec_check import (
    TYPICAL_VELOCITY_LIMITS,
    foot_findings,
    velocity_limit_findings,
)
from udewalk.robots.spec_init import starter_spec

sys.path.insert(0, str(Path(__file__).parent))
from onboarding_urdf import biped_urdf  # noqa: E402

SMALL = Path(load_spec("small_humanoid").source or "")


@pytest.fixture(autouse=True)
def _own_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("UDEWALK_CACHE", str(tmp_path / "cache"))


def _small_with_foot(foot: dict) -> RobotSpec:
    data = tomllib.loads(SMALL.read_text())
    data["foot"] = foot
    return RobotSpec.from_dict(data, base_dir=SMALL.parent)


BOX = {"shape": "box", "size": [0.13, 0.07, 0.015], "offset": [0.0, 0.0, 0.0075]}


# --- the spec ---------------------------------------------------------------------------


def test_per_foot_tables_give_each_foot_its_rectangle_and_the_intersection_to_the_rest():
    spec = _small_with_foot(
        {
            "left": {"length": 0.13, "width": 0.08, "offset": [0.0, 0.005]},
            "right": {"length": 0.14, "width": 0.08, "offset": [0.01, -0.005]},
            "collision": BOX,
        }
    )
    foot = spec.foot
    assert foot.per_foot
    assert foot.rectangle("left") == FootRectangle(0.13, 0.08, (0.0, 0.005))
    assert foot.rectangles[1] == FootRectangle(0.14, 0.08, (0.01, -0.005))
    # Left x in [-0.065, 0.065], y in [-0.035, 0.045]; right x in [-0.06, 0.08],
    # y in [-0.045, 0.035]: both x in [-0.06, 0.065], y in [-0.035, 0.035].
    assert (foot.length, foot.width) == pytest.approx((0.125, 0.07), abs=1e-15)
    assert foot.offset == pytest.approx((0.0025, 0.0), abs=1e-15)
    # Centred on the sole frame inside both: half-length min(0.065, 0.06).
    assert foot.planner_rectangle.length == pytest.approx(0.12, abs=1e-15)
    assert foot.planner_rectangle.width == pytest.approx(0.07, abs=1e-15)
    assert foot.planner_rectangle.offset == (0.0, 0.0)
    assert (
        foot.collision_of("left")
        == foot.collision_of("right")
        == BoxCollision((0.13, 0.07, 0.015), (0.0, 0.0, 0.0075))
    )
    robot_foot_length = load_robot("small_humanoid").foot_length  # the single form unchanged
    assert robot_foot_length == 0.13 and not load_spec("small_humanoid").foot.per_foot


def test_per_foot_collisions_and_the_generated_mujoco_boxes(tmp_path: Path):
    wide = dict(BOX, size=[0.13, 0.09, 0.015])
    spec = _small_with_foot(
        {
            "left": {"length": 0.13, "width": 0.07, "collision": BOX},
            "right": {"length": 0.13, "width": 0.09, "collision": wide},
        }
    )
    assert spec.foot.collision_of("right").size == (0.13, 0.09, 0.015)  # type: ignore[union-attr]
    robot = load_robot(spec)
    boxes = {
        c.get("name"): c.find("geometry/box").get("size")  # type: ignore[union-attr]
        for c in ET.parse(robot.mujoco_urdf_path).getroot().iter("collision")
        if (c.get("name") or "").endswith("_sole_box")
    }
    assert sorted(boxes.values()) == ["0.13 0.07 0.015", "0.13 0.09 0.015"]


@pytest.mark.parametrize(
    ("foot", "message"),
    [
        ({"left": {"length": 0.1, "width": 0.05}, "collision": BOX}, "missing table [foot.right]"),
        (
            {"length": 0.1, "left": {"length": 0.1, "width": 0.05},
             "right": {"length": 0.1, "width": 0.05}, "collision": BOX},
            "either in [foot] (both feet) or in [foot.left] and [foot.right]",
        ),
        (
            {"left": {"length": 0.1, "width": 0.05}, "right": {"length": 0.1, "width": 0.05}},
            "foot.collision: missing",
        ),
        (
            {"left": {"length": 0.1, "width": 0.05, "offset": [0.2, 0.0]},
             "right": {"length": 0.1, "width": 0.05}, "collision": BOX},
            "do not overlap",
        ),
        (
            {"left": {"length": 0.1, "width": 0.05, "widht": 1},
             "right": {"length": 0.1, "width": 0.05}, "collision": BOX},
            "foot.left.widht: unknown field",
        ),
        (
            {"left": {"length": -0.1, "width": 0.05},
             "right": {"length": 0.1, "width": 0.05}, "collision": BOX},
            "foot.left.length: must be > 0",
        ),
    ],
)  # fmt: skip
def test_bad_per_foot_tables_are_refused(foot: dict, message: str):
    with pytest.raises(RobotSpecError, match=re.escape(message)):
        _small_with_foot(foot)


def test_foot_spec_refuses_a_common_rectangle_that_is_not_the_intersection():
    left, right = FootRectangle(0.2, 0.1), FootRectangle(0.2, 0.12)
    box = BoxCollision((0.2, 0.1, 0.02))
    assert FootSpec.of_sides(left, right, box).width == 0.1
    with pytest.raises(RobotSpecError, match="must be the intersection"):
        FootSpec(0.2, 0.12, box, left=left, right=right)
    with pytest.raises(RobotSpecError, match="does not contain its sole frame"):
        FootRectangle(0.1, 0.1, (0.06, 0.0)).centred()


# --- robot check: what the walking rectangle loses -------------------------------------------


def test_check_says_how_much_an_offset_or_a_second_foot_shrinks_the_walking_rectangle():
    # Mirrored feet, each 0.12 m wide and 1 cm toward its outside: the centred
    # rectangle inside both is 0.2 x 0.10 m, 83 % of each foot.
    mirrored = FootSpec.of_sides(
        FootRectangle(0.2, 0.12, (0.0, 0.01)),
        FootRectangle(0.2, 0.12, (0.0, -0.01)),
        BoxCollision((0.2, 0.1, 0.02)),
    )
    ok, warning = foot_findings(mirrored)
    assert "left 0.2000 x 0.1200 m at offset (+0.0000, +0.0100)" in ok.what
    assert warning.level == "warning"
    assert "the walking rectangle is 0.2000 x 0.1000 m, 83 % of the left foot's area" in (
        warning.what
    )
    assert "an offset shrinks it" in warning.what
    assert "the feet differ" not in warning.what  # mirror images of each other
    # Feet of different sizes, no offset: 100 % of the smaller.
    sizes = FootSpec.of_sides(
        FootRectangle(0.2, 0.1), FootRectangle(0.2, 0.125), BoxCollision((0.2, 0.1, 0.02))
    )
    (_, warning) = foot_findings(sizes)
    assert "100 % of the left foot's area and 80 % of the right's" in warning.what
    assert "(the feet differ: it is inside both)" in warning.what
    # One centred rectangle for both: nothing lost, nothing to warn of.
    (only,) = foot_findings(load_spec("small_humanoid").foot)
    assert only.level == "ok" and "both feet" in only.what


# --- robot init: each foot measured ------------------------------------------------------


def test_init_measures_each_foot_and_check_stands_on_them(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = biped_urdf(tmp_path, right_foot_box=(0.2, 0.12))  # the right foot 2 cm wider
    out = tmp_path / "spec.toml"
    assert main(["robot", "init", str(urdf), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "feet 0.200 x 0.100 / 0.200 x 0.120 m" in printed
    assert "warning: the feet differ" in printed
    text = out.read_text()
    assert "[foot.left]" in text and "[foot.right.collision]" in text
    spec = load_spec(out)
    assert spec.foot.rectangles == (FootRectangle(0.2, 0.1), FootRectangle(0.2, 0.12))
    assert spec.foot.collision_of("right").size == (0.2, 0.12, 0.02)  # type: ignore[union-attr]
    report = check_spec(out)
    assert report.ok and report.stood, [f.line() for f in report.findings]
    (warning,) = [f for f in report.findings if f.level == "warning"]
    assert "100 % of the left foot's area and 83 % of the right's" in warning.what


def test_init_keeps_one_rectangle_for_feet_within_a_millimetre(tmp_path: Path) -> None:
    result = starter_spec(biped_urdf(tmp_path, right_foot_box=(0.2005, 0.1)), spec_dir=tmp_path)
    assert not result.per_foot and "[foot.left]" not in result.text
    assert result.warnings == ()
    spec = RobotSpec.from_dict(tomllib.loads(result.text), base_dir=tmp_path)
    assert (spec.foot.length, spec.foot.width) == (0.2, 0.1)  # the smaller of each side


def test_push_bound_to_the_right_uses_the_right_foots_outer_edge(tmp_path: Path) -> None:
    urdf = biped_urdf(tmp_path, right_foot_box=(0.2, 0.12))
    robot = load_robot(RobotSpec.from_dict(tomllib.loads(starter_spec(urdf).text)))
    c = pin.centerOfMass(robot.model, robot.model.createData(), np.asarray(robot.q0))
    y_left = robot.frame_placement("left_foot").translation[1]
    y_right = robot.frame_placement("right_foot").translation[1]
    d_right = c[1] - (y_right - 0.06)  # the right foot's outer edge, 6 cm from its frame
    d_left = (y_left + 0.05) - c[1]
    assert d_right - d_left == pytest.approx(0.01, abs=1e-6)
    T = 0.1
    for direction, d in ((-90.0, d_right), (90.0, d_left)):
        bounds = standing_push_bounds(robot, direction, T)
        assert bounds.edge_distance == pytest.approx(d, abs=1e-9)
        w = bounds.omega
        exact = (bounds.com_height / bounds.push_height) * robot.mass * w**2 * d
        assert bounds.exact == pytest.approx(exact / (1.0 - math.exp(-w * T)), rel=1e-9)


# --- velocity limits ----------------------------------------------------------------------


def test_velocity_limits_outside_actuator_ranges_are_warned_of_with_the_qps_behaviour():
    low, high = TYPICAL_VELOCITY_LIMITS
    assert (low, high) == (0.5, 50.0)
    names = [f"j{i}" for i in range(9)]
    limits = [100.0] * 7 + [6.0, 0.1]  # iCub-like placeholders, a normal one, a slow one
    fast, slow = velocity_limit_findings(names, limits)
    assert fast.level == slow.level == "warning"
    assert fast.what.startswith("7 joints have velocity limits above 50 rad/s")
    assert "j0 100, j1 100" in fast.what and "and 1 more" in fast.what
    assert "will never bind" in fast.what and "joint_velocity_violations" in fast.what
    assert "<limit velocity" in fast.fix
    assert slow.what.startswith("1 joints have velocity limits below 0.5 rad/s: j8 0.1 rad/s")
    assert "qp_failed" in slow.what
    assert velocity_limit_findings(["a", "b"], [6.0, 50.0]) == []
    assert velocity_limit_findings(["a"], [math.inf]) == []  # missing: the limits check's


def test_check_and_init_warn_of_a_100_rad_s_velocity_limit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    urdf = biped_urdf(tmp_path, velocity_limit=100.0)  # hips and ankles
    result = starter_spec(urdf, spec_dir=tmp_path)
    assert len(result.warnings) == 1
    assert result.warnings[0].startswith("4 joints have velocity limits above 50 rad/s")
    assert "l_hip: [-1.5, 1.5] rad, 60 N m, 100 rad/s  UNUSUAL velocity limit" in result.text
    assert "l_knee: [0, 2.5] rad, 60 N m, 10 rad/s\n" in result.text
    spec = tmp_path / "spec.toml"
    spec.write_text(result.text)
    assert main(["robot", "check", str(spec), "--no-stand"]) == 0  # a warning, not an error
    printed = capsys.readouterr().out
    assert "warning: 4 joints have velocity limits above 50 rad/s" in printed
    assert "l_hip 100, l_ankle 100, r_hip 100, r_ankle 100 rad/s" in printed


def test_kinematic_plant_clamps_the_zmp_to_each_foots_own_rectangle() -> None:
    from udewalk.plants import KinematicPlant
    from udewalk.walking import JointCommand

    # The right foot 4 cm longer, its rectangle 2 cm ahead: its front edge 10.5 cm
    # ahead of its sole frame, the left's 6.5 cm.
    robot = load_robot(
        _small_with_foot(
            {
                "left": {"length": 0.13, "width": 0.07},
                "right": {"length": 0.17, "width": 0.07, "offset": [0.02, 0.0]},
                "collision": BOX,
            }
        )
    )
    q0 = np.array(robot.q0)
    plant = KinematicPlant(robot, q0)
    _, T_right = plant.truth().T_world_soles
    # Far ahead of the right sole: the nearest point of the hull of both feet is on
    # the right foot's own front edge (one rectangle for both, the left's, would put
    # it 4 cm further back).
    target = np.array([5.0, T_right[1, 3]])
    plant.apply(
        JointCommand(ok=True, tau=None, q=q0, v=np.zeros(robot.nv), a=None, p_world_zmp=target)
    )
    zmp = plant.truth().p_world_zmp
    np.testing.assert_allclose(zmp[:2], [T_right[0, 3] + 0.105, T_right[1, 3]], atol=1e-9)
