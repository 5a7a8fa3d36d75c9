"""A loaded humanoid: Pinocchio models, the initial posture and the generated URDFs."""

from __future__ import annotations

import dataclasses
import re
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from udewalk.errors import RobotSpecError
from udewalk.robots._model_checks import check_com_height, check_model_masses, urdf_masses
from udewalk.robots._urdf import MUJOCO_FREE_JOINT, foot_geom_names, generate
from udewalk.robots.spec import RobotSpec

if TYPE_CHECKING:
    import placo

#: Margin [rad] a joint the posture does not name keeps from its limits: a joint
#: resting on a limit is pressed against a soft stop in MuJoCo and drifts past it.
DEFAULT_ANGLE_MARGIN = 0.05


def _default_angle(lower: float, upper: float) -> float:
    """Start angle [rad] of a joint absent from the posture: 0 moved inside the range."""
    if upper - lower <= 2 * DEFAULT_ANGLE_MARGIN:
        return 0.5 * (lower + upper)
    return min(max(0.0, lower + DEFAULT_ANGLE_MARGIN), upper - DEFAULT_ANGLE_MARGIN)


#: Largest angle [rad] between the two soles at the initial posture (0.06 deg: far
#: above the 4e-6 rad of a URDF angle rounded to 1.5708, far below a visible tilt).
SOLE_ANGLE_TOLERANCE = 1e-3
#: Largest sole height difference and left/right mirror asymmetry [m] at the initial posture.
SOLE_POSITION_TOLERANCE = 1e-3
_ANGLE_TOL = SOLE_ANGLE_TOLERANCE
_LENGTH_TOL = SOLE_POSITION_TOLERANCE


class Robot:
    """A humanoid built from its :class:`RobotSpec`, shared read-only (see ``load_robot``).

    The Pinocchio model has a free-flyer root (``q[:7]`` is position and quaternion
    ``(x, y, z, qx, qy, qz, qw)`` of the base in the world). Treat the models and
    arrays as read-only: :func:`udewalk.robots.load_robot` hands the same instance to
    every caller (arrays are flagged non-writeable; copy the model with
    ``pin.Model(robot.model)`` before changing it).

    Attributes:
        spec: The robot's specification.
        urdf_path: Generated URDF with frames ``left_foot``, ``right_foot``
            (sole centres, z up, x forward) and ``trunk``, mesh paths absolute.
        mujoco_urdf_path: Generated URDF for MuJoCo: a dummy world link and a
            ``floating`` joint named :attr:`mujoco_free_joint` above the root link,
            the spec's foot collision shapes instead of the feet's own.
        mujoco_free_joint: Name of MuJoCo's free joint.
        mujoco_foot_geoms: Names of the foot collision geoms in MuJoCo's model,
            ``{"left": (...), "right": (...)}``.
        package_dirs: Folders that resolve the original URDF's ``package://`` URIs.
        model: Pinocchio model with a free-flyer root.
        visual_model: Visual geometry with meshes, for viewers (loaded on first use).
        collision_model: Collision geometry (loaded on first use).
        joint_names: Actuated joints in Pinocchio order (``q[7:]``, ``v[6:]``).
        q0: Initial configuration, shape (nq,): the spec's posture with the base
            placed so both soles lie flat at z = 0, x forward, their midpoint at the
            origin.
        mass: Total mass [kg].
        com_height: CoM height above the soles at ``q0`` [m].
        position_lower, position_upper: Joint position limits [rad], shape (n,).
        velocity_limit: Joint velocity limits [rad/s], shape (n,).
        effort_limit: Joint effort limits [N m], shape (n,).
    """

    def __init__(self, spec: RobotSpec, source_urdf: Path, package_dirs: list[str]) -> None:
        self.spec = spec
        self.package_dirs = list(package_dirs)
        urdfs = generate(spec, source_urdf, self.package_dirs)
        self.urdf_path = urdfs.urdf_path
        self.mujoco_urdf_path = urdfs.mujoco_urdf_path
        self.urdf_repairs = urdfs.repairs  # inertias repaired, meshes converted
        self.mujoco_free_joint = MUJOCO_FREE_JOINT
        self.mujoco_foot_geoms = foot_geom_names(spec)
        self.source_urdf = source_urdf
        masses = urdf_masses(self.urdf_path, source_urdf)  # before urdfdom drops one
        try:
            self.model = pin.buildModelFromUrdf(str(self.urdf_path), pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as exc:
            raise RobotSpecError(f"Pinocchio cannot load {self.urdf_path}: {exc}") from None
        check_model_masses(self.model, masses, source_urdf)

        joints = list(self.model.joints)[2:]  # universe, then the free flyer
        names = list(self.model.names)[2:]
        for name, joint in zip(names, joints, strict=True):
            if joint.nv != 1:
                raise RobotSpecError(
                    f"urdf: joint {name!r} has {joint.nv} DoF; only 1-DoF joints are supported"
                )
        self.joint_names: tuple[str, ...] = tuple(names)
        iq = [j.idx_q for j in joints]
        iv = [j.idx_v for j in joints]
        self.position_lower = _frozen(self.model.lowerPositionLimit[iq])
        self.position_upper = _frozen(self.model.upperPositionLimit[iq])
        self.velocity_limit = _frozen(self.model.velocityLimit[iv])
        self.effort_limit = _frozen(self.model.effortLimit[iv])

        for frame in ("left_foot", "right_foot", "trunk"):
            if not self.model.existFrame(frame):
                raise RobotSpecError(f"frames.{frame}: missing in the model of {self.urdf_path}")
        self.q0 = _frozen(self._initial_configuration())
        self.mass = float(pin.computeTotalMass(self.model))
        p_world_com = pin.centerOfMass(self.model, self.model.createData(), self.q0)
        self.com_height = float(p_world_com[2])
        if spec.com_height_auto:  # walking.com_height = "auto": the measured one, to 0.1 mm
            self.spec = spec = dataclasses.replace(spec, com_height=round(self.com_height, 4))
        where = f"{spec.source}: " if spec.source else ""
        check_com_height(spec.com_height, self.com_height, where)

    # --- properties -------------------------------------------------------------

    @property
    def name(self) -> str:
        """The spec's name."""
        return self.spec.name

    @property
    def nq(self) -> int:
        """Configuration size (7 for the free flyer plus one per joint)."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Number of degrees of freedom (6 for the free flyer plus one per joint)."""
        return int(self.model.nv)

    @property
    def foot_length(self) -> float:
        """Foot rectangle length along the sole's x [m] (inside both feet when they
        differ: ``spec.foot.rectangle(side)`` has each foot's own)."""
        return self.spec.foot.length

    @property
    def foot_width(self) -> float:
        """Foot rectangle width along the sole's y [m] (inside both feet when they differ)."""
        return self.spec.foot.width

    @property
    def max_step_length(self) -> float:
        """Longest step a user may ask for [m]."""
        return self.spec.max_step_length

    @cached_property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry with its meshes, for viewers (loaded on first use: 1-3 s)."""
        return self._geometry(pin.GeometryType.VISUAL)

    @cached_property
    def collision_model(self) -> pin.GeometryModel:
        """Collision geometry of the original URDF (loaded on first use)."""
        return self._geometry(pin.GeometryType.COLLISION)

    def _geometry(self, kind: pin.GeometryType) -> pin.GeometryModel:
        try:
            return pin.buildGeomFromUrdf(
                self.model, str(self.urdf_path), kind, package_dirs=self.package_dirs
            )
        except (RuntimeError, ValueError) as exc:
            raise RobotSpecError(
                f"Pinocchio cannot load {kind} of {self.urdf_path}: {exc}"
            ) from None

    @property
    def T_world_base(self) -> pin.SE3:
        """Base placement at ``q0``."""
        return pin.XYZQUATToSE3(self.q0[:7])

    def frame_placement(self, frame: str, q: NDArray[np.float64] | None = None) -> pin.SE3:
        """World placement of a frame at ``q`` (default ``q0``), e.g. ``"left_foot"``.

        Raises:
            RobotSpecError: No frame of that name.
        """
        if not self.model.existFrame(frame):
            raise RobotSpecError(f"{self.name}: no frame named {frame!r}")
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, self.q0 if q is None else q)
        return data.oMf[self.model.getFrameId(frame)].copy()

    # --- PlaCo --------------------------------------------------------------------

    def make_placo_robot(self) -> placo.HumanoidRobot:
        """A new PlaCo ``HumanoidRobot`` from :attr:`urdf_path`, its state set to ``q0``.

        PlaCo's configuration layout is its own, so joints are set by name and the
        floating base by its placement.

        Raises:
            RobotSpecError: PlaCo cannot load the URDF.
        """
        import placo

        from udewalk._native_stderr import PLACO_OPTIONAL_FRAME_WARNINGS, dropped_stderr_lines

        try:
            with dropped_stderr_lines(PLACO_OPTIONAL_FRAME_WARNINGS):
                # From the URDF's text without its geometry: PlaCo's kinematics and
                # dynamics never use it, and loading Talos' meshes takes 0.6 s a robot.
                robot = placo.HumanoidRobot(
                    str(self.urdf_path.parent), placo.Flags.ignore_collisions, self._placo_urdf
                )
            for name, angle in zip(self.joint_names, self.q0[7:], strict=True):
                robot.set_joint(name, float(angle))
            robot.set_T_world_fbase(self.T_world_base.homogeneous)
            robot.update_kinematics()
        except RuntimeError as exc:
            raise RobotSpecError(f"PlaCo cannot load {self.urdf_path}: {exc}") from None
        return robot

    @cached_property
    def _placo_urdf(self) -> str:
        """:attr:`urdf_path`'s text without ``<visual>`` and ``<collision>`` elements."""
        text = self.urdf_path.read_text()
        return _GEOMETRY_ELEMENT.sub("", text)

    # --- initial posture ----------------------------------------------------------

    def _initial_configuration(self) -> NDArray[np.float64]:
        model = self.model
        q = pin.neutral(model)
        posture = self.spec.posture
        unknown = sorted(set(posture) - set(self.joint_names))
        if unknown:
            raise RobotSpecError(
                f"initial_posture: no joint(s) {unknown} in {self.source_urdf} "
                f"(joints: {', '.join(self.joint_names)})"
            )
        out_of_range = []
        for k, name in enumerate(self.joint_names):
            lower, upper = self.position_lower[k], self.position_upper[k]
            if name in posture:
                angle = posture[name]
                if not lower <= angle <= upper:
                    out_of_range.append(f"{name}={angle} not in [{lower:g}, {upper:g}]")
            else:
                angle = _default_angle(lower, upper)
            q[7 + k] = angle
        if out_of_range:
            raise RobotSpecError(f"initial_posture: {'; '.join(out_of_range)}")

        data = model.createData()
        pin.framesForwardKinematics(model, data, q)
        T_base_left = data.oMf[model.getFrameId("left_foot")]
        T_base_right = data.oMf[model.getFrameId("right_foot")]
        tilt = np.linalg.norm(pin.log3(T_base_left.rotation.T @ T_base_right.rotation))
        if tilt > _ANGLE_TOL:
            raise RobotSpecError(
                f"initial_posture: the soles are not parallel (angle {tilt:.6f} rad > "
                f"{_ANGLE_TOL:g} rad), so they cannot both lie flat"
            )
        R_world_base = T_base_left.rotation.T  # soles flat and facing x
        p_mid = 0.5 * (T_base_left.translation + T_base_right.translation)
        T_world_base = pin.SE3(R_world_base, -R_world_base @ p_mid)
        p_left = (T_world_base * T_base_left).translation
        p_right = (T_world_base * T_base_right).translation
        if abs(p_left[2] - p_right[2]) > _LENGTH_TOL:
            raise RobotSpecError(
                f"initial_posture: the soles are {abs(p_left[2] - p_right[2]):.6f} m apart in "
                f"height (> {_LENGTH_TOL:g} m), so they cannot both stand on the floor"
            )
        # Mirror symmetry about the trunk frame's x-z plane (the base's for the shipped
        # robots; a y-up root link has its own): same x and z, opposite y.
        T_trunk_base = data.oMf[model.getFrameId("trunk")].inverse()
        p_trunk_left = (T_trunk_base * T_base_left).translation
        p_trunk_right = (T_trunk_base * T_base_right).translation
        mirror = np.array([1.0, -1.0, 1.0])
        asymmetry = np.linalg.norm(p_trunk_left - mirror * p_trunk_right)
        if asymmetry > _LENGTH_TOL:
            raise RobotSpecError(
                f"initial_posture: the feet are not symmetric about the trunk's x-z plane by "
                f"{asymmetry:.6f} m > {_LENGTH_TOL:g} m (left "
                f"{np.round(p_trunk_left, 6).tolist()}, right "
                f"{np.round(p_trunk_right, 6).tolist()} in the trunk frame)"
            )
        q[:7] = pin.SE3ToXYZQUAT(T_world_base)
        return q

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, mass={self.mass:.3f} kg, nq={self.nq}, nv={self.nv}, "
            f"com_height={self.com_height:.3f} m)"
        )


#: A URDF ``<visual>`` or ``<collision>`` element (empty or with content).
_GEOMETRY_ELEMENT = re.compile(r"<(visual|collision)\b[^>]*?(/>|>.*?</\1\s*>)", re.S)


def _frozen(a: Any) -> NDArray[np.float64]:
    arr = np.array(a, dtype=float)
    arr.flags.writeable = False
    return arr
