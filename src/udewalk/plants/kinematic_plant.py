"""The kinematic plant: the commanded joint motion, its CoM on the pushed LIPM.

A position-controlled robot whose joints follow their commands exactly, on a
floor that holds its soles: what it cannot do is leave its CoM where the
command puts it when pushed, or move its ZMP outside the soles on the floor.
Each tick, with the command's configuration ``q_d``, velocity ``v_d`` and the
ZMP ``p_d`` of the commanded motion (:class:`~udewalk.walking.JointCommand`):

1. the horizontal CoM ``c`` advances on the 3D-LIPM (exactly over the tick,
   :class:`~udewalk.plants.LipmPlant`) with the ZMP ``p_d`` clamped to the
   support polygon of the soles on the floor (sole frames within
   ``contact_height`` of the floor) and every push acting on the CoM,

   .. math::

       \\ddot c = \\omega^2 (c - \\operatorname{clamp}(p_d)) + F_{xy} / m ;

   unpushed and inside the polygon this is the commanded motion's own CoM
   motion, so the plant adds nothing;
2. the body is the commanded one, translated horizontally so that its CoM is
   ``c``: the base position gets ``c - c(q_d)`` and the base velocity
   ``c' - c'(q_d, v_d)`` (a push thus slides the whole robot, soles included,
   by the CoM's deviation from the commanded motion: that deviation is what
   the CoM loop sees and corrects).

The push's point and its moment are ignored (every push acts at the CoM, as
on the LIPM); the contact forces are not modelled (:class:`PlantTruth` gives
NaN forces).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from udewalk._records import unchecked
from udewalk._validation import finite_array, positive
from udewalk.errors import ShapeError
from udewalk.model.lipm_parameters import LipmParameters
from udewalk.planning.support_polygon import SupportPolygon
from udewalk.plants.base import ComMeasurement, Plant, PlantTruth
from udewalk.plants.lipm_plant import LipmPlant
from udewalk.plants.mujoco_plant import JointState
from udewalk.plants.push import PushSchedule
from udewalk.robots import Robot
from udewalk.walking.joint_command import JointCommand

#: Names of the sole frames (PlaCo's convention).
SOLE_FRAMES = ("left_foot", "right_foot")


def base_tilt(quaternion_xyzw: NDArray[np.float64]) -> float:
    """Angle [rad] between the base z axis and the world z axis."""
    x, y, z, w = np.asarray(quaternion_xyzw, dtype=float).tolist()
    cos_tilt = 1.0 - 2.0 * (x * x + y * y) / (x * x + y * y + z * z + w * w)  # R[2, 2]
    return math.acos(min(1.0, max(-1.0, cos_tilt)))


class KinematicPlant(Plant):
    """Joints that follow their command; CoM on the pushed, ZMP-clamped LIPM.

    Args:
        robot: The robot (``model``, ``mass``, ``spec.foot``).
        q0: Initial configuration (model layout), shape (nq,).
        pushes: Push schedule (each push acts on the CoM).
        dt: Tick period [s].
        contact_height: A sole whose frame is within this height of the floor
            (the lower sole at ``q0``) is on the floor [m].
    """

    def __init__(
        self,
        robot: Robot,
        q0: ArrayLike,
        pushes: PushSchedule | None = None,
        *,
        dt: float = 1e-3,
        contact_height: float = 1e-3,
    ) -> None:
        super().__init__(pushes)
        self.robot = robot
        model: pin.Model = robot.model
        self.model = model
        self.data = model.createData()
        self._sole_ids = [model.getFrameId(f) for f in SOLE_FRAMES]
        # Each sole's own rectangle, in the order of SOLE_FRAMES (left, right).
        self._foot = tuple(robot.spec.foot.rectangles)
        self.contact_height = positive("contact_height", contact_height)
        q = finite_array("q0", q0, (model.nq,)).copy()
        v = np.zeros(model.nv)
        c, _ = self._com(q, v)
        soles = self._soles()
        self.floor_height = min(float(T[2, 3]) for T in soles)
        params = LipmParameters(
            mass=float(robot.mass),
            com_height=float(c[2]) - self.floor_height,
        )
        self.lipm = LipmPlant(params, c[:2], (0.0, 0.0), dt=dt, pushes=self.pushes)
        self._q, self._v = q, v
        self._polygon: SupportPolygon | None = None
        self._polygon_key: list[tuple[float, ...]] = []
        self._truth: PlantTruth | None = self._make_truth(c, np.zeros(3), soles, c[:2], np.zeros(3))
        self._last: tuple[Any, ...] = ()

    @property
    def t(self) -> float:
        """Current time [s]."""
        return self.lipm.t

    @property
    def dt(self) -> float:
        """Tick period [s]."""
        return self.lipm.dt

    def _com(
        self, q: NDArray[np.float64], v: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        pin.centerOfMass(self.model, self.data, q, v)  # and the joint placements
        return self.data.com[0].copy(), self.data.vcom[0].copy()

    def _soles(self) -> list[NDArray[np.float64]]:
        """The sole frames of the configuration :meth:`_com` was given (the sole frames
        alone, not every frame: ``updateFramePlacement``'s values are
        ``updateFramePlacements``')."""
        model, data = self.model, self.data
        return [
            np.asarray(pin.updateFramePlacement(model, data, i).homogeneous) for i in self._sole_ids
        ]

    def _support(self, soles: list[NDArray[np.float64]]) -> SupportPolygon | None:
        """Polygon of the soles on the floor (rebuilt only when they move by 1 um or more)."""
        contact = [
            k for k, T in enumerate(soles) if T[2, 3] - self.floor_height <= self.contact_height
        ]
        if not contact:
            return None
        in_contact = [soles[k] for k in contact]
        key: list[tuple[float, ...]] = [
            (float(k), T[0, 3], T[1, 3], T[0, 0], T[1, 0])
            for k, T in zip(contact, in_contact, strict=True)
        ]
        old = self._polygon_key
        if len(old) != len(key) or any(
            abs(a - b) >= 1e-6
            for k, o in zip(key, old, strict=True)
            for a, b in zip(k, o, strict=True)
        ):
            self._polygon = SupportPolygon.of_soles(in_contact, [self._foot[k] for k in contact])
            self._polygon_key = key
        return self._polygon

    def measure(self) -> JointState:
        """``(q, v)`` at the start of the tick (exact)."""
        return JointState._unchecked(self.t, self._q.copy(), self._v.copy())

    def measure_com(self) -> ComMeasurement:
        """The CoM state (the LIPM's horizontal state, the body's height)."""
        return self.lipm.measure_com()

    def apply(self, command: JointCommand) -> None:
        """Advance one tick with ``command`` (a :class:`~udewalk.walking.JointCommand`)."""
        q_d = np.asarray(command.q, dtype=np.float64)
        v_d = np.asarray(command.v, dtype=np.float64)
        zmp = np.asarray(command.p_world_zmp, dtype=np.float64)
        for name, arr, shape in (
            ("q", q_d, (self.model.nq,)),
            ("v", v_d, (self.model.nv,)),
            ("p_world_zmp", zmp, (2,)),
        ):
            if arr.shape != shape:
                raise ShapeError(f"command.{name}", shape, arr.shape)
        c_d, cd_d = self._com(q_d, v_d)
        soles = self._soles()
        self.lipm.set_support(self._support(soles))
        applied = self.lipm.step(zmp)
        c, cd = self.lipm.horizontal_state()
        q = q_d.copy()
        q[0:2] += c - c_d[:2]
        v = v_d.copy()
        R_world_base = pin.Quaternion(q[3:7]).toRotationMatrix()
        v[0:3] += R_world_base.T @ np.array([cd[0] - cd_d[0], cd[1] - cd_d[1], 0.0])
        self._q, self._v = q, v
        shift = np.array([c[0] - c_d[0], c[1] - c_d[1], 0.0])
        for T in soles:
            T[:3, 3] += shift
        self._truth = None
        self._last = (c, cd, c_d[2], cd_d[2], soles, applied)

    def _make_truth(
        self,
        p_world_com: NDArray[np.float64],
        v_world_com: NDArray[np.float64],
        soles: list[NDArray[np.float64]],
        zmp: NDArray[np.float64],
        push: NDArray[np.float64],
    ) -> PlantTruth:
        floor, height = self.floor_height, self.contact_height
        touching = np.array([T[2, 3] - floor <= height for T in soles])
        unknown = np.full((2, 3), np.nan)  # forces and CoPs are not modelled
        return unchecked(
            PlantTruth,
            t=self.t,
            p_world_com=p_world_com,
            v_world_com=v_world_com,
            push_force_in_world=np.asarray(push, dtype=float),
            feet_in_contact=touching,
            T_world_soles=np.stack(soles),
            foot_force_in_world=unknown,
            cop_in_world=unknown,
            p_world_zmp=np.asarray(zmp, dtype=float),
            non_foot_contact=False,
            base_height=float(self._q[2]) - self.floor_height,
            base_tilt=base_tilt(self._q[3:7]),
            min_leg_distance=math.nan,
            self_penetration=0.0,
            leg_contact=False,
        )

    def truth(self) -> PlantTruth:
        """Ground truth of the last tick (the state after it, the push and ZMP during it)."""
        if self._truth is None:
            c, cd, z, zd, soles, applied = self._last
            self._truth = self._make_truth(
                np.array([c[0], c[1], z]),
                np.array([cd[0], cd[1], zd]),
                soles,
                applied.zmp_applied,
                self.pushes.force_at(applied.t),
            )
        return self._truth
