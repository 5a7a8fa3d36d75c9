"""Pure-numpy helpers of the viewers: transform decomposition, frame and push timing.

Nothing here imports meshcat, so these pieces are unit-tested without it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from udewalk._validation import positive
from udewalk.errors import InvalidParameterError, ShapeError


@dataclass(frozen=True)
class Decomposition:
    """A 4x4 transform split into three.js' position, quaternion and scale.

    ``T = translation(position) @ rotation(quaternion_xyzw) @ diag(scale)``.

    Attributes:
        position: Translation [m], shape (3,).
        quaternion_xyzw: Unit quaternion, scalar last (three.js order), shape (4,).
        scale: Per-axis scale, shape (3,); only ``scale[0]`` can be negative.
    """

    position: NDArray[np.float64]
    quaternion_xyzw: NDArray[np.float64]
    scale: NDArray[np.float64]


def threejs_decompose(T: NDArray[np.float64]) -> Decomposition:
    """Split a 4x4 transform exactly as three.js' ``Matrix4.decompose`` does.

    Why this exists (meshcat 0.3.2): a live ``set_transform`` sends the whole matrix and
    three.js decomposes it in the browser, so a mirrored mesh (Talos' right limbs carry
    ``meshScale = (1, -1, 1)``, which Pinocchio folds into the node transform
    ``T = oMg @ diag(s)``) renders correctly. An *animation* instead stores position and
    quaternion tracks computed in Python, and meshcat's ``animation.js_quaternion`` calls
    ``quaternion_from_matrix`` on the improper matrix ``R @ diag(1, -1, 1)``: the result
    is some unrelated rotation, and the mirror (scale) is not animated at all, so the
    right arm and leg are drawn twisted and unmirrored. three.js represents a matrix of
    negative determinant as a proper rotation times a scale whose *x* component is
    negative: ``R' = M diag(1/sx, 1/sy, 1/sz)`` with ``sx = -|M e_x|``. Tracks built from
    that split, plus a scale track, reproduce ``T`` exactly.

    Args:
        T: Homogeneous transform, shape (4, 4), whose 3x3 block is a rotation times a
            non-singular diagonal scale.

    Returns:
        The decomposition; ``compose(d)`` gives back ``T``.
    """
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4):
        raise ShapeError("T", (4, 4), T.shape)
    M = T[:3, :3]
    scale = np.linalg.norm(M, axis=0)  # column norms, (3,)
    if np.any(scale <= 0.0):
        raise InvalidParameterError("T", T.tolist(), "has a zero-length axis (singular scale)")
    if np.linalg.det(M) < 0.0:
        scale[0] = -scale[0]
    R = M / scale  # divides each column
    return Decomposition(T[:3, 3].copy(), _quaternion_xyzw_from_rotation(R), scale)


def _quaternion_xyzw_from_rotation(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """three.js ``Quaternion.setFromRotationMatrix`` (Shepperd's method), scalar last."""
    m11, m12, m13 = R[0]
    m21, m22, m23 = R[1]
    m31, m32, m33 = R[2]
    trace = m11 + m22 + m33
    if trace > 0.0:
        s = 0.5 / np.sqrt(trace + 1.0)
        q = (0.25 / s, (m32 - m23) * s, (m13 - m31) * s, (m21 - m12) * s)
    elif m11 > m22 and m11 > m33:
        s = 2.0 * np.sqrt(1.0 + m11 - m22 - m33)
        q = ((m32 - m23) / s, 0.25 * s, (m12 + m21) / s, (m13 + m31) / s)
    elif m22 > m33:
        s = 2.0 * np.sqrt(1.0 + m22 - m11 - m33)
        q = ((m13 - m31) / s, (m12 + m21) / s, 0.25 * s, (m23 + m32) / s)
    else:
        s = 2.0 * np.sqrt(1.0 + m33 - m11 - m22)
        q = ((m21 - m12) / s, (m13 + m31) / s, (m23 + m32) / s, 0.25 * s)
    w, x, y, z = q
    return np.array([x, y, z, w])


def compose(d: Decomposition) -> NDArray[np.float64]:
    """Inverse of :func:`threejs_decompose`: ``translation @ rotation @ diag(scale)``."""
    x, y, z, w = d.quaternion_xyzw
    R = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    T = np.eye(4)
    T[:3, :3] = R * d.scale
    T[:3, 3] = d.position
    return T


def make_quaternions_continuous(quaternions: NDArray[np.float64]) -> NDArray[np.float64]:
    """Flip signs so consecutive quaternions (rows, shape (N, 4)) have a positive dot."""
    q = np.array(quaternions, dtype=float)
    for k in range(1, len(q)):
        if np.dot(q[k - 1], q[k]) < 0.0:
            q[k] = -q[k]
    return q


def rotation_from_y_to(direction: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrix (3, 3) taking the unit *y* axis onto ``direction``.

    three.js cylinders and cones have their axis along *y*; this orients an arrow.
    """
    d = np.asarray(direction, dtype=float)
    norm = float(np.linalg.norm(d))
    if d.shape != (3,) or not np.isfinite(norm) or norm == 0.0:
        raise InvalidParameterError("direction", d.tolist(), "must be a finite non-zero 3-vector")
    d = d / norm
    e_y = np.array([0.0, 1.0, 0.0])
    c = float(np.dot(e_y, d))
    if c < -1.0 + 1e-12:  # antiparallel: half turn about x
        return np.diag([1.0, -1.0, -1.0])
    v = np.cross(e_y, d)
    V = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + V + V @ V / (1.0 + c)  # Rodrigues with sin = |v|, cos = c


def check_times(times: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return ``times`` [s] as a 1-D float array, raising unless finite and increasing."""
    t = np.asarray(times, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise InvalidParameterError("times", f"array of shape {t.shape}", "must be 1-D, non-empty")
    if not np.all(np.isfinite(t)):
        raise InvalidParameterError("times", "array with NaN or inf", "must be finite")
    if t.size > 1 and np.any(np.diff(t) <= 0.0):
        k = int(np.argmax(np.diff(t) <= 0.0))
        raise InvalidParameterError(
            "times", f"t[{k}]={t[k]}, t[{k + 1}]={t[k + 1]}", "must be strictly increasing"
        )
    return t


def frame_indices(times: NDArray[np.float64], fps: float) -> NDArray[np.int64]:
    """Indices of the samples to keep to replay ``times`` at about ``fps`` frames/s.

    For each grid time ``t0 + k / fps`` up to the last sample, the nearest sample is
    kept; duplicates are dropped (a trajectory sampled slower than ``fps`` keeps every
    sample) and the last sample is always kept, so the replay ends where the run ends.

    Args:
        times: Sample times [s], strictly increasing, shape (T,).
        fps: Target frame rate [1/s].

    Returns:
        Increasing sample indices, shape (F,), starting at 0 and ending at T - 1.
    """
    t = check_times(times)
    fps = positive("fps", fps)
    if t.size == 1:
        return np.zeros(1, dtype=np.int64)
    n_grid = int(np.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    grid = t[0] + np.arange(n_grid) / fps
    right = np.clip(np.searchsorted(t, grid), 1, t.size - 1)
    left = right - 1
    nearest = np.where(np.abs(t[left] - grid) <= np.abs(t[right] - grid), left, right)
    return np.unique(np.append(nearest, t.size - 1)).astype(np.int64)


def visibility_keys(
    start: float, duration: float, t_first: float, t_last: float, min_duration: float = 0.0
) -> list[tuple[float, bool]]:
    """Keyframes of a discrete visibility track showing an object on ``[start, end)``.

    ``end = start + max(duration, min_duration)``, so an impulse shorter than one
    replay frame still shows. Times are clipped to the replay ``[t_first, t_last]``;
    the track starts at ``t_first`` and has a key at ``t_last`` so that its clip lasts
    as long as the robot's.

    Returns:
        ``(time, visible)`` pairs [s], times increasing (a step track: each value holds
        until the next key).
    """
    end = start + max(duration, min_duration)
    keys: list[tuple[float, bool]] = [(t_first, bool(start <= t_first < end))]
    if t_first < start < t_last:
        keys.append((start, True))
    if max(t_first, start) < end < t_last:
        keys.append((end, False))
    if keys[-1][0] < t_last:
        keys.append((t_last, keys[-1][1] and t_last < end))
    return [(float(t), bool(v)) for t, v in keys]
