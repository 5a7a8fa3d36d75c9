"""The recorded trajectories of a walk and the metrics computed from them."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

# Files are written through udewalk.io (strict JSON, atomic); still importable from here.
from udewalk.io import write_json_atomic as write_json_atomic
from udewalk.io import write_npz_atomic as write_npz_atomic
from udewalk.planning.base import STANCE_CODES, WalkReference

#: Tolerances of the joint feasibility checks: position [rad], velocity (relative).
POSITION_TOLERANCE = 1e-6
VELOCITY_TOLERANCE = 1e-6
#: How far outside [m] the ZMP may be and still count as inside (round-off).
ZMP_TOLERANCE = 1e-9


class WalkRecorder:
    """Preallocated per-tick logs of a walk (the content of ``trajectory.npz``).

    Args:
        capacity: Number of ticks of the run.
        nq: Configuration size (0 to record no configuration).
    """

    def __init__(self, capacity: int, nq: int) -> None:
        self.n = 0
        self.t = np.zeros(capacity)
        self.q = np.zeros((capacity, nq))
        self.com = np.zeros((capacity, 3))
        self.com_ref = np.zeros((capacity, 3))
        self.com_wholebody = np.full((capacity, 3), np.nan)
        self.zmp = np.zeros((capacity, 2))
        self.zmp_cmd = np.zeros((capacity, 2))
        self.zmp_ref = np.zeros((capacity, 2))
        self.support = np.zeros(capacity, dtype=np.int8)
        self.d = np.zeros((capacity, 2))
        self.d_hat = np.zeros((capacity, 2))
        self.clamped = np.zeros(capacity, dtype=bool)
        self.wholebody_com_error = np.full(capacity, np.nan)
        self.wholebody_solve_time = np.full(capacity, np.nan)

    def add(
        self,
        *,
        t: float,
        q: NDArray[np.float64] | None,
        com: NDArray[np.float64],
        com_ref: NDArray[np.float64],
        com_wholebody: NDArray[np.float64],
        zmp: NDArray[np.float64],
        zmp_cmd: NDArray[np.float64],
        zmp_ref: NDArray[np.float64],
        stance: str,
        d: NDArray[np.float64],
        d_hat: NDArray[np.float64],
        clamped: bool,
        wholebody_com_error: float,
        wholebody_solve_time: float,
    ) -> None:
        """Record one tick."""
        k = self.n
        self.t[k] = t
        if q is not None and self.q.shape[1]:
            self.q[k] = q
        self.com[k] = com
        self.com_ref[k] = com_ref
        self.com_wholebody[k] = com_wholebody
        self.zmp[k] = zmp
        self.zmp_cmd[k] = zmp_cmd
        self.zmp_ref[k] = zmp_ref
        self.support[k] = STANCE_CODES[stance]
        self.d[k] = d
        self.d_hat[k] = d_hat
        self.clamped[k] = clamped
        self.wholebody_com_error[k] = wholebody_com_error
        self.wholebody_solve_time[k] = wholebody_solve_time
        self.n = k + 1

    def arrays(self) -> dict[str, NDArray[Any]]:
        """The recorded ticks (a view of the first ``n`` rows of each log)."""
        n = self.n
        return {
            "t": self.t[:n],
            "q": self.q[:n],
            "com": self.com[:n],
            "com_ref": self.com_ref[:n],
            "com_wholebody": self.com_wholebody[:n],
            "zmp": self.zmp[:n],
            "zmp_cmd": self.zmp_cmd[:n],
            "zmp_ref": self.zmp_ref[:n],
            "support": self.support[:n],
            "d": self.d[:n],
            "d_hat": self.d_hat[:n],
            "clamped": self.clamped[:n],
            "wholebody_com_error": self.wholebody_com_error[:n],
            "wholebody_solve_time": self.wholebody_solve_time[:n],
        }


@dataclass(frozen=True)
class JointFeasibility:
    """Joint limit checks over a recorded trajectory.

    Attributes:
        position_violations: Number of (sample, joint) pairs outside the position
            limits by more than :data:`POSITION_TOLERANCE`.
        velocity_violations: Number of (tick, joint) pairs whose finite-difference
            velocity exceeds the limit by more than :data:`VELOCITY_TOLERANCE` (relative).
        max_velocity_ratio: Largest ``|v| / v_max`` over ticks and joints.
        worst_velocity_joint: Joint of ``max_velocity_ratio``.
    """

    position_violations: int
    velocity_violations: int
    max_velocity_ratio: float
    worst_velocity_joint: str


def joint_feasibility(
    q: NDArray[np.float64],
    dt: float,
    joint_names: tuple[str, ...],
    position_lower: NDArray[np.float64],
    position_upper: NDArray[np.float64],
    velocity_limit: NDArray[np.float64],
) -> JointFeasibility:
    """Check every sample of ``q`` (shape (T, 7 + n)) against the URDF limits.

    Velocities are finite differences of consecutive samples over ``dt`` (the
    joints are 1-DoF, so ``q[7:]`` differences are exact).
    """
    joints = q[:, 7:]
    outside = (joints < position_lower - POSITION_TOLERANCE) | (
        joints > position_upper + POSITION_TOLERANCE
    )
    if len(q) < 2:
        return JointFeasibility(int(outside.sum()), 0, 0.0, "")
    velocity = np.diff(joints, axis=0) / dt
    ratio = np.abs(velocity) / velocity_limit
    worst = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
    return JointFeasibility(
        position_violations=int(outside.sum()),
        velocity_violations=int((ratio > 1.0 + VELOCITY_TOLERANCE).sum()),
        max_velocity_ratio=float(ratio[worst]),
        worst_velocity_joint=joint_names[int(worst[1])],
    )


def zmp_margins(
    reference: WalkReference, t: NDArray[np.float64], zmp: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Signed distance [m] of each ZMP sample to the polygon of its phase (> 0 inside).

    A sample belongs to the phase :meth:`WalkReference.phase_at` gives (phases
    are half-open; times outside the walk take the first or last phase).
    """
    starts = np.array([phase.t_start for phase in reference.phases])
    index = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
    margins = np.empty(len(t))
    for i, phase in enumerate(reference.phases):
        mask = index == i
        if np.any(mask):
            margins[mask] = phase.polygon.margins(zmp[mask])
    return margins


def rms(x: NDArray[np.float64]) -> float:
    """Root mean square of the row norms of ``x`` (shape (T, k)); NaN when empty."""
    if len(x) == 0:
        return math.nan
    return float(np.sqrt(np.mean(np.sum(x * x, axis=1))))
