"""Loaded robots: standing posture, limits, inertias, PlaCo and MuJoCo views of one URDF."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from udewalk.robots import Robot, load_robot, load_spec
from udewalk.robots._urdf import generate

ROBOTS = ("small_humanoid", "talos", "g1")


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request: pytest.FixtureRequest) -> Robot:
    return load_robot(request.param)


def test_load_robot_is_cached_per_process() -> None:
    assert load_robot("small_humanoid") is load_robot("small_humanoid")
    assert load_robot(load_spec("small_humanoid")) is load_robot("small_humanoid")


def test_free_flyer_and_joint_layout(robot: Robot) -> None:
    model = robot.model
    assert model.joints[1].shortname() == "JointModelFreeFlyer"
    assert robot.nq == 7 + len(robot.joint_names)
    assert robot.nv == 6 + len(robot.joint_names)
    assert list(robot.joint_names) == list(model.names)[2:]
    for k, name in enumerate(robot.joint_names):
        assert model.joints[model.getJointId(name)].idx_q == 7 + k
    n = len(robot.joint_names)
    for limits in (robot.position_lower, robot.position_upper, robot.velocity_limit):
        assert limits.shape == (n,)
    assert np.all(robot.position_lower < robot.position_upper)
    assert np.all(robot.velocity_limit > 0.0)
    assert np.all(robot.effort_limit > 0.0)


def test_soles_flat_on_the_floor_at_q0(robot: Robot) -> None:
    for frame in ("left_foot", "right_foot"):
        T_world_sole = robot.frame_placement(frame)
        np.testing.assert_allclose(T_world_sole.rotation, np.eye(3), atol=1e-9)
        assert abs(T_world_sole.translation[2]) < 1e-9


def test_trunk_upright_facing_x_at_q0(robot: Robot) -> None:
    np.testing.assert_allclose(robot.frame_placement("trunk").rotation, np.eye(3), atol=1e-9)


def test_feet_symmetric_about_the_base_sagittal_plane(robot: Robot) -> None:
    T_base_world = robot.T_world_base.inverse()
    p_left = (T_base_world * robot.frame_placement("left_foot")).translation
    p_right = (T_base_world * robot.frame_placement("right_foot")).translation
    np.testing.assert_allclose(p_left, p_right * [1.0, -1.0, 1.0], atol=1e-9)
    assert p_left[1] > 0.02  # the left foot is on the left, feet apart


def test_q0_within_joint_limits(robot: Robot) -> None:
    q = robot.q0[7:]
    assert np.all(robot.position_lower <= q)
    assert np.all(q <= robot.position_upper)
    assert np.linalg.norm(robot.q0[3:7]) == pytest.approx(1.0, abs=1e-12)
    assert not robot.q0.flags.writeable


def test_knees_bent_at_q0(robot: Robot) -> None:
    knee_names = ("knee", "leg_left_4_joint", "leg_right_4_joint")  # Talos: leg_*_4
    knees = [k for k, name in enumerate(robot.joint_names) if any(n in name for n in knee_names)]
    assert len(knees) == 2
    assert np.all(robot.q0[7:][knees] > 0.5)  # far from the straight-leg singularity


def test_com_height_is_measured_and_near_nominal(robot: Robot) -> None:
    p_world_com = pin.centerOfMass(robot.model, robot.model.createData(), robot.q0)
    assert robot.com_height == pytest.approx(p_world_com[2], abs=1e-12)
    assert robot.com_height == pytest.approx(robot.spec.com_height, rel=0.01)


def test_com_above_the_double_support_rectangle(robot: Robot) -> None:
    p_world_com = pin.centerOfMass(robot.model, robot.model.createData(), robot.q0)
    p_left = robot.frame_placement("left_foot").translation
    p_right = robot.frame_placement("right_foot").translation
    assert abs(p_world_com[0]) < 0.5 * robot.foot_length
    assert p_right[1] < p_world_com[1] < p_left[1]


def test_inertias_physically_valid(robot: Robot) -> None:
    for i in range(1, robot.model.njoints):
        inertia = robot.model.inertias[i]
        assert inertia.mass > 0.0, robot.model.names[i]
        eig = np.sort(np.linalg.eigvalsh(inertia.inertia))
        assert eig[0] > 0.0, robot.model.names[i]
        assert eig[0] + eig[1] >= eig[2] * (1.0 - 1e-9), robot.model.names[i]
    assert robot.mass == pytest.approx(sum(i.mass for i in robot.model.inertias), rel=1e-12)


def test_generated_urdf_has_frames_and_absolute_meshes(robot: Robot) -> None:
    root = ET.parse(robot.urdf_path).getroot()
    links = {link.get("name") for link in root.findall("link")}
    assert {"left_foot", "right_foot", "trunk"} <= links
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename", "")
        assert not filename.startswith("package://")
        assert Path(filename).is_absolute() and Path(filename).is_file(), filename
    for frame in ("left_foot", "right_foot", "trunk"):
        assert robot.model.frames[robot.model.getFrameId(frame)].parentJoint > 0


def test_placo_humanoid_robot_builds_at_q0(robot: Robot) -> None:
    placo_robot = robot.make_placo_robot()
    for frame in ("left_foot", "right_foot", "trunk"):
        T_placo = placo_robot.get_T_world_frame(frame)
        T_pin = robot.frame_placement(frame).homogeneous
        np.testing.assert_allclose(T_placo, T_pin, atol=1e-9)
    np.testing.assert_allclose(
        placo_robot.com_world(),
        pin.centerOfMass(robot.model, robot.model.createData(), robot.q0),
        atol=1e-9,
    )
    assert placo_robot.total_mass() == pytest.approx(robot.mass, rel=1e-9)
    for name, angle in zip(robot.joint_names, robot.q0[7:], strict=True):
        assert placo_robot.get_joint(name) == pytest.approx(angle)


def test_make_placo_robot_returns_a_new_instance() -> None:
    robot = load_robot("small_humanoid")
    first = robot.make_placo_robot()
    first.set_joint("left_knee_joint", 1.0)
    second = robot.make_placo_robot()
    assert second is not first
    assert second.get_joint("left_knee_joint") == pytest.approx(0.6)


def _mujoco_at_q0(robot: Robot) -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec.from_file(str(robot.mujoco_urdf_path))
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
    model = spec.compile()
    data = mujoco.MjData(model)
    a = model.joint(robot.mujoco_free_joint).qposadr[0]
    x, y, z, w = robot.q0[3:7]
    data.qpos[a : a + 7] = [*robot.q0[:3], w, x, y, z]
    for name, angle in zip(robot.joint_names, robot.q0[7:], strict=True):
        data.qpos[model.joint(name).qposadr[0]] = angle
    return model, data


def test_mujoco_model_matches_pinocchio(robot: Robot) -> None:
    model, data = _mujoco_at_q0(robot)
    assert (model.nq, model.nv) == (robot.nq, robot.nv)
    assert model.jnt_type[model.joint(robot.mujoco_free_joint).id] == mujoco.mjtJoint.mjJNT_FREE
    assert float(np.sum(model.body_mass)) == pytest.approx(robot.mass, rel=1e-9)
    mujoco.mj_forward(model, data)
    p_world_com = pin.centerOfMass(robot.model, robot.model.createData(), robot.q0)
    np.testing.assert_allclose(data.subtree_com[0], p_world_com, atol=1e-6)


def test_mujoco_feet_use_the_spec_collision_shape(robot: Robot) -> None:
    model, data = _mujoco_at_q0(robot)
    data.qpos[model.joint(robot.mujoco_free_joint).qposadr[0] + 2] -= 1e-3  # sink 1 mm
    mujoco.mj_forward(model, data)
    floor = model.geom("floor").id
    feet = {model.geom(n).id for side in ("left", "right") for n in robot.mujoco_foot_geoms[side]}
    touching = set()
    for contact in data.contact[: data.ncon]:
        if floor in contact.geom:
            touching.add(int(contact.geom[0] + contact.geom[1] - floor))
            assert contact.dist == pytest.approx(-1e-3, abs=1e-6)
    assert touching == feet  # every foot geom and nothing else touches the floor
    contacts = sum(floor in c.geom for c in data.contact[: data.ncon])
    assert contacts == 8  # four corners per foot


def test_talos_matches_the_published_model() -> None:
    robot = load_robot("talos")
    assert robot.mass == pytest.approx(90.27, rel=1e-3)
    assert (robot.nq, robot.nv) == (39, 38)
    # half_sitting of the SRDF, ankle rolls zeroed (see talos.toml).
    assert robot.q0[7 + robot.joint_names.index("leg_left_4_joint")] == pytest.approx(0.859395)
    # The base stands where the SRDF puts it, up to the zeroed ankle rolls (< 0.2 mm).
    assert robot.q0[2] == pytest.approx(1.01927, abs=2e-4)


def test_g1_dof() -> None:
    robot = load_robot("g1")
    assert robot.nv == 6 + 29


def test_mass_is_the_sum_of_the_urdf_masses(robot: Robot) -> None:
    root = ET.parse(robot.source_urdf).getroot()
    total = sum(float(m.get("value", "nan")) for m in root.iter("mass"))
    assert robot.mass == pytest.approx(total, rel=1e-12)


def test_cache_dir_is_keyed_and_overridable(isolated_cache: Path) -> None:
    robot = load_robot("small_humanoid")
    paths = generate(robot.spec, robot.source_urdf, robot.package_dirs)
    assert paths.urdf_path.parent.parent == isolated_cache
    assert paths.urdf_path.parent.name.startswith("small_humanoid-")
    assert paths.urdf_path.read_text() == robot.urdf_path.read_text()
    stamp = paths.urdf_path.stat().st_mtime_ns
    assert generate(robot.spec, robot.source_urdf, robot.package_dirs) == paths
    assert paths.urdf_path.stat().st_mtime_ns == stamp  # reused, not rewritten
    assert sorted(p.name for p in paths.urdf_path.parent.iterdir()) == [
        "sha256sums",  # digests of the two files: a damaged cached file is remade
        "small_humanoid.urdf",
        "small_humanoid_mujoco.urdf",
    ]  # no temporary file left behind
    other = dataclasses.replace(robot.spec, com_height=0.3)
    assert generate(other, robot.source_urdf, robot.package_dirs).urdf_path != paths.urdf_path


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_visual_and_collision_models_load_meshes(name: str) -> None:
    robot = load_robot(name)
    visual = robot.visual_model
    assert visual.ngeoms > 0
    meshes = [g.meshPath for g in visual.geometryObjects if g.meshPath.lower().endswith(".stl")]
    assert (len(meshes) > 0) == (name != "small_humanoid")  # ours is primitives only
    for path in meshes:
        assert Path(path).is_absolute() and Path(path).is_file(), path
    assert robot.collision_model.ngeoms > 0
    assert robot.visual_model is visual  # loaded once
