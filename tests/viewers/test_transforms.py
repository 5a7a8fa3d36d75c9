"""Transform decomposition, frame subsampling and push visibility (no meshcat needed)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from udewalk.errors import InvalidParameterError
from udewalk.viewers._transforms import (
    Decomposition,
    compose,
    frame_indices,
    make_quaternions_continuous,
    rotation_from_y_to,
    threejs_decompose,
    visibility_keys,
)


def _transform(R: np.ndarray, p: np.ndarray, scale: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R @ np.diag(scale)
    T[:3, 3] = p
    return T


def _rotations() -> list[np.ndarray]:
    # Random ones plus half turns about each axis and near them: every branch of
    # Shepperd's method (trace > 0, then the largest diagonal term x, y or z).
    half_turns = [Rotation.from_rotvec(np.pi * np.eye(3)[k]) for k in range(3)]
    tilted = [Rotation.from_rotvec(3.0 * np.array(v) / np.linalg.norm(v)) for v in np.eye(3) + 0.1]
    randoms = list(Rotation.random(40, random_state=7))
    return [r.as_matrix() for r in [Rotation.identity(), *half_turns, *tilted, *randoms]]


@pytest.mark.parametrize("mesh_scale", [(1.0, 1.0, 1.0), (1.0, -1.0, 1.0), (0.5, 2.0, -0.1)])
def test_decomposition_rebuilds_the_transform(mesh_scale: tuple[float, float, float]) -> None:
    rng = np.random.default_rng(3)
    for R in _rotations():
        T = _transform(R, rng.normal(size=3), np.array(mesh_scale))
        d = threejs_decompose(T)
        # Rebuilt with scipy, independently of compose(): rotation(q) @ diag(scale).
        R_q = Rotation.from_quat(d.quaternion_xyzw).as_matrix()  # scipy is scalar-last too
        np.testing.assert_allclose(R_q * d.scale, T[:3, :3], atol=1e-12)
        np.testing.assert_allclose(d.position, T[:3, 3], atol=0.0)
        np.testing.assert_allclose(compose(d), T, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(d.quaternion_xyzw), 1.0, atol=1e-12)
        # three.js puts the mirror on x: |s| per axis, x negated iff det < 0.
        expected = np.abs(mesh_scale) * np.array([np.sign(np.prod(mesh_scale)), 1.0, 1.0])
        np.testing.assert_allclose(d.scale, expected, atol=1e-12)


def test_mirror_about_y_is_a_half_turn_about_z_with_x_negated() -> None:
    # diag(1, -1, 1) = Rz(pi) @ diag(-1, 1, 1): three.js' split of a y-mirror.
    d = threejs_decompose(np.diag([1.0, -1.0, 1.0, 1.0]))
    assert abs(d.quaternion_xyzw[2]) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(d.scale, [-1.0, 1.0, 1.0])


def test_meshcat_animation_quaternion_is_wrong_for_mirrored_meshes() -> None:
    """The trap the decomposition avoids: meshcat 0.3.2's animation drops the mirror."""
    from meshcat.animation import js_quaternion

    R = Rotation.from_rotvec([0.3, -0.5, 0.8]).as_matrix()
    T = _transform(R, np.zeros(3), np.array([1.0, -1.0, 1.0]))
    naive = Decomposition(np.zeros(3), np.array(js_quaternion(T)), np.ones(3))
    assert np.max(np.abs(compose(naive) - T)) > 0.5
    np.testing.assert_allclose(compose(threejs_decompose(T)), T, atol=1e-12)


def test_decomposition_rejects_a_singular_scale() -> None:
    with pytest.raises(InvalidParameterError, match="zero-length axis"):
        threejs_decompose(np.diag([1.0, 0.0, 1.0, 1.0]))


def test_quaternions_are_made_continuous() -> None:
    q = Rotation.from_rotvec(np.outer(np.linspace(0, 3, 30), [0, 0, 1])).as_quat()
    flipped = q * np.where(np.arange(30) % 3 == 0, -1.0, 1.0)[:, None]
    fixed = make_quaternions_continuous(flipped)
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=1) > 0.0)
    np.testing.assert_allclose(np.abs(np.sum(fixed * q, axis=1)), 1.0, atol=1e-12)


@pytest.mark.parametrize(
    "direction", [(0, 1, 0), (0, -1, 0), (1, 0, 0), (0, 0, -3), (0.2, -0.9, 0.1), (1, 2, 3)]
)
def test_rotation_from_y_to_direction(direction: tuple[float, float, float]) -> None:
    d = np.array(direction, dtype=float)
    R = rotation_from_y_to(d)
    np.testing.assert_allclose(R @ [0, 1, 0], d / np.linalg.norm(d), atol=1e-12)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)


def test_rotation_from_y_rejects_a_zero_direction() -> None:
    with pytest.raises(InvalidParameterError, match="non-zero"):
        rotation_from_y_to(np.zeros(3))


def test_frames_of_a_1khz_run_at_25_fps() -> None:
    times = np.arange(2001) * 1e-3 + 0.5  # 2 s at 1 kHz, starting at 0.5 s
    idx = frame_indices(times, 25.0)
    assert idx.size == 51
    np.testing.assert_allclose(np.diff(times[idx]), 0.04, atol=1e-9)
    assert idx[0] == 0 and idx[-1] == times.size - 1


def test_frames_pick_the_nearest_irregular_sample_and_keep_the_last() -> None:
    rng = np.random.default_rng(0)
    times = np.cumsum(rng.uniform(0.001, 0.009, size=1000))
    idx = frame_indices(times, 30.0)
    grid = times[0] + np.arange(idx.size - 1) / 30.0
    for k, t_grid in enumerate(grid):
        assert abs(times[idx[k]] - t_grid) == pytest.approx(np.min(np.abs(times - t_grid)))
    assert idx[-1] == times.size - 1
    assert np.all(np.diff(idx) > 0)


def test_frames_keep_every_sample_of_a_slow_trajectory() -> None:
    times = np.arange(11) * 0.1  # 10 Hz < 25 fps
    np.testing.assert_array_equal(frame_indices(times, 25.0), np.arange(11))
    np.testing.assert_array_equal(frame_indices(np.array([3.0]), 25.0), [0])


@pytest.mark.parametrize(
    ("times", "match"),
    [([0.0, 0.1, 0.1], "strictly increasing"), ([0.0, np.nan], "finite"), ([], "non-empty")],
)
def test_frames_reject_bad_times(times: list[float], match: str) -> None:
    with pytest.raises(InvalidParameterError, match=match):
        frame_indices(np.array(times), 25.0)


def test_frames_reject_a_non_positive_fps() -> None:
    with pytest.raises(InvalidParameterError, match="fps"):
        frame_indices(np.arange(3.0), 0.0)


def _visible_at(keys: list[tuple[float, bool]], t: float) -> bool:
    """Value of a step track at ``t`` (three.js' discrete interpolation)."""
    value = keys[0][1]
    for t_key, v in keys:
        if t_key <= t:
            value = v
    return value


@pytest.mark.parametrize(
    ("start", "duration", "shown"),
    [
        (1.0, 0.5, (1.0, 1.5)),  # inside the replay
        (0.0, 0.2, (0.0, 0.2)),  # from the first frame
        (2.8, 1.0, (2.8, 3.0)),  # runs past the end
        (1.0, 0.01, (1.0, 1.04)),  # shorter than a frame: shown one frame (min_duration)
        (3.5, 0.1, None),  # after the end
    ],
)
def test_push_visibility_windows(
    start: float, duration: float, shown: tuple[float, float] | None
) -> None:
    keys = visibility_keys(start, duration, 0.0, 3.0, min_duration=0.04)
    times = [k[0] for k in keys]
    assert times[0] == 0.0 and times[-1] == 3.0 and times == sorted(times)
    for t in np.linspace(0.0, 3.0, 301):
        expected = shown is not None and shown[0] <= t < shown[1] - 1e-12
        if shown is not None and shown[1] >= 3.0 and t == 3.0:
            expected = True  # still acting when the replay ends
        assert _visible_at(keys, t) == expected, t
