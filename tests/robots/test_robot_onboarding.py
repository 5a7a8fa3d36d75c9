"""``udewalk robot init`` / ``robot check``: starter specs, repairs, refusals (issue 15)."""

from __future__ import annotations

import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from udewalk.cli import main
from udewalk.errors import RobotSpecError
from udewalk.experiments.robot_check import check_spec
from udewalk.robots import load_robot, load_spec
from udewalk.robots._urdf import REPAIR_DENSITY, _rpy_matrix
from udewalk.robots.spec_init import DEFAULT_HEIGHT_RATIO, starter_spec

sys.path.insert(0, str(Path(__file__).parent))
from onboarding_urdf import biped_urdf  # noqa: E402

# Straight-leg CoM height of the constructed biped: pelvis 5 kg at 0, thighs 1 kg at
# the hips (-0.05), shanks 1 kg at the knees (-0.35), feet 0.5 kg at the ankles
# (-0.65), soles 0.05 below the ankles: 0.70 - 0.145 = 0.555 m.
BIPED_STRAIGHT_HEIGHT = 0.70 + (2 * -0.05 + 2 * -0.35 + 1.0 * -0.65) / 10.0


@pytest.fixture(autouse=True)
def _own_cache(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("UDEWALK_CACHE", str(tmp_path / "cache"))


def _write_spec(folder: Path, urdf: Path, **kwargs: object) -> Path:
    result = starter_spec(urdf, spec_dir=folder, **kwargs)  # type: ignore[arg-type]
    path = folder / "spec.toml"
    path.write_text(result.text)
    return path


# --- robot init ---------------------------------------------------------------------


def test_init_biped_posture_is_flat_and_at_the_asked_height(tmp_path: Path) -> None:
    urdf = biped_urdf(tmp_path)
    result = starter_spec(urdf, spec_dir=tmp_path)
    assert pytest.approx(0.555) == BIPED_STRAIGHT_HEIGHT
    assert result.com_height == pytest.approx(DEFAULT_HEIGHT_RATIO * 0.555, abs=1e-5)
    # A planar leg's sole is parallel to the pelvis when its pitch angles sum to zero.
    for side in ("l", "r"):
        angles = [result.posture[f"{side}_{j}"] for j in ("hip", "knee", "ankle")]
        assert sum(angles) == pytest.approx(0.0, abs=2e-6)
        assert angles[1] > 0.1  # the knee bent toward its range [0, 2.5]
    assert result.left.link == "l_foot" and result.right.link == "r_foot"
    np.testing.assert_allclose(result.left.xyz, (0.03, 0.0, -0.05), atol=1e-9)
    assert (result.left.length, result.left.width) == (0.2, 0.1)
    asked = starter_spec(urdf, com_height=0.5, spec_dir=tmp_path)
    assert asked.com_height == pytest.approx(0.5, abs=1e-5)
    robot = load_robot(load_spec(_write_spec(tmp_path, urdf)))
    assert robot.com_height == pytest.approx(result.com_height, abs=1e-4)


def test_init_refuses_a_height_above_straight_legs(tmp_path: Path) -> None:
    with pytest.raises(RobotSpecError, match="below the straight-leg CoM height 0.5550 m"):
        starter_spec(biped_urdf(tmp_path), com_height=0.6)


def _sole_in_joint(model: pin.Model, parent_link: str, xyz: object, rpy: object) -> pin.SE3:
    frame = model.frames[model.getFrameId(parent_link)]
    return frame.placement * pin.SE3(_rpy_matrix(tuple(rpy)), np.array(xyz))  # type: ignore[arg-type]


@pytest.mark.parametrize("name", ["small_humanoid", "g1", "talos"])
def test_init_reproduces_the_shipped_specs(name: str, tmp_path: Path) -> None:
    robot = load_robot(name)
    spec = robot.spec
    result = starter_spec(robot.source_urdf, spec_dir=tmp_path)
    model = robot.model
    for guess, frame in ((result.left, spec.left_foot), (result.right, spec.right_foot)):
        ours = _sole_in_joint(model, guess.link, guess.xyz, guess.rpy)
        theirs = _sole_in_joint(model, frame.parent, frame.xyz, frame.rpy)
        assert model.frames[model.getFrameId(guess.link)].parentJoint == (
            model.frames[model.getFrameId(frame.parent)].parentJoint
        )
        np.testing.assert_allclose(ours.translation, theirs.translation, atol=0.005)
        np.testing.assert_allclose(ours.rotation, theirs.rotation, atol=1e-6)
        assert guess.length == pytest.approx(spec.foot.length, rel=0.10)
        assert guess.width == pytest.approx(spec.foot.width, rel=0.10)
    assert result.trunk_link == spec.trunk.parent
    assert result.com_height == pytest.approx(spec.com_height, rel=0.02)


def test_cli_init_then_check_small_humanoid(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    robot = load_robot("small_humanoid")
    out = tmp_path / "mine.toml"
    assert main(["robot", "init", str(robot.source_urdf), "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    assert main(["robot", "init", str(robot.source_urdf), "--out", str(out)]) == 2  # exists
    assert "exists (use --force)" in capsys.readouterr().err
    assert main(["robot", "check", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "stood 2 s in MuJoCo" in printed and "PASS" in printed


@pytest.mark.slow
@pytest.mark.parametrize("name", ["g1", "talos"])
def test_init_and_check_full_humanoids(name: str, tmp_path: Path) -> None:
    robot = load_robot(name)
    report = check_spec(_write_spec(tmp_path, robot.source_urdf))
    assert report.ok, [f.line() for f in report.findings]
    assert report.stood is True


# --- robot check: repairs and refusals -----------------------------------------------------


def _collada_box(path: Path, extents: tuple[float, float, float], up_axis: str) -> Path:
    import trimesh

    text = trimesh.creation.box(extents=extents).export(file_type="dae")
    text = text if isinstance(text, bytes) else text.encode()
    text = text.replace(b"Z_UP", f"{up_axis}_UP".encode())
    assert f"<up_axis>{up_axis}_UP</up_axis>".encode() in text
    path.write_bytes(text)
    return path


def test_dae_mesh_converted_to_stl_with_its_up_axis(tmp_path: Path) -> None:
    import trimesh

    from udewalk.plants.mujoco_plant import MujocoPlant

    _collada_box(tmp_path / "pelvis.dae", (0.2, 0.1, 0.05), "Y")
    urdf = biped_urdf(
        tmp_path, pelvis_collision='<geometry><mesh filename="pelvis.dae"/></geometry>'
    )
    robot = load_robot(load_spec(_write_spec(tmp_path, urdf)))
    (line,) = [r for r in robot.urdf_repairs if r.startswith("converted")]
    assert "pelvis.dae (.dae, up axis Y, which MuJoCo cannot read) to STL" in line
    meshes = [m.get("filename", "") for m in ET.parse(robot.mujoco_urdf_path).iter("mesh")]
    assert len(meshes) == 1 and meshes[0].endswith(".stl")
    # Y-up: the file's y (0.1) becomes z, its z (0.05) becomes y.
    extents = trimesh.load(meshes[0], force="mesh").extents
    np.testing.assert_allclose(extents, (0.2, 0.05, 0.1), atol=1e-9)
    plant = MujocoPlant(robot)
    assert float(np.sum(plant.model.body_mass)) == pytest.approx(robot.mass, rel=1e-9)


def test_zero_inertia_repaired_by_the_stated_rule(tmp_path: Path) -> None:
    from udewalk.plants.mujoco_plant import MujocoPlant

    urdf = biped_urdf(tmp_path, thigh_inertia='ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"')
    report = check_spec(_write_spec(tmp_path, urdf), stand=False)
    repaired = [f.what for f in report.findings if f.level == "repaired"]
    assert any("link 'l_thigh': zero inertia with mass 1 kg" in w for w in repaired)
    assert report.ok
    robot = load_robot(load_spec(tmp_path / "spec.toml"))
    r = (3.0 / (4.0 * math.pi * REPAIR_DENSITY)) ** (1.0 / 3.0)  # 1 kg of water: r = 6.2 cm
    thigh = robot.model.inertias[robot.model.getJointId("l_hip")]
    np.testing.assert_allclose(np.diag(thigh.inertia), 0.4 * r * r, rtol=1e-9)
    MujocoPlant(robot)  # MuJoCo compiles it


def test_triangle_inequality_repaired(tmp_path: Path) -> None:
    from udewalk.plants.mujoco_plant import MujocoPlant

    urdf = biped_urdf(
        tmp_path, thigh_inertia='ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.01"'
    )
    robot = load_robot(load_spec(_write_spec(tmp_path, urdf)))
    lines = [r for r in robot.urdf_repairs if "l_thigh" in r]
    assert lines and "triangle inequality" in lines[0]
    a, b, c = np.diag(robot.model.inertias[robot.model.getJointId("l_hip")].inertia)
    assert c == pytest.approx(0.01) and a == pytest.approx(b) and a + b >= c
    MujocoPlant(robot)


def test_negative_inertia_refused(tmp_path: Path) -> None:
    biped_urdf(tmp_path, thigh_inertia='ixx="-0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"')
    spec = tmp_path / "spec.toml"
    spec.write_text(_good_spec_text(tmp_path))
    report = check_spec(spec, stand=False)
    assert not report.ok
    assert "link 'l_thigh'" in report.findings[0].what
    assert "negative principal moment" in report.findings[0].what


def _good_spec_text(folder: Path) -> str:
    """The starter spec of the well-formed biped (then the URDF is swapped under it)."""
    good = folder / "good"
    good.mkdir(exist_ok=True)
    text = starter_spec(biped_urdf(good), spec_dir=folder).text
    return text.replace('file = "good/biped.urdf"', 'file = "biped.urdf"')


def test_rounded_angle_sole_accepted_and_a_real_tilt_refused(tmp_path: Path) -> None:
    # Feet yawed +90 deg at the ankles, the sole frames turned back by -pi/2 in the spec:
    # 1.5708 on the left ankle, pi/2 to full precision on the right, 3.7e-6 rad apart.
    text = _good_spec_text(tmp_path)
    frame = "xyz = [0.03, 0.0, -0.05]\nrpy = [0.0, 0.0, 0.0]"
    assert text.count(frame) == 2
    text = text.replace(frame, f"xyz = [0.0, -0.03, -0.05]\nrpy = [0.0, 0.0, {-math.pi / 2!r}]")
    spec = tmp_path / "spec.toml"
    spec.write_text(text)
    exact = f"0 0 {math.pi / 2!r}"
    biped_urdf(tmp_path, left_ankle_rpy="0 0 1.5708", right_ankle_rpy=exact, ankle_axis="1 0 0")
    report = check_spec(spec, stand=False)
    assert report.ok, [f.line() for f in report.findings]
    assert f"angle between them {1.5708 - math.pi / 2:.3e} rad" in report.findings[0].what
    biped_urdf(tmp_path, left_ankle_rpy="0 0 1.58", right_ankle_rpy=exact, ankle_axis="1 0 0")
    with pytest.raises(RobotSpecError) as info:
        load_robot(load_spec(spec))
    assert f"not parallel (angle {1.58 - math.pi / 2:.6f} rad > 0.001 rad)" in str(info.value)


def test_check_reports_soles_not_flat_under_the_trunk(tmp_path: Path) -> None:
    spec = tmp_path / "spec.toml"
    text = _good_spec_text(tmp_path)
    biped_urdf(tmp_path)
    lines = [
        line if not line.startswith(("l_ankle", "r_ankle")) else line.split("=")[0] + "= -0.1"
        for line in text.splitlines()
    ]
    spec.write_text("\n".join(lines).replace("com_height = ", "com_height = 0.53 #"))
    posture = load_spec(spec).posture
    tilt = abs(posture["l_hip"] + posture["l_knee"] + posture["l_ankle"])  # planar leg
    report = check_spec(spec, stand=False)
    errors = [f for f in report.findings if f.level == "error"]
    assert errors and not report.ok  # (the CoM, leaning with the trunk, may be outside too)
    assert f"the trunk is tilted {tilt:.4f} rad" in errors[0].what
    assert "robot init" in errors[0].fix


def test_check_reports_missing_effort_limits(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(_good_spec_text(tmp_path))
    biped_urdf(tmp_path, knee_effort=0.0)
    assert main(["robot", "check", str(spec), "--no-stand"]) == 1
    printed = capsys.readouterr().out
    assert "2 joints without limits: l_knee (effort), r_knee (effort)" in printed
    assert "FAIL" in printed


def test_check_warns_that_an_offset_shrinks_the_rectangle(tmp_path: Path) -> None:
    text = (Path(load_spec("small_humanoid").source or "")).read_text()
    urdf = load_robot("small_humanoid").source_urdf
    text = text.replace('file = "small_humanoid.urdf"', f'file = "{urdf}"')
    text = text.replace(
        "width = 0.07   # [m] along the sole's y", "width = 0.07\noffset = [0.01, 0.0]"
    )
    spec = tmp_path / "offset.toml"
    spec.write_text(text)
    report = check_spec(spec, stand=False)
    (warning,) = [f for f in report.findings if f.level == "warning"]
    assert "0.1100 x 0.0700 m" in warning.what  # 0.13 - 2 * 0.01
    assert report.ok


def test_check_fails_a_robot_that_cannot_stand(tmp_path: Path) -> None:
    spec = tmp_path / "spec.toml"
    spec.write_text(_good_spec_text(tmp_path))
    biped_urdf(tmp_path)
    assert check_spec(spec).stood is True
    biped_urdf(tmp_path, knee_effort=1.0)  # 1 N m knees cannot hold 10 kg on bent legs
    report = check_spec(spec)
    assert report.stood is False and not report.ok
    assert "did not stand 2 s in MuJoCo with its feet flat" in report.findings[-1].what
    assert report.summary().endswith("did not stand)")


def test_package_uri_with_an_empty_package_name_resolves(tmp_path: Path) -> None:
    from udewalk.robots._urdf import _resolve_mesh

    mesh = tmp_path / "pkg" / "meshes" / "torso.STL"
    mesh.parent.mkdir(parents=True)
    mesh.write_bytes(b"solid x\nendsolid x\n")
    # Talos' full URDF writes package:///example-robot-data/... (three slashes).
    assert _resolve_mesh("package:///pkg/meshes/torso.STL", tmp_path, [str(tmp_path)]) == mesh


def test_massless_moving_link_given_a_gram_and_feet_named_like_the_frames(
    tmp_path: Path,
) -> None:
    from udewalk.plants.mujoco_plant import MujocoPlant
    from udewalk.robots._urdf import REPAIR_MASSLESS_MASS

    urdf = biped_urdf(tmp_path, virtual_hip_roll=True, foot_names=("left_foot", "right_foot"))
    result = starter_spec(urdf, spec_dir=tmp_path)
    assert (result.left.link, result.right.link) == ("left_foot", "right_foot")
    spec = tmp_path / "spec.toml"
    spec.write_text(result.text)
    report = check_spec(spec, stand=False)
    assert report.ok, [f.line() for f in report.findings]
    repaired = [f.what for f in report.findings if f.level == "repaired"]
    assert sorted(w.split("'")[1] for w in repaired) == ["l_hip_virtual", "r_hip_virtual"]
    robot = load_robot(load_spec(spec))
    assert robot.mass == pytest.approx(10.0 + 2 * REPAIR_MASSLESS_MASS, rel=1e-12)
    plant = MujocoPlant(robot)  # MuJoCo refuses massless moving bodies without the repair
    assert float(np.sum(plant.model.body_mass)) == pytest.approx(robot.mass, rel=1e-9)


def test_y_up_urdf_gets_an_upright_base(tmp_path: Path) -> None:
    from udewalk.plants.kinematic_plant import base_tilt

    urdf = biped_urdf(tmp_path)
    # A y-up root above the pelvis: its y axis is the pelvis' z (Rx(-90 deg) e_z = e_y).
    text = urdf.read_text().replace(
        '<robot name="biped">',
        '<robot name="biped">\n  <link name="root_yup"/>\n  <joint name="yup" type="fixed">'
        '<parent link="root_yup"/><child link="pelvis"/>'
        f'<origin xyz="0 0 0" rpy="{-math.pi / 2!r} 0 0"/></joint>',
    )
    urdf.write_text(text)
    result = starter_spec(urdf, spec_dir=tmp_path)
    assert result.trunk_link == "root_yup"
    np.testing.assert_allclose(result.trunk_rpy, (-math.pi / 2, 0.0, 0.0), atol=1e-12)  # = pelvis
    assert result.com_height == pytest.approx(
        DEFAULT_HEIGHT_RATIO * BIPED_STRAIGHT_HEIGHT, abs=1e-5
    )
    spec = tmp_path / "spec.toml"
    spec.write_text(result.text)
    robot = load_robot(load_spec(spec))
    # The free flyer's body is the added upright root: no tilt at q0 (the y-up root's
    # z axis would be horizontal, and every fall criterion would trip at once).
    assert base_tilt(robot.q0[3:7]) == pytest.approx(0.0, abs=1e-6)
    report = check_spec(spec)
    assert report.ok and report.stood, [f.line() for f in report.findings]


def test_com_height_auto_is_measured_by_the_loader(tmp_path: Path) -> None:
    text = starter_spec(biped_urdf(tmp_path), spec_dir=tmp_path).text
    line = next(x for x in text.splitlines() if x.startswith("com_height = "))
    spec = tmp_path / "spec.toml"
    spec.write_text(text.replace(line, 'com_height = "auto"'))
    assert load_spec(spec).com_height_auto
    robot = load_robot(load_spec(spec))
    assert robot.spec.com_height == round(robot.com_height, 4)
    assert robot.com_height == pytest.approx(DEFAULT_HEIGHT_RATIO * BIPED_STRAIGHT_HEIGHT, abs=1e-5)
    spec.write_text(text.replace(line, 'com_height = "measured"'))
    with pytest.raises(RobotSpecError, match='walking.com_height: expected a number or "auto"'):
        load_spec(spec)
