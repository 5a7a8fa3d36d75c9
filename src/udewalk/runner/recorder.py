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

    def __init__(self, capacity: int, nq: int, nu: int = 0) -> None:
        self.n = 0
        n = capacity
        self.t = np.zeros(n)
        self.q = np.zeros((n, nq))
        self.com = np.zeros((n, 3))
        self.com_ref = np.zeros((n, 3))
        self.com_wholebody = np.full((n, 3), np.nan)
        self.zmp = np.zeros((n, 2))
        self.zmp_cmd = np.zeros((n, 2))
        self.zmp_ref = np.zeros((n, 2))
        self.zmp_contact = np.full((n, 2), np.nan)
        self.support = np.zeros(n, dtype=np.int8)
        self.feet_in_contact = np.zeros((n, 2), dtype=bool)
        self.T_world_soles = np.zeros((n, 2, 4, 4))  # true sole frames, for slip and tilt
        self.d = np.zeros((n, 2))
        self.d_hat = np.zeros((n, 2))
        self.a_commanded = np.zeros((n, 2))
        self.a_achieved = np.zeros((n, 2))
        self.clamped = np.zeros(n, dtype=bool)
        self.wholebody_com_error = np.full(n, np.nan)
        self.wholebody_solve_time = np.full(n, np.nan)
        self.nu = nu
        self.tau = np.zeros((n, nu))
        self.contact_force = np.full((n, 2, 3), np.nan)
        self.cop_in_world = np.full((n, 2, 3), np.nan)  # cop_in_sole is derived in arrays()
        self._T_world_soles_start = np.full((2, 4, 4), np.nan)  # before the first tick
        self.push_force = np.zeros((n, 3))
        self.ctrl_time = np.full(n, np.nan)
        self.plant_time = np.full(n, np.nan)
        self.base_height = np.zeros(n)
        self.base_tilt = np.zeros(n)
        self.com_speed = np.zeros(n)
        self.dcm_margin = np.full(n, np.nan)
        self.non_foot_contact = np.zeros(n, dtype=bool)
        self.min_leg_distance = np.full(n, np.nan)
        self.self_penetration = np.zeros(n)
        self.leg_contact = np.zeros(n, dtype=bool)
        self.p_world_com_true = np.zeros((n, 3))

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
        self.t[k] = t
        self.q[k] = q
        self.com[k] = com
        sample = status.sample
        self.com_ref[k] = sample.p_world_com
        self.com_wholebody[k] = status.p_world_com
        zmp = after.p_world_zmp
        # A plant that knows its ZMP (kinematic) gives it; else the whole-body layer's.
        self.zmp[k] = zmp if self.nu == 0 and np.isfinite(zmp).all() else status.zmp_applied
        self.zmp_contact[k] = zmp
        self.zmp_cmd[k] = status.zmp_commanded
        self.zmp_ref[k] = sample.p_world_zmp
        self.support[k] = STANCE_CODES[sample.phase.stance]
        self.feet_in_contact[k] = after.feet_in_contact
        self.T_world_soles[k] = after.T_world_soles
        push = after.push_force_in_world
        self.d[k] = push[:2] / mass
        self.d_hat[k] = status.d_hat
        self.a_commanded[k] = status.a_commanded
        self.a_achieved[k] = status.a_achieved
        self.clamped[k] = status.clamped
        self.wholebody_com_error[k] = status.wholebody_com_error
        self.wholebody_solve_time[k] = status.wholebody_solve_time
        if self.nu:  # a plant with forces (and torques)
            if command.tau is not None:
                self.tau[k] = command.tau
            self.contact_force[k] = after.foot_force_in_world
            self.cop_in_world[k] = after.cop_in_world
            if k == 0:
                self._T_world_soles_start[:] = before.T_world_soles
            self.self_penetration[k] = after.self_penetration
            self.leg_contact[k] = after.leg_contact
        self.push_force[k] = push
        self.ctrl_time[k] = ctrl_time
        self.plant_time[k] = plant_time
        self.base_height[k] = after.base_height
        self.base_tilt[k] = after.base_tilt
        v_com = after.v_world_com
        self.com_speed[k] = math.hypot(v_com[0], v_com[1])
        self.dcm_margin[k] = dcm_margin
        self.non_foot_contact[k] = after.non_foot_contact
        self.min_leg_distance[k] = after.min_leg_distance
        self.p_world_com_true[k] = after.p_world_com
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
