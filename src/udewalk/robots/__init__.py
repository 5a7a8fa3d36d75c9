"""Robot specifications and the one loader every layer uses.

>>> from udewalk.robots import load_robot
>>> robot = load_robot("talos")            # doctest: +SKIP
>>> placo_robot = robot.make_placo_robot()  # doctest: +SKIP

Specs are TOML files in the repository's ``robots/`` folder (shipped as the package
``udewalk.robot_data``); :func:`list_specs` names them.
"""

from udewalk.robots.loader import list_specs, load_robot, load_spec
from udewalk.robots.robot import Robot
from udewalk.robots.spec import (
    BoxCollision,
    FootRectangle,
    FootSpec,
    FrameSpec,
    RobotSpec,
    SpheresCollision,
    UrdfSource,
)

__all__ = [
    "BoxCollision",
    "FootRectangle",
    "FootSpec",
    "FrameSpec",
    "Robot",
    "RobotSpec",
    "SpheresCollision",
    "UrdfSource",
    "list_specs",
    "load_robot",
    "load_spec",
]
