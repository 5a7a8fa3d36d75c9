"""Whole-body inverse dynamics: the CoM command mapped to joint torques with PlaCo.

One PlaCo ``DynamicsSolver`` QP per tick over ``x = [qdd, f_1, f_2, ...]``:

- equations of motion, ``M qdd + b = S^T tau + sum_i J_i^T f_i`` with zero
  floating-base torque;
- a planar unilateral contact per stance foot: ``f_z >= 0``, the CoP inside the
  (scaled) sole rectangle, a friction pyramid (PlaCo's ``add_planar_contact``),
  with a dominant task holding the sole where it touched down. PlaCo does not
  bound the contact's yaw moment: a weight on the moments keeps the QP from
  planning one the sole cannot hold, and a solution that still asks a sole for
  more is solved again (``_bound_yaw_moments``);
- the CoM: horizontal acceleration equal to the CoM controller's command
  ``a = nu - d_hat`` (kp = kd = 0 on x-y, the command as target acceleration,
  so no second PD acts on top of the SFC), height with its own PD. A command
  whose LIPM ZMP ``c - a / omega^2`` lies outside the support polygon is first
  saturated to its edge (``clip_to_support``); inside, it passes unchanged;
- the swing foot, the trunk orientation and the posture as soft PD tasks;
- torque limits, joint position limits (a braking constraint) and joint
  velocity limits on the next tick's velocity, ``|v + qdd dt| <= v_max``, as
  constraints. When PlaCo's braking rows make the QP infeasible (a joint beyond
  its braking envelope), it is solved again with the rows relaxed to the
  joints' braking decelerations (consistent by construction), then with softer
  braking.

A QP without a solution is diagnosed: each constraint group is relaxed alone
and the problem solved again; the first group whose relaxation makes it
feasible names the failure (:class:`~udewalk.errors.QpInfeasibleError`).

When the contacts cannot produce the commanded CoM acceleration (CoP at the
sole edge, friction, torque limits) the QP returns the closest feasible one.
The CoM acceleration it actually produced,

.. math::

    \\ddot c = J_{com} \\ddot q + \\dot J_{com} \\dot q,

is reported to the controller (``ComController.report_applied``) so the UDE
estimate does not wind up. It is exactly what the QP's torques give a rigid
robot with both soles welded (Pinocchio's constraint dynamics agree to 1e-7 on
Talos). The UDE's estimate ``m d_hat`` of a steady push ``F`` nevertheless
reads more than ``F`` (Talos, 30 N lateral on the pelvis: 31.6 N): at fixed
joint torques a force on one body also changes the contact forces, so it moves
the CoM like 32.0 N on the CoM in rigid dynamics (32.9 N when it acts at the
CoM point of the pelvis), 31.3 N with MuJoCo's soft contacts. The UDE rejects
that equivalent disturbance (the CoM stays within microns); reading ``F``
itself from it would need the push point.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from udewalk._records import unchecked
from udewalk._validation import finite_array, non_negative, positive
from udewalk.control import ComCommand, ComController
from udewalk.errors import InvalidParameterError, QpInfeasibleError, RobotSpecError
from udewalk.planning.support_polygon import SoleRectangles, SupportPolygon
from udewalk.wholebody.contact_wrench import yaw_moment_excess

#: Which feet carry the robot: both, or only the named one.
Support = Literal["double", "left", "right"]
SUPPORTS: tuple[str, ...] = ("double", "left", "right")
_SIDES = ("left", "right")
_ZERO3 = np.zeros(3)
_ZERO3.setflags(write=False)
#: Gravity acceleration [m/s^2] of the ZMP saturation (PlaCo's and MuJoCo's default).
GRAVITY = 9.81
#: Constraint groups of the QP, in the order a failure diagnosis relaxes them.
#: The limits that demand an acceleration come before the torque limits that may
#: not deliver it: a joint braking toward its limit names the limit.
CONSTRAINT_GROUPS: tuple[str, ...] = (
    "joint_position",
    "joint_velocity",
    "cop",
    "friction",
    "contact_wrench",
    "torque",
)
#: Braking scales tried, in order, when the QP is infeasible with the joints'
#: braking decelerations (several joints braked at once may need more torque
#: than each one's ``tau_max / M_jj`` leaves).
BRAKING_FALLBACK: tuple[float, ...] = (0.25, 0.0625, 0.015625)
#: Relaxed CoP rectangle [m] and friction coefficient of the diagnosis.
_RELAXED_SOLE, _RELAXED_MU = 1e3, 1e6


def _checked_vector(name: str, value: ArrayLike, n: int) -> NDArray[np.float64]:
    """``finite_array(name, value, (n,))``, cheaper for a float vector (a tick's ``q``, ``v``).

    A finite sum means every entry is finite; anything else (another type,
    shape or dtype, a NaN, an inf or an overflowing sum) takes the full check.
    """
    if (
        type(value) is np.ndarray
        and value.dtype == np.float64
        and value.shape == (n,)
        and math.isfinite(value.sum())
    ):
        return value
    return finite_array(name, value, (n,))


#: Yaw moment beyond a sole's bound that makes the QP solve again, as a fraction of
#: the sole's largest yaw moment under the robot's weight, ``mu (X + Y) m g``.
YAW_MOMENT_TOLERANCE = 1e-3
#: A stance sole carrying less than this fraction of the robot's weight counts as
#: unloaded: only those are re-solved (see ``_bound_yaw_moments``).
UNLOADED_FRACTION = 0.1
#: Factor on an offending sole's moment weight in that second solve.
YAW_MOMENT_REWEIGHT = 1e4


def yaw_holding_cop_scale(
    wrench: NDArray[np.float64], half_length: float, half_width: float, mu: float
) -> float:
    r"""The fraction ``s`` of a sole rectangle (half-extents ``X``, ``Y``) within which
    any CoP leaves the sole able to transmit ``wrench``'s yaw moment and tangential
    force (friction ``mu``).

    With the CoP in the ``s``-scaled rectangle, ``|tau_x| <= s Y f_z`` and
    ``|tau_y| <= s X f_z``, so the rectangle's contact wrench cone
    (:func:`~udewalk.wholebody.contact_wrench.yaw_moment_bounds`) holds at least

    .. math::

        |\tau_z| \le \mu (1 - s) (X + Y) f_z - Y |f_x| - X |f_y|,

    which gives

    .. math::

        s = 1 - \frac{|\tau_z| + Y |f_x| + X |f_y|}{\mu (X + Y) f_z}.

    A sole whose CoP sits at a corner can transmit almost no yaw moment: asked for
    one, it pivots about that corner. Returns ``-inf`` for ``f_z <= 0``.
    """
    fx, fy, fz, _, _, tz = (float(x) for x in wrench[:6])
    if fz <= 0.0:
        return -math.inf
    X, Y = half_length, half_width
    return 1.0 - (abs(tz) + Y * abs(fx) + X * abs(fy)) / (mu * (X + Y) * fz)


def _stance_sides(support: str) -> tuple[str, ...]:
    return _SIDES if support == "double" else (support,)


def _leg_joints(model: pin.Model) -> set[str]:
    """Names of the joints between the free flyer and the sole frames."""
    legs: set[str] = set()
    for frame in ("left_foot", "right_foot"):
        if not model.existFrame(frame):
            raise RobotSpecError(f"the model has no {frame!r} frame")
        j = model.frames[model.getFrameId(frame)].parentJoint
        while j > 1:  # 0 is the universe, 1 the free flyer
            legs.add(model.names[j])
            j = model.parents[j]
    return legs


def joint_braking_decelerations(
    model: pin.Model,
    posture: ArrayLike,
    ratio: float = 1.0,
    dt: float = 1e-3,
    overshoot: float = 2e-3,
) -> NDArray[np.float64]:
    """Braking deceleration of each joint [rad/s^2], order of ``v[6:]``.

    .. math::

        a_j = \\min\\left(r \\, \\tau_{max,j} / M_{jj}(q), \\; 2 \\delta / dt^2\\right)

    with ``M_jj`` the diagonal of the joint-space inertia matrix at ``posture``:
    the composite inertia of everything beyond joint ``j`` about its axis, which
    its effort limit accelerates at most at ``tau_max / M_jj`` (the rest of the
    body still). On Talos this is 18 rad/s^2 (shoulder roll) to thousands
    (wrists, grippers), median 250.

    The cap comes from the discrete constraint: PlaCo bounds the next velocity
    by ``sqrt(2 a d)``, so one tick may still carry the joint past its limit by
    up to ``a dt^2 / 2`` (``d = a dt^2 / 2``); ``2 delta / dt^2`` keeps that below
    ``delta`` (4000 rad/s^2 at 1 ms for 2 mrad). Uncapped, a light link (G1's
    ankle roll, 9e4 rad/s^2: the foot alone) may pass its limit by 45 mrad in a
    tick. Capped too low, the constraint fights what light links do in free
    motion: at 1000 rad/s^2 it throws G1's unloaded foot, which flaps at
    30 rad/s under a lateral push, back at 1e4 rad/s^2, and G1's largest 0.1 s
    lateral push drops from ~134 N to ~80 N.

    Args:
        model: Pinocchio model with a free-flyer root and 1-DoF joints.
        posture: Configuration [SI], shape (nq,).
        ratio: Fraction ``r`` of the torque-limited acceleration (> 0).
        dt: Control period [s].
        overshoot: Largest one-tick overshoot ``delta`` of a limit [rad].
    """
    q = finite_array("posture", posture, (model.nq,))
    M = pin.crba(model, model.createData(), q)
    inertia = np.diag(M)[6:]
    cap = 2.0 * positive("overshoot", overshoot) / positive("dt", dt) ** 2
    torque_limited = positive("ratio", ratio) * model.effortLimit[6:] / inertia
    return np.asarray(np.minimum(torque_limited, cap), dtype=float)


def torso_joints(model: pin.Model) -> set[str]:
    """Names of the joints, off the legs, that carry more than one limb (waist, torso).

    A joint whose subtree holds several leaves of the kinematic tree (both arms,
    the head) moves the whole upper body: Talos' ``torso_*``, G1's ``waist_*``.
    """
    legs = _leg_joints(model)
    children: dict[int, list[int]] = {j: [] for j in range(model.njoints)}
    for j in range(2, model.njoints):
        children[model.parents[j]].append(j)

    def leaves(j: int) -> int:
        return 1 if not children[j] else sum(leaves(c) for c in children[j])

    return {
        model.names[j]
        for j in range(2, model.njoints)
        if model.names[j] not in legs and leaves(j) > 1
    }


@dataclass(frozen=True)
class WholeBodyReference:
    """What the whole-body layer tracks at one tick (from a standing or walking plan).

    Attributes:
        p_world_com: Reference CoM position [m], shape (3,).
        v_world_com: Reference CoM velocity [m/s], shape (3,).
        a_world_com: Reference CoM acceleration [m/s^2], shape (3,).
        support: Stance feet: ``"double"``, ``"left"`` or ``"right"``.
        T_world_left_foot: Target pose of the left sole, shape (4, 4).
        T_world_right_foot: Target pose of the right sole, shape (4, 4).
        v_world_left_foot: Target linear velocity of the left sole [m/s], shape (3,).
        v_world_right_foot: Target linear velocity of the right sole [m/s], shape (3,).
        R_world_trunk: Target trunk orientation, shape (3, 3).
    """

    p_world_com: NDArray[np.float64]
    T_world_left_foot: NDArray[np.float64]
    T_world_right_foot: NDArray[np.float64]
    v_world_com: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    a_world_com: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    support: Support = "double"
    v_world_left_foot: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    v_world_right_foot: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    R_world_trunk: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        for name, shape in (
            ("p_world_com", (3,)),
            ("v_world_com", (3,)),
            ("a_world_com", (3,)),
            ("T_world_left_foot", (4, 4)),
            ("T_world_right_foot", (4, 4)),
            ("v_world_left_foot", (3,)),
            ("v_world_right_foot", (3,)),
            ("R_world_trunk", (3, 3)),
        ):
            object.__setattr__(self, name, finite_array(name, getattr(self, name), shape))
        if self.support not in SUPPORTS:
            raise InvalidParameterError("support", self.support, f"must be one of {SUPPORTS}")

    def T_world_foot(self, side: str) -> NDArray[np.float64]:
        """Target pose of the ``side`` sole."""
        return self.T_world_left_foot if side == "left" else self.T_world_right_foot

    def v_world_foot(self, side: str) -> NDArray[np.float64]:
        """Target linear velocity of the ``side`` sole [m/s]."""
        return self.v_world_left_foot if side == "left" else self.v_world_right_foot


@dataclass(frozen=True)
class InverseDynamicsGains:
    """Gains and weights of the whole-body QP.

    PlaCo's tasks are PD-driven accelerations ``kp e + kd de + dd_target``; a
    ``kd`` below zero means critically damped (``2 sqrt(kp)``).

    Attributes:
        com_height_kp: CoM height stiffness [1/s^2].
        com_height_kd: CoM height damping [1/s].
        com_weight: Weight of the CoM task (soft, so the QP stays feasible at
            the contact limits). It must dominate the posture and trunk tasks:
            any shortfall they cause is reported as "achieved" and so hidden
            from the UDE, leaving a steady CoM offset.
        trunk_kp: Trunk orientation stiffness [1/s^2].
        trunk_weight: Weight of the trunk orientation task.
        posture_kp: Joint posture stiffness [1/s^2].
        posture_weight: Weight of the posture task of the leg joints.
        torso_posture_weight: Weight of the posture task of the torso joints
            (those off the legs that carry several limbs: Talos' ``torso_*``,
            G1's ``waist_*``).
        torso_posture_kp: Stiffness of the torso posture [1/s^2]. Nothing in
            the QP bounds the centroidal angular momentum, so the torso serves
            as a reaction wheel that shifts the effective CoP. Standing, that is
            part of push recovery (Talos' largest 0.1 s lateral push: ~460 N
            with 100, ~310 N with 400). Walking, the demand comes back every
            single support and accumulates: on G1 (5 cm wide soles, CoP at the
            sole edge in every single support) the waist roll at 100 swings
            0.23, 0.51, then 0.52 rad (its limit) in the first three steps and
            stays past it for 172 ticks (without joint limits and on MuJoCo's
            default 20 ms contact, the robot falls at t = 5.1 s); at 400 it
            stays within 0.13 rad (see
            :data:`udewalk.walking.WALKING_GAINS`).
        upper_body_posture_weight: Weight of the posture task of the other
            joints (arms, head). A little above the legs' so a walk does
            not drift Talos' head into its limits (at 1e-2 it does); much
            higher (0.1 or more) takes away the arm motion that lateral push
            recovery needs (Talos' largest 0.1 s lateral push drops from ~450 N
            to ~300 N).
        foot_kp: Stiffness of the stance-foot tasks [1/s^2], toward the pose the
            sole had when it became a stance foot (not the planned one: a target
            the real foot cannot reach, e.g. 1 mm above where it rests in
            MuJoCo's soft floor, makes the QP predict a motion that does not
            happen). Zero only keeps the sole's acceleration at zero, so a sole
            that starts to tilt is never brought back flat.
        swing_kp: Stiffness of the swing-foot task [1/s^2].
        swing_weight: Weight of the swing-foot task.
        foot_weight: Weight of the stance-foot tasks (``0`` makes them hard
            constraints; soft but dominant keeps the QP feasible when the state
            contradicts the contact model, e.g. a sole starting to tip).
        tangential_weight: Weight of the tangential contact forces, per unit
            ``(f_t / (m g))^2``: a small cost that keeps the QP from choosing
            arbitrary internal (squeezing) forces between the feet.
        moment_weight: Weight of the contact moments, per unit
            ``(m / (m g l / 2))^2`` with ``l`` the sole length. PlaCo's planar
            contact bounds the CoP but not the yaw moment; unweighted, the QP
            may plan a yaw moment the sole cannot hold.
        friction: Friction coefficient of the contact model.
        cop_scale: Fraction of the sole rectangle the CoP may use: the planned
            CoP stays ``(1 - cop_scale)`` of the half-extent inside the edge, so
            the real foot keeps some margin before it tips.
        torque_cost: Weight of the torque regularization.
        clip_to_support: Saturate the commanded horizontal CoM acceleration so
            its LIPM ZMP, ``c - a / omega^2``, stays in the (scaled) support
            polygon before it reaches the QP. Unsaturated commands pass
            unchanged. Without it, a command the contacts cannot produce makes
            the soft CoM task buy CoM acceleration from light links (arms) at
            thousands of rad/s^2, which blows up the simulation.
        joint_limits: Keep the joints inside their URDF position limits with
            PlaCo's braking constraint ``qd + dt qdd <= sqrt(2 d a)`` (``d`` the
            distance to the limit, ``a`` the joint's braking deceleration); a
            joint past a limit is accelerated back at ``a``. When these rows
            make the QP infeasible (a joint the plant carried beyond its braking
            envelope, asked for more than ``a``; rows of one joint that
            contradict each other or the velocity bound), it is solved again
            with rows consistent by construction, then with softer braking
            (``InverseDynamicsController._solve_relaxed``).
        joint_limit_braking: The braking deceleration ``a`` of each joint as a
            fraction of what its effort limit gives the inertia it moves,
            ``tau_max / M_jj`` at the posture (:func:`joint_braking_decelerations`).
            PlaCo's default, 1 rad/s^2 for every joint, caps a walking knee at
            ``sqrt(2 d)`` rad/s (the small humanoid's QP fails within 1.2 s);
            one value for all joints is either too low for the legs or more
            than the arms can brake (Talos' shoulder roll: 18 rad/s^2, so the
            QP turns infeasible in push recovery).
        joint_limit_overshoot: Largest one-tick overshoot of a joint limit the
            discrete braking constraint may allow [rad]; it caps the braking
            deceleration at ``2 overshoot / dt^2``.
        velocity_limits: Keep the next tick's joint velocities inside the URDF
            velocity limits, ``-v_max <= v + dt qdd <= v_max`` (PlaCo's velocity
            limits). A joint the plant carried past its limit is brought back
            within one tick, as far as the torque limits allow.
        yaw_moment_bound: Hold a stance sole's yaw moment within what its
            rectangle and friction can transmit
            (:func:`~udewalk.wholebody.contact_wrench.yaw_moment_bounds`): a
            solution that asks more is solved again, an unloaded sole's moments
            weighted :data:`YAW_MOMENT_REWEIGHT` times more, a loaded sole's CoP
            held to the part of the sole that can transmit the yaw moment
            (:func:`yaw_holding_cop_scale`) (PlaCo 0.10.2's planar contact has
            no yaw bound).
        yaw_cop_scale_min: The smallest fraction of the sole rectangle a loaded
            sole's CoP is held to for its yaw moment: a larger demand keeps this
            much of the ankle's torque and is left partly unmet. Chosen by
            measurement on Talos, no principle: at 0.5 a 225 N walking push away
            from the stance foot (stepping off) fell, the shrunk soles short of
            ankle torque; at 0.7 the 625 N backward standing push (stepping on)
            fell; at 0.8 the 325 N forward walking push (stepping off) fell, a
            sole pivoting 0.86 rad; at 0.6 all three recover.
    """

    com_height_kp: float = 400.0
    com_height_kd: float = 40.0
    com_weight: float = 1e4
    trunk_kp: float = 400.0
    trunk_weight: float = 10.0
    posture_kp: float = 100.0
    posture_weight: float = 1e-2
    upper_body_posture_weight: float = 0.03
    torso_posture_weight: float = 0.03
    torso_posture_kp: float = 100.0
    foot_kp: float = 100.0
    swing_kp: float = 1000.0
    swing_weight: float = 100.0
    foot_weight: float = 1e6
    tangential_weight: float = 1.0
    moment_weight: float = 100.0
    friction: float = 0.8
    cop_scale: float = 0.9
    torque_cost: float = 1e-3
    clip_to_support: bool = True
    joint_limits: bool = True
    joint_limit_braking: float = 1.0
    joint_limit_overshoot: float = 2e-3
    velocity_limits: bool = True
    yaw_moment_bound: bool = True
    yaw_cop_scale_min: float = 0.6

    def __post_init__(self) -> None:
        for name in (
            "com_height_kp",
            "com_height_kd",
            "trunk_kp",
            "posture_kp",
            "torso_posture_kp",
            "foot_kp",
            "swing_kp",
            "foot_weight",
            "tangential_weight",
            "moment_weight",
            "torque_cost",
        ):
            object.__setattr__(self, name, non_negative(name, getattr(self, name)))
        for name in (
            "com_weight",
            "trunk_weight",
            "posture_weight",
            "upper_body_posture_weight",
            "torso_posture_weight",
            "swing_weight",
            "friction",
            "joint_limit_braking",
            "joint_limit_overshoot",
        ):
            object.__setattr__(self, name, positive(name, getattr(self, name)))
        scale = positive("cop_scale", self.cop_scale)
        if scale > 1.0:
            raise InvalidParameterError("cop_scale", scale, "must be in (0, 1]")
        object.__setattr__(self, "cop_scale", scale)
        least = positive("yaw_cop_scale_min", self.yaw_cop_scale_min)
        if least > scale:
            raise InvalidParameterError(
                "yaw_cop_scale_min", least, f"must be in (0, cop_scale = {scale}]"
            )
        object.__setattr__(self, "yaw_cop_scale_min", least)


@dataclass(frozen=True)
class SoleRectangle:
    """The contact rectangle of a sole, centred on its frame.

    Attributes:
        length: Extent along the sole's x axis [m].
        width: Extent along the sole's y axis [m].
    """

    length: float
    width: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "length", positive("length", self.length))
        object.__setattr__(self, "width", positive("width", self.width))

    @classmethod
    def inside(cls, length: float, width: float, offset: ArrayLike = (0.0, 0.0)) -> SoleRectangle:
        """The largest rectangle centred on the sole frame inside an off-centre one.

        PlaCo's planar contact is centred on its frame; a sole rectangle whose
        centre is ``offset`` [m] from the frame is shrunk to stay inside.
        """
        o = np.abs(finite_array("offset", offset, (2,)))
        return cls(positive("length", length) - 2.0 * o[0], positive("width", width) - 2.0 * o[1])


@dataclass(frozen=True)
class WholeBodyCommand:
    """One tick of the whole-body controller.

    Attributes:
        success: Whether the QP was solved (if not, ``tau`` is zero).
        tau: Joint torques [N m], order of ``v[6:]`` of the robot's model.
        qdd: Generalized accelerations of the QP [SI], shape (nv,).
        com: The CoM controller's output (horizontal).
        p_world_com: Measured CoM [m], shape (3,).
        v_world_com: Measured CoM velocity [m/s], shape (3,).
        a_world_com_commanded: CoM acceleration asked of the QP [m/s^2], shape (3,):
            the controller's command, saturated to the support polygon when
            ``clip_to_support``, and the height PD.
        a_world_com_achieved: CoM acceleration the QP produced [m/s^2], shape (3,).
        clipped: Whether the horizontal command was saturated to the support.
        wrenches: Contact wrench of each stance foot in its sole frame
            ``(f, m)`` [N, N m], shape (6,).
        cop_in_world: CoP of each stance foot [m], shape (3,).
        solve_time: Wall time of this tick [s].
        limits_relaxed: PlaCo's joint-limit rows made the QP infeasible and it
            was solved with rows consistent by construction
            (``InverseDynamicsController._solve_relaxed``).
        braking_scale: Fraction of the joints' braking decelerations the
            joint-limit and velocity rows asked for: 1, or less when the QP
            was infeasible with them and solved with softer braking.
        failure: When ``success`` is False, the diagnosed failure (its
            ``constraint_group`` and message); None otherwise.
    """

    success: bool
    tau: NDArray[np.float64]
    qdd: NDArray[np.float64]
    com: ComCommand
    p_world_com: NDArray[np.float64]
    v_world_com: NDArray[np.float64]
    a_world_com_commanded: NDArray[np.float64]
    a_world_com_achieved: NDArray[np.float64]
    clipped: bool
    wrenches: Mapping[str, NDArray[np.float64]]
    cop_in_world: Mapping[str, NDArray[np.float64]]
    solve_time: float
    failure: QpInfeasibleError | None = None
    limits_relaxed: bool = False
    braking_scale: float = 1.0


class InverseDynamicsController:
    """Balances a humanoid with a CoM controller and PlaCo's ``DynamicsSolver``.

    Call :meth:`step` every control period with the measured state and the
    reference; it returns the joint torques for the plant. A loop that runs
    its own CoM controller calls :meth:`solve` with the command instead.

    Args:
        placo_robot: PlaCo robot (``RobotWrapper`` or ``HumanoidRobot``) with the
            ``left_foot``, ``right_foot`` and ``trunk`` frames.
        model: Pinocchio model whose ``q``/``v`` order the measurements and
            torques use (joints are mapped to PlaCo's model by name).
        com_controller: Horizontal CoM controller (SFC or UDE+SFC) that :meth:`step`
            runs; None when the commands come from outside (:meth:`solve`).
        sole: Contact rectangle of the soles.
        posture: Joint configuration the posture task holds (order of ``model``),
            shape (nq,).
        gains: Gains and weights of the QP.
        dt: Control period [s].
        report_achieved: Report the achieved CoM acceleration to the CoM
            controller (anti-windup). False only to show the wind-up.
        raise_on_failure: Raise the diagnosed
            :class:`~udewalk.errors.QpInfeasibleError` when the QP fails; by
            default the failure is returned in ``WholeBodyCommand.failure``
            (with ``success`` False).
    """

    def __init__(
        self,
        placo_robot: Any,
        model: pin.Model,
        com_controller: ComController | None,
        sole: SoleRectangle,
        posture: ArrayLike,
        *,
        gains: InverseDynamicsGains | None = None,
        dt: float = 1e-3,
        report_achieved: bool = True,
        raise_on_failure: bool = False,
    ) -> None:
        import placo

        self.robot = placo_robot
        self.model = model
        self.com_controller = com_controller
        self.sole = sole
        self.gains = gains if gains is not None else InverseDynamicsGains()
        self.dt = positive("dt", dt)
        self.report_achieved = bool(report_achieved)
        self.raise_on_failure = bool(raise_on_failure)
        posture = finite_array("posture", posture, (model.nq,))
        self._map_joints()
        self._placo_nq, self._placo_nv = int(placo_robot.model.nq), int(placo_robot.model.nv)
        # Both models are read from one URDF: when they keep one joint order (every
        # shipped robot) the state is PlaCo's as measured and the maps are slices.
        self._same_layout = (
            np.array_equal(self._model_q_idx, np.arange(7, model.nq))
            and np.array_equal(self._placo_q_idx, self._model_q_idx)
            and np.array_equal(self._model_v_idx, np.arange(6, model.nv))
            and np.array_equal(self._placo_v_idx, self._model_v_idx)
        )
        #: PlaCo's joint coordinates in q and v (slices when the layouts agree).
        self._pq: slice | NDArray[np.intp] = (
            slice(7, model.nq) if self._same_layout else self._placo_q_idx
        )
        self._pv: slice | NDArray[np.intp] = (
            slice(6, model.nv) if self._same_layout else self._placo_v_idx
        )
        g = self.gains

        solver = placo.DynamicsSolver(placo_robot)
        solver.dt = self.dt
        solver.torque_cost = g.torque_cost
        solver.enable_torque_limits(True)
        solver.enable_joint_limits(g.joint_limits)
        self.velocity_limit = np.asarray(placo_robot.model.velocityLimit, dtype=float)[
            self._placo_v_idx
        ]
        if g.velocity_limits:
            bad = [
                n
                for n, lim in zip(self._joint_names, self.velocity_limit, strict=True)
                if not (math.isfinite(lim) and lim > 0.0)
            ]
            if bad:
                raise RobotSpecError(
                    f"joints {bad} have no velocity limit in the URDF (set velocity_limits=False)"
                )
        solver.enable_velocity_limits(g.velocity_limits)
        self.joint_braking = joint_braking_decelerations(
            model, posture, g.joint_limit_braking, self.dt, g.joint_limit_overshoot
        )
        if g.velocity_limits:
            # PlaCo demands qdd <= -a of a joint past its limit, and the velocity
            # limit qdd >= -(v_max + v) / dt: a <= v_max / (2 dt) keeps the two
            # compatible unless the joint already returns faster than v_max / 2.
            self.joint_braking = np.minimum(self.joint_braking, 0.5 * self.velocity_limit / self.dt)
        # PlaCo reads the velocity limits from its model at every solve: a view of
        # them is rewritten each tick (see _set_velocity_limits).
        self._placo_velocity_limit = placo_robot.model.velocityLimit
        self._placo_lower = np.asarray(placo_robot.model.lowerPositionLimit)[self._placo_q_idx]
        self._placo_upper = np.asarray(placo_robot.model.upperPositionLimit)[self._placo_q_idx]
        # Views of the limits PlaCo's braking rows read, rewritten around each
        # solve (see _set_position_limits); the copies above are the URDF's.
        self._placo_lower_limit = placo_robot.model.lowerPositionLimit
        self._placo_upper_limit = placo_robot.model.upperPositionLimit
        for name, qdd_safe in zip(self._joint_names, self.joint_braking, strict=True):
            solver.set_qdd_safe(name, qdd_safe)
        self.solver = solver

        # Horizontal CoM: the command is the target acceleration, no PD.
        self.com_xy_task = solver.add_com_task(np.zeros(3))
        self.com_xy_task.configure("com_xy", "soft", g.com_weight)
        self.com_xy_task.mask.set_axises("xy")
        self.com_xy_task.kp = 0.0
        self.com_xy_task.kd = 0.0
        self.com_z_task = solver.add_com_task(np.zeros(3))
        self.com_z_task.configure("com_z", "soft", g.com_weight)
        self.com_z_task.mask.set_axises("z")
        self.com_z_task.kp = g.com_height_kp
        self.com_z_task.kd = g.com_height_kd

        self.trunk_task = solver.add_orientation_task("trunk", np.eye(3))
        self.trunk_task.configure("trunk", "soft", g.trunk_weight)
        self.trunk_task.kp = g.trunk_kp
        self.trunk_task.kd = -1.0

        legs = _leg_joints(model)
        torso = torso_joints(model)
        targets = {
            name: float(posture[iq])
            for name, iq in zip(self._joint_names, self._model_q_idx, strict=True)
        }
        group_of = {n: "legs" if n in legs else "torso" if n in torso else "upper" for n in targets}
        self.posture_tasks = []
        for group, weight in (
            ("legs", g.posture_weight),
            ("torso", g.torso_posture_weight),
            ("upper", g.upper_body_posture_weight),
        ):
            joints = {n: a for n, a in targets.items() if group_of[n] == group}
            if not joints:
                continue
            task = solver.add_joints_task()
            task.set_joints(joints)
            task.configure(f"posture_{group}", "soft", weight)
            task.kp = g.torso_posture_kp if group == "torso" else g.posture_kp
            task.kd = -1.0
            self.posture_tasks.append(task)

        weight_force = GRAVITY * float(placo_robot.total_mass())  # m g [N]
        self.foot_tasks: dict[str, Any] = {}
        self.contacts: dict[str, Any] = {}
        for side in _SIDES:
            task = solver.add_frame_task(f"{side}_foot", np.eye(4))
            contact = solver.add_planar_contact(task)
            contact.length = g.cop_scale * sole.length
            contact.width = g.cop_scale * sole.width
            contact.mu = g.friction
            contact.weight_tangentials = g.tangential_weight / weight_force**2
            contact.weight_moments = g.moment_weight / (weight_force * sole.length / 2.0) ** 2
            self.foot_tasks[side] = task
            self.contacts[side] = contact
        half_sum = 0.5 * (sole.length + sole.width)  # X + Y [m]
        self._yaw_tolerance = YAW_MOMENT_TOLERANCE * g.friction * half_sum * weight_force
        self._unloaded_force = UNLOADED_FRACTION * weight_force  # [N]
        # The feet's position sub-tasks (PlaCo builds a wrapper at each position()).
        self._foot_positions = {side: task.position() for side, task in self.foot_tasks.items()}
        self._support: str | None = None
        # The held stance soles (read-only: replaced, never changed in place) and
        # their version, which keys what is derived from them: the support
        # polygon and the ground height.
        self._stance_targets: dict[str, NDArray[np.float64]] = {}
        self._stance_version = 0
        self._polygon: SupportPolygon | None = None
        self._polygon_key: tuple[Any, ...] | None = None
        self._rectangles: tuple[float, SoleRectangles] | None = None  # (cop_scale, rectangles)
        self._ground_z_key = -1
        self._ground_z = math.nan
        self._J_com = np.zeros((3, model.nv))
        self._rq = np.zeros(self._placo_nq)  # PlaCo's state of this tick (_load_state)
        #: Ticks whose QP was solved again to bound a sole's yaw moment.
        self.yaw_moment_resolves = 0
        self._rv = np.zeros(self._placo_nv)

    def _map_joints(self) -> None:
        pm, rm = self.model, self.robot.model
        if pm.nv != rm.nv or pm.nq != rm.nq:
            raise RobotSpecError(
                f"PlaCo's model (nq={rm.nq}, nv={rm.nv}) differs from the robot's"
                f" (nq={pm.nq}, nv={pm.nv})"
            )
        names, mq, mv, rq, rv = [], [], [], [], []
        for j in range(2, pm.njoints):
            name = pm.names[j]
            if not rm.existJointName(name):
                raise RobotSpecError(f"joint {name!r} is not in PlaCo's model")
            rj = rm.joints[rm.getJointId(name)]
            names.append(name)
            mq.append(pm.joints[j].idx_q)
            mv.append(pm.joints[j].idx_v)
            rq.append(rj.idx_q)
            rv.append(rj.idx_v)
        order = np.argsort(mv)
        self._joint_names = [names[i] for i in order]
        self._model_q_idx = np.asarray(mq)[order]
        self._model_v_idx = np.asarray(mv)[order]
        self._placo_q_idx = np.asarray(rq)[order]
        self._placo_v_idx = np.asarray(rv)[order]

    def _set_support(self, support: str) -> None:
        if support == self._support:
            return
        stance = _stance_sides(support)
        previous = _stance_sides(self._support) if self._support is not None else ()
        for side in _SIDES:
            in_stance = side in stance
            self.contacts[side].active = in_stance
            task = self.foot_tasks[side]
            if in_stance and side not in previous:
                # Hold a stance sole where it touched down, not where the plan put it.
                held = np.array(self.robot.get_T_world_frame(f"{side}_foot"))
                held.setflags(write=False)
                self._stance_targets[side] = held
            elif not in_stance:
                self._stance_targets.pop(side, None)
            if in_stance:
                weight = self.gains.foot_weight if self.gains.foot_weight > 0.0 else 1.0
                priority = "soft" if self.gains.foot_weight > 0.0 else "hard"
            else:
                weight, priority = self.gains.swing_weight, "soft"
            task.configure(f"{side}_foot", priority, weight, weight)
            kp = self.gains.foot_kp if in_stance else self.gains.swing_kp
            for sub in (task.position(), task.orientation()):
                sub.kp = kp
                sub.kd = -1.0
        self._support = support
        self._stance_version += 1

    def _support_polygon(self, sides: tuple[str, ...]) -> SupportPolygon:
        """Scaled hull of the stance soles where they are held (cached per support)."""
        key = (sides, self._stance_version)
        if self._polygon is None or self._polygon_key != key:
            # SupportPolygon.of_feet's vertices bit for bit, the rectangles checked once:
            # this runs on the tick a support changes (a recovery step's lift-off).
            scale = self.gains.cop_scale
            if self._rectangles is None or self._rectangles[0] != scale:
                length, width = scale * self.sole.length, scale * self.sole.width
                rectangles = SoleRectangles([length] * 2, [width] * 2, [(0.0, 0.0)] * 2)
                self._rectangles = (scale, rectangles)
            self._polygon = self._rectangles[1].of(
                [self._stance_targets[s] for s in sides], [0] * len(sides)
            )
            self._polygon_key = key
        return self._polygon

    def lipm_omega2(self, p_world_com: ArrayLike) -> float:
        """``omega^2 = g / h`` [1/s^2], ``h`` the CoM height above the held stance soles."""
        if self._ground_z_key != self._stance_version:
            heights = [float(T[2, 3]) for T in self._stance_targets.values()]
            # np.mean's value
            self._ground_z = heights[0] if len(heights) == 1 else sum(heights) / len(heights)
            self._ground_z_key = self._stance_version
        height = float(np.asarray(p_world_com, dtype=float)[2]) - self._ground_z
        return GRAVITY / max(height, 1e-3)

    def _clip_to_support(
        self, p_com: NDArray[np.float64], a_xy: NDArray[np.float64], reference: WholeBodyReference
    ) -> NDArray[np.float64]:
        sides = _stance_sides(reference.support)
        omega2 = self.lipm_omega2(p_com)
        zmp = p_com[:2] - a_xy / omega2
        polygon = self._support_polygon(sides)
        if polygon.contains(zmp):
            return a_xy
        return np.asarray(omega2 * (p_com[:2] - polygon.clamp(zmp)), dtype=float)

    def _load_state(
        self, q_in: ArrayLike, v_in: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Set PlaCo's state from ``(q, v)``; return the CoM and its velocity."""
        q = _checked_vector("q", q_in, self.model.nq)
        v = _checked_vector("v", v_in, self.model.nv)
        if self._same_layout:
            rq, rv = q.copy(), v.copy()
        else:
            rq = np.empty(self._placo_nq)
            rv = np.empty(self._placo_nv)
            rq[:7] = q[:7]
            rv[:6] = v[:6]
            rq[self._placo_q_idx] = q[self._model_q_idx]
            rv[self._placo_v_idx] = v[self._model_v_idx]
        robot = self.robot
        state = robot.state
        state.q = rq  # PlaCo copies them: rq, rv are this tick's state as PlaCo holds it
        state.qd = rv
        self._rq, self._rv = rq, rv
        robot.update_kinematics()
        self._J_com = np.asarray(robot.com_jacobian(), dtype=float)
        p_com = np.asarray(robot.com_world(), dtype=float)
        return p_com, self._J_com @ rv

    def step(self, q: ArrayLike, v: ArrayLike, reference: WholeBodyReference) -> WholeBodyCommand:
        """One control tick with the controller's own CoM controller: command, QP, torques.

        The achieved CoM acceleration is reported to the CoM controller (when
        ``report_achieved``).

        Args:
            q: Measured configuration (order of ``model``), shape (nq,).
            v: Measured velocity (order of ``model``), shape (nv,).
            reference: What to track this tick.
        """
        if self.com_controller is None:
            raise InvalidParameterError(
                "com_controller", None, "step() needs one; use solve() with an external command"
            )
        start = time.perf_counter()
        p_com, v_com = self._load_state(q, v)
        ref = reference
        com = self.com_controller.step(
            p_com[:2], v_com[:2], ref.p_world_com[:2], ref.v_world_com[:2], ref.a_world_com[:2]
        )
        command = self._solve_loaded(p_com, v_com, ref, com, start)
        if command.success and self.report_achieved:
            self.com_controller.report_applied(command.a_world_com_achieved[:2])
        return command

    def solve(
        self, q: ArrayLike, v: ArrayLike, reference: WholeBodyReference, com: ComCommand
    ) -> WholeBodyCommand:
        """One QP for a CoM command computed outside (e.g. by a walking loop).

        The caller reports ``a_world_com_achieved[:2]`` to its CoM controller.

        Args:
            q: Measured configuration (order of ``model``), shape (nq,).
            v: Measured velocity (order of ``model``), shape (nv,).
            reference: What to track this tick.
            com: The CoM controller's command for this tick.
        """
        start = time.perf_counter()
        p_com, v_com = self._load_state(q, v)
        return self._solve_loaded(p_com, v_com, reference, com, start)

    def _set_velocity_limits(
        self,
        rq: NDArray[np.float64],
        rv: NDArray[np.float64],
        braking: NDArray[np.float64] | None = None,
    ) -> None:
        """This tick's velocity bound of each joint (PlaCo order), so the QP stays feasible.

        .. math::

            \\bar v_j = \\max(v_{max,j}, \\; |v_j| - a_j dt)

        A joint the plant carried past ``v_max`` (an impact, a sole slapping
        flat) is braked back at its braking deceleration ``a_j`` rather than
        within one tick (PlaCo's ``|v + dt qdd| <= v_max`` would ask for
        ``(|v| - v_max) / dt``, thousands of rad/s^2, and the QP turns infeasible
        or whips the light links). A joint past a position limit, which PlaCo
        makes accelerate back at ``a_j``, may do so: ``|v_j| + a_j dt``.
        """
        v = np.abs(rv[self._pv])
        step = (self.joint_braking if braking is None else braking) * self.dt
        bound = np.maximum(self.velocity_limit, v - step)
        if self.gains.joint_limits:
            q = rq[self._pq]
            past = (q > self._placo_upper) | (q < self._placo_lower)
            if past.any():
                bound = np.where(past, np.maximum(bound, v + step), bound)
        self._placo_velocity_limit[self._pv] = bound

    def _set_position_limits(
        self,
        rq: NDArray[np.float64],
        rv: NDArray[np.float64],
        braking: NDArray[np.float64] | None = None,
    ) -> None:
        """This tick's position limits of PlaCo's braking rows, so they never conflict.

        PlaCo bounds the next velocity ``v' = v + qdd dt`` of a joint inside its
        range by ``v' <= sqrt(2 a d_u)`` and ``v' >= -sqrt(2 a d_l)`` (``d`` the
        distance to the limit, ``a`` the braking deceleration) and demands
        ``qdd <= -a`` (``>= a``) of a joint past its upper (lower) limit. A joint
        that approaches a limit faster than it can brake for it (the plant
        carried it past its braking envelope: a sole slapping flat, an impact)
        is asked for more than ``a``, and a joint past one limit that returns
        fast is outside the envelope of the other: the rows of one joint then
        contradict each other or the torque limits, and the QP is infeasible.
        Each row is therefore relaxed to what braking at ``a`` reaches, the
        distance PlaCo sees widened to

        .. math::

            d'_u = \\max\\left(d_u, \\; \\max(t_u, 0)^2 / (2 a)\\right),
            \\quad t_u = v - a\\,dt \\;(v + a\\,dt \\text{ past the lower limit})

        (mirrored for ``d_l``). Within its envelope a joint's rows are PlaCo's
        own; beyond it the joint brakes at ``a`` (the deceleration a joint past
        its limit gets), ``v' = v - a dt`` stays allowed, which the velocity
        bound (:meth:`_set_velocity_limits`) admits: the rows are consistent by
        construction.

        ``braking`` replaces the joints' braking decelerations ``a`` (PlaCo's
        ``qdd_safe`` must be set to the same values).
        """
        q = rq[self._placo_q_idx]
        v = rv[self._placo_v_idx]
        a = self.joint_braking if braking is None else braking
        step = a * self.dt
        lower, upper = self._placo_lower, self._placo_upper
        past_lower, past_upper = q < lower, q > upper
        t_upper = np.maximum(np.where(past_lower, v + step, v - step), 0.0)
        t_lower = np.maximum(np.where(past_upper, step - v, -v - step), 0.0)
        reach_upper = t_upper**2 / (2.0 * a)
        reach_lower = t_lower**2 / (2.0 * a)
        beyond_upper = ~past_upper & (reach_upper > upper - q)
        beyond_lower = ~past_lower & (reach_lower > q - lower)
        self._placo_upper_limit[self._placo_q_idx] = np.where(beyond_upper, q + reach_upper, upper)
        self._placo_lower_limit[self._placo_q_idx] = np.where(beyond_lower, q - reach_lower, lower)

    def _set_braking(self, braking: NDArray[np.float64]) -> None:
        for name, qdd_safe in zip(self._joint_names, braking, strict=True):
            self.solver.set_qdd_safe(name, float(qdd_safe))

    def _solve_relaxed(self, rq: NDArray[np.float64], rv: NDArray[np.float64]) -> tuple[Any, float]:
        """Solve a QP that PlaCo's rows made infeasible with rows consistent by construction.

        First the braking rows relaxed to the joints' braking decelerations
        (:meth:`_set_position_limits`), then with those decelerations scaled by
        :data:`BRAKING_FALLBACK`: every joint-limit and velocity row asks at most
        the scaled deceleration of its joint, so the demands shrink toward none
        (a joint past its limit: no further acceleration outward). Returns
        ``(result, scale)``, the result None when nothing solves; the nominal
        rows are restored either way.
        """
        g = self.gains
        result, scale = None, 1.0
        try:
            for scale in (1.0, *BRAKING_FALLBACK):
                braking = scale * self.joint_braking
                if scale != 1.0:
                    self._set_braking(braking)
                    if g.velocity_limits:
                        self._set_velocity_limits(rq, rv, braking)
                if g.joint_limits:
                    self._set_position_limits(rq, rv, braking)
                result, _ = self._try_solve()
                if result is not None:
                    break
        finally:
            self._set_braking(self.joint_braking)
            if g.velocity_limits:
                self._set_velocity_limits(rq, rv)
            if g.joint_limits:
                self._restore_position_limits()
        return result, scale

    def _restore_position_limits(self) -> None:
        self._placo_upper_limit[self._placo_q_idx] = self._placo_upper
        self._placo_lower_limit[self._placo_q_idx] = self._placo_lower

    def _try_solve(self) -> tuple[Any, str]:
        """PlaCo's solve: ``(result, "")``, or ``(None, why)`` when it failed."""
        try:
            result = self.solver.solve(False)
        except RuntimeError as exc:  # PlaCo raises on a broken problem (e.g. NaN in the state)
            return None, str(exc)
        return (result, "") if result.success else (None, "")

    def _bound_yaw_moments(self, result: Any, support: str) -> Any:
        """``result``, or the QP solved again where it asked a sole for a yaw moment
        beyond :func:`~udewalk.wholebody.contact_wrench.yaw_moment_bounds`.

        Works around PlaCo 0.10.2: ``PlanarContact`` bounds the force, the CoP and
        the friction of a sole but not its yaw moment (PlaCo's API has no
        constraint on the yaw moment alone). The bound is that of the whole sole
        rectangle (not the QP's ``cop_scale`` one). At most two more solves:

        - a sole carrying less than :data:`UNLOADED_FRACTION` of the weight
          (``f_z ~ 0``; Talos, 300 N lateral push: 25 N m asked at ``f_z = 0``, the
          real sole spun 0.45 rad) gets its moments weighted
          :data:`YAW_MOMENT_REWEIGHT` times more;
        - in double support with both soles loaded, a sole gets its CoP rectangle
          shrunk to
          :func:`yaw_holding_cop_scale` (not below ``yaw_cop_scale_min``), so the
          QP keeps the CoP where the sole can transmit the yaw moment. Unbounded,
          a CoP at a corner (a saturated CoM command clipped onto the edge of the
          hull between two soles) was asked for 10-20 N m against a bound of
          1-8 N m: both Talos soles pivoted about their loaded corners (0.3 and
          0.6 rad, the right sole's centre moving 7.8 cm) after a 300 N forward
          walking push, and the robot fell. Weighting a loaded sole's moments
          instead pulls its CoP to the centre and takes the ankle's whole torque
          away (a 450 N forward push on Talos then fell).

        The lone loaded sole (of a single support, or of a double support whose
        other sole is unloaded) is left alone. A single support's: the QP asks it for the
        reaction of a fast recovery swing (Talos, 625 N backward standing push:
        25-110 N m at the whole weight, where the sole transmits at most
        ``mu (X + Y) m g`` = 125 N m with its CoP at the centre), no other contact
        can take it over, and shrinking the rectangle only took the ankle's
        torque away (that push then fell). A lateral standing push loads the near
        sole alone the same way; shrinking it took the lateral ankle torque away
        (Talos, 90 deg, stepping off: 450 N ended not settled, where the
        unbounded sole recovered it).
        """
        g = self.gains
        X, Y, mu = 0.5 * self.sole.length, 0.5 * self.sole.width, g.friction
        scales: dict[str, float] = {}
        sides = _stance_sides(support)
        for _ in range(2):
            light, shrink = [], {}
            wrenches = {
                side: np.asarray(self.contacts[side].wrench, dtype=float).reshape(6)
                for side in sides
            }
            # Both soles loaded: the other one can take over a yaw moment.
            shared = len(sides) == 2 and all(
                w[2] >= self._unloaded_force for w in wrenches.values()
            )
            for side in sides:
                contact, wrench = self.contacts[side], wrenches[side]
                if yaw_moment_excess(wrench, X, Y, mu) <= self._yaw_tolerance:
                    continue
                if wrench[2] < self._unloaded_force:
                    light.append(contact)
                    continue
                if not shared:
                    continue  # the lone loaded sole: see the docstring
                now = scales.get(side, g.cop_scale)
                wanted = max(g.yaw_cop_scale_min, yaw_holding_cop_scale(wrench, X, Y, mu))
                if wanted < now:
                    shrink[side] = wanted
            if not light and not shrink:
                return result
            self.yaw_moment_resolves += 1
            scales.update(shrink)
            weights = [c.weight_moments for c in light]
            for c in light:
                c.weight_moments = c.weight_moments * YAW_MOMENT_REWEIGHT
            for side, scale in scales.items():
                self.contacts[side].length = scale * self.sole.length
                self.contacts[side].width = scale * self.sole.width
            try:
                again, _ = self._try_solve()
            finally:
                for c, w in zip(light, weights, strict=True):
                    c.weight_moments = w
                for side in scales:
                    self.contacts[side].length = g.cop_scale * self.sole.length
                    self.contacts[side].width = g.cop_scale * self.sole.width
            if again is None:
                return result
            result = again
        return result

    def _relaxed(self, group: str, relax: bool) -> None:
        """Relax (or restore) one constraint group of the QP."""
        g, solver = self.gains, self.solver
        if group == "torque":
            solver.enable_torque_limits(not relax)
        elif group == "joint_position":
            solver.enable_joint_limits(g.joint_limits and not relax)
        elif group == "joint_velocity":
            solver.enable_velocity_limits(g.velocity_limits and not relax)
        else:
            for contact in self.contacts.values():
                if group == "cop":
                    contact.length = _RELAXED_SOLE if relax else g.cop_scale * self.sole.length
                    contact.width = _RELAXED_SOLE if relax else g.cop_scale * self.sole.width
                elif group == "friction":
                    contact.mu = _RELAXED_MU if relax else g.friction
                else:  # contact_wrench: a bilateral contact (f_z < 0, any CoP, no cone)
                    contact.unilateral = not relax

    def _diagnose(self, broken: str) -> QpInfeasibleError:
        """Relax each constraint group alone; the first that makes the QP feasible is named."""
        t = math.nan
        if broken:
            return QpInfeasibleError(
                "unknown", f"the inverse-dynamics QP failed: PlaCo: {broken}", t
            )
        fixes = []
        for group in CONSTRAINT_GROUPS:
            self._relaxed(group, True)
            try:
                result, _ = self._try_solve()
            finally:
                self._relaxed(group, False)
            if result is not None:
                fixes.append(group)
        if not fixes:
            return QpInfeasibleError(
                "unknown",
                "the inverse-dynamics QP is infeasible and stays so with any one of the"
                f" constraint groups {', '.join(CONSTRAINT_GROUPS)} relaxed",
                t,
            )
        others = f" (relaxing {', '.join(fixes[1:])} alone also solves it)" if fixes[1:] else ""
        return QpInfeasibleError(
            fixes[0],
            f"the inverse-dynamics QP is infeasible because of its {fixes[0]} constraints:"
            f" it solves with them relaxed{others}",
            t,
        )

    def _solve_loaded(
        self,
        p_com: NDArray[np.float64],
        v_com: NDArray[np.float64],
        ref: WholeBodyReference,
        com: ComCommand,
        start: float,
    ) -> WholeBodyCommand:
        robot = self.robot
        rq, rv = self._rq, self._rv  # robot.state.q, .qd (set by _load_state)
        J_com = self._J_com
        self._set_support(ref.support)
        a_raw = np.asarray(com.acceleration, dtype=float)
        a_xy = self._clip_to_support(p_com, a_raw, ref) if self.gains.clip_to_support else a_raw
        clipped = a_xy is not a_raw and bool((a_xy != a_raw).any())
        self.com_xy_task.target_world = p_com
        self.com_xy_task.dtarget_world = v_com
        self.com_xy_task.ddtarget_world = np.array([a_xy[0], a_xy[1], 0.0])
        self.com_z_task.target_world = ref.p_world_com
        self.com_z_task.dtarget_world = ref.v_world_com
        self.com_z_task.ddtarget_world = ref.a_world_com
        a_z = (
            self.gains.com_height_kp * (ref.p_world_com[2] - p_com[2])
            + self.gains.com_height_kd * (ref.v_world_com[2] - v_com[2])
            + ref.a_world_com[2]
        )
        a_commanded = np.array([a_xy[0], a_xy[1], a_z])

        held = self._stance_targets
        for side in _SIDES:
            task = self.foot_tasks[side]
            if side in held:
                task.T_world_frame = held[side]
                self._foot_positions[side].dtarget_world = _ZERO3  # PlaCo copies it
            else:
                task.T_world_frame = ref.T_world_foot(side)
                self._foot_positions[side].dtarget_world = ref.v_world_foot(side)
        self.trunk_task.R_world_frame = ref.R_world_trunk

        if self.gains.velocity_limits:
            self._set_velocity_limits(rq, rv)
        g = self.gains
        relaxed, scale = False, 1.0
        result, broken = self._try_solve()
        if result is None and not broken and (g.joint_limits or g.velocity_limits):
            result, scale = self._solve_relaxed(rq, rv)
            relaxed = result is not None
        if result is not None and g.yaw_moment_bound:
            result = self._bound_yaw_moments(result, ref.support)
        failure = self._diagnose(broken) if result is None else None
        nu = self.model.nv - 6
        if failure is not None:
            if self.raise_on_failure:
                raise failure
            return WholeBodyCommand(
                success=False,
                tau=np.zeros(nu),
                qdd=np.full(self.model.nv, np.nan),
                com=com,
                p_world_com=p_com,
                v_world_com=v_com,
                a_world_com_commanded=a_commanded,
                a_world_com_achieved=np.full(3, np.nan),
                clipped=clipped,
                wrenches={},
                cop_in_world={},
                solve_time=time.perf_counter() - start,
                failure=failure,
            )
        rqdd = np.asarray(result.qdd, dtype=float)
        a_achieved = J_com @ rqdd + robot.com_jacobian_time_variation() @ rv

        tau_placo = np.asarray(result.tau, dtype=float)
        if self._same_layout:
            tau, qdd = tau_placo[6:].copy(), rqdd.copy()
        else:
            tau = tau_placo[self._placo_v_idx]
            qdd = np.empty(self.model.nv)
            qdd[:6] = rqdd[:6]
            qdd[self._model_v_idx] = rqdd[self._placo_v_idx]
        wrenches: dict[str, NDArray[np.float64]] = {}
        cops: dict[str, NDArray[np.float64]] = {}
        for side in _stance_sides(ref.support):
            contact = self.contacts[side]
            wrench = np.asarray(contact.wrench, dtype=float).reshape(6)
            wrenches[side] = wrench
            T = robot.get_T_world_frame(f"{side}_foot")
            if wrench[2] > 1e-9:
                cops[side] = T[:3, :3] @ np.asarray(contact.zmp(), dtype=float) + T[:3, 3]
            else:
                cops[side] = np.full(3, np.nan)
        return unchecked(
            WholeBodyCommand,
            success=True,
            tau=tau,
            qdd=qdd,
            com=com,
            p_world_com=p_com,
            v_world_com=v_com,
            a_world_com_commanded=a_commanded,
            a_world_com_achieved=a_achieved,
            clipped=clipped,
            wrenches=wrenches,
            cop_in_world=cops,
            solve_time=time.perf_counter() - start,
            failure=None,
            limits_relaxed=relaxed,
            braking_scale=scale,
        )
