"""What a walk on a rigid-body plant measures beyond the CoM, and the checks on it.

Every tick the MuJoCo walk plant reports a :class:`DynamicsTick`: the torques the
inverse dynamics commanded, each foot's contact force and CoP from the plant's
ground truth (:meth:`~udewalk.plants.mujoco_plant.MujocoPlant.ground_truth`), the
push that acted, and the wall time of the controller and of the plant.
:class:`DynamicsRecorder` keeps them (they go to ``trajectory.npz``) and the
functions below turn them into the summary's counts:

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
from typing import Any

import numpy as np
from numpy.typing import NDArray

from udewalk.plants.push import Push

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


@dataclass(frozen=True, eq=False)
class DynamicsTick:
    """What a rigid-body plant commanded and measured over one tick (world frame).

    Attributes:
        tau: Joint torques the controller commanded [N m], order of ``v[6:]``, shape (nu,).
        force_in_world: Total contact force on each foot [N] (order of :data:`FEET`),
            shape (2, 3).
        cop_in_sole: CoP of each foot in its sole frame (x, y) [m], NaN when the foot
            carries no load, shape (2, 2).
        touching: Whether each foot has a contact point with the floor, shape (2,).
        push_force_in_world: Push force that acted over the tick [N], shape (3,).
        controller_time: Wall time of the whole-body QP [s].
        plant_time: Wall time of the plant (state measurement and the simulator step) [s].
    """

    tau: NDArray[np.float64]
    force_in_world: NDArray[np.float64]
    cop_in_sole: NDArray[np.float64]
    touching: NDArray[np.bool_]
    push_force_in_world: NDArray[np.float64]
    controller_time: float
    plant_time: float


class DynamicsRecorder:
    """Preallocated per-tick logs of :class:`DynamicsTick` (part of ``trajectory.npz``).

    Args:
        capacity: Number of ticks of the run.
        tau_limit: Effort limit of each actuated joint [N m], order of ``tau``.
        friction: Friction coefficient of the plant's floor.
        sole: The sole rectangle.
    """

    def __init__(
        self,
        capacity: int,
        tau_limit: NDArray[np.float64],
        friction: float,
        sole: SoleGeometry,
    ) -> None:
        self.tau_limit = np.asarray(tau_limit, dtype=float).copy()
        self.friction = float(friction)
        self.sole = sole
        nu = self.tau_limit.size
        self.n = 0
        self.tau = np.zeros((capacity, nu))
        self.contact_force = np.zeros((capacity, 2, 3))
        self.cop_in_sole = np.full((capacity, 2, 2), np.nan)
        self.touching = np.zeros((capacity, 2), dtype=bool)
        self.push_force = np.zeros((capacity, 3))
        self.ctrl_time = np.full(capacity, np.nan)
        self.plant_time = np.full(capacity, np.nan)

    def add(self, tick: DynamicsTick, *, ctrl_time: float, plant_time: float) -> None:
        """Record one tick with the loop's controller and plant wall times [s]."""
        k = self.n
        self.tau[k] = tick.tau
        self.contact_force[k] = tick.force_in_world
        self.cop_in_sole[k] = tick.cop_in_sole
        self.touching[k] = tick.touching
        self.push_force[k] = tick.push_force_in_world
        self.ctrl_time[k] = ctrl_time
        self.plant_time[k] = plant_time
        self.n = k + 1

    def arrays(self) -> dict[str, NDArray[Any]]:
        """The recorded ticks and the constants the checks use."""
        n = self.n
        return {
            "tau": self.tau[:n],
            "tau_limit": self.tau_limit,
            "contact_force": self.contact_force[:n],
            "cop_in_sole": self.cop_in_sole[:n],
            "touching": self.touching[:n],
            "push_force": self.push_force[:n],
            "ctrl_time": self.ctrl_time[:n],
            "plant_time": self.plant_time[:n],
            "feet": np.array(FEET),
            "friction": np.array(self.friction),
            "sole_bounds": self.sole.bounds(),
        }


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


def dynamics_summary(
    arrays: dict[str, NDArray[Any]],
    *,
    t: NDArray[np.float64],
    d_hat: NDArray[np.float64],
    mass: float,
    joint_names: Sequence[str],
    sole: SoleGeometry,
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
    cop = arrays["cop_in_sole"]
    margins = sole.margins(cop)  # NaN where the foot carries no load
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
