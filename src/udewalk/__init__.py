"""udewalk: robust humanoid walking with UDE-augmented state-feedback CoM control.

The light core (the 3D-LIPM, the SFC and UDE+SFC controllers, their closed-loop
simulations and the push schedule) is re-exported here. The robot, planning,
whole-body, plant and viewer layers import Pinocchio, PlaCo, MuJoCo or meshcat
and live in their subpackages: ``udewalk.robots``, ``udewalk.planning``,
``udewalk.wholebody``, ``udewalk.plants``, ``udewalk.viewers``.
"""

from udewalk.control import (
    CONTROLLER_KINDS,
    ComCommand,
    ComController,
    FeedbackGains,
    SfcAxis,
    UdeSfcAxis,
)
from udewalk.errors import (
    InvalidParameterError,
    MissingOptionalDependencyError,
    PlanningError,
    RobotSpecError,
    ShapeError,
    SolverError,
    UdewalkError,
)
from udewalk.model import Lipm, LipmParameters, LipmState
from udewalk.plants.push import Push, PushSchedule
from udewalk.simulation import (
    AxisTrajectory,
    DiscreteClosedLoop,
    ExactClosedLoop,
    SinusoidalDisturbance,
)

__version__ = "0.1.0"

__all__ = [
    "CONTROLLER_KINDS",
    "AxisTrajectory",
    "ComCommand",
    "ComController",
    "DiscreteClosedLoop",
    "ExactClosedLoop",
    "FeedbackGains",
    "InvalidParameterError",
    "Lipm",
    "LipmParameters",
    "LipmState",
    "MissingOptionalDependencyError",
    "PlanningError",
    "Push",
    "PushSchedule",
    "RobotSpecError",
    "SfcAxis",
    "ShapeError",
    "SinusoidalDisturbance",
    "SolverError",
    "UdeSfcAxis",
    "UdewalkError",
    "__version__",
]
