"""Per-tick logs of a run: the measured state, the controller's internals, the ground truth."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from udewalk.planning.base import STANCE_CODES
from udewalk.plants.base import PlantTruth
from udewalk.walking.joint_command import JointCommand
from udewalk.walking.walking_status import WalkingStatus

#: Order of the feet in the per-foot arrays.
FEET: tuple[str, str] = ("left", "right")
#: The per-tick scalars (float), columns of one block written once a tick, and
#: the value of a row before it is written.
_SCALARS: tuple[tuple[str, float], ...] = (
    ("t", 0.0),
    ("wholebody_com_error", math.nan),
    ("wholebody_solve_time", math.nan),
    ("ctrl_time", math.nan),
    ("plant_time", math.nan),
    ("base_height", 0.0),
    ("base_tilt", 0.0),
    ("com_speed", 0.0),
    ("dcm_margin", math.nan),
    ("min_leg_distance", math.nan),
    ("self_penetration", 0.0),
)
#: The per-tick vectors (float), each a block of columns of one array written
#: once a tick (in this order), its width and the value of a row before it is written.
_VECTORS: tuple[tuple[str, int, float], ...] = (
    ("com", 3, 0.0),
    ("com_ref", 3, 0.0),
    ("com_wholebody", 3, math.nan),
    ("zmp", 2, 0.0),
    ("zmp_cmd", 2, 0.0),
    ("zmp_ref", 2, 0.0),
    ("zmp_contact", 2, math.nan),
    ("d", 2, 0.0),
    ("d_hat", 2, 0.0),
    ("a_commanded", 2, 0.0),
    ("a_achieved", 2, 0.0),
    ("push_force", 3, 0.0),
    ("p_world_com_true", 3, 0.0),
)


class Recorder:
    """Preallocated per-tick arrays (the content of ``trajectory.npz``).

    Row ``k`` is tick ``k``: the state measured at its start (``t``, ``q``,
    ``com``), what the controller did (``com_ref``, ``d_hat``, ``zmp_cmd``,
    ``tau``, ...), and what the plant did over it (``zmp``, ``d``, contact
    forces, push); the balance signals (``base_height`` ... ``dcm_margin``) are
    the ground truth after the tick. With forces (``nu`` > 0: MuJoCo) also
    the self-collision signals (``self_penetration``, ``leg_contact``) of every
    tick; ``min_leg_distance`` is the plant's (MuJoCo's is sampled: see
    :attr:`~udewalk.plants.MujocoPlantOptions.leg_distance_period`).

    Args:
        capacity: Most ticks of the run.
        nq: Configuration size.
        nu: Number of torques (0: none recorded).
    """

    # Columns of the block of per-tick scalars (_SCALARS), set in __init__.
    t: NDArray[np.float64]
    wholebody_com_error: NDArray[np.float64]
    wholebody_solve_time: NDArray[np.float64]
    ctrl_time: NDArray[np.float64]
    plant_time: NDArray[np.float64]
    base_height: NDArray[np.float64]
    base_tilt: NDArray[np.float64]
    com_speed: NDArray[np.float64]
    dcm_margin: NDArray[np.float64]
    min_leg_distance: NDArray[np.float64]
    self_penetration: NDArray[np.float64]
    # Column blocks of the per-tick vectors (_VECTORS), set in __init__.
    com: NDArray[np.float64]
    com_ref: NDArray[np.float64]
    com_wholebody: NDArray[np.float64]
    zmp: NDArray[np.float64]
    zmp_cmd: NDArray[np.float64]
    zmp_ref: NDArray[np.float64]
    zmp_contact: NDArray[np.float64]
    d: NDArray[np.float64]
    d_hat: NDArray[np.float64]
    a_commanded: NDArray[np.float64]
    a_achieved: NDArray[np.float64]
    push_force: NDArray[np.float64]
    p_world_com_true: NDArray[np.float64]

    def __init__(self, capacity: int, nq: int, nu: int = 0) -> None:
        self.n = 0
        n = capacity
        # The scalars of a tick in one row (one write a tick); each is a column view.
        self._scalars = np.empty((n, len(_SCALARS)))
        for i, (name, initial) in enumerate(_SCALARS):
            column = self._scalars[:, i]
            column[:] = initial
            setattr(self, name, column)
        # The vectors of a tick in one row (one write a tick); each is a block view.
        self._vectors = np.empty((n, sum(width for _, width, _ in _VECTORS)))
        start = 0
        for name, width, initial in _VECTORS:
            block = self._vectors[:, start : start + width]
            block[:] = initial
            setattr(self, name, block)
            start += width
        self.q = np.zeros((n, nq))
        self.support = np.zeros(n, dtype=np.int8)
        self.feet_in_contact = np.zeros((n, 2), dtype=bool)
        self.T_world_soles = np.zeros((n, 2, 4, 4))  # true sole frames, for slip and tilt
        self.clamped = np.zeros(n, dtype=bool)
        self.nu = nu
        self.tau = np.zeros((n, nu))
        self.contact_force = np.full((n, 2, 3), np.nan)
        self.cop_in_world = np.full((n, 2, 3), np.nan)  # cop_in_sole is derived in arrays()
        self._T_world_soles_start = np.full((2, 4, 4), np.nan)  # before the first tick
        self.non_foot_contact = np.zeros(n, dtype=bool)
        self.leg_contact = np.zeros(n, dtype=bool)

    def add(
        self,
        *,
        t: float,
        q: NDArray[np.float64],
        com: NDArray[np.float64],
        status: WalkingStatus,
        command: JointCommand,
        before: PlantTruth,
        after: PlantTruth,
        mass: float,
        dcm_margin: float,
        ctrl_time: float,
        plant_time: float,
    ) -> None:
        """Record one tick (``before``/``after``: the plant's truth at the tick's start/end).

        ``before`` is the previous tick's ``after`` (the run loop's order); only the
        first tick's is kept.
        """
        k = self.n
        nu = self.nu
        v_com = after.v_world_com
        self._scalars[k] = (
            t,
            status.wholebody_com_error,
            status.wholebody_solve_time,
            ctrl_time,
            plant_time,
            after.base_height,
            after.base_tilt,
            math.hypot(v_com[0], v_com[1]),
            dcm_margin,
            after.min_leg_distance,
            after.self_penetration if nu else 0.0,
        )
        self.q[k] = q
        sample = status.sample
        zmp = after.p_world_zmp
        push = after.push_force_in_world
        # The row of _VECTORS, in its order. A plant that knows its ZMP (kinematic)
        # gives it; else the whole-body layer's.
        np.concatenate(
            (
                com,
                sample.p_world_com,
                status.p_world_com,
                zmp if nu == 0 and np.isfinite(zmp).all() else status.zmp_applied,
                status.zmp_commanded,
                sample.p_world_zmp,
                zmp,
                push[:2] / mass,
                status.d_hat,
                status.a_commanded,
                status.a_achieved,
                push,
                after.p_world_com,
            ),
            out=self._vectors[k],
        )
        self.support[k] = STANCE_CODES[sample.phase.stance]
        self.feet_in_contact[k] = after.feet_in_contact
        self.T_world_soles[k] = after.T_world_soles
        self.clamped[k] = status.clamped
        if nu:  # a plant with forces (and torques)
            if command.tau is not None:
                self.tau[k] = command.tau
            self.contact_force[k] = after.foot_force_in_world
            self.cop_in_world[k] = after.cop_in_world
            if k == 0:
                self._T_world_soles_start[:] = before.T_world_soles
            self.leg_contact[k] = after.leg_contact
        self.non_foot_contact[k] = after.non_foot_contact
        self.n = k + 1

    def cop_in_sole(self) -> NDArray[np.float64]:
        """Each foot's CoP in its sole frame at the tick's start [m], shape (n, 2, 2).

        NaN where the foot is unloaded (no CoP). Computed from the recorded
        world CoPs and sole frames, for all ticks at once.
        """
        n = self.n
        if n == 0:
            return np.zeros((0, 2, 2))
        T = np.concatenate((self._T_world_soles_start[None], self.T_world_soles[: n - 1]))
        offset = self.cop_in_world[:n] - T[:, :, :3, 3]
        local = np.einsum("nkji,nkj->nki", T[:, :, :3, :3], offset)
        return np.asarray(local[:, :, :2])

    def arrays(self) -> dict[str, NDArray[Any]]:
        """The recorded ticks (views of the first ``n`` rows)."""
        n = self.n
        out: dict[str, NDArray[Any]] = {
            name: getattr(self, name)[:n]
            for name in (
                "t",
                "q",
                "com",
                "com_ref",
                "com_wholebody",
                "zmp",
                "zmp_cmd",
                "zmp_ref",
                "zmp_contact",
                "support",
                "feet_in_contact",
                "T_world_soles",
                "d",
                "d_hat",
                "a_commanded",
                "a_achieved",
                "clamped",
                "wholebody_com_error",
                "wholebody_solve_time",
                "push_force",
                "ctrl_time",
                "plant_time",
                "base_height",
                "base_tilt",
                "com_speed",
                "dcm_margin",
                "non_foot_contact",
                "min_leg_distance",
            )
        }
        if self.nu:
            out["tau"] = self.tau[:n]
            out["contact_force"] = self.contact_force[:n]
            out["cop_in_sole"] = self.cop_in_sole()
            out["touching"] = self.feet_in_contact[:n]
            out["self_penetration"] = self.self_penetration[:n]
            out["leg_contact"] = self.leg_contact[:n]
        return out
