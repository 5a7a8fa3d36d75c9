"""Robot models checked at load: inertials kept and physical, spec CoM height, cache intact."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pinocchio as pin
import pytest

from udewalk.errors import RobotSpecError
from udewalk.robots import load_robot
from udewalk.robots._data import robots_dir
from udewalk.robots._urdf import generate
from udewalk.robots.loader import load_spec

#: The small humanoid's head link (0.3 kg, inertia 2.43e-4 kg m^2 about each axis).
_HEAD = '<link name="head">'
_HEAD_MASS = 0.3


def _broken_urdf(tmp_path: Path, old: str, new: str) -> Path:
    """A copy of the small humanoid's URDF with ``old`` (first after the head link) replaced."""
    text = (robots_dir() / "small_humanoid.urdf").read_text()
    head = text.index(_HEAD)
    at = text.index(old, head)
    path = tmp_path / "broken.urdf"
    path.write_text(text[:at] + new + text[at + len(old) :])
    return path


@pytest.fixture
def spec_with_urdf(write_spec: Callable[..., Path]) -> Callable[[Path], Path]:
    def make(urdf: Path) -> Path:
        def edit(data: dict[str, Any]) -> None:
            data["urdf"]["file"] = str(urdf)

        return write_spec(edit)

    return make


def test_the_shipped_small_humanoid_passes(isolated_cache: Path) -> None:
    robot = load_robot("small_humanoid")
    assert robot.mass == pytest.approx(4.39964, abs=1e-9)  # the URDF's masses summed


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        pytest.param(
            '<origin xyz="0 0 0" rpy="0 0 0"/>\n      <mass value="0.3"/>',
            '<origin xyz="nan 0 0" rpy="0 0 0"/>\n      <mass value="0.3"/>',
            "inertial origin xyz='nan 0 0' must be 3 finite numbers",
            id="nan-origin",
        ),
        pytest.param(
            '<mass value="0.3"/>', '<mass value="-2.7"/>', "mass '-2.7' must be", id="negative"
        ),
        pytest.param('<mass value="0.3"/>', '<mass value="inf"/>', "mass 'inf'", id="inf-mass"),
        pytest.param('ixx="0.000243"', 'ixx="-0.000243"', "negative principal", id="neg-ixx"),
        pytest.param('ixy="0"', 'ixy="0.001"', "negative principal", id="indefinite"),
        pytest.param('iyy="0.000243"', 'iyy="nan"', "iyy='nan' must be finite", id="nan-iyy"),
    ],
)
def test_a_broken_inertial_is_refused(
    tmp_path: Path,
    spec_with_urdf: Callable[[Path], Path],
    old: str,
    new: str,
    message: str,
) -> None:
    spec = spec_with_urdf(_broken_urdf(tmp_path, old, new))
    with pytest.raises(RobotSpecError, match=re.escape(message)) as info:
        load_robot(spec)
    assert "link 'head'" in str(info.value) and "broken.urdf" in str(info.value)


def test_urdfdom_really_drops_an_inertial_with_a_nan_origin(tmp_path: Path) -> None:
    """What the check guards against: Pinocchio alone loses the head's 0.3 kg."""
    urdf = _broken_urdf(
        tmp_path,
        'xyz="0 0 0" rpy="0 0 0"/>\n      <mass',
        'xyz="nan 0 0" rpy="0 0 0"/>\n      <mass',
    )
    model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    intact = pin.buildModelFromUrdf(
        str(robots_dir() / "small_humanoid.urdf"), pin.JointModelFreeFlyer()
    )
    dropped = pin.computeTotalMass(intact) - pin.computeTotalMass(model)
    assert dropped == pytest.approx(_HEAD_MASS, abs=1e-9)


def test_a_dropped_inertial_is_found_by_mass(tmp_path: Path) -> None:
    """The mass comparison alone (values the URDF check accepts, body short of its mass)."""
    from udewalk.robots._model_checks import check_inertials

    model = pin.buildModelFromUrdf(
        str(robots_dir() / "small_humanoid.urdf"), pin.JointModelFreeFlyer()
    )
    # The head hangs on a fixed joint: Pinocchio lumps it into the torso's body.
    body = model.frames[model.getFrameId("head")].parentJoint
    model.inertias[body] = pin.Inertia.Zero()
    expected = r"has 0 kg but its links \['torso', 'head'\] have 2\.39964 kg"
    with pytest.raises(RobotSpecError, match=expected):
        check_inertials(robots_dir() / "small_humanoid.urdf", model, Path("my.urdf"))


@pytest.mark.parametrize("com_height", [0.30, 0.5, 1.5])
def test_spec_com_height_far_from_the_model_is_refused(
    write_spec: Callable[..., Path], com_height: float
) -> None:
    def edit(data: dict[str, Any]) -> None:
        data["walking"]["com_height"] = com_height

    with pytest.raises(RobotSpecError) as info:
        load_robot(write_spec(edit))
    message = str(info.value)
    assert f"walking.com_height = {com_height:g} m" in message
    assert "0.3529 m above the soles" in message  # the measured value beside it


def test_spec_com_height_within_two_percent_is_accepted(write_spec: Callable[..., Path]) -> None:
    def edit(data: dict[str, Any]) -> None:
        data["walking"]["com_height"] = 0.3529 * 1.015

    assert load_robot(write_spec(edit)).com_height == pytest.approx(0.3529, abs=1e-4)


@pytest.mark.parametrize("damage", ["truncate", "edit", "manifest"])
def test_a_damaged_cached_urdf_is_regenerated(isolated_cache: Path, damage: str) -> None:
    spec = load_spec("small_humanoid")
    source = robots_dir() / "small_humanoid.urdf"
    paths = generate(spec, source, [str(robots_dir())])
    good = paths.urdf_path.read_text()
    if damage == "truncate":
        paths.urdf_path.write_text(good[: len(good) // 2])
    elif damage == "edit":
        paths.urdf_path.write_text(good.replace('value="0.3"', 'value="0.4"'))
    else:
        (paths.urdf_path.parent / "sha256sums").unlink()  # a cache from before the digests
    again = generate(spec, source, [str(robots_dir())])
    assert again == paths
    assert again.urdf_path.read_text() == good
