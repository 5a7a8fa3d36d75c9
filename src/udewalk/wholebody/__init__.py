"""The whole-body layer: CoM, soles and trunk targets mapped to joints with PlaCo.

- :class:`~udewalk.wholebody.id.InverseDynamicsController` (``id``): one
  ``DynamicsSolver`` QP per tick, joint torques (torque-controlled robots, MuJoCo);
- :class:`~udewalk.wholebody.ik.WalkIk` (``ik``): one ``KinematicsSolver`` QP
  per tick, joint positions (position-controlled robots, the kinematic plant);
- :class:`ConfigurationMap`: the one mapping between PlaCo's and the robot
  model's configurations.
"""

from udewalk.wholebody.base import WholeBodySolution, WholeBodySolver, WholeBodyTargets
from udewalk.wholebody.configuration_map import ConfigurationMap
from udewalk.wholebody.id import (
    InverseDynamicsController,
    InverseDynamicsGains,
    SoleRectangle,
    WholeBodyCommand,
    WholeBodyReference,
)
from udewalk.wholebody.ik import IkSettings, WalkIk

__all__ = [
    "ConfigurationMap",
    "IkSettings",
    "InverseDynamicsController",
    "InverseDynamicsGains",
    "SoleRectangle",
    "WalkIk",
    "WholeBodyCommand",
    "WholeBodyReference",
    "WholeBodySolution",
    "WholeBodySolver",
    "WholeBodyTargets",
]
