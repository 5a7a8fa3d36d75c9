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


#: The contact forces and CoPs, not modelled (shape (2, 3), read-only: one for all truths).
_UNKNOWN = np.full((2, 3), np.nan)
_UNKNOWN.flags.writeable = False
#: ``feet_in_contact`` of each contact pattern of the two soles (read-only).
_FEET_IN_CONTACT: dict[tuple[bool, ...], NDArray[np.bool_]] = {}
for _pattern in ((False, False), (False, True), (True, False), (True, True)):
    _FEET_IN_CONTACT[_pattern] = np.array(_pattern)
    _FEET_IN_CONTACT[_pattern].flags.writeable = False
#: No push (read-only: one for all truths).
_NO_PUSH = np.zeros(3)
_NO_PUSH.flags.writeable = False


def base_tilt(quaternion_xyzw: NDArray[np.float64]) -> float:
    """Angle [rad] between the base z axis and the world z axis."""
    return _tilt(*np.asarray(quaternion_xyzw, dtype=float).tolist())


def _tilt(x: float, y: float, z: float, w: float) -> float:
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
        self._q_shape, self._v_shape = (model.nq,), (model.nv,)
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
        touching = [T[2, 3] - self.floor_height <= self.contact_height for T in soles]
        params = LipmParameters(
            mass=float(robot.mass),
            com_height=float(c[2]) - self.floor_height,
        )
        self.lipm = LipmPlant(params, c[:2], (0.0, 0.0), dt=dt, pushes=self.pushes)
        self._q, self._v = q, v
        self._polygon: SupportPolygon | None = None
        self._polygon_key: list[float] = []
        self._truth: PlantTruth | None = self._make_truth(
            c, np.zeros(3), soles, touching, c[:2], np.zeros(3)
        )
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

    def _soles(self) -> NDArray[np.float64]:
        """The sole frames of the configuration :meth:`_com` was given, shape (2, 4, 4)
        (the sole frames alone, not every frame: ``updateFramePlacement``'s values
        are ``updateFramePlacements``')."""
        model, data = self.model, self.data
        soles = np.empty((len(self._sole_ids), 4, 4))
        for k, i in enumerate(self._sole_ids):
            soles[k] = pin.updateFramePlacement(model, data, i).homogeneous
        return soles

    def _support(self, soles: NDArray[np.float64], touching: list[bool]) -> SupportPolygon | None:
        """Polygon of the soles on the floor (rebuilt only when they move by 1 um or more)."""
        contact = [k for k, on in enumerate(touching) if on]
        if not contact:
            return None
        # Each sole on the floor: its index, position (x, y) and x axis (x, y).
        frames = soles[:, :2, ::3].tolist()  # [[T00, T03], [T10, T13]] a sole
        key: list[float] = []
        for k in contact:
            (r00, x), (r10, y) = frames[k]
            key += (float(k), x, y, r00, r10)
        old = self._polygon_key
        moved = len(old) != len(key)
        if not moved:
            for a, b in zip(key, old, strict=True):
                if abs(a - b) >= 1e-6:
                    moved = True
                    break
        if moved:
            self._polygon = SupportPolygon.of_soles(
                [soles[k] for k in contact], [self._foot[k] for k in contact]
            )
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
        model = self.model
        q_d = np.asarray(command.q, dtype=np.float64)
        v_d = np.asarray(command.v, dtype=np.float64)
        zmp = np.asarray(command.p_world_zmp, dtype=np.float64)
        if q_d.shape != self._q_shape:
            raise ShapeError("command.q", self._q_shape, q_d.shape)
        if v_d.shape != self._v_shape:
            raise ShapeError("command.v", self._v_shape, v_d.shape)
        if zmp.shape != (2,):
            raise ShapeError("command.p_world_zmp", (2,), zmp.shape)
        zx, zy = zmp.tolist()
        if not (math.isfinite(zx) and math.isfinite(zy)):
            finite_array("p_world_zmp", zmp, (2,))  # raises, naming the value
        # The CoM of the command (and the joint placements for the soles).
        cx_d, cy_d, cz_d = pin.centerOfMass(model, self.data, q_d, v_d).tolist()
        vx_d, vy_d, vz_d = self.data.vcom[0].tolist()
        soles = self._soles()
        floor, height = self.floor_height, self.contact_height
        touching = [z - floor <= height for z in soles[:, 2, 3].tolist()]
        lipm = self.lipm
        lipm.set_support(self._support(soles, touching))
        t0 = lipm.t
        p, _, _, _ = lipm._advance(zmp)
        cx, cy, vx, vy = lipm._state
        # Elementwise as on numpy's arrays: q[0:2] += c - c_d[:2].
        sx, sy = cx - cx_d, cy - cy_d
        q = q_d.copy()
        q[0] += sx
        q[1] += sy
        v = v_d.copy()
        R_world_base = pin.Quaternion(q[3:7]).toRotationMatrix()
        v[0:3] += R_world_base.T @ np.array([vx - vx_d, vy - vy_d, 0.0])
        self._q, self._v = q, v
        # soles[:, :3, 3] += (sx, sy, 0.0), element by element.
        for k in range(len(soles)):
            soles[k, 0, 3] += sx
            soles[k, 1, 3] += sy
            soles[k, 2, 3] += 0.0
        self._truth = None
        self._last = (cx, cy, cz_d, vx, vy, vz_d, soles, touching, t0, p)

    def _make_truth(
        self,
        p_world_com: NDArray[np.float64],
        v_world_com: NDArray[np.float64],
        soles: NDArray[np.float64],
        touching: list[bool],
        zmp: NDArray[np.float64],
        push: NDArray[np.float64],
    ) -> PlantTruth:
        base_z, x, y, z, w = self._q[2:7].tolist()
        feet = _FEET_IN_CONTACT.get(tuple(touching))
        if feet is None:
            feet = np.array(touching)
        return unchecked(
            PlantTruth,
            t=self.t,
            p_world_com=p_world_com,
            v_world_com=v_world_com,
            push_force_in_world=np.asarray(push, dtype=float),
            feet_in_contact=feet,
            T_world_soles=soles,
            foot_force_in_world=_UNKNOWN,  # forces and CoPs are not modelled
            cop_in_world=_UNKNOWN,
            p_world_zmp=np.asarray(zmp, dtype=float),
            non_foot_contact=False,
            base_height=base_z - self.floor_height,
            base_tilt=_tilt(x, y, z, w),
            min_leg_distance=math.nan,
            self_penetration=0.0,
            leg_contact=False,
        )

    def truth(self) -> PlantTruth:
        """Ground truth of the last tick (the state after it, the push and ZMP during it)."""
        if self._truth is None:
            cx, cy, z, vx, vy, zd, soles, touching, t0, zmp = self._last
            pushes = self.pushes
            self._truth = self._make_truth(
                np.array([cx, cy, z]),
                np.array([vx, vy, zd]),
                soles,
                touching,
                zmp,
                pushes.force_at(t0) if pushes.pushes else _NO_PUSH,
            )
        return self._truth
