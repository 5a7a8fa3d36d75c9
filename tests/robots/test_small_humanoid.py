"""Our small humanoid: Table 1's mass and CoM height, primitive geometry, a reproducible URDF."""

from __future__ import annotations

import importlib.util
import sys
import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from udewalk.robots import load_robot
from udewalk.robots._data import robots_dir

#: Table 1 of the paper.
PAPER_MASS = 4.39964  # [kg]
PAPER_COM_HEIGHT = 0.35289  # [m]

URDF = robots_dir() / "small_humanoid.urdf"
LEG_JOINTS = [
    f"{side}_{joint}_joint"
    for side in ("left", "right")
    for joint in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
]
ARM_JOINTS = [
    f"{side}_{joint}_joint"
    for side in ("left", "right")
    for joint in ("shoulder_pitch", "shoulder_roll", "elbow")
]


@pytest.fixture(scope="module")
def committed_model() -> pin.Model:
    """Pinocchio's model of the committed URDF itself (not the loader's generated copy)."""
    return pin.buildModelFromUrdf(str(URDF), pin.JointModelFreeFlyer())


def test_mass_matches_table_1(committed_model: pin.Model) -> None:
    mass = pin.computeTotalMass(committed_model)
    assert mass == pytest.approx(PAPER_MASS, rel=0.01)
    assert mass == pytest.approx(PAPER_MASS, rel=1e-6)  # we aimed much closer


def test_standing_com_height_matches_table_1(committed_model: pin.Model) -> None:
    robot = load_robot("small_humanoid")
    assert list(committed_model.names) == list(robot.model.names)
    data = committed_model.createData()
    p_world_com = pin.centerOfMass(committed_model, data, robot.q0)
    # The loader stands the robot with its soles at z = 0 (checked in test_load_robot).
    sole_z = [robot.frame_placement(f).translation[2] for f in ("left_foot", "right_foot")]
    height = p_world_com[2] - np.mean(sole_z)
    assert height == pytest.approx(PAPER_COM_HEIGHT, rel=0.01)
    assert height == pytest.approx(PAPER_COM_HEIGHT, rel=1e-5)
    assert robot.com_height == pytest.approx(height, abs=1e-12)


def test_soles_are_the_bottom_of_the_foot_boxes() -> None:
    robot = load_robot("small_humanoid")
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, robot.q0)
    geom = robot.collision_model
    geom_data = pin.GeometryData(geom)
    pin.updateGeometryPlacements(model, data, geom, geom_data)
    lowest = np.inf
    for k, obj in enumerate(geom.geometryObjects):
        if "foot" in obj.name:
            half = obj.geometry.halfSide
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            world = [geom_data.oMg[k].act(c * half) for c in corners]
            lowest = min(lowest, min(p[2] for p in world))
    assert lowest == pytest.approx(0.0, abs=1e-9)


def test_size_is_op3_like() -> None:
    robot = load_robot("small_humanoid")
    top_of_head = robot.frame_placement("trunk").translation[2]
    root = ET.parse(URDF).getroot()
    head_joint = next(j for j in root.findall("joint") if j.find("child").get("link") == "head")
    top_of_head += float(head_joint.find("origin").get("xyz").split()[2])
    head = next(link for link in root.findall("link") if link.get("name") == "head")
    top_of_head += float(head.find("visual/geometry/sphere").get("radius"))
    assert 0.45 < top_of_head < 0.65  # [m] standing with bent knees


def test_joints_links_and_limits() -> None:
    root = ET.parse(URDF).getroot()
    revolute = [j for j in root.findall("joint") if j.get("type") == "revolute"]
    assert sorted(j.get("name") for j in revolute) == sorted(LEG_JOINTS + ARM_JOINTS)
    for joint in revolute:
        limit = joint.find("limit")
        lower, upper = float(limit.get("lower")), float(limit.get("upper"))
        assert lower < upper, joint.get("name")
        assert float(limit.get("effort")) > 0.0
        assert float(limit.get("velocity")) > 0.0
    assert not list(root.iter("mesh"))  # primitives only
    shapes = {g.tag for g in root.iter() if g.tag in ("box", "cylinder", "sphere")}
    assert shapes == {"box", "cylinder", "sphere"}


def test_link_inertias_are_physical() -> None:
    for link in ET.parse(URDF).getroot().findall("link"):
        mass = float(link.find("inertial/mass").get("value"))
        assert mass > 0.0
        i = link.find("inertial/inertia").attrib
        inertia = np.array(
            [
                [float(i["ixx"]), float(i["ixy"]), float(i["ixz"])],
                [float(i["ixy"]), float(i["iyy"]), float(i["iyz"])],
                [float(i["ixz"]), float(i["iyz"]), float(i["izz"])],
            ]
        )
        eig = np.sort(np.linalg.eigvalsh(inertia))
        assert eig[0] > 0.0, link.get("name")
        assert eig[0] + eig[1] >= eig[2], link.get("name")
        # A solid of that mass no larger than 0.2 m has moments below m (0.2 m)^2 / 6.
        assert eig[2] < mass * 0.2**2 / 6.0, link.get("name")


def test_no_self_collision_at_q0() -> None:
    robot = load_robot("small_humanoid")
    model = mujoco.MjSpec.from_file(str(robot.mujoco_urdf_path)).compile()
    data = mujoco.MjData(model)
    a = model.joint(robot.mujoco_free_joint).qposadr[0]
    x, y, z, w = robot.q0[3:7]
    data.qpos[a : a + 7] = [*robot.q0[:3], w, x, y, z]
    for name, angle in zip(robot.joint_names, robot.q0[7:], strict=True):
        data.qpos[model.joint(name).qposadr[0]] = angle
    mujoco.mj_forward(model, data)
    assert data.ncon == 0


def test_generator_reproduces_the_committed_urdf(monkeypatch: pytest.MonkeyPatch) -> None:
    path = robots_dir().parent / "scripts" / "make_small_humanoid.py"
    if not path.is_file():
        pytest.skip("the generator ships with the repository, not the package")
    spec = importlib.util.spec_from_file_location("make_small_humanoid", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # dataclasses look their module up
    spec.loader.exec_module(module)
    assert module.main(["--check"]) == 0
