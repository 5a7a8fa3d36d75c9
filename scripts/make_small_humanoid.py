"""Generate ``robots/small_humanoid.urdf``: a small humanoid built from primitive shapes.

The robot is the size of a Robotis OP3 (about 0.58 m tall): a box torso with a
sphere head, two arms (shoulder pitch/roll, elbow) and two 6-DoF legs (hip
yaw/roll/pitch, knee, ankle pitch/roll). Every inertia is the closed-form inertia
of its link's primitive shape, so it is positive definite and satisfies the
triangle inequality by construction.

Two numbers are imposed by Table 1 of the paper: the total mass (4.39964 kg) and
the CoM height above the soles in the spec's initial posture (0.35289 m). The
torso takes the mass left over by the other links, and the height of the torso's
CoM inside its box (battery and computer mounted high) is solved in closed form
so that the whole-body CoM lands on the target. The posture and sole frames are
read from ``robots/small_humanoid.toml``; this script's own forward kinematics
(numpy only) computes the CoM, and the tests check it again with Pinocchio.

Run ``python scripts/make_small_humanoid.py`` (``--check`` only compares with the
committed file).
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "robots"
SPEC_PATH = ROBOTS_DIR / "small_humanoid.toml"
URDF_PATH = ROBOTS_DIR / "small_humanoid.urdf"

#: Table 1 of the paper.
TARGET_MASS = 4.39964  # [kg]
TARGET_COM_HEIGHT = 0.35289  # [m]

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Shape:
    """A primitive shape: ``box`` (size x, y, z), ``cylinder`` (radius, length along z)
    or ``sphere`` (radius), centred at ``xyz`` in its link frame."""

    kind: str
    dims: tuple[float, ...]
    xyz: Vec3 = (0.0, 0.0, 0.0)

    def inertia(self, mass: float) -> NDArray[np.float64]:
        """Inertia tensor [kg m^2] of a solid of this shape about its centre."""
        if self.kind == "box":
            x, y, z = self.dims
            return mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
        if self.kind == "cylinder":
            r, h = self.dims
            i_xx = mass / 12.0 * (3.0 * r * r + h * h)
            return np.diag([i_xx, i_xx, 0.5 * mass * r * r])
        if self.kind == "sphere":
            (r,) = self.dims
            return np.eye(3) * 0.4 * mass * r * r
        raise ValueError(f"unknown shape {self.kind!r}")

    def urdf(self) -> str:
        if self.kind == "box":
            return f'<box size="{_f(self.dims[0])} {_f(self.dims[1])} {_f(self.dims[2])}"/>'
        if self.kind == "cylinder":
            return f'<cylinder radius="{_f(self.dims[0])}" length="{_f(self.dims[1])}"/>'
        return f'<sphere radius="{_f(self.dims[0])}"/>'


@dataclass
class Link:
    """A rigid link whose mass is spread uniformly over ``shape``.

    ``com_shift`` moves the CoM away from the shape's centre (the torso's
    battery); ``collision`` is a smaller shape used for contacts, or None.
    """

    name: str
    mass: float
    shape: Shape
    color: str
    collision: Shape | None = None
    com_shift: Vec3 = (0.0, 0.0, 0.0)

    @property
    def com(self) -> NDArray[np.float64]:
        return np.add(self.shape.xyz, self.com_shift)


@dataclass(frozen=True)
class Joint:
    """A revolute joint; limits are position [rad], effort [N m], velocity [rad/s]."""

    name: str
    parent: str
    child: str
    xyz: Vec3
    axis: Vec3
    lower: float
    upper: float
    effort: float
    velocity: float


@dataclass
class Robot:
    name: str
    links: dict[str, Link] = field(default_factory=dict)
    joints: list[Joint] = field(default_factory=list)
    fixed: list[tuple[str, str, Vec3]] = field(default_factory=list)  # parent, child, xyz

    def add(self, link: Link) -> Link:
        self.links[link.name] = link
        return link


# Servo classes (Dynamixel XM430 / XH540-like): effort [N m], velocity [rad/s].
ARM_SERVO = (4.0, 6.0)
LEG_SERVO = (8.0, 6.0)

COLORS = {
    "body": "0.85 0.85 0.88 1",
    "servo": "0.15 0.15 0.18 1",
    "limb": "0.25 0.45 0.8 1",
    "foot": "0.3 0.3 0.3 1",
}


def build() -> Robot:
    """The robot with every mass fixed except the torso's (set by :func:`tune`)."""
    robot = Robot("small_humanoid")
    torso_size = (0.09, 0.13, 0.16)
    robot.add(
        Link("torso", 0.0, Shape("box", torso_size), "body", collision=Shape("box", torso_size))
    )
    head = Shape("sphere", (0.045,))
    robot.add(Link("head", 0.30, head, "body", collision=head))
    robot.fixed.append(("torso", "head", (0.0, 0.0, 0.5 * torso_size[2] + 0.05)))

    for side, s in (("left", 1.0), ("right", -1.0)):
        _add_arm(robot, side, s, torso_size)
        _add_leg(robot, side, s, torso_size)
    return robot


def _add_arm(robot: Robot, side: str, s: float, torso_size: Vec3) -> None:
    p = f"{side}_"
    effort, velocity = ARM_SERVO
    shoulder = robot.add(
        Link(
            p + "shoulder_link",
            0.08,
            Shape("box", (0.035, 0.03, 0.035), (0, s * 0.015, 0)),
            "servo",
        )
    )
    upper = Shape("cylinder", (0.018, 0.11), (0.0, 0.0, -0.055))
    robot.add(
        Link(
            p + "upper_arm_link",
            0.13,
            upper,
            "limb",
            Shape("cylinder", (0.018, 0.07), (0, 0, -0.055)),
        )
    )
    fore = Shape("cylinder", (0.015, 0.11), (0.0, 0.0, -0.055))
    robot.add(
        Link(
            p + "forearm_link", 0.09, fore, "limb", Shape("cylinder", (0.015, 0.08), (0, 0, -0.06))
        )
    )
    y_shoulder = s * (0.5 * torso_size[1] + 0.01)
    z_shoulder = 0.5 * torso_size[2] - 0.02
    roll_lo, roll_hi = (-0.2, 1.6) if s > 0 else (-1.6, 0.2)
    robot.joints += [
        Joint(p + "shoulder_pitch_joint", "torso", shoulder.name, (0.0, y_shoulder, z_shoulder),
              (0, 1, 0), -3.0, 3.0, effort, velocity),
        Joint(p + "shoulder_roll_joint", shoulder.name, p + "upper_arm_link", (0.0, s * 0.03, 0.0),
              (1, 0, 0), roll_lo, roll_hi, effort, velocity),
        Joint(p + "elbow_joint", p + "upper_arm_link", p + "forearm_link", (0.0, 0.0, -0.11),
              (0, 1, 0), -2.4, 0.0, effort, velocity),
    ]  # fmt: skip


THIGH = 0.13  # hip pitch axis to knee axis [m]
SHIN = 0.13  # knee axis to ankle axis [m]
ANKLE_TO_SOLE = 0.035  # [m]
FOOT_SIZE = (0.13, 0.07, 0.015)  # [m]
FOOT_X = 0.01  # foot centre ahead of the ankle axis [m]


def _add_leg(robot: Robot, side: str, s: float, torso_size: Vec3) -> None:
    p = f"{side}_"
    effort, velocity = LEG_SERVO
    yaw = robot.add(
        Link(p + "hip_yaw_link", 0.05, Shape("cylinder", (0.018, 0.02), (0, 0, -0.01)), "servo")
    )
    roll = robot.add(Link(p + "hip_roll_link", 0.10, Shape("box", (0.04, 0.035, 0.035)), "servo"))
    thigh = robot.add(
        Link(p + "thigh_link", 0.20, Shape("box", (0.045, 0.045, THIGH), (0, 0, -THIGH / 2)),
             "limb", Shape("box", (0.045, 0.045, THIGH - 0.04), (0, 0, -THIGH / 2 - 0.005)))
    )  # fmt: skip
    shin = robot.add(
        Link(p + "shin_link", 0.19, Shape("box", (0.04, 0.04, SHIN), (0, 0, -SHIN / 2)),
             "limb", Shape("box", (0.04, 0.04, SHIN - 0.04), (0, 0, -SHIN / 2)))
    )  # fmt: skip
    ankle = robot.add(Link(p + "ankle_link", 0.08, Shape("box", (0.035, 0.035, 0.03)), "servo"))
    foot_shape = Shape("box", FOOT_SIZE, (FOOT_X, 0.0, -ANKLE_TO_SOLE + FOOT_SIZE[2] / 2))
    foot = robot.add(Link(p + "foot_link", 0.08, foot_shape, "foot", collision=foot_shape))
    z_hip = -0.5 * torso_size[2] - 0.005  # hip yaw axis just below the torso
    robot.joints += [
        Joint(p + "hip_yaw_joint", "torso", yaw.name, (0.0, s * 0.045, z_hip),
              (0, 0, 1), -1.0, 1.0, effort, velocity),
        Joint(p + "hip_roll_joint", yaw.name, roll.name, (0.0, 0.0, -0.045),
              (1, 0, 0), -0.6, 0.6, effort, velocity),
        Joint(p + "hip_pitch_joint", roll.name, thigh.name, (0.0, 0.0, 0.0),
              (0, 1, 0), -1.8, 1.0, effort, velocity),
        Joint(p + "knee_joint", thigh.name, shin.name, (0.0, 0.0, -THIGH),
              (0, 1, 0), 0.0, 2.3, effort, velocity),
        Joint(p + "ankle_pitch_joint", shin.name, ankle.name, (0.0, 0.0, -SHIN),
              (0, 1, 0), -1.2, 1.0, effort, velocity),
        Joint(p + "ankle_roll_joint", ankle.name, foot.name, (0.0, 0.0, 0.0),
              (1, 0, 0), -0.6, 0.6, effort, velocity),
    ]  # fmt: skip


# --- kinematics (numpy only, independent of Pinocchio) ---------------------------


def _rot(axis: Vec3, angle: float) -> NDArray[np.float64]:
    """Rodrigues' rotation matrix about a unit ``axis``."""
    k = np.asarray(axis, dtype=float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * K @ K


def _rpy(rpy: Vec3) -> NDArray[np.float64]:
    r, p, y = rpy
    return _rot((0, 0, 1), y) @ _rot((0, 1, 0), p) @ _rot((1, 0, 0), r)


def link_poses(robot: Robot, q: dict[str, float]) -> dict[str, NDArray[np.float64]]:
    """World transforms (4x4) of every link with the torso at the identity."""
    T = {"torso": np.eye(4)}
    edges: list[tuple[str, str, Vec3, Vec3 | None, float]] = [
        (parent, child, xyz, None, 0.0) for parent, child, xyz in robot.fixed
    ]
    edges += [(j.parent, j.child, j.xyz, j.axis, q.get(j.name, 0.0)) for j in robot.joints]
    while len(T) < len(robot.links):
        for parent, child, xyz, axis, angle in edges:
            if parent in T and child not in T:
                local = np.eye(4)
                local[:3, 3] = xyz
                if axis is not None:
                    local[:3, :3] = _rot(axis, angle)
                T[child] = T[parent] @ local
    return T


@dataclass(frozen=True)
class Standing:
    """Mass properties in the standing posture, heights measured from the soles."""

    mass: float
    com_height: float
    sole_z: float  # height of the soles in the torso frame [m]
    sole_tilt: float  # largest angle between a sole normal and the torso's z [rad]


def standing(robot: Robot, spec: dict) -> Standing:
    """CoM height above the soles with the posture and sole frames of ``spec``."""
    T = link_poses(robot, spec["initial_posture"])
    mass = sum(link.mass for link in robot.links.values())
    moments = [
        link.mass * (T[n][:3, :3] @ link.com + T[n][:3, 3]) for n, link in robot.links.items()
    ]
    p_com = np.sum(moments, axis=0) / mass
    soles = []
    for side in ("left_foot", "right_foot"):
        frame = spec["frames"][side]
        T_sole = T[frame["parent"]].copy()
        T_sole[:3, 3] += T_sole[:3, :3] @ np.asarray(frame["xyz"], dtype=float)
        T_sole[:3, :3] = T_sole[:3, :3] @ _rpy(tuple(frame.get("rpy", (0.0, 0.0, 0.0))))
        soles.append(T_sole)
    sole_z = float(np.mean([T_s[2, 3] for T_s in soles]))
    tilt = max(float(np.arccos(np.clip(T_s[2, 2], -1.0, 1.0))) for T_s in soles)
    if abs(soles[0][2, 3] - soles[1][2, 3]) > 1e-9:
        raise ValueError("soles at different heights in the initial posture")
    return Standing(mass, float(p_com[2]) - sole_z, sole_z, tilt)


def tune(robot: Robot, spec: dict) -> Standing:
    """Set the torso's mass and CoM height so Table 1's mass and CoM height hold."""
    torso = robot.links["torso"]
    torso.mass = 0.0
    others = standing(robot, spec)
    torso.mass = round(TARGET_MASS - others.mass, 6)
    torso.com_shift = (0.0, 0.0, 0.0)
    centred = standing(robot, spec)
    # CoM height is linear in the torso's CoM height (the torso frame is the world's).
    dz = (TARGET_COM_HEIGHT - centred.com_height) * TARGET_MASS / torso.mass
    if abs(dz) > 0.5 * torso.shape.dims[2]:
        raise ValueError(f"torso CoM would leave the torso box (shift {dz:.3f} m)")
    torso.com_shift = (0.0, 0.0, round(dz, 7))
    return standing(robot, spec)


# --- URDF text --------------------------------------------------------------------


def _f(x: float) -> str:
    return f"{x:.9g}" if x != 0.0 else "0"


def _v(v: NDArray[np.float64] | tuple[float, ...]) -> str:
    return " ".join(_f(float(x)) for x in v)


def to_urdf(robot: Robot) -> str:
    lines = [
        '<?xml version="1.0"?>',
        "<!-- Generated by scripts/make_small_humanoid.py: edit the script, not this file. -->",
        f'<robot name="{robot.name}">',
    ]
    for name, rgba in COLORS.items():
        lines += [f'  <material name="{name}"><color rgba="{rgba}"/></material>']
    for link in robot.links.values():
        inertia = link.shape.inertia(link.mass)
        lines += [
            f'  <link name="{link.name}">',
            "    <inertial>",
            f'      <origin xyz="{_v(link.com)}" rpy="0 0 0"/>',
            f'      <mass value="{_f(link.mass)}"/>',
            f'      <inertia ixx="{_f(inertia[0, 0])}" ixy="0" ixz="0" iyy="{_f(inertia[1, 1])}"'
            f' iyz="0" izz="{_f(inertia[2, 2])}"/>',
            "    </inertial>",
            "    <visual>",
            f'      <origin xyz="{_v(link.shape.xyz)}" rpy="0 0 0"/>',
            f"      <geometry>{link.shape.urdf()}</geometry>",
            f'      <material name="{link.color}"/>',
            "    </visual>",
        ]
        if link.collision is not None:
            lines += [
                "    <collision>",
                f'      <origin xyz="{_v(link.collision.xyz)}" rpy="0 0 0"/>',
                f"      <geometry>{link.collision.urdf()}</geometry>",
                "    </collision>",
            ]
        lines += ["  </link>"]
    for parent, child, xyz in robot.fixed:
        lines += [
            f'  <joint name="{child}_fixed_joint" type="fixed">',
            f'    <parent link="{parent}"/>',
            f'    <child link="{child}"/>',
            f'    <origin xyz="{_v(xyz)}" rpy="0 0 0"/>',
            "  </joint>",
        ]
    for j in robot.joints:
        lines += [
            f'  <joint name="{j.name}" type="revolute">',
            f'    <parent link="{j.parent}"/>',
            f'    <child link="{j.child}"/>',
            f'    <origin xyz="{_v(j.xyz)}" rpy="0 0 0"/>',
            f'    <axis xyz="{_v(j.axis)}"/>',
            f'    <limit lower="{_f(j.lower)}" upper="{_f(j.upper)}" effort="{_f(j.effort)}"'
            f' velocity="{_f(j.velocity)}"/>',
            "  </joint>",
        ]
    lines += ["</robot>", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="compare with the committed URDF")
    args = parser.parse_args(argv)
    spec = tomllib.loads(SPEC_PATH.read_text())
    robot = build()
    result = tune(robot, spec)
    text = to_urdf(robot)
    print(
        f"mass {result.mass:.6f} kg (target {TARGET_MASS}), CoM height "
        f"{result.com_height:.6f} m (target {TARGET_COM_HEIGHT}), torso CoM shift "
        f"{robot.links['torso'].com_shift[2]:+.4f} m, sole tilt {result.sole_tilt:.1e} rad, "
        f"standing height {standing_height(robot, spec):.3f} m"
    )
    if args.check:
        if not URDF_PATH.exists() or URDF_PATH.read_text() != text:
            print(f"{URDF_PATH} is out of date: run {Path(__file__).name}", file=sys.stderr)
            return 1
        return 0
    URDF_PATH.write_text(text)
    print(f"wrote {URDF_PATH}")
    return 0


def standing_height(robot: Robot, spec: dict) -> float:
    """Top of the head above the soles in the initial posture [m]."""
    T = link_poses(robot, spec["initial_posture"])
    head = robot.links["head"]
    top = T["head"][2, 3] + head.shape.xyz[2] + head.shape.dims[0]
    return float(top - standing(robot, spec).sole_z)


if __name__ == "__main__":
    raise SystemExit(main())
