"""A walk reference held as arrays (no PlaCo object), made from another reference.

PlaCo's trajectories do not pickle: a plan made in another process (the resumed
walk's, :mod:`udewalk.walking.resume_planning`) comes back as this, made there
from the PlaCo reference.
"""

from __future__ import annotations

import bisect
import math
import mmap
import os
import tempfile
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import positive
from udewalk.planning.base import ReferenceSample, WalkReference
from udewalk.planning.placo_planner import PlacoWalkReference
from udewalk.planning.zmp_check import ZmpSupportCheck

#: A time within this fraction of ``dt`` of a grid time is that grid time: a
#: controller's clock (a simulator's sum of its steps) drifts from ``k dt`` by
#: rounding only.
GRID_TOLERANCE = 1e-6


class SampledWalkReference(WalkReference):
    """A reference's CoM pieces and its feet and trunk every ``dt``, read back.

    The CoM of a PlaCo plan is the generator's: on each of its samples the cubic
    of its position, velocity, acceleration and jerk there
    (:meth:`~udewalk.planning.placo_planner.PlacoWalkReference.com_pieces`; the
    same CoM as PlaCo's to rounding, ~1e-15 m); of another reference, its CoM
    every ``dt``. The soles and the trunk are the reference's every ``dt`` from its
    start. At a time on the grid (``t_start + k dt`` within :data:`GRID_TOLERANCE`
    ``dt``) a sample holds the ``k``-th ones bit for bit; between grid times they are
    interpolated linearly (the rotations too: within ``dt^2`` of one; no
    controller tick asks for such a time). A sample's phase is the one holding its
    time, as in the reference.

    Args:
        reference: The reference.
        dt: Grid period [s] (the control period).
    """

    def __init__(self, reference: WalkReference, dt: float) -> None:
        super().__init__(
            reference.phases,
            reference.footstep_plan,
            reference.omega,
            reference.sample_dt,
            reference.foot_length,
            reference.foot_width,
        )
        self.dt = positive("dt", dt)
        # One grid time past the end: a last tick asks for t and t + dt.
        n = int(math.floor((self.t_end - self.t_start) / self.dt + 1e-9)) + 2
        times = self.t_start + self.dt * np.arange(n)
        # Each CoM piece's start [s], and its middle and p, v, a, j there (13 floats).
        self._pieces: tuple[list[float], list[tuple[float, ...]]] | None = None
        self._com: NDArray[np.float64] | None = None  # (n, 3, 3): p, v, a every dt
        if isinstance(reference, PlacoWalkReference):
            begins, middles, pvaj = reference.com_pieces()
            self._pieces = (
                begins.tolist(),
                [(float(m), *map(float, x.ravel())) for m, x in zip(middles, pvaj, strict=True)],
            )
            self._poses: NDArray[np.float64] = reference.poses(times)
        else:
            com = np.empty((n, 3, 3))
            poses = np.empty((n, 41))
            for k, t in enumerate(times):
                s = reference.sample(float(t))
                com[k] = (s.p_world_com, s.v_world_com, s.a_world_com)
                poses[k, :16] = s.T_world_left.ravel()
                poses[k, 16:32] = s.T_world_right.ravel()
                poses[k, 32:] = s.R_world_trunk.ravel()
            self._com, self._poses = com, poses
        self._inv_omega2 = 1.0 / (self.omega * self.omega)
        self.zmp_check: ZmpSupportCheck | None = getattr(reference, "zmp_check", None)
        self._file: str | None = None

    @property
    def samples(self) -> int:
        """Number of grid times held."""
        return len(self._poses)

    # -------------------------------------------------------------- storage
    def store_poses(self, directory: str | Path) -> None:
        """Move the feet and trunk array to a file in ``directory`` (a pickle then
        carries its name only); :meth:`load_poses` maps it back."""
        fd, name = tempfile.mkstemp(prefix="plan-", suffix=".f64", dir=directory)
        with os.fdopen(fd, "wb") as f:
            f.write(np.ascontiguousarray(self._poses, dtype=np.float64).tobytes())
        self._file = name
        self._poses = np.empty((0, 41))

    def load_poses(self) -> None:
        """Map the file of :meth:`store_poses` (read-only, its pages read as the walk
        goes: no copy) and remove its name."""
        if self._file is None:
            return
        fd = os.open(self._file, os.O_RDONLY)
        try:
            mapped = mmap.mmap(fd, 0, prot=mmap.PROT_READ)
        finally:
            os.close(fd)
        os.unlink(self._file)
        self._file = None
        self._poses = np.frombuffer(mapped, dtype=np.float64).reshape(-1, 41)

    # -------------------------------------------------------------- reading
    def _where(self, t: float) -> tuple[int, float]:
        """The grid time at or before ``t`` (clamped) and the fraction to the next."""
        x = (t - self.t_start) / self.dt
        last = len(self._poses) - 1
        k = round(x)
        if abs(x - k) <= GRID_TOLERANCE or x <= 0.0 or x >= last:
            return min(max(k, 0), last), 0.0
        k = math.floor(x)
        return k, x - k

    def _pva(self, t: float) -> NDArray[np.float64]:
        """CoM position, velocity, acceleration at ``t``, shape (3, 3)."""
        if self._pieces is None:
            com = self._com
            assert com is not None
            k, w = self._where(t)
            return np.array(com[k]) if w == 0.0 else (1.0 - w) * com[k] + w * com[k + 1]
        begins, pieces = self._pieces
        tc = min(max(t, self.t_start), self.t_end - 1e-9)
        m, *pvaj = pieces[max(bisect.bisect_right(begins, tc) - 1, 0)]
        tau = tc - m
        # In floats (a tick's cost; numpy's per-call overhead is most of it on 3-vectors).
        rows = [
            [
                pvaj[x] + tau * (pvaj[3 + x] + tau * (pvaj[6 + x] / 2.0 + tau * pvaj[9 + x] / 6.0))
                for x in range(3)
            ],
            [pvaj[3 + x] + tau * (pvaj[6 + x] + tau * pvaj[9 + x] / 2.0) for x in range(3)],
            [pvaj[6 + x] + tau * pvaj[9 + x] for x in range(3)],
        ]
        return np.array(rows)

    def _pose(self, t: float) -> NDArray[np.float64]:
        k, w = self._where(t)
        poses = self._poses
        return np.array(poses[k]) if w == 0.0 else (1.0 - w) * poses[k] + w * poses[k + 1]

    def com(self, t: float) -> NDArray[np.float64]:
        """CoM position [m], shape (3,)."""
        return self._pva(t)[0]

    def zmp(self, t: float) -> NDArray[np.float64]:
        """ZMP [m], shape (2,): ``c - c'' / omega^2``."""
        pva = self._pva(t)
        return np.asarray(pva[0, :2] - pva[2, :2] * self._inv_omega2)

    def zmps(self, t: ArrayLike) -> NDArray[np.float64]:
        """ZMP [m] at each time of ``t`` [s], shape (n, 2)."""
        times = np.asarray(t, dtype=float).reshape(-1)
        out = np.empty((len(times), 2))
        for i, time in enumerate(times):
            out[i] = self.zmp(float(time))
        return out

    def sample(self, t: float) -> ReferenceSample:
        """The reference at ``t`` [s] (held at the ends)."""
        pva = self._pva(t)
        pose = self._pose(t)
        return ReferenceSample(
            t=t,
            p_world_com=pva[0],
            v_world_com=pva[1],
            a_world_com=pva[2],
            p_world_zmp=pva[0, :2] - pva[2, :2] * self._inv_omega2,
            T_world_left=pose[:16].reshape(4, 4),
            T_world_right=pose[16:32].reshape(4, 4),
            R_world_trunk=pose[32:].reshape(3, 3),
            phase=self.phase_at(min(max(t, self.t_start), self.t_end)),
        )
