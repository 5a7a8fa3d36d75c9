"""The one mapping between PlaCo's and the robot's (Pinocchio's) configurations.

PlaCo loads its own copy of the robot's URDF (with the ``left_foot``,
``right_foot`` and ``trunk`` frames), whose joint order may differ from the
:class:`~udewalk.robots.Robot` model's. Both have the free flyer first
(position, quaternion ``(x, y, z, w)``; velocities in the base frame), so the
base part is copied and the joints are mapped by name.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from udewalk.errors import RobotSpecError, ShapeError


class ConfigurationMap:
    """Index maps between a Pinocchio model and PlaCo's model of the same robot.

    Args:
        model: The robot's Pinocchio model (free-flyer root, 1-DoF joints).
        placo_model: PlaCo's Pinocchio model (``placo_robot.model``).

    Raises:
        RobotSpecError: A joint of ``model`` is missing from PlaCo's model, or
            the sizes differ.
    """

    def __init__(self, model: pin.Model, placo_model: Any) -> None:
        if model.nq != placo_model.nq or model.nv != placo_model.nv:
            raise RobotSpecError(
                f"PlaCo's model (nq={placo_model.nq}, nv={placo_model.nv}) differs from the"
                f" robot's (nq={model.nq}, nv={model.nv})"
            )
        q_model, v_model = list(range(7)), list(range(6))
        q_placo, v_placo = list(range(7)), list(range(6))
        for j in range(2, model.njoints):  # 0 is the universe, 1 the free flyer
            name = model.names[j]
            if not placo_model.existJointName(name):
                raise RobotSpecError(f"joint {name!r} is not in PlaCo's model")
            pj = placo_model.joints[placo_model.getJointId(name)]
            q_model.append(model.joints[j].idx_q)
            v_model.append(model.joints[j].idx_v)
            q_placo.append(pj.idx_q)
            v_placo.append(pj.idx_v)
        self.nq, self.nv = int(model.nq), int(model.nv)
        # model_q[q_model[i]] == placo_q[q_placo[i]]
        self._q_model = np.asarray(q_model, dtype=np.intp)
        self._v_model = np.asarray(v_model, dtype=np.intp)
        self._q_placo = np.asarray(q_placo, dtype=np.intp)
        self._v_placo = np.asarray(v_placo, dtype=np.intp)
        # Both models from one URDF usually keep one joint order: the maps are then
        # copies (every shipped robot).
        self._same = bool(
            np.array_equal(self._q_model, self._q_placo)
            and np.array_equal(self._q_model, np.arange(self.nq))
            and np.array_equal(self._v_model, self._v_placo)
            and np.array_equal(self._v_model, np.arange(self.nv))
        )

    def q_from_placo(self, q_placo: ArrayLike) -> NDArray[np.float64]:
        """PlaCo's configuration in the model's layout, shape (nq,)."""
        if self._same:
            return _copy_of("q_placo", q_placo, self.nq)
        q = np.empty(self.nq)
        q[self._q_model] = np.asarray(q_placo, dtype=float)[self._q_placo]
        return q

    def v_from_placo(self, v_placo: ArrayLike) -> NDArray[np.float64]:
        """PlaCo's velocity (or acceleration) in the model's layout, shape (nv,)."""
        if self._same:
            return _copy_of("v_placo", v_placo, self.nv)
        v = np.empty(self.nv)
        v[self._v_model] = np.asarray(v_placo, dtype=float)[self._v_placo]
        return v

    def q_to_placo(self, q: ArrayLike) -> NDArray[np.float64]:
        """The model's configuration in PlaCo's layout, shape (nq,)."""
        if self._same:
            return _copy_of("q", q, self.nq)
        out = np.empty(self.nq)
        out[self._q_placo] = np.asarray(q, dtype=float)[self._q_model]
        return out

    def v_to_placo(self, v: ArrayLike) -> NDArray[np.float64]:
        """The model's velocity in PlaCo's layout, shape (nv,)."""
        if self._same:
            return _copy_of("v", v, self.nv)
        out = np.empty(self.nv)
        out[self._v_placo] = np.asarray(v, dtype=float)[self._v_model]
        return out


def _copy_of(name: str, value: ArrayLike, n: int) -> NDArray[np.float64]:
    """A float copy of ``value``, shape (n,) (the maps' result when the layouts agree)."""
    out = np.array(value, dtype=float)
    if out.shape != (n,):
        raise ShapeError(name, (n,), out.shape)
    return out
