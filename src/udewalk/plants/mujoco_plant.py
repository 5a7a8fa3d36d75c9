"""The full rigid-body plant: MuJoCo, built from the robot's own URDF.

Measurements and commands follow Pinocchio's conventions (the robot's
``model``), so a controller never sees MuJoCo's:

- configuration ``q``: base position, base quaternion ``(x, y, z, w)``, then the
  joints in Pinocchio's order (MuJoCo stores ``(w, x, y, z)`` and orders joints
  its own way; joints are mapped by name);
- velocity ``v``: base linear and angular velocity both in the *base* frame,
  then the joint velocities (MuJoCo's free joint has its linear velocity in the
  world frame and its angular velocity in the base frame);
- torques ``tau``: one per actuated joint, in the order of ``v[6:]``.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from udewalk._records import unchecked
from udewalk._validation import finite_array, non_negative, positive
from udewalk.errors import InvalidParameterError, RobotSpecError
from udewalk.plants.base import ComMeasurement, Plant, PlantTruth
from udewalk.plants.push import PushSchedule

if TYPE_CHECKING:
    from udewalk.walking.joint_command import JointCommand

#: Names of the sole frames every robot's URDF carries (PlaCo's convention).
FOOT_FRAMES: Mapping[str, str] = {"left": "left_foot", "right": "right_foot"}
#: Name of the trunk frame (PlaCo's convention); a push on ``"trunk"`` acts on it.
TRUNK_FRAME = "trunk"

# Collision bits. MuJoCo makes a contact between two geoms when the contype of
# either meets the conaffinity of the other: contype says what a geom is,
# conaffinity what it touches. Every robot geom touches the floor; with
# self-collisions, each leg touches the other leg and the upper limbs.
_FLOOR_BIT = 1
_LEG_BITS = {"left": 2, "right": 4}
_UPPER_LIMB_BIT = 8
#: The CoPs of two unloaded feet (copied: ``np.full`` costs several times a copy).
_HOMOGENEOUS_ROW = np.array([0.0, 0.0, 0.0, 1.0])
_NAN_3 = (math.nan, math.nan, math.nan)
_HOMOGENEOUS_ROW.flags.writeable = False


class MujocoRobot(Protocol):
    """What :class:`MujocoPlant` needs from a robot (``udewalk.robots.Robot``).

    Attributes:
        mujoco_urdf_path: URDF for MuJoCo (absolute mesh paths, a floating joint
            above the root link, the spec's foot collision geometry).
        model: Pinocchio model with a free-flyer root and the ``left_foot``,
            ``right_foot`` and ``trunk`` frames.
        q0: Initial configuration (Pinocchio convention), feet flat at z = 0.
    """

    @property
    def mujoco_urdf_path(self) -> Path: ...

    @property
    def model(self) -> pin.Model: ...

    @property
    def q0(self) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class FallCriteria:
    """When the plant declares the robot fallen.

    Attributes:
        base_height_ratio: The robot has fallen when its base is below this
            fraction of its initial height.
        allowed_bodies: Bodies besides the feet that may touch the floor.
    """

    base_height_ratio: float = 0.6
    allowed_bodies: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        ratio = positive("base_height_ratio", self.base_height_ratio)
        if ratio >= 1.0:
            raise InvalidParameterError("base_height_ratio", ratio, "must be < 1")
        object.__setattr__(self, "base_height_ratio", ratio)
        object.__setattr__(self, "allowed_bodies", tuple(self.allowed_bodies))


@dataclass(frozen=True)
class FallStatus:
    """Whether, when and why the robot fell.

    Attributes:
        fallen: True once a criterion of :class:`FallCriteria` was met.
        t: Time of the fall [s] (NaN when not fallen).
        reason: What was detected (empty when not fallen).
    """

    fallen: bool = False
    t: float = math.nan
    reason: str = ""


@dataclass(frozen=True)
class JointState:
    """Configuration and velocity in Pinocchio's convention.

    Attributes:
        t: Time [s].
        q: Configuration, shape (nq,), base quaternion ``(x, y, z, w)``.
        v: Velocity, shape (nv,), base velocities in the base frame.
    """

    t: float
    q: NDArray[np.float64]
    v: NDArray[np.float64]

    @classmethod
    def _unchecked(cls, t: float, q: NDArray[np.float64], v: NDArray[np.float64]) -> JointState:
        """A state built without the frozen dataclass's per-field ``__setattr__`` (a
        plant's measurement of every tick; the class has no checks to skip)."""
        state = object.__new__(cls)
        state.__dict__.update(t=t, q=q, v=v)
        return state


@dataclass(frozen=True)
class FootContact:
    """Ground-truth contact of one foot with the floor.

    Attributes:
        force_in_world: Total contact force on the foot [N], world frame.
        cop_in_world: Centre of pressure on the floor [m] (NaN when unloaded).
        n_points: Number of MuJoCo contact points.
    """

    force_in_world: NDArray[np.float64]
    cop_in_world: NDArray[np.float64]
    n_points: int

    @property
    def in_contact(self) -> bool:
        """Whether the foot carries load."""
        return self.n_points > 0 and float(self.force_in_world[2]) > 0.0


@dataclass(frozen=True)
class GroundTruth:
    """What the simulator knows and a controller does not (for logging).

    Contacts (``feet``, ``bodies_touching_floor``, ``self_contacts``) are those
    MuJoCo's last step acted with; the other fields are of the current state.

    Attributes:
        t: Time [s].
        push_force_in_world: Total push force applied over the last step [N].
        feet: Contact of each foot, keyed ``"left"`` / ``"right"``.
        bodies_touching_floor: Names of the bodies in contact with the floor.
        p_world_com: CoM [m], shape (3,), MuJoCo's ``subtree_com`` of the world.
        v_world_com: CoM velocity [m/s], shape (3,), MuJoCo's ``subtree_linvel``.
        base_height: Height of the base (free-flyer body) origin [m].
        base_tilt: Angle between the base z axis and the world z axis [rad].
        self_contacts: Pairs of robot bodies in contact with each other (sorted
            names; only pairs that may not touch collide: leg-leg, leg-arm).
        self_penetration_max_m: Deepest penetration among ``self_contacts`` [m]
            (0 without any).
        leg_contact: Whether one of ``self_contacts`` is between the two legs.
        min_leg_distance_m: Smallest distance between a left-leg and a right-leg
            collision geom [m] (negative: penetration), whether or not
            self-collisions are simulated.
    """

    t: float
    push_force_in_world: NDArray[np.float64]
    feet: Mapping[str, FootContact]
    bodies_touching_floor: tuple[str, ...]
    p_world_com: NDArray[np.float64] = field(default_factory=lambda: np.full(3, np.nan))
    v_world_com: NDArray[np.float64] = field(default_factory=lambda: np.full(3, np.nan))
    base_height: float = math.nan
    base_tilt: float = math.nan
    self_contacts: tuple[tuple[str, str], ...] = ()
    self_penetration_max_m: float = 0.0
    leg_contact: bool = False
    min_leg_distance_m: float = math.nan


class _ContactTruth(NamedTuple):
    """The last step's contacts as arrays (left, right).

    A named tuple: built every step, it costs a fifth of a frozen dataclass.
    """

    foot_force_in_world: NDArray[np.float64]  # (2, 3) [N]
    cop_in_world: NDArray[np.float64]  # (2, 3) [m], NaN when unloaded
    n_points: NDArray[np.int_]  # (2,)
    non_foot_contact: bool  # a body not allowed on the floor touches it
    self_penetration: float  # deepest robot-robot penetration [m]
    leg_contact: bool  # the two legs touch


@dataclass(frozen=True)
class MujocoPlantOptions:
    """Simulation settings.

    Attributes:
        dt: Integration period [s].
        friction: Sliding friction coefficient of the floor.
        self_collisions: Whether the legs collide with each other and with the
            upper limbs (arms, head: bodies off the legs whose subtree is one
            chain). The collision geometry is the URDF's (MuJoCo collides a mesh
            by its convex hull; the soles are the spec's boxes or spheres). Body
            pairs that already overlap at the initial posture are excluded, as
            MuJoCo excludes parent and child. Other pairs (arm-arm, arm-torso)
            never collide.
        noslip_iterations: Iterations of MuJoCo's no-slip solver. MuJoCo's soft
            friction lets a loaded foot creep (~2 mm/s on Talos under a 30 N
            lateral push); the no-slip pass removes the creep, as a real sole
            in static friction has none. 0 turns it off.
        contact_time_constant: Time constant of MuJoCo's contact (``solref``)
            [s], for the floor and every robot geom. MuJoCo's default, 20 ms,
            lets a loaded foot sink 1.3 mm; a 5 cm wide sole (G1's) whose CoP
            sits 22 mm off centre then rolls 43 mrad onto its edge, while the
            controller models it flat. 5 ms (5 ticks; MuJoCo needs at least 2)
            sinks it 0.2 mm and rolls it 6 mrad.
        fall: Fall-detection criteria.
        leg_distance_period: :meth:`MujocoPlant.truth` computes the legs'
            distance (``mj_geomDistance`` over leg geom pairs, ~0.1 ms on Talos)
            every this many ticks, and every tick while it is below
            ``leg_distance_near`` or the legs touch; between, it repeats the last
            value (a leg moving at 2 m/s closes 2 cm in 10 ticks). Contacts and
            penetration come from MuJoCo's contacts every tick. 1: every tick.
        leg_distance_near: Leg distance [m] below which it is computed every tick.
    """

    dt: float = 1e-3
    friction: float = 1.0
    self_collisions: bool = True
    noslip_iterations: int = 5
    contact_time_constant: float = 0.005
    fall: FallCriteria = field(default_factory=FallCriteria)
    leg_distance_period: int = 10
    leg_distance_near: float = 0.01

    def __post_init__(self) -> None:
        object.__setattr__(self, "dt", positive("dt", self.dt))
        period = self.leg_distance_period
        if isinstance(period, bool) or not isinstance(period, int) or period < 1:
            raise InvalidParameterError("leg_distance_period", period, "must be an integer >= 1")
        object.__setattr__(
            self, "leg_distance_near", non_negative("leg_distance_near", self.leg_distance_near)
        )
        object.__setattr__(self, "friction", positive("friction", self.friction))
        tc = positive("contact_time_constant", self.contact_time_constant)
        if tc < 2.0 * self.dt:
            raise InvalidParameterError(
                "contact_time_constant", tc, f"must be at least 2 dt = {2.0 * self.dt:g} s"
            )
        object.__setattr__(self, "contact_time_constant", tc)
        if isinstance(self.noslip_iterations, bool) or not isinstance(self.noslip_iterations, int):
            raise InvalidParameterError(
                "noslip_iterations", self.noslip_iterations, "must be an integer"
            )
        if self.noslip_iterations < 0:
            raise InvalidParameterError("noslip_iterations", self.noslip_iterations, "must be >= 0")


@dataclass(frozen=True)
class _PushTarget:
    body_id: int  # MuJoCo body the force acts on
    joint_id: int  # Pinocchio joint of that body
    T_joint_frame: pin.SE3  # pushed frame in the joint frame


_LOG = logging.getLogger("udewalk.mujoco")


def _collision_bits(limb: str | None) -> tuple[int, int]:
    """``(contype, conaffinity)`` of a robot geom on ``limb`` (None: floor only)."""
    if limb in _LEG_BITS:
        other = _LEG_BITS["right" if limb == "left" else "left"]
        return _LEG_BITS[limb], _FLOOR_BIT | other | _UPPER_LIMB_BIT
    if limb == "upper":
        return _UPPER_LIMB_BIT, _FLOOR_BIT
    return 0, _FLOOR_BIT


def _log_mujoco_warning(message: str) -> None:
    _LOG.warning("MuJoCo: %s", message.strip())


def _import_mujoco() -> Any:
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - mujoco is a dependency
        from udewalk.errors import MissingOptionalDependencyError

        raise MissingOptionalDependencyError("mujoco", "the MuJoCo plant") from exc
    # MuJoCo's default handler appends warnings (e.g. a diverged simulation, which
    # the plant records as a fall) to MUJOCO_LOG.TXT in the working directory.
    # Route them to logging instead, unless the application installed a handler.
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_log_mujoco_warning)
    return mujoco


class MujocoPlant(Plant):
    """A humanoid simulated by MuJoCo, driven by joint torques.

    Built from ``robot.mujoco_urdf_path`` with a floor, one motor per joint
    whose control range is the URDF effort limit, the ``implicitfast``
    integrator and ``dt`` = 1 ms. Pushes act through ``data.xfrc_applied``.

    Args:
        robot: The robot (see :class:`MujocoRobot`).
        pushes: Push schedule.
        options: Simulation settings.
        q0: Initial configuration (Pinocchio convention); ``robot.q0`` by default.
        v0: Initial velocity (Pinocchio convention); zero by default.
    """

    def __init__(
        self,
        robot: MujocoRobot,
        pushes: PushSchedule | None = None,
        *,
        options: MujocoPlantOptions | None = None,
        q0: ArrayLike | None = None,
        v0: ArrayLike | None = None,
    ) -> None:
        super().__init__(pushes)
        mujoco = _import_mujoco()
        self._mj = mujoco
        self.robot = robot
        self.options = options if options is not None else MujocoPlantOptions()
        self.pin_model: pin.Model = robot.model
        self.pin_data = self.pin_model.createData()
        self._nq, self._nv = int(self.pin_model.nq), int(self.pin_model.nv)
        self._badqacc = int(mujoco.mjtWarning.mjWARN_BADQACC)
        self.model, self.spec = self._build(Path(robot.mujoco_urdf_path))
        self.data = mujoco.MjData(self.model)
        self._steps = 0  # steps and state changes so far (keys the per-step contact cache)
        self._map_joints()
        self._foot_bodies = {side: self._body_of_frame(name) for side, name in FOOT_FRAMES.items()}
        self._floor_geom = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, "floor")
        self._index_limbs()
        #: Body pairs excluded from self-collision (they overlap at ``robot.q0``).
        self.excluded_body_pairs: tuple[tuple[str, str], ...] = ()
        if self.options.self_collisions:
            self._exclude_initial_overlaps()
        self._push_targets: dict[str, _PushTarget] = {}
        for push in self.pushes.pushes:
            self._push_target(push.body)
        self._last_push = np.zeros(3)
        self._fall = FallStatus()
        self._index_truth()
        self.reset(q0, v0)

    # ------------------------------------------------------------------ build
    def _build(self, urdf: Path) -> tuple[Any, Any]:
        mujoco = self._mj
        if not urdf.is_file():
            raise RobotSpecError(f"MuJoCo URDF not found: {urdf}")
        try:
            spec = mujoco.MjSpec.from_file(str(urdf))
        except Exception as exc:  # mujoco raises ValueError with the parser's message
            raise RobotSpecError(f"MuJoCo cannot load {urdf}: {exc}") from exc
        spec.option.timestep = self.options.dt
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
        spec.option.noslip_iterations = self.options.noslip_iterations
        self.limb_of_body = self._limbs(spec)
        for geom in spec.geoms:
            geom.solref = [self.options.contact_time_constant, 1.0]
            limb = self.limb_of_body.get(geom.parent.name) if self.options.self_collisions else None
            geom.contype, geom.conaffinity = _collision_bits(limb)
        floor = spec.worldbody.add_geom()
        floor.name = "floor"
        floor.type = mujoco.mjtGeom.mjGEOM_PLANE
        floor.size = [0.0, 0.0, 1.0]  # infinite plane
        floor.friction = [self.options.friction, 0.005, 0.0001]
        floor.solref = [self.options.contact_time_constant, 1.0]
        floor.contype, floor.conaffinity = _FLOOR_BIT, 0
        effort = {
            self.pin_model.names[j]: self.pin_model.effortLimit[self.pin_model.joints[j].idx_v]
            for j in range(2, self.pin_model.njoints)
            if self.pin_model.joints[j].nv == 1
        }
        for joint in spec.joints:
            if joint.type == mujoco.mjtJoint.mjJNT_FREE:
                continue
            if joint.name not in effort:
                raise RobotSpecError(f"MuJoCo joint {joint.name!r} is not in the Pinocchio model")
            limit = float(effort[joint.name])
            if not (math.isfinite(limit) and limit > 0.0):
                raise RobotSpecError(f"joint {joint.name!r} has no effort limit in the URDF")
            act = spec.add_actuator()
            act.name = joint.name
            act.target = joint.name
            act.trntype = mujoco.mjtTrn.mjTRN_JOINT
            act.gainprm[0] = 1.0
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [-limit, limit]
        try:
            model = spec.compile()
        except Exception as exc:
            raise RobotSpecError(f"MuJoCo cannot compile {urdf}: {exc}") from exc
        return model, spec

    def _limbs(self, spec: Any) -> dict[str, str]:
        """Limb of each MuJoCo body: ``"left"``/``"right"`` leg or ``"upper"`` limb.

        A leg is the chain of bodies from the base to a sole frame; an upper limb
        is a body off the legs whose subtree is one chain (an arm, the head), so
        the base and the torso (which carry several limbs) are in none. Bodies
        without a joint (MuJoCo fuses them into their parent) count as part of
        their parent, so every spec body, fused or not, is in the map.
        """
        pm = self.pin_model
        body_of_joint = {joint.name: joint.parent.name for joint in spec.joints}
        limbs: dict[str, str] = {}
        for side, frame in FOOT_FRAMES.items():
            if not pm.existFrame(frame):
                raise RobotSpecError(f"the model has no {frame!r} frame")
            j = pm.frames[pm.getFrameId(frame)].parentJoint
            while j > 1:  # 0 is the universe, 1 the free flyer
                limbs[body_of_joint[pm.names[j]]] = side
                j = pm.parents[j]

        def moving_children(body: Any) -> list[Any]:
            """The nearest bodies with a joint below ``body``."""
            out = []
            for child in body.bodies:
                out.extend([child] if list(child.joints) else moving_children(child))
            return out

        def is_chain(body: Any) -> bool:
            children = moving_children(body)
            return len(children) == 0 or (len(children) == 1 and is_chain(children[0]))

        def classify(body: Any, limb: str | None) -> None:
            if list(body.joints):  # a moving body: its own limb (fixed ones inherit)
                limb = limbs.get(body.name) or (limb or ("upper" if is_chain(body) else None))
            if limb is not None:
                limbs[body.name] = limb
            for child in body.bodies:
                classify(child, limb)

        for root in spec.worldbody.bodies:  # the free-flyer body: in no limb
            for child in root.bodies:
                classify(child, None)
        return limbs

    def _exclude_initial_overlaps(self) -> None:
        """Exclude the colliding body pairs that overlap at ``robot.q0`` (always touching)."""
        mujoco = self._mj
        self.set_state(self.robot.q0, np.zeros(self.pin_model.nv))
        contact, n = self.data.contact, self.data.ncon
        pairs = self._self_contact_body_pairs(contact.geom[:n], contact.dist[:n] < 0.0)
        self.excluded_body_pairs = tuple((self._body_name(a), self._body_name(b)) for a, b in pairs)
        if not self.excluded_body_pairs:
            return
        for a, b in self.excluded_body_pairs:
            self.spec.add_exclude(bodyname1=a, bodyname2=b)
        try:
            self.model = self.spec.compile()
        except Exception as exc:
            raise RobotSpecError(f"MuJoCo cannot compile the excluded pairs: {exc}") from exc
        self.data = mujoco.MjData(self.model)

    def _map_joints(self) -> None:
        mujoco, m, pm = self._mj, self.model, self.pin_model
        free = [j for j in range(m.njnt) if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
        if len(free) != 1:
            raise RobotSpecError(
                "the MuJoCo model needs exactly one free joint above the root link, got"
                f" {len(free)} (MuJoCo merges a URDF root link into the world: add a dummy"
                " root and a floating joint)"
            )
        if pm.joints[1].nq != 7:
            raise RobotSpecError("the Pinocchio model needs a free-flyer root joint")
        self._free_qadr = int(m.jnt_qposadr[free[0]])
        self._free_vadr = int(m.jnt_dofadr[free[0]])
        self._base_body = int(m.jnt_bodyid[free[0]])
        n_act = pm.nv - 6
        if m.nu != n_act:
            raise RobotSpecError(f"MuJoCo has {m.nu} actuated joints, Pinocchio {n_act}")
        # Index arrays: pinocchio joint coordinate k (>= 7 in q, >= 6 in v) <-> MuJoCo address.
        self._pin_q_idx = np.empty(n_act, dtype=int)
        self._pin_v_idx = np.empty(n_act, dtype=int)
        self._mj_q_idx = np.empty(n_act, dtype=int)
        self._mj_v_idx = np.empty(n_act, dtype=int)
        self._act_idx = np.empty(n_act, dtype=int)
        for k, j in enumerate(range(2, pm.njoints)):
            name = pm.names[j]
            if pm.joints[j].nq != 1 or pm.joints[j].nv != 1:
                raise RobotSpecError(f"joint {name!r}: only 1-DoF joints are supported")
            jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
            aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            if jid < 0 or aid < 0:
                raise RobotSpecError(f"joint {name!r} of the Pinocchio model is not in MuJoCo")
            self._pin_q_idx[k] = pm.joints[j].idx_q
            self._pin_v_idx[k] = pm.joints[j].idx_v
            self._mj_q_idx[k] = m.jnt_qposadr[jid]
            self._mj_v_idx[k] = m.jnt_dofadr[jid]
            self._act_idx[k] = aid
        order = np.argsort(self._pin_v_idx)
        # Torques arrive in the order of v[6:]; keep the arrays sorted that way.
        for name in ("_pin_q_idx", "_pin_v_idx", "_mj_q_idx", "_mj_v_idx", "_act_idx"):
            setattr(self, name, getattr(self, name)[order])
        self.tau_limit = np.array(
            [self.model.actuator_ctrlrange[a, 1] for a in self._act_idx], dtype=float
        )
        self._nu = int(m.nu)  # the torques a command carries (apply's check)

    def _index_limbs(self) -> None:
        """Body and geom index arrays of the legs (for self contacts and leg distance)."""
        m = self.model
        names = [self._body_name(b) for b in range(m.nbody)]
        # 0: neither leg, 1: left leg, 2: right leg
        self._leg_of_body = np.array(
            [{"left": 1, "right": 2}.get(self.limb_of_body.get(n, ""), 0) for n in names]
        )
        leg_of_geom = self._leg_of_body[m.geom_bodyid]
        left, right = np.flatnonzero(leg_of_geom == 1), np.flatnonzero(leg_of_geom == 2)
        self._leg_pairs = np.array([(a, b) for a in left for b in right], dtype=int).reshape(-1, 2)
        self._closest_leg_pair = 0

    def _self_contact_body_pairs(
        self, geom: NDArray[np.int_], mask: NDArray[np.bool_] | None = None
    ) -> list[tuple[int, int]]:
        """Distinct ``(body, body)`` pairs of the robot-robot contacts in ``geom`` (where ``mask``).

        Args:
            geom: The contacts' geom pairs, shape (ncon, 2).
            mask: Which contacts to consider, shape (ncon,); all when None.
        """
        robot = np.all(geom != self._floor_geom, axis=1)
        if mask is not None:
            robot &= mask
        if not np.any(robot):
            return []
        bodies = np.sort(self.model.geom_bodyid[geom[robot]], axis=1)
        return [(int(a), int(b)) for a, b in np.unique(bodies, axis=0)]

    def _body_of_frame(self, frame: str) -> int:
        pm, mujoco = self.pin_model, self._mj
        if pm.existFrame(frame):
            joint = pm.frames[pm.getFrameId(frame)].parentJoint
            if joint == 1:
                return self._base_body
            jid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, pm.names[joint])
            return int(self.model.jnt_bodyid[jid])
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, frame)
        if bid < 0:
            raise InvalidParameterError("body", frame, "is neither a frame of the robot nor a body")
        return int(bid)

    def _push_target(self, body: str) -> _PushTarget:
        if body in self._push_targets:
            return self._push_targets[body]
        pm = self.pin_model
        frame = TRUNK_FRAME if body == "trunk" else body
        if pm.existFrame(frame):
            f = pm.frames[pm.getFrameId(frame)]
            target = _PushTarget(self._body_of_frame(frame), int(f.parentJoint), f.placement)
        else:
            bid = self._body_of_frame(frame)
            # A MuJoCo body without a Pinocchio frame: push in its own frame.
            target = _PushTarget(bid, -1, pin.SE3.Identity())
        self._push_targets[body] = target
        return target

    # ------------------------------------------------------------------ state
    def reset(self, q0: ArrayLike | None = None, v0: ArrayLike | None = None) -> None:
        """Restart at ``(q0, v0)`` (Pinocchio convention), t = 0."""
        mujoco = self._mj
        q = self.robot.q0 if q0 is None else q0
        q = finite_array("q0", q, (self.pin_model.nq,))
        v = (
            np.zeros(self.pin_model.nv)
            if v0 is None
            else finite_array("v0", v0, (self.pin_model.nv,))
        )
        mujoco.mj_resetData(self.model, self.data)
        self.set_state(q, v)
        self._leg_distance, self._leg_distance_age = math.nan, 0
        self._initial_base_height = float(q[2])
        self._fall = FallStatus()
        self._last_push = np.zeros(3)

    def set_state(self, q: ArrayLike, v: ArrayLike) -> None:
        """Overwrite the simulator state with ``(q, v)`` in Pinocchio's convention."""
        q = finite_array("q", q, (self.pin_model.nq,))
        v = finite_array("v", v, (self.pin_model.nv,))
        d, qa, va = self.data, self._free_qadr, self._free_vadr
        quat_xyzw = q[3:7] / np.linalg.norm(q[3:7])
        d.qpos[qa : qa + 3] = q[0:3]
        d.qpos[qa + 3 : qa + 7] = [quat_xyzw[3], quat_xyzw[0], quat_xyzw[1], quat_xyzw[2]]
        R_world_base = pin.Quaternion(quat_xyzw).toRotationMatrix()
        d.qvel[va : va + 3] = R_world_base @ v[0:3]
        d.qvel[va + 3 : va + 6] = v[3:6]
        d.qpos[self._mj_q_idx] = q[self._pin_q_idx]
        d.qvel[self._mj_v_idx] = v[self._pin_v_idx]
        self._mj.mj_forward(self.model, self.data)
        self._steps += 1  # the contacts are the new state's

    @property
    def t(self) -> float:
        """Simulation time [s]."""
        return float(self.data.time)

    @property
    def dt(self) -> float:
        """Integration period [s]."""
        return float(self.model.opt.timestep)

    @property
    def nu(self) -> int:
        """Number of actuated joints (length of ``tau``)."""
        return int(self.model.nu)

    def measure(self) -> JointState:
        """``(q, v)`` in Pinocchio's convention."""
        d, qa, va = self.data, self._free_qadr, self._free_vadr
        qpos, qvel = d.qpos, d.qvel  # one access each: each builds a view
        q = np.empty(self._nq)
        v = np.empty(self._nv)
        w, x, y, z = qpos[qa + 3 : qa + 7].tolist()
        q[0:3] = qpos[qa : qa + 3]
        q[3:7] = (x, y, z, w)
        R_world_base = pin.Quaternion(w, x, y, z).toRotationMatrix()
        v[0:3] = R_world_base.T @ qvel[va : va + 3]
        v[3:6] = qvel[va + 3 : va + 6]
        q[self._pin_q_idx] = qpos[self._mj_q_idx]
        v[self._pin_v_idx] = qvel[self._mj_v_idx]
        return JointState._unchecked(float(d.time), q, v)

    def measure_com(self) -> ComMeasurement:
        """CoM position and velocity computed by Pinocchio from the measured ``(q, v)``."""
        state = self.measure()
        pin.centerOfMass(self.pin_model, self.pin_data, state.q, state.v)
        return ComMeasurement(state.t, self.pin_data.com[0].copy(), self.pin_data.vcom[0].copy())

    # ------------------------------------------------------------------ step
    def step(self, tau: ArrayLike) -> None:
        """Apply the joint torques ``tau`` [N m] (order of ``v[6:]``) and the pushes for one ``dt``.

        Torques beyond the URDF effort limits are clipped by MuJoCo's control range.
        """
        self._step(finite_array("tau", tau, (self.nu,)))

    def _step(self, tau: NDArray[np.float64]) -> None:
        self._apply_pushes()
        self.data.ctrl[self._act_idx] = tau
        t_next = float(self.data.time) + float(self.model.opt.timestep)
        self._mj.mj_step(self.model, self.data)
        self._steps += 1
        self._update_fall(t_next)

    def _apply_pushes(self) -> None:
        d = self.data
        d.xfrc_applied[:] = 0.0
        total = np.zeros(3)
        active = self.pushes.active(self.t)
        if active:
            state = self.measure()
            pin.forwardKinematics(self.pin_model, self.pin_data, state.q)
        for push in active:
            target = self._push_target(push.body)
            if target.joint_id >= 0:
                T_world_frame = self.pin_data.oMi[target.joint_id] * target.T_joint_frame
                p_world_point = T_world_frame.act(push.point_in_body)
            else:
                p_world_point = d.xpos[target.body_id] + d.xmat[target.body_id].reshape(
                    3, 3
                ) @ np.asarray(push.point_in_body)
            # xfrc_applied acts at the body's CoM: move the force there.
            lever = p_world_point - d.xipos[target.body_id]
            d.xfrc_applied[target.body_id, 0:3] += push.force_in_world
            d.xfrc_applied[target.body_id, 3:6] += np.cross(lever, push.force_in_world)
            total += push.force_in_world
        self._last_push = total

    def _index_truth(self) -> None:
        """Constant index arrays of the per-tick ground truth (:meth:`truth`)."""
        m, pm = self.model, self.pin_model
        body = m.geom_bodyid
        feet = [self._foot_bodies[side] for side in ("left", "right")]
        #: Per geom: 0 on the left foot, 1 on the right foot, -1 elsewhere.
        self._geom_foot = np.where(body == feet[0], 0, np.where(body == feet[1], 1, -1))
        allowed = {self._body_name(b) for b in feet} | set(self.options.fall.allowed_bodies)
        names = [self._body_name(b) for b in range(m.nbody)]
        self._geom_allowed_on_floor = np.array([names[b] in allowed for b in body], dtype=bool)
        self._geom_leg = self._leg_of_body[body]
        self._geom_foot_list: list[int] = self._geom_foot.tolist()
        self._geom_allowed_list: list[bool] = self._geom_allowed_on_floor.tolist()
        self._geom_leg_list: list[int] = self._geom_leg.tolist()
        self._sole_bodies = np.array(feet)
        self._sole_body_list: list[int] = [int(b) for b in feet]
        # The sole frames in their MuJoCo bodies (a body's frame is its URDF link's,
        # Pinocchio's joint frame).
        self._T_body_sole = np.stack(
            [pm.frames[pm.getFrameId(FOOT_FRAMES[s])].placement.homogeneous for s in FOOT_FRAMES]
        )
        self._T_body_sole_rotation = np.ascontiguousarray(self._T_body_sole[:, :3, :])
        self._contact_cache: tuple[int, _ContactTruth] | None = None
        # MuJoCo's warning counters, a view of ``self.data`` (``d.warning.number``
        # builds one per access): rebuilt when ``self.data`` is another object.
        self._warnings_of: Any = None
        self._warning_number = np.zeros(0, dtype=np.int32)
        self._wrench = np.zeros(6)  # mj_contactForce's output
        self._leg_distance = math.nan
        self._leg_distance_age = 0

    def _contact_truth(self) -> _ContactTruth:
        """What the last step's contacts say (computed once a step, from MuJoCo's arrays)."""
        cached = self._contact_cache
        if cached is not None and cached[0] == self._steps:
            return cached[1]
        contact, n = self.data.contact, self.data.ncon  # one access: each builds a view
        # A few to a few tens of contacts: classified and summed in Python (numpy's
        # per-call overhead exceeds the work).
        floor, foot_of, allowed, leg_of = (
            self._floor_geom,
            self._geom_foot_list,
            self._geom_allowed_list,
            self._geom_leg_list,
        )
        rows: tuple[list[int], list[int]] = ([], [])
        signs: tuple[list[float], list[float]] = ([], [])
        robot_rows: list[int] = []
        non_foot = leg_contact = False
        for i, (g1, g2) in enumerate(contact.geom[:n].tolist()):
            if g1 == floor:  # the force acts on geom2, the foot: as is
                other, sign = g2, 1.0
            elif g2 == floor:  # the foot is geom1: flipped
                other, sign = g1, -1.0
            else:
                robot_rows.append(i)
                leg_contact = leg_contact or leg_of[g1] * leg_of[g2] == 2  # 1: left, 2: right
                continue
            side = foot_of[other]
            if side >= 0:
                rows[side].append(i)
                signs[side].append(sign)
            elif not allowed[other]:
                non_foot = True
        # Each foot's force and fz-weighted contact points, summed in floats: per
        # contact one C call (mj_contactForce: the force in the contact frame,
        # whose rows are the normal, geom1 -> geom2, and the tangents) and the
        # frame's transpose applied.
        contact_force, m, d, wrench = self._mj.mj_contactForce, self.model, self.data, self._wrench
        forces: list[tuple[float, float, float]] = []
        cops: list[tuple[float, float, float]] = []
        if rows[0] or rows[1]:
            frames, points = contact.frame[:n].tolist(), contact.pos[:n].tolist()
        for side in (0, 1):
            fx = fy = fz = mx = my = mz = 0.0
            for i, sign in zip(rows[side], signs[side], strict=True):
                contact_force(m, d, i, wrench)
                l0, l1, l2 = wrench[:3].tolist()
                r = frames[i]
                f_z = sign * (r[2] * l0 + r[5] * l1 + r[8] * l2)
                fx += sign * (r[0] * l0 + r[3] * l1 + r[6] * l2)
                fy += sign * (r[1] * l0 + r[4] * l1 + r[7] * l2)
                fz += f_z
                px, py, pz = points[i]
                mx += f_z * px
                my += f_z * py
                mz += f_z * pz
            forces.append((fx, fy, fz))
            cops.append((mx / fz, my / fz, mz / fz) if fz > 1e-9 else _NAN_3)
        penetration = 0.0
        if robot_rows:
            penetration = max(0.0, -float(np.min(contact.dist[:n][robot_rows])))
        truth = _ContactTruth(
            np.array(forces),
            np.array(cops),
            np.array([len(rows[0]), len(rows[1])]),
            non_foot,
            penetration,
            leg_contact,
        )
        self._contact_cache = (self._steps, truth)
        return truth

    # ------------------------------------------------------------ ground truth
    def _body_name(self, body_id: int) -> str:
        return str(self.model.body(body_id).name)

    def bodies_touching_floor(self) -> tuple[str, ...]:
        """Names of the bodies touching the floor now (sorted)."""
        d, m = self.data, self.model
        geom = d.contact.geom[: d.ncon]  # one access: each builds a view
        on_floor = geom == self._floor_geom
        other = np.where(on_floor[:, 0], geom[:, 1], geom[:, 0])[np.any(on_floor, axis=1)]
        return tuple(sorted(self._body_name(int(b)) for b in np.unique(m.geom_bodyid[other])))

    def self_contacts(self) -> tuple[tuple[tuple[str, str], ...], float, bool]:
        """Robot-robot contacts now: body name pairs, deepest penetration [m], leg-leg or not."""
        contact, n = self.data.contact, self.data.ncon  # one access: each builds a view
        geom = contact.geom[:n]
        pairs = self._self_contact_body_pairs(geom)
        if not pairs:
            return (), 0.0, False
        robot = np.all(geom != self._floor_geom, axis=1)
        penetration = max(0.0, -float(np.min(contact.dist[:n][robot])))
        legs = self._leg_of_body
        leg_contact = any({int(legs[a]), int(legs[b])} == {1, 2} for a, b in pairs)
        names = tuple(tuple(sorted((self._body_name(a), self._body_name(b)))) for a, b in pairs)
        return names, penetration, leg_contact  # type: ignore[return-value]

    def min_leg_distance(self, max_distance: float = 1.0) -> float:
        """Smallest distance between a left-leg and a right-leg collision geom [m].

        Negative when they penetrate; ``max_distance`` when all are farther. Pairs
        are tried in the order of a lower bound (bounding spheres), and the search
        stops once that bound exceeds the best distance found (the closest pair of
        the previous call goes first, as a cut-off). Uses the geom poses of the last
        kinematics pass (:meth:`ground_truth` updates them).
        """
        mujoco, m, d = self._mj, self.model, self.data
        if self._leg_pairs.size == 0:
            return math.nan
        a, b = self._leg_pairs[:, 0], self._leg_pairs[:, 1]
        lower = (
            np.linalg.norm(d.geom_xpos[a] - d.geom_xpos[b], axis=1)
            - m.geom_rbound[a]
            - m.geom_rbound[b]
        )
        fromto = np.zeros(6)
        # The closest pair changes slowly: its distance first gives a tight cut-off.
        last = self._closest_leg_pair
        best = float(mujoco.mj_geomDistance(m, d, int(a[last]), int(b[last]), max_distance, fromto))
        for k in np.argsort(lower):
            if lower[k] >= best:
                break
            if k == last:
                continue
            dist = float(mujoco.mj_geomDistance(m, d, int(a[k]), int(b[k]), best, fromto))
            if dist < best:
                best, self._closest_leg_pair = dist, int(k)
        return best

    def foot_contacts(self) -> dict[str, FootContact]:
        """Contact force and CoP of each foot, from MuJoCo's contact solver."""
        mujoco, d, m = self._mj, self.data, self.model
        contact, n = d.contact, d.ncon  # one access: each builds a view
        geom = contact.geom[:n]
        frame, pos = contact.frame[:n], contact.pos[:n]
        floor_first = geom[:, 0] == self._floor_geom
        on_floor = floor_first | (geom[:, 1] == self._floor_geom)
        body = m.geom_bodyid[np.where(floor_first, geom[:, 1], geom[:, 0])]
        wrench = np.zeros(6)
        out = {}
        for side, foot in self._foot_bodies.items():
            idx = np.flatnonzero(on_floor & (body == foot))
            local = np.empty((idx.size, 3))
            for row, i in enumerate(idx):
                mujoco.mj_contactForce(m, d, int(i), wrench)
                local[row] = wrench[:3]
            # Rows of the contact frame: normal (geom1 -> geom2), tangents. The
            # force acts on geom2; flip it when the foot is geom1.
            frames = frame[idx].reshape(-1, 3, 3)
            f_world = np.einsum("kji,kj->ki", frames, local)
            f_world[~floor_first[idx]] *= -1.0
            force = f_world.sum(axis=0)
            fz = force[2]
            cop = (f_world[:, 2:3] * pos[idx]).sum(axis=0) / fz if fz > 1e-9 else np.full(3, np.nan)
            out[side] = FootContact(force, cop, int(idx.size))
        return out

    def ground_truth(self) -> GroundTruth:
        """Push, contacts, CoM, base and leg distance at the current state.

        Runs MuJoCo's kinematics and CoM passes (``mj_kinematics``,
        ``mj_comPos``, ``mj_comVel``, ``mj_subtreeVel``) on the current state:
        ``mj_step`` leaves them at the state before its integration.
        """
        mujoco, m, d = self._mj, self.model, self.data
        feet = self.foot_contacts()
        touching = self.bodies_touching_floor()
        pairs, penetration, leg_contact = self.self_contacts()
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_subtreeVel(m, d)
        R_world_base = d.xmat[self._base_body].reshape(3, 3)
        return GroundTruth(
            t=self.t,
            push_force_in_world=self._last_push.copy(),
            feet=feet,
            bodies_touching_floor=touching,
            p_world_com=d.subtree_com[0].copy(),
            v_world_com=d.subtree_linvel[0].copy(),
            base_height=float(d.xpos[self._base_body, 2]),
            base_tilt=float(np.arccos(np.clip(R_world_base[2, 2], -1.0, 1.0))),
            self_contacts=pairs,
            self_penetration_max_m=penetration,
            leg_contact=leg_contact,
            min_leg_distance_m=self.min_leg_distance(),
        )

    # -------------------------------------------------- joint-level plant surface
    def apply(self, command: JointCommand) -> None:
        """One step with the torques of ``command`` (the run loop's plant interface)."""
        if command.tau is None:
            raise InvalidParameterError(
                "command.tau", None, "the MuJoCo plant needs torques (a dynamics-mode controller)"
            )
        tau = command.tau
        # The controller's torques: the full check only when the cheap one fails.
        if not (
            isinstance(tau, np.ndarray)
            and tau.shape == (self._nu,)
            and tau.dtype == np.float64
            and math.isfinite(float(tau.sum()))
        ):
            tau = finite_array("command.tau", tau, (self.nu,))
        self._step(tau)

    def truth(self) -> PlantTruth:
        """The ground truth after the last step, in the form the run loop records.

        Computed once a tick from MuJoCo's arrays: the contacts (forces, CoPs,
        non-foot and self contacts) of the last step, the CoM, base and sole
        frames of the current state (``mj_kinematics``, ``mj_comPos``,
        ``mj_comVel``, ``mj_subtreeVel``: ``mj_step`` leaves them at the state
        before its integration), the legs' distance as
        :attr:`MujocoPlantOptions.leg_distance_period` says.
        """
        mujoco, m, d = self._mj, self.model, self.data
        contacts = self._contact_truth()
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_subtreeVel(m, d)
        left, right = self._sole_body_list
        xmat, xpos = d.xmat, d.xpos  # one access each: each builds a view
        R = np.empty((2, 9))
        R[0], R[1] = xmat[left], xmat[right]
        soles = R.reshape(2, 3, 3) @ self._T_body_sole_rotation  # (2, 3, 4)
        soles[0, :, 3] += xpos[left]
        soles[1, :, 3] += xpos[right]
        T_world_soles = np.empty((2, 4, 4))
        T_world_soles[:, :3, :] = soles
        T_world_soles[:, 3, :] = _HOMOGENEOUS_ROW
        force, cop = contacts.foot_force_in_world, contacts.cop_in_world
        # The ZMP of the loaded feet (finite CoP, fz > 0), in floats: two feet.
        (fz_l, fz_r), ((x_l, y_l), (x_r, y_r)) = force[:, 2].tolist(), cop[:, :2].tolist()
        w_l = fz_l if fz_l > 0.0 and math.isfinite(x_l) else 0.0
        w_r = fz_r if fz_r > 0.0 and math.isfinite(x_r) else 0.0
        total = w_l + w_r
        if total > 0.0:
            zmp = np.array(
                [
                    ((w_l * x_l if w_l else 0.0) + (w_r * x_r if w_r else 0.0)) / total,
                    ((w_l * y_l if w_l else 0.0) + (w_r * y_r if w_r else 0.0)) / total,
                ]
            )
        else:
            zmp = np.full(2, np.nan)
        base = self._base_body
        # Every field given, from MuJoCo's arrays: built without the frozen
        # dataclass's per-field __setattr__ (PlantTruth has no checks to skip).
        return unchecked(
            PlantTruth,
            t=float(d.time),
            p_world_com=d.subtree_com[0].copy(),
            v_world_com=d.subtree_linvel[0].copy(),
            push_force_in_world=self._last_push.copy(),
            feet_in_contact=contacts.n_points > 0,
            T_world_soles=T_world_soles,
            foot_force_in_world=force,
            cop_in_world=cop,
            p_world_zmp=zmp,
            non_foot_contact=contacts.non_foot_contact,
            base_height=float(xpos[base, 2]),
            base_tilt=math.acos(min(1.0, max(-1.0, float(xmat[base, 8])))),
            min_leg_distance=self._sampled_leg_distance(contacts.leg_contact),
            self_penetration=contacts.self_penetration,
            leg_contact=contacts.leg_contact,
        )

    def _sampled_leg_distance(self, leg_contact: bool) -> float:
        """:meth:`min_leg_distance`, recomputed as the options' leg-distance sampling says."""
        options = self.options
        last = self._leg_distance
        self._leg_distance_age += 1
        if (
            leg_contact
            or not last >= options.leg_distance_near  # NaN (first tick) included
            or self._leg_distance_age >= options.leg_distance_period
        ):
            self._leg_distance = self.min_leg_distance()
            self._leg_distance_age = 0
        return self._leg_distance

    @property
    def fall(self) -> FallStatus:
        """The fall status, updated after every step."""
        return self._fall

    def _update_fall(self, t: float) -> None:
        if self._fall.fallen:
            return
        d = self.data
        if d is not self._warnings_of:
            self._warnings_of, self._warning_number = d, d.warning.number
        bad = self._warning_number[self._badqacc] > 0
        qvel = d.qvel
        # A finite sum means every term is finite; only an inf/NaN sum (or an
        # overflow) needs the element-wise check.
        if bad or not (math.isfinite(qvel.sum()) or np.isfinite(qvel).all()):
            # MuJoCo resets the state (and its clock) when the accelerations blow up.
            self._fall = FallStatus(True, t, "simulation diverged (MuJoCo reset the state)")
            return
        criteria = self.options.fall
        base_z = float(d.qpos[self._free_qadr + 2])
        threshold = criteria.base_height_ratio * self._initial_base_height
        if base_z < threshold:
            self._fall = FallStatus(True, t, f"base at {base_z:.3f} m, below {threshold:.3f} m")
            return
        if not self._contact_truth().non_foot_contact:
            return
        allowed = {self._body_name(b) for b in self._foot_bodies.values()}
        allowed.update(criteria.allowed_bodies)
        others = [b for b in self.bodies_touching_floor() if b not in allowed]
        if others:
            self._fall = FallStatus(True, t, f"{', '.join(others)} touches the floor")
