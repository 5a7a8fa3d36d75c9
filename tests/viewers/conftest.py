"""Fixtures of the viewer tests: Talos built straight from example-robot-data."""

from __future__ import annotations

import sysconfig
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from numpy.typing import NDArray

TALOS_URDF = "talos_data/robots/talos_reduced.urdf"


def example_robot_data_robots() -> Path:
    """The ``.../share/example-robot-data/robots`` folder."""
    try:
        import example_robot_data

        return Path(example_robot_data.getModelPath(TALOS_URDF))
    except ImportError:  # the loaders wheel is not installed; the data ships with cmeel
        purelib = Path(sysconfig.get_paths()["purelib"])
        return purelib / "cmeel.prefix" / "share" / "example-robot-data" / "robots"


@dataclass(frozen=True)
class Talos:
    model: pin.Model
    visual_model: pin.GeometryModel
    q0: NDArray[np.float64]


@pytest.fixture(scope="session")
def talos() -> Talos:
    robots = example_robot_data_robots()
    urdf = robots / TALOS_URDF
    share = robots.parent.parent  # mesh URIs are package://example-robot-data/robots/...
    if not urdf.is_file():
        pytest.skip(f"Talos URDF not found at {urdf}")
    model, _, visual_model = pin.buildModelsFromUrdf(
        str(urdf), [str(share)], pin.JointModelFreeFlyer()
    )
    q0 = pin.neutral(model)
    q0[2] = 1.08  # base height with straight legs [m]
    # Arms out to the side (shoulder roll) so both are apart from the torso in a front view.
    for name, angle in (("arm_left_2_joint", 0.5), ("arm_right_2_joint", -0.5)):
        q0[model.idx_qs[model.getJointId(name)]] = angle
    return Talos(model, visual_model, q0)


@dataclass(frozen=True)
class Toy:
    """A free-flying box with a mirrored box on a revolute arm (three visual objects)."""

    model: pin.Model
    visual_model: pin.GeometryModel


@pytest.fixture(scope="session")
def toy() -> Toy:
    import coal

    model = pin.Model()
    root = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root_joint")
    model.appendBodyToJoint(root, pin.Inertia.FromBox(10.0, 0.2, 0.3, 0.5), pin.SE3.Identity())
    model.addBodyFrame("base", root, pin.SE3.Identity(), 0)
    arm = model.addJoint(
        root, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0, -0.2, 0.2])), "arm"
    )
    model.appendBodyToJoint(arm, pin.Inertia.FromSphere(1.0, 0.05), pin.SE3.Identity())
    model.addBodyFrame("arm_link", arm, pin.SE3.Identity(), 0)

    visual_model = pin.GeometryModel()
    base = pin.GeometryObject("base_0", root, pin.SE3.Identity(), coal.Box(0.2, 0.3, 0.5))
    tilt = pin.SE3(pin.rpy.rpyToMatrix(0.3, -0.2, 0.5), np.array([0.0, -0.05, -0.1]))
    mirrored = pin.GeometryObject("arm_0", arm, tilt, coal.Box(0.05, 0.1, 0.3))
    mirrored.meshScale = np.array([1.0, -1.0, 1.0])  # like Talos' right limbs
    ball = pin.GeometryObject("ball_0", arm, pin.SE3.Identity(), coal.Sphere(0.05))
    for g in (base, mirrored, ball):
        g.meshColor = np.array([0.5, 0.5, 0.5, 1.0])
        visual_model.addGeometryObject(g)
    return Toy(model, visual_model)
