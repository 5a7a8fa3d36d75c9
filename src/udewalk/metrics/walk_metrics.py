"""The metrics of a walk, computed in one place from its recorded arrays.

Every figure of a walk's summary (tracking, ZMP, joint limits, torques,
friction, CoP, the push-force estimate, timing) is a function of the arrays the
run loop recorded (:class:`~udewalk.runner.Recorder`), so that each can be
checked on constructed data. :func:`walk_summary` gathers them.

On a rigid-body plant:


- torque-limit violations: ``|tau_j| > (1 + TORQUE_TOLERANCE) tau_max_j``, one
  per joint per tick. MuJoCo's motors clip their input to the URDF effort limit,
  so a violation is a torque the controller asked for and did not get;
- friction-cone violations: a foot touching the floor whose total contact force
  has ``||f_t|| > (1 + FRICTION_TOLERANCE) mu f_z + FRICTION_ABS_TOLERANCE``
  (``mu`` the plant's friction coefficient), one per foot per tick. A foot with
  no contact point does not count; a touching foot pulling on the floor
  (``f_z < 0``) does;
- the CoP of each loaded foot against its sole rectangle, in the sole frame
  (outside by more than ``COP_TOLERANCE``);
- the push-force estimation error ``m d_hat - F`` (x-y), RMS over the push
  windows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from udewalk.errors import ShapeError
from udewalk.planning.base import STANCE_CODES, WalkReference
from udewalk.planning.steering import CommandSchedule


class Push(Protocol):
    """What the metrics read of a push (:class:`udewalk.plants.push.Push`): its window [s].

    A protocol, so that the metrics need not import the plants that apply the pushes.
    """

    @property
    def start(self) -> float: ...

    @property
    def end(self) -> float: ...


#: Feet, in the order of the per-foot arrays.
FEET: tuple[str, str] = ("left", "right")
#: Relative tolerance of the torque-limit check (QP round-off).
TORQUE_TOLERANCE = 1e-6
#: Relative tolerance of the friction-cone check.
FRICTION_TOLERANCE = 1e-6
#: Absolute tolerance of the friction-cone check [N] (contact-solver round-off).
FRICTION_ABS_TOLERANCE = 1e-6
#: How far outside its sole rectangle [m] a CoP may be and count as inside: MuJoCo's
#: contact points of a box sole lie on its edges, so a CoP at the edge is round-off.
COP_TOLERANCE = 1e-6


#: Tolerances of the joint feasibility checks: position [rad], velocity (relative).
POSITION_TOLERANCE = 1e-6
VELOCITY_TOLERANCE = 1e-6
#: How far outside [m] the ZMP may be and still count as inside (round-off).
ZMP_TOLERANCE = 1e-9


@dataclass(frozen=True)
class SoleGeometry:
    """The sole rectangle the CoP is checked against (the robot spec's ``[foot]``).

    Attributes:
        length: Extent along the sole's x axis [m].
        width: Extent along the sole's y axis [m].
        offset: Centre of the rectangle in the sole frame [m], shape (2,).
    """

    length: float
    width: float
    offset: tuple[float, float] = (0.0, 0.0)

    def bounds(self) -> NDArray[np.float64]:
        """``[[x_min, x_max], [y_min, y_max]]`` in the sole frame [m]."""
        half = np.array([self.length, self.width]) / 2.0
        centre = np.asarray(self.offset, dtype=float)
        return np.stack([centre - half, centre + half], axis=1)

    def margins(self, cop_in_sole: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed distance [m] of CoPs (shape (..., 2)) to the rectangle's edge (> 0 inside)."""
        b = self.bounds()
        p = np.asarray(cop_in_sole, dtype=float)
        return np.min(np.concatenate([p - b[:, 0], b[:, 1] - p], axis=-1), axis=-1)


@dataclass(frozen=True)
class TorqueCheck:
    """Torques against the effort limits.

    Attributes:
        violations: (tick, joint) pairs with ``|tau| > (1 + tolerance) tau_max``.
        max_ratio: Largest ``|tau| / tau_max`` (0 without samples).
        worst_joint: Joint of ``max_ratio`` (empty without samples).
        tolerance: The relative tolerance used.
    """

    violations: int
    max_ratio: float
    worst_joint: str
    tolerance: float


def torque_limit_check(
    tau: NDArray[np.float64],
    tau_limit: NDArray[np.float64],
    joint_names: Sequence[str],
    tolerance: float = TORQUE_TOLERANCE,
) -> TorqueCheck:
    """Count the samples of ``tau`` (shape (T, n)) beyond ``tau_limit`` (shape (n,))."""
    tau = np.asarray(tau, dtype=float)
    if tau.size == 0:
        return TorqueCheck(0, 0.0, "", tolerance)
    ratio = np.abs(tau) / np.asarray(tau_limit, dtype=float)
    worst = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return TorqueCheck(
        violations=int(np.count_nonzero(ratio > 1.0 + tolerance)),
        max_ratio=float(ratio[worst]),
        worst_joint=str(joint_names[int(worst[1])]),
        tolerance=tolerance,
    )


@dataclass(frozen=True)
class FrictionCheck:
    """Measured foot forces against the friction cone ``||f_t|| <= mu f_z``.

    Attributes:
        violations: (tick, foot) pairs of a touching foot outside the cone.
        violations_per_foot: The same, per foot (order of :data:`FEET`).
        max_ratio: Largest ``||f_t|| / (mu f_z)`` of a touching foot carrying
            at least 1 % of the largest normal force of the run (lighter contacts
            make the ratio meaningless); 0 without any.
        friction: The friction coefficient ``mu``.
        tolerance: Relative tolerance.
        abs_tolerance: Absolute tolerance [N].
    """

    violations: int
    violations_per_foot: tuple[int, int]
    max_ratio: float
    friction: float
    tolerance: float
    abs_tolerance: float


def friction_cone_check(
    force_in_world: NDArray[np.float64],
    touching: NDArray[np.bool_],
    friction: float,
    tolerance: float = FRICTION_TOLERANCE,
    abs_tolerance: float = FRICTION_ABS_TOLERANCE,
) -> FrictionCheck:
    """Count touching feet whose force (shape (T, 2, 3), floor normal z) leaves the cone."""
    f = np.asarray(force_in_world, dtype=float).reshape(-1, 2, 3)
    on = np.asarray(touching, dtype=bool).reshape(-1, 2)
    f_t = np.linalg.norm(f[..., :2], axis=-1)
    f_z = f[..., 2]
    outside = on & (f_t > (1.0 + tolerance) * friction * f_z + abs_tolerance)
    per_foot = outside.sum(axis=0)
    loaded = on & (f_z > 0.01 * float(np.max(f_z, initial=0.0))) & (f_z > 0.0)
    max_ratio = float(np.max(f_t[loaded] / (friction * f_z[loaded]))) if np.any(loaded) else 0.0
    return FrictionCheck(
        violations=int(per_foot.sum()),
        violations_per_foot=(int(per_foot[0]), int(per_foot[1])),
        max_ratio=max_ratio,
        friction=float(friction),
        tolerance=tolerance,
        abs_tolerance=abs_tolerance,
    )


def push_windows(t: NDArray[np.float64], pushes: Sequence[Push]) -> NDArray[np.bool_]:
    """Ticks inside any push's ``[start, end)``; all ticks when there is no push."""
    t = np.asarray(t, dtype=float)
    if not pushes:
        return np.ones(t.shape, dtype=bool)
    mask = np.zeros(t.shape, dtype=bool)
    for push in pushes:
        mask |= (t >= push.start) & (t < push.end)
    return mask


def push_force_rms_error(
    t: NDArray[np.float64],
    d_hat: NDArray[np.float64],
    push_force_in_world: NDArray[np.float64],
    mass: float,
    pushes: Sequence[Push],
) -> float:
    """RMS [N] of ``m d_hat - F`` (x-y) over the push windows (the whole run without a push).

    ``d_hat[k]`` and ``F[k]`` are those of tick ``k`` (the estimate the controller
    used and the push that acted over the tick), so the estimator's lag counts
    as error. NaN when no tick falls in a window.
    """
    mask = push_windows(t, pushes)
    if not np.any(mask):
        return math.nan
    error = mass * np.asarray(d_hat, dtype=float)[mask] - np.asarray(push_force_in_world)[mask, :2]
    return float(np.sqrt(np.mean(np.sum(error * error, axis=1))))


@dataclass(frozen=True)
class JointFeasibility:
    """Joint limit checks over a recorded trajectory.

    Attributes:
        position_violations: Number of (sample, joint) pairs outside the position
            limits by more than :data:`POSITION_TOLERANCE`.
        velocity_violations: Number of (tick, joint) pairs whose finite-difference
            velocity exceeds the limit by more than :data:`VELOCITY_TOLERANCE` (relative).
        max_velocity_ratio: Largest ``|v| / v_max`` over ticks and joints.
        worst_velocity_joint: Joint of ``max_velocity_ratio``.
    """

    position_violations: int
    velocity_violations: int
    max_velocity_ratio: float
    worst_velocity_joint: str


def joint_feasibility(
    q: NDArray[np.float64],
    dt: float,
    joint_names: tuple[str, ...],
    position_lower: NDArray[np.float64],
    position_upper: NDArray[np.float64],
    velocity_limit: NDArray[np.float64],
) -> JointFeasibility:
    """Check every sample of ``q`` (shape (T, 7 + n)) against the URDF limits.

    Velocities are finite differences of consecutive samples over ``dt`` (the
    joints are 1-DoF, so ``q[7:]`` differences are exact).
    """
    joints = q[:, 7:]
    outside = (joints < position_lower - POSITION_TOLERANCE) | (
        joints > position_upper + POSITION_TOLERANCE
    )
    if len(q) < 2:
        return JointFeasibility(int(outside.sum()), 0, 0.0, "")
    velocity = np.diff(joints, axis=0) / dt
    ratio = np.abs(velocity) / velocity_limit
    worst = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return JointFeasibility(
        position_violations=int(outside.sum()),
        velocity_violations=int((ratio > 1.0 + VELOCITY_TOLERANCE).sum()),
        max_velocity_ratio=float(ratio[worst]),
        worst_velocity_joint=joint_names[int(worst[1])],
    )


def zmp_margins(
    reference: WalkReference, t: NDArray[np.float64], zmp: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Signed distance [m] of each ZMP sample to the polygon of its phase (> 0 inside).

    A sample belongs to the phase :meth:`WalkReference.phase_at` gives (phases
    are half-open; times outside the walk take the first or last phase).
    """
    starts = np.array([phase.t_start for phase in reference.phases])
    index = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
    margins = np.empty(len(t))
    for i, phase in enumerate(reference.phases):
        mask = index == i
        if np.any(mask):
            margins[mask] = phase.polygon.margins(zmp[mask])
    return margins


def rms(x: NDArray[np.float64]) -> float:
    """Root mean square of the row norms of ``x`` (shape (T, k)); NaN when empty."""
    if len(x) == 0:
        return math.nan
    return float(np.sqrt(np.mean(np.sum(x * x, axis=1))))


#: The keys :func:`dynamics_summary` adds; null in the summary of a walk on a plant
#: without forces and torques (the LIPM), so every walk summary has the same keys.
DYNAMICS_SUMMARY_KEYS = (
    "torque_limit_violations",
    "torque_limit_tolerance_rel",
    "max_torque_ratio",
    "max_torque_ratio_joint",
    "friction_cone_violations",
    "friction_cone_violations_per_foot",
    "friction_cone_mu",
    "friction_cone_tolerance",
    "max_friction_ratio",
    "cop_outside_sole_ticks",
    "cop_min_margin_m",
    "push_force_rms_error_n",
    "ctrl_ms_median",
    "plant_ms_median",
    "real_time_factor",
)


def dynamics_summary(
    arrays: dict[str, NDArray[Any]],
    *,
    t: NDArray[np.float64],
    d_hat: NDArray[np.float64],
    mass: float,
    joint_names: Sequence[str],
    sole: SoleGeometry | tuple[SoleGeometry, SoleGeometry],
    pushes: Sequence[Push],
    estimates_disturbance: bool,
    loop_wall: float,
    dt: float,
) -> dict[str, Any]:
    """The summary keys of a rigid-body walk (see the module docstring)."""
    torque = torque_limit_check(arrays["tau"], arrays["tau_limit"], joint_names)
    cone = friction_cone_check(
        arrays["contact_force"], arrays["touching"], float(arrays["friction"])
    )
    cop = arrays["cop_in_sole"]  # (n, foot, 2), feet in FEET order
    per_foot = sole if isinstance(sole, tuple) else (sole, sole)
    margins = np.stack([s.margins(cop[:, k]) for k, s in enumerate(per_foot)], axis=-1)
    # (NaN where the foot carries no load)
    loaded = np.isfinite(margins)
    n = len(t)
    ctrl, plant = arrays["ctrl_time"], arrays["plant_time"]
    return {
        "torque_limit_violations": torque.violations,
        "torque_limit_tolerance_rel": torque.tolerance,
        "max_torque_ratio": torque.max_ratio,
        "max_torque_ratio_joint": torque.worst_joint,
        "friction_cone_violations": cone.violations,
        "friction_cone_violations_per_foot": dict(zip(FEET, cone.violations_per_foot, strict=True)),
        "friction_cone_mu": cone.friction,
        "friction_cone_tolerance": {"rel": cone.tolerance, "abs_n": cone.abs_tolerance},
        "max_friction_ratio": cone.max_ratio,
        "cop_outside_sole_ticks": int(np.count_nonzero(margins[loaded] < -COP_TOLERANCE)),
        "cop_min_margin_m": float(np.min(margins[loaded])) if np.any(loaded) else None,
        "push_force_rms_error_n": (
            _json_float(push_force_rms_error(t, d_hat, arrays["push_force"], mass, pushes))
            if estimates_disturbance
            else None
        ),
        "ctrl_ms_median": float(np.median(ctrl) * 1e3) if n else None,
        "plant_ms_median": float(np.median(plant) * 1e3) if n else None,
        "real_time_factor": n * dt / loop_wall if n and loop_wall > 0.0 else None,
    }


def _json_float(x: float) -> float | None:
    return x if math.isfinite(x) else None


@dataclass(frozen=True)
class RigidBodyLimits:
    """What the rigid-body checks compare against.

    Attributes:
        tau_limit: Effort limit of each actuated joint [N m], order of ``tau``.
        friction: Friction coefficient of the plant's floor.
        sole: The sole rectangle of the CoP check, or one per foot (left, right).
    """

    tau_limit: NDArray[np.float64]
    friction: float
    sole: SoleGeometry | tuple[SoleGeometry, SoleGeometry]


def walk_summary(
    data: dict[str, Any],
    reference: WalkReference,
    *,
    dt: float,
    mass: float,
    joint_names: Sequence[str],
    position_lower: NDArray[np.float64],
    position_upper: NDArray[np.float64],
    velocity_limit: NDArray[np.float64],
    pushes: Sequence[Push],
    estimates_disturbance: bool,
    loop_wall: float,
    joints: bool = True,
    rigid_body: RigidBodyLimits | None = None,
) -> dict[str, Any]:
    """The metric keys of a walk's summary from its recorded arrays.

    Tracking, ZMP and disturbance figures cover the plan (``t <= t_end``; a run
    may go on standing while its balance is decided); limits, torques and
    friction cover every tick.

    Args:
        data: The recorded arrays (:meth:`~udewalk.runner.Recorder.arrays`).
        reference: The plan the run followed.
        dt: Tick period [s].
        mass: Robot mass [kg].
        joint_names: Joint names, order of ``q[7:]`` and ``tau``.
        position_lower: Joint lower limits [rad], shape (n,).
        position_upper: Joint upper limits [rad], shape (n,).
        velocity_limit: Joint velocity limits [rad/s], shape (n,).
        pushes: The run's pushes.
        estimates_disturbance: Whether the controller estimates ``d`` (UDE).
        loop_wall: Wall time of the loop [s].
        joints: Check the joint trajectories.
        rigid_body: Torque, friction and CoP checks (a torque-driven plant).
    """
    t = np.asarray(data["t"], dtype=float)
    n = len(t)
    plan = t <= reference.t_end + 1e-9
    summary: dict[str, Any] = {"ticks": n, "t_end_s": float(t[-1]) if n else 0.0}
    com_xy, ref_xy = data["com"][plan, :2], data["com_ref"][plan, :2]
    summary["distance_m"] = float(np.linalg.norm(com_xy[-1] - com_xy[0])) if n else 0.0
    error = com_xy - ref_xy
    summary["com_tracking_rms_m"] = rms(error)
    summary["com_tracking_max_m"] = (
        float(np.max(np.linalg.norm(error, axis=1))) if len(error) else math.nan
    )
    # The whole-body layer: the IK on a kinematic plant, the inverse dynamics on a
    # rigid-body one; the other's keys are null (docs/summary.md).
    wholebody_errors = data["wholebody_com_error"]
    solved = n > 0 and bool(np.any(np.isfinite(wholebody_errors)))
    com_error = float(np.nanmax(wholebody_errors)) if solved else None
    layer = "id" if rigid_body is not None else "ik"
    summary["ik_com_error_max_m"] = com_error if layer == "ik" and joints else None
    summary["id_com_error_max_m"] = com_error if layer == "id" else None
    margins = zmp_margins(reference, t[plan], data["zmp"][plan])
    summary["zmp_outside_support_s"] = float(np.count_nonzero(margins < -ZMP_TOLERANCE)) * dt
    summary["zmp_min_margin_m"] = float(margins.min()) if len(margins) else math.nan
    summary["zmp_clamped_s"] = float(np.count_nonzero(data["clamped"][plan])) * dt
    if joints and n > 0:
        feasibility = joint_feasibility(
            data["q"], dt, tuple(joint_names), position_lower, position_upper, velocity_limit
        )
        summary["joint_position_violations"] = feasibility.position_violations
        summary["joint_velocity_violations"] = feasibility.velocity_violations
        summary["max_joint_velocity_ratio"] = feasibility.max_velocity_ratio
        summary["max_joint_velocity_joint"] = feasibility.worst_velocity_joint
    else:
        summary["joint_position_violations"] = None
        summary["joint_velocity_violations"] = None
        summary["max_joint_velocity_ratio"] = None
        summary["max_joint_velocity_joint"] = None
    d_hat, d = data["d_hat"][plan], data["d"][plan]
    # An SFC run has no estimate (d_hat = 0): its "error" would be d_rms itself.
    summary["d_hat_rms_error"] = rms(d_hat - d) if estimates_disturbance else None
    summary["d_rms"] = rms(d)
    summary["wall_s"] = loop_wall
    solve_times = data["wholebody_solve_time"]
    finite = np.isfinite(solve_times)
    solve_ms = float(np.median(solve_times[finite]) * 1e3) if finite.any() else None
    summary["ik_ms_median"] = solve_ms if layer == "ik" else None
    summary["id_ms_median"] = solve_ms if layer == "id" else None
    contact = np.asarray(data["feet_in_contact"], dtype=bool)
    summary["single_support_measured_s"] = float(np.count_nonzero(contact.sum(axis=1) == 1)) * dt
    summary.update(
        foot_yaw_metrics(t, data["T_world_soles"], contact, reference, data.get("support"))
        if "T_world_soles" in data  # the recorder's; constructed data may leave it out
        else dict.fromkeys(FOOT_YAW_KEYS)
    )
    if rigid_body is not None:
        arrays = dict(data)
        arrays["tau_limit"] = rigid_body.tau_limit
        arrays["friction"] = np.array(rigid_body.friction)
        summary.update(
            dynamics_summary(
                arrays,
                t=t,
                d_hat=data["d_hat"],
                mass=mass,
                joint_names=joint_names,
                sole=rigid_body.sole,
                pushes=pushes,
                estimates_disturbance=estimates_disturbance,
                loop_wall=loop_wall,
                dt=dt,
            )
        )
    else:
        summary.update(dict.fromkeys(DYNAMICS_SUMMARY_KEYS))
    return summary


#: Keys of :func:`walk_velocity`.
WALK_VELOCITY_KEYS = (
    "command_segments",
    "steady_steps",
    "mean_velocity_m_s",
    "mean_yaw_rate_rad_s",
    "planned_velocity_m_s",
    "planned_yaw_rate_rad_s",
    "commanded_velocity_m_s",
    "commanded_yaw_rate_rad_s",
)


def _yaw(T: NDArray[np.float64]) -> float:
    return math.atan2(float(T[1, 0]), float(T[0, 0]))


def _se2(T: NDArray[np.float64]) -> NDArray[np.float64]:
    """The planar part (3, 3) of a frame (4, 4)."""
    out = np.eye(3)
    out[:2, :2], out[:2, 2] = T[:2, :2], T[:2, 3]
    return out


def _heading(T_stance: NDArray[np.float64], offset: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(x, y, yaw)`` of the heading frame of a stance sole whose planned pose in that
    frame is ``offset`` (3, 3)."""
    H = _se2(T_stance) @ np.linalg.inv(offset)
    return np.array([H[0, 2], H[1, 2], math.atan2(H[1, 0], H[0, 0])])


def _step_velocities(
    times: NDArray[np.float64], headings: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``R(yaw_k)^T (h_{k+1} - h_k) / T_k`` [m/s], shape (n - 1, 2), and the yaw rates
    [rad/s], shape (n - 1,), between successive headings ``(x, y, yaw)``."""
    p, yaws = headings[:, :2], headings[:, 2]
    h = np.diff(times)
    c, s = np.cos(yaws[:-1]), np.sin(yaws[:-1])
    d = np.diff(p, axis=0)
    v = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1) / h[:, None]
    turn = np.remainder(np.diff(yaws) + math.pi, 2.0 * math.pi) - math.pi
    return v, turn / h


def _mean(v: NDArray[np.float64], w: NDArray[np.float64]) -> tuple[list[float], float]:
    """Mean velocity and yaw rate over an even number of steps (one dropped from an odd
    count: a side step opens the feet on every other step)."""
    n = len(w) - len(w) % 2 if len(w) > 1 else len(w)
    mean = np.mean(v[:n], axis=0)
    return [float(mean[0]), float(mean[1])], float(np.mean(w[:n]))


def walk_velocity(
    t: NDArray[np.float64],
    T_world_soles: NDArray[np.float64],
    reference: WalkReference,
    schedule: CommandSchedule | None = None,
    headings: NDArray[np.float64] | None = None,
) -> dict[str, Any]:
    """Mean velocity and yaw rate over the steady steps, measured, planned and commanded.

    The steps are the single supports of ``reference``; the steady ones exclude the
    first and the last. Each step runs from its lift-off to the next one's. The
    heading frame at a lift-off is the stance sole (the footstep that landed
    last) moved back by its planned pose in the heading frame (``headings``; half
    the initial feet spacing inward without them): the frame a velocity
    command moves by ``(vx, vy, yaw_rate) x period`` per step
    (:mod:`udewalk.planning.steering`). A step's velocity is the heading's
    displacement in the heading frame at its lift-off over its duration, its yaw
    rate the heading's turn over its duration. A side step opens the feet on
    every other step, so an even number of steps is averaged (one dropped from
    an odd count). Measured: the true soles; planned: the reference's soles;
    commanded: the ``schedule``'s command at each step's lift-off. (The CoM
    travels the same path on average; on a turn its point is off the heading
    origin, so its displacement turns with it.)

    Args:
        t: Tick times [s], shape (n,).
        T_world_soles: True sole frames (left, right), shape (n, 2, 4, 4).
        reference: The plan.
        schedule: The commands the plan follows (None: no commanded keys).
        headings: The plan's heading frames before the first step and after each
            (:attr:`~udewalk.planning.steering.CommandFootsteps.headings`, shape
            (steps + 1, 3, 3)): each stance sole's planned pose in its heading frame
            then comes from the plan (a side step's opening, a tight turn's widening);
            None: half the initial feet spacing inward.

    Returns:
        :data:`WALK_VELOCITY_KEYS`: ``steady_steps`` (those averaged);
        ``command_segments``: per command of ``schedule``, its ``t``, ``vx``, ``vy``,
        ``yaw_rate``, the steady ``steps`` that lift off while it holds, and their
        measured and planned ``mean_...``/``planned_...`` velocity and yaw rate (an
        even count of them; null without steps); ``mean_velocity_m_s``,
        ``planned_velocity_m_s``, ``commanded_velocity_m_s`` as ``[vx, vy]`` in the
        heading frame; the ``..._yaw_rate_rad_s`` ones. None where fewer than three
        steps (or the run ended before the second one's end).
    """
    out: dict[str, Any] = dict.fromkeys(WALK_VELOCITY_KEYS)
    t = np.asarray(t, dtype=float)
    lift_offs = [p for p in reference.phases if not p.is_double]
    steady = lift_offs[1:]  # steps 2 .. N - 1: from the second lift-off to the last
    steady = [p for p in steady if len(t) and p.t_start <= t[-1] + 1e-9]
    if len(steady) < 2:
        return out
    times = np.array([p.t_start for p in steady])
    stance = [0 if p.stance == "left" else 1 for p in steady]
    index = np.clip(np.searchsorted(t, times - 1e-9), 0, len(t) - 1)
    footsteps = reference.footstep_plan.footsteps
    spacing = float(np.linalg.norm(footsteps[0].p_world_sole[:2] - footsteps[1].p_world_sole[:2]))
    offsets = []
    for k, j in enumerate(stance, start=2):  # step k's stance sole: footsteps[k]
        if headings is not None and k < len(footsteps) and k - 1 < len(headings):
            offsets.append(np.linalg.inv(headings[k - 1]) @ _se2(footsteps[k].T_world_sole))
        else:
            offsets.append(
                np.array([[1, 0, 0], [0, 1, (0.5 if j == 0 else -0.5) * spacing], [0, 0, 1.0]])
            )
    measured = np.array(
        [
            _heading(np.asarray(T_world_soles[i, j]), offset)
            for i, j, offset in zip(index, stance, offsets, strict=True)
        ]
    )
    n = len(times) - 1
    out["steady_steps"] = n - n % 2 if n > 1 else n
    v_measured, w_measured = _step_velocities(t[index], measured)
    out["mean_velocity_m_s"], out["mean_yaw_rate_rad_s"] = _mean(v_measured, w_measured)
    samples = [reference.sample(float(b)) for b in times]
    planned = np.array(
        [
            _heading(s.T_world_left if j == 0 else s.T_world_right, offset)
            for s, j, offset in zip(samples, stance, offsets, strict=True)
        ]
    )
    v_planned, w_planned = _step_velocities(times, planned)
    out["planned_velocity_m_s"], out["planned_yaw_rate_rad_s"] = _mean(v_planned, w_planned)
    if schedule is None:
        return out
    commands = [schedule.at(float(b)) for b in times[:-1]]
    used = out["steady_steps"]
    out["commanded_velocity_m_s"] = [
        float(np.mean([c.vx for c in commands[:used]])),
        float(np.mean([c.vy for c in commands[:used]])),
    ]
    out["commanded_yaw_rate_rad_s"] = float(np.mean([c.yaw_rate for c in commands[:used]]))
    segments = []
    for j, (start, command) in enumerate(zip(schedule.times, schedule.commands, strict=True)):
        end = schedule.times[j + 1] if j + 1 < len(schedule.times) else math.inf
        steps = np.flatnonzero((times[:-1] >= start - 1e-9) & (times[:-1] < end - 1e-9))
        segment: dict[str, Any] = {"t": start, **command.as_dict(), "steps": len(steps)}
        for name, (v, w) in (
            ("mean", (v_measured, w_measured)),
            ("planned", (v_planned, w_planned)),
        ):
            velocity, yaw_rate = _mean(v[steps], w[steps]) if len(steps) else (None, None)
            segment[f"{name}_velocity_m_s"] = velocity
            segment[f"{name}_yaw_rate_rad_s"] = yaw_rate
        segments.append(segment)
    out["command_segments"] = segments
    return out


#: Keys of :func:`foot_yaw_metrics`.
FOOT_YAW_KEYS = ("max_foot_yaw_error_rad", "max_foot_yaw_error_foot", "max_foot_yaw_slip_rad")


def foot_yaw_metrics(
    t: NDArray[np.float64],
    T_world_soles: NDArray[np.float64],
    feet_in_contact: NDArray[np.bool_],
    reference: WalkReference | None,
    support: NDArray[np.integer[Any]] | None = None,
) -> dict[str, Any]:
    """How far the feet twist about the vertical while on the floor.

    - ``max_foot_yaw_error_rad``: the largest ``|yaw(sole) - yaw(planned footstep)|``
      (wrapped to ``[-pi, pi]``) over the ticks a foot touches the floor while the
      plan has it on a footstep (the footstep of its side in the support phase of
      that tick; a foot down while the plan swings it is not counted, nor while
      the support the controller followed, ``support``, swings it: a recovery
      step's swing), and its foot, ``max_foot_yaw_error_foot``;
    - ``max_foot_yaw_slip_rad``: the largest yaw change of a sole within one
      contact interval, from its yaw at the interval's first tick (a touchdown):
      the twist the floor let through, whatever the plan.

    Args:
        t: Tick times [s], shape (n,).
        T_world_soles: Measured left and right sole frames [m], shape (n, 2, 4, 4).
        feet_in_contact: Whether each foot touches the floor, shape (n, 2).
        reference: The plan (None: no plan, the error keys are None).
        support: The followed support of each tick (:data:`STANCE_CODES`, the
            recorder's ``support``), shape (n,); None: the plan's.

    Returns:
        The :data:`FOOT_YAW_KEYS`; None where no tick counts.
    """
    times = np.asarray(t, dtype=float)
    T = np.asarray(T_world_soles, dtype=float)
    contact = np.asarray(feet_in_contact, dtype=bool)
    n = len(times)
    if T.shape != (n, 2, 4, 4):
        raise ShapeError("T_world_soles", (n, 2, 4, 4), T.shape)
    if contact.shape != (n, 2):
        raise ShapeError("feet_in_contact", (n, 2), contact.shape)
    out: dict[str, Any] = dict.fromkeys(FOOT_YAW_KEYS)
    if n == 0:
        return out
    yaw = np.arctan2(T[:, :, 1, 0], T[:, :, 0, 0])  # (n, 2)
    slip = 0.0
    for i in range(2):
        edges = np.diff(np.concatenate([[0], contact[:, i].astype(int), [0]]))
        for start, end in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1), strict=True):
            slip = max(slip, float(np.max(np.abs(_wrap(yaw[start:end, i] - yaw[start, i])))))
    out["max_foot_yaw_slip_rad"] = slip if np.any(contact) else None
    if reference is None:
        return out
    planned = np.full((len(reference.phases), 2), np.nan)
    for k, phase in enumerate(reference.phases):
        for footstep in phase.footsteps:
            planned[k, FEET.index(footstep.side)] = _yaw(footstep.T_world_sole)
    index = reference.phase_indices(times)
    error = np.abs(_wrap(yaw - planned[index]))
    counted = contact & np.isfinite(error)
    if support is not None:
        codes = np.asarray(support).reshape(n)
        followed_down = np.stack(
            [codes != STANCE_CODES[side] for side in ("right", "left")], axis=1
        )  # a foot is down unless the other one is the single support
        counted &= followed_down
    if np.any(counted):
        worst = np.unravel_index(int(np.argmax(np.where(counted, error, -1.0))), error.shape)
        out["max_foot_yaw_error_rad"] = float(error[worst])
        out["max_foot_yaw_error_foot"] = FEET[int(worst[1])]
    return out


def _wrap(angle: NDArray[np.float64]) -> NDArray[np.float64]:
    """Angles [rad] wrapped to ``[-pi, pi)``."""
    return np.asarray(np.remainder(angle + np.pi, 2.0 * np.pi) - np.pi)
