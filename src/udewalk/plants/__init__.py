"""Plants: physics only, driven by a command, pushed by one :class:`PushSchedule`.

- :class:`LipmPlant`: the reduced 3D-LIPM, driven by a ZMP (the CoM loop alone);
- :class:`KinematicPlant`: joints that follow a
  :class:`~udewalk.walking.JointCommand`, CoM on the pushed LIPM;
- :class:`~udewalk.plants.mujoco_plant.MujocoPlant`: the rigid body in MuJoCo,
  driven by joint torques.

Joint-level plants give the measured ``(q, v)`` (``measure()``) and their
ground truth for the recorder (:class:`PlantTruth`).
"""

from udewalk.plants.base import ComMeasurement, Plant, PlantTruth
from udewalk.plants.kinematic_plant import KinematicPlant
from udewalk.plants.lipm_plant import LipmPlant, LipmStep
from udewalk.plants.mujoco_plant import (
    FallStatus,
    GroundTruth,
    JointState,
    MujocoPlant,
    MujocoPlantOptions,
)
from udewalk.plants.push import Push, PushSchedule

__all__ = [
    "ComMeasurement",
    "FallStatus",
    "GroundTruth",
    "JointState",
    "KinematicPlant",
    "LipmPlant",
    "LipmStep",
    "MujocoPlant",
    "MujocoPlantOptions",
    "Plant",
    "PlantTruth",
    "Push",
    "PushSchedule",
]
