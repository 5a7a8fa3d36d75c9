"""Robot specs: the shipped files parse, bad ones fail with the file and field named."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from udewalk.errors import RobotSpecError, UdewalkError
from udewalk.robots import (
    BoxCollision,
    FootSpec,
    FrameSpec,
    RobotSpec,
    SpheresCollision,
    list_specs,
    load_robot,
    load_spec,
)
from udewalk.robots._data import robots_dir

ROBOTS = ("g1", "small_humanoid", "talos")


def test_list_specs_names_the_shipped_robots() -> None:
    assert list_specs() == sorted(ROBOTS)


@pytest.mark.parametrize("name", ROBOTS)
def test_shipped_spec_parses(name: str) -> None:
    spec = load_spec(name)
    assert spec.name == name
    assert spec.source == robots_dir() / f"{name}.toml"
    assert spec.left_foot.parent != spec.right_foot.parent
    assert 0.1 < spec.com_height < 1.5
    assert 0.0 < spec.max_step_length < 1.0
    assert spec.foot.length > spec.foot.width > 0.0
    assert spec.initial_posture, "bent knees need a posture"


def test_load_spec_accepts_a_path(write_spec: Callable[..., Path]) -> None:
    path = write_spec()
    spec = load_spec(path)
    assert spec.source == path
    assert load_spec(str(path)) == spec


def test_unknown_robot_lists_known_names() -> None:
    with pytest.raises(RobotSpecError, match="unknown robot 'nao'") as info:
        load_spec("nao")
    for name in ROBOTS:
        assert name in str(info.value)
    assert isinstance(info.value, UdewalkError)


def test_missing_spec_file_names_it(tmp_path: Path) -> None:
    path = tmp_path / "nowhere.toml"
    with pytest.raises(RobotSpecError, match="spec file not found") as info:
        load_spec(path)
    assert str(path) in str(info.value)


def test_invalid_toml_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.toml"
    path.write_text("name = \n")
    with pytest.raises(RobotSpecError, match="not valid TOML") as info:
        load_spec(path)
    assert str(path) in str(info.value)


def _delete(*keys: str) -> Callable[[dict], None]:
    def edit(data: dict) -> None:
        table = data
        for key in keys[:-1]:
            table = table[key]
        del table[keys[-1]]

    return edit


@pytest.mark.parametrize(
    ("keys", "field"),
    [
        (("frames", "trunk"), "frames.trunk"),
        (("frames", "left_foot", "parent"), "frames.left_foot.parent"),
        (("frames", "right_foot", "xyz"), "frames.right_foot.xyz"),
        (("walking", "com_height"), "walking.com_height"),
        (("walking", "max_step_length"), "walking.max_step_length"),
        (("foot", "width"), "foot.width"),
        (("foot", "collision"), "foot.collision"),
        (("foot", "collision", "size"), "foot.collision.size"),
        (("name",), "name"),
        (("urdf",), "urdf"),
    ],
)
def test_missing_field_is_named_with_the_file(
    write_spec: Callable[..., Path], keys: tuple[str, ...], field: str
) -> None:
    path = write_spec(_delete(*keys))
    with pytest.raises(RobotSpecError, match="missing") as info:
        load_spec(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {field}:"), message


def _set(value: object, *keys: str) -> Callable[[dict], None]:
    def edit(data: dict) -> None:
        table = data
        for key in keys[:-1]:
            table = table[key]
        table[keys[-1]] = value

    return edit


@pytest.mark.parametrize(
    ("keys", "value", "field", "reason"),
    [
        (("frames", "left_foot", "xyz"), [0.0, 0.0], "frames.left_foot.xyz", "3 numbers"),
        (("frames", "trunk", "rpy"), [0, 0, "x"], "frames.trunk.rpy", "number"),
        (("frames", "left_foot", "parent"), "", "frames.left_foot.parent", "non-empty"),
        (("foot", "length"), -0.1, "foot.length", "> 0"),
        (("foot", "width"), "wide", "foot.width", "expected int or float"),
        (("foot", "offset"), [0.0, 0.0, 0.0], "foot.offset", "2 numbers"),
        (("foot", "collision", "shape"), "mesh", "foot.collision.shape", "'box' or 'spheres'"),
        (("foot", "collision", "size"), [0.1, 0.0, 0.01], "foot.collision.size", "> 0"),
        (("walking", "com_height"), 0, "walking.com_height", "> 0"),
        (("walking", "max_step_length"), True, "walking.max_step_length", "got True"),
        (("initial_posture", "left_knee_joint"), "bent", "initial_posture.left_knee_joint", ""),
        (
            ("frames", "head"),
            {"parent": "head", "xyz": [0, 0, 0]},
            "frames.head",
            "only the frames",
        ),
        (("foot", "lenght"), 0.2, "foot.lenght", "unknown field in foot"),
        (("frames", "trunk", "rpy_deg"), [0, 0, 0], "frames.trunk.rpy_deg", "unknown field"),
        (("foot", "collision", "radius"), 0.01, "foot.collision.radius", "shape = 'box'"),
        (("walking", "step_length"), 0.2, "walking.step_length", "unknown field"),
        (("urdf", "path"), "x.urdf", "urdf.path", "unknown field"),
        (("robot_name",), "x", "robot_name", "unknown field in top level"),
    ],
)
def test_bad_field_is_named(
    write_spec: Callable[..., Path], keys: tuple[str, ...], value: object, field: str, reason: str
) -> None:
    path = write_spec(_set(value, *keys))
    with pytest.raises(RobotSpecError) as info:
        load_spec(path)
    message = str(info.value)
    assert message.startswith(f"{path}: {field}"), message
    assert reason in message


def test_urdf_source_needs_exactly_one_kind(write_spec: Callable[..., Path]) -> None:
    path = write_spec(_set("talos_data/robots/talos_reduced.urdf", "urdf", "example_robot_data"))
    with pytest.raises(RobotSpecError, match="exactly one of"):
        load_spec(path)


def test_missing_urdf_file_names_the_path(write_spec: Callable[..., Path], tmp_path: Path) -> None:
    missing = tmp_path / "no_such_robot.urdf"
    path = write_spec(_set(str(missing), "urdf", "file"))
    spec = load_spec(path)  # the spec itself is fine
    with pytest.raises(RobotSpecError, match="URDF not found") as info:
        load_robot(spec)
    assert str(missing) in str(info.value)
    assert str(path) in str(info.value)


def test_missing_example_robot_data_urdf_names_it(write_spec: Callable[..., Path]) -> None:
    def edit(data: dict) -> None:
        del data["urdf"]["file"]
        data["urdf"]["example_robot_data"] = "nao_description/urdf/nao.urdf"

    with pytest.raises(RobotSpecError, match="nao_description/urdf/nao.urdf"):
        load_robot(load_spec(write_spec(edit)))


def test_relative_urdf_file_is_relative_to_the_spec(tmp_path: Path) -> None:
    frame = {"parent": "a", "xyz": [0, 0, 0]}
    collision = {"shape": "box", "size": [0.2, 0.1, 0.01]}
    spec = RobotSpec.from_dict(
        {
            "name": "x",
            "urdf": {"file": "robot.urdf"},
            "frames": {f: frame for f in ("left_foot", "right_foot", "trunk")},
            "foot": {"length": 0.2, "width": 0.1, "collision": collision},
            "walking": {"com_height": 0.8, "max_step_length": 0.3},
        },
        base_dir=tmp_path,
    )
    assert spec.urdf.file == tmp_path / "robot.urdf"
    assert spec.posture == {}


def test_frame_parent_not_in_urdf(write_spec: Callable[..., Path]) -> None:
    path = write_spec(_set("ankle_of_nobody", "frames", "left_foot", "parent"))
    with pytest.raises(RobotSpecError, match="frames.left_foot.parent") as info:
        load_robot(path)
    assert "ankle_of_nobody" in str(info.value)


def test_posture_joint_not_in_urdf(write_spec: Callable[..., Path]) -> None:
    path = write_spec(_set(0.1, "initial_posture", "left_wrist_joint"))
    with pytest.raises(RobotSpecError, match="initial_posture") as info:
        load_robot(path)
    assert "left_wrist_joint" in str(info.value)


def test_posture_outside_joint_limits(write_spec: Callable[..., Path]) -> None:
    path = write_spec(_set(-0.2, "initial_posture", "left_knee_joint"))
    with pytest.raises(RobotSpecError, match=r"left_knee_joint=-0.2 not in \[0, 2.3\]"):
        load_robot(path)


def test_posture_with_tilted_sole_is_refused(write_spec: Callable[..., Path]) -> None:
    path = write_spec(_set(-0.2, "initial_posture", "left_ankle_pitch_joint"))
    with pytest.raises(RobotSpecError, match="soles are not parallel"):
        load_robot(path)


def test_asymmetric_posture_is_refused(write_spec: Callable[..., Path]) -> None:
    def edit(data: dict) -> None:  # left leg more bent than the right, soles still parallel
        data["initial_posture"].update(
            left_hip_pitch_joint=-0.4, left_knee_joint=0.8, left_ankle_pitch_joint=-0.4
        )

    with pytest.raises(RobotSpecError, match="apart in height|not symmetric"):
        load_robot(write_spec(edit))


def test_mirrored_hip_yaw_is_refused(write_spec: Callable[..., Path]) -> None:
    def edit(data: dict) -> None:  # both feet toe-out: soles not parallel
        data["initial_posture"].update(left_hip_yaw_joint=0.2, right_hip_yaw_joint=-0.2)

    with pytest.raises(RobotSpecError, match="not parallel"):
        load_robot(write_spec(edit))


def test_invalid_urdf_is_wrapped(write_spec: Callable[..., Path], tmp_path: Path) -> None:
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(RobotSpecError, match="not valid XML") as info:
        load_robot(write_spec(_set(str(bad), "urdf", "file")))
    assert str(bad) in str(info.value)


def test_pinocchio_errors_are_wrapped(write_spec: Callable[..., Path], tmp_path: Path) -> None:
    # Well-formed XML that urdfdom rejects: a joint limit that is not a number.
    text = (robots_dir() / "small_humanoid.urdf").read_text()
    bad = tmp_path / "bad.urdf"
    bad.write_text(text.replace('lower="-0.6"', 'lower="minus a bit"', 1))
    with pytest.raises(RobotSpecError, match="Pinocchio cannot load"):
        load_robot(write_spec(_set(str(bad), "urdf", "file")))


def test_urdf_with_two_roots_is_refused(write_spec: Callable[..., Path], tmp_path: Path) -> None:
    text = (robots_dir() / "small_humanoid.urdf").read_text()
    bad = tmp_path / "two_roots.urdf"
    bad.write_text(text.replace('<child link="left_forearm_link"/>', '<child link="nothing"/>'))
    with pytest.raises(RobotSpecError, match="2 root links") as info:
        load_robot(write_spec(_set(str(bad), "urdf", "file")))
    assert str(bad) in str(info.value)


def test_dataclasses_validate_in_code() -> None:
    with pytest.raises(RobotSpecError, match="xyz"):
        FrameSpec("ankle", (0.0, 0.0))
    with pytest.raises(RobotSpecError, match="at least 3 spheres"):
        SpheresCollision(0.01, ((0.0, 0.0, 0.01),))
    with pytest.raises(RobotSpecError, match="width"):
        FootSpec(0.2, -0.1, BoxCollision((0.2, 0.1, 0.01)))
    with pytest.raises(RobotSpecError, match="must be finite"):
        FrameSpec("ankle", (0.0, float("nan"), 0.0))


def test_specs_are_hashable_and_frozen() -> None:
    spec = load_spec("small_humanoid")
    assert hash(spec) == hash(load_spec("small_humanoid"))
    with pytest.raises(AttributeError):
        spec.com_height = 1.0
