"""The plants a walk can run on, behind one interface (``--plant lipm | mujoco``).

A :class:`WalkPlant` takes the CoM controller's command and the reference of
the tick, and returns what happened: the configuration, the ZMP and the model
acceleration actually applied (for the UDE), the true disturbance. The LIPM
plant maps its CoM to joints with the kinematic IK; a rigid-body plant would
turn the command into torques with inverse dynamics instead.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from udewalk.control import ComCommand
from udewalk.errors import InvalidParameterError, SolverError
from udewalk.experiments.walk_dynamics import DynamicsRecorder, DynamicsTick
from udewalk.model import LipmParameters
from udewalk.planning.base import ReferenceSample, WalkReference
from udewalk.plants.base import ComMeasurement
from udewalk.plants.lipm_plant import LipmPlant
from udewalk.plants.push import PushSchedule
from udewalk.robots import Robot
from udewalk.wholebody.base import WholeBodyTargets
from udewalk.wholebody.ik import WalkIk

if TYPE_CHECKING:
    import placo


class RobotFailureError(SolverError):
    """The robot failed during a walk (recorded as the run's outcome, not raised out).

    Attributes:
        outcome: Short name of the failure (``"qp_failed"``, ``"ik_diverged"``).
        t: Time of the failure [s].
    """

    def __init__(self, outcome: str, t: float, message: str) -> None:
        super().__init__(f"{outcome} at t={t:.3f} s: {message}")
        self.outcome = outcome
        self.t = t


@dataclass(frozen=True, eq=False)
class WalkTick:
    """What one tick of a :class:`WalkPlant` did (world frame).

    Attributes:
        q: Configuration at the start of the tick, :class:`Robot` layout, shape (nq,).
        p_world_com: CoM of the plant at the start of the tick [m], shape (3,).
        p_world_com_wholebody: CoM of ``q`` [m], shape (3,).
        zmp_commanded: ZMP the controller asked for [m], shape (2,).
        zmp_applied: ZMP the plant applied [m], shape (2,).
        clamped: Whether the plant could not apply the commanded ZMP.
        acceleration_applied: Model acceleration applied over the tick [m/s^2], shape (2,).
        disturbance: True disturbance acceleration ``F / m`` over the tick [m/s^2], shape (2,).
        wholebody_com_error: Distance of the CoM of ``q`` from its target [m].
        wholebody_solve_time: Wall time of the whole-body tick [s] (NaN without one).
        dynamics: Torques, contact forces, CoPs and push of a rigid-body plant
            (None for the LIPM plant).
    """

    q: NDArray[np.float64] | None
    p_world_com: NDArray[np.float64]
    p_world_com_wholebody: NDArray[np.float64]
    zmp_commanded: NDArray[np.float64]
    zmp_applied: NDArray[np.float64]
    clamped: bool
    acceleration_applied: NDArray[np.float64]
    disturbance: NDArray[np.float64]
    wholebody_com_error: float
    wholebody_solve_time: float
    dynamics: DynamicsTick | None = None


@dataclass(frozen=True, eq=False)
class WalkSetup:
    """What a plant factory may use to build its plant.

    Attributes:
        robot: The robot.
        placo_robot: PlaCo's robot at the walk's initial pose.
        ik: The kinematic IK over ``placo_robot`` (None to skip the joint mapping).
        reference: The planned walk.
        params: LIPM parameters of the CoM controller.
        dt: Control period [s].
        pushes: Pushes of the run.
    """

    robot: Robot
    placo_robot: placo.HumanoidRobot
    ik: WalkIk | None
    reference: WalkReference
    params: LipmParameters
    dt: float
    pushes: PushSchedule


class WalkPlant(ABC):
    """A plant driven by the CoM controller along a planned walk."""

    #: Name of the plant (``--plant``).
    name: str = ""

    @abstractmethod
    def measure_com(self) -> ComMeasurement:
        """The CoM state the controller measures now."""

    @abstractmethod
    def step(self, command: ComCommand, sample: ReferenceSample) -> WalkTick:
        """Apply ``command`` for one tick; ``sample`` is the reference at the tick's start.

        Raises:
            RobotFailureError: The robot failed (QP failure, IK divergence, fall).
        """

    def dynamics_recorder(self, capacity: int) -> DynamicsRecorder | None:
        """A recorder for the :class:`DynamicsTick` of ``capacity`` ticks (None: none reported)."""
        return None


class LipmWalkPlant(WalkPlant):
    """The LIPM plant, its CoM mapped to joint trajectories by the kinematic IK.

    Each tick the IK places the robot's CoM at the plant's CoM (x, y) and the
    plan's height, the soles on the plan's footsteps and swing trajectories and
    the trunk at the plan's orientation; then the LIPM advances with the
    commanded ZMP, clamped to the current support polygon.
    """

    name = "lipm"

    def __init__(self, setup: WalkSetup) -> None:
        reference = setup.reference
        p0 = reference.com(reference.t_start)
        self.plant = LipmPlant(
            setup.params,
            p0,
            (0.0, 0.0),
            dt=setup.dt,
            pushes=setup.pushes,
            support=reference.phase_at(reference.t_start).polygon,
        )
        self.ik = setup.ik
        self._q_index = _placo_to_robot_q(setup.robot, setup.placo_robot)

    def measure_com(self) -> ComMeasurement:
        """The LIPM's CoM state (exact)."""
        return self.plant.measure_com()

    def step(self, command: ComCommand, sample: ReferenceSample) -> WalkTick:
        """IK for the current CoM, then one LIPM tick with the commanded ZMP."""
        measured = self.plant.measure_com()
        p_com = np.array([measured.p_world_com[0], measured.p_world_com[1], sample.p_world_com[2]])
        q: NDArray[np.float64] | None = None
        p_com_wb = np.full(3, np.nan)
        com_error = solve_time = float("nan")
        if self.ik is not None:
            targets = WholeBodyTargets(
                p_world_com=p_com,
                T_world_left=sample.T_world_left,
                T_world_right=sample.T_world_right,
                R_world_trunk=sample.R_world_trunk,
                stance=sample.phase.stance,
            )
            try:
                solution = self.ik.step(targets)
            except SolverError as exc:
                raise RobotFailureError("qp_failed", sample.t, str(exc)) from exc
            if self.ik.diverged(solution):
                raise RobotFailureError(
                    "ik_diverged",
                    sample.t,
                    f"CoM error {solution.com_error:.4f} m, sole error "
                    f"{solution.foot_error:.4f} m (threshold "
                    f"{self.ik.settings.divergence_threshold} m)",
                )
            q = solution.q[self._q_index]
            p_com_wb = solution.p_world_com
            com_error = solution.com_error
            solve_time = solution.solve_time
        self.plant.set_support(sample.phase.polygon)
        applied = self.plant.step(command.zmp)
        return WalkTick(
            q=q,
            p_world_com=p_com,
            p_world_com_wholebody=p_com_wb,
            zmp_commanded=applied.zmp_commanded,
            zmp_applied=applied.zmp_applied,
            clamped=applied.clamped,
            acceleration_applied=applied.acceleration_applied,
            disturbance=applied.push_acceleration,
            wholebody_com_error=com_error,
            wholebody_solve_time=solve_time,
        )


def _placo_to_robot_q(robot: Robot, placo_robot: placo.HumanoidRobot) -> NDArray[np.intp]:
    """Indices taking PlaCo's configuration to the :class:`Robot` model's layout."""
    pmodel = placo_robot.model
    index = list(range(7))  # free flyer first in both
    for name in robot.joint_names:
        if not pmodel.existJointName(name):
            raise InvalidParameterError("robot", robot.name, f"PlaCo's model has no joint {name}")
        index.append(int(pmodel.joints[pmodel.getJointId(name)].idx_q))
    return np.array(index, dtype=np.intp)


PlantFactory = Callable[[WalkSetup], WalkPlant]


#: Plants known but not buildable yet, with the reason.
UNAVAILABLE_PLANTS: dict[str, str] = {}


def _mujoco_plant(setup: WalkSetup) -> WalkPlant:
    # MuJoCo stepped with the torques of udewalk.wholebody.id (imported here:
    # that module builds on this one).
    from udewalk.experiments.push_walking import MujocoWalkPlant

    return MujocoWalkPlant(setup)


#: The plants ``--plant`` accepts, by name.
WALK_PLANTS: dict[str, PlantFactory] = {
    "lipm": LipmWalkPlant,
    "mujoco": _mujoco_plant,
}


def check_plant(name: str) -> None:
    """Raise :class:`InvalidParameterError` unless ``name`` is a plant that can be built."""
    if name not in WALK_PLANTS:
        raise InvalidParameterError("plant", name, f"must be one of {sorted(WALK_PLANTS)}")
    if name in UNAVAILABLE_PLANTS:
        raise InvalidParameterError("plant", name, UNAVAILABLE_PLANTS[name])


def make_walk_plant(name: str, setup: WalkSetup) -> WalkPlant:
    """Build the plant named ``name`` (see :data:`WALK_PLANTS`)."""
    check_plant(name)
    return WALK_PLANTS[name](setup)
