"""Support polygons: sole rectangles, convex hulls, margins and the ZMP clamp."""

import math

import numpy as np
import pytest

from udewalk.errors import InvalidParameterError
from udewalk.planning import SupportPolygon, convex_hull, foot_rectangle


def _T(x: float, y: float, yaw: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = [x, y]
    return T


def test_rotated_rectangle_corners():
    # A sole turned by 90 deg: its length lies along world y.
    corners = foot_rectangle(_T(1.0, 2.0, math.pi / 2), length=0.2, width=0.1)
    expected = {(1.05, 1.9), (1.05, 2.1), (0.95, 2.1), (0.95, 1.9)}
    assert {tuple(np.round(c, 12)) for c in corners} == expected


def test_hull_of_two_aligned_soles_is_their_bounding_box():
    poly = SupportPolygon.of_feet([_T(0, 0.1), _T(0, -0.1)], length=0.2, width=0.1)
    assert len(poly.vertices) == 4
    np.testing.assert_allclose(poly.vertices.min(axis=0), [-0.1, -0.15])
    np.testing.assert_allclose(poly.vertices.max(axis=0), [0.1, 0.15])
    np.testing.assert_allclose(poly.centroid, [0.0, 0.0], atol=1e-15)


def test_hull_of_staggered_soles_has_six_vertices_and_contains_all_corners():
    feet = [_T(0.0, 0.1), _T(0.3, -0.1)]
    poly = SupportPolygon.of_feet(feet, length=0.2, width=0.1)
    assert len(poly.vertices) == 6
    for T in feet:
        for corner in foot_rectangle(T, 0.2, 0.1):
            assert poly.margin(corner) > -1e-12


def test_margin_is_distance_to_nearest_edge_inside():
    poly = SupportPolygon.of_feet([_T(0, 0)], length=0.2, width=0.1)
    assert poly.margin([0.0, 0.0]) == pytest.approx(0.05)
    assert poly.margin([0.09, 0.0]) == pytest.approx(0.01)
    assert poly.margin([0.0, 0.07]) == pytest.approx(-0.02)
    assert poly.contains([0.1, 0.05]) and not poly.contains([0.1, 0.0501])


def test_clamp_projects_on_an_edge_or_a_vertex():
    poly = SupportPolygon.of_feet([_T(0, 0)], length=0.2, width=0.1)
    np.testing.assert_array_equal(poly.clamp([0.03, -0.02]), [0.03, -0.02])  # inside
    np.testing.assert_allclose(poly.clamp([0.03, 0.2]), [0.03, 0.05])  # across an edge
    np.testing.assert_allclose(poly.clamp([0.5, 0.5]), [0.1, 0.05])  # beyond a vertex
    assert poly.distance_outside([0.5, 0.05]) == pytest.approx(0.4)


def test_clamp_is_the_nearest_boundary_point_for_random_points():
    """Against brute force: the nearest of 40000 points spread on the boundary."""
    rng = np.random.default_rng(0)
    poly = SupportPolygon.of_feet([_T(0.0, 0.1, 0.3), _T(0.25, -0.12, -0.2)], 0.22, 0.13)
    v = poly.vertices
    s = np.linspace(0.0, 1.0, 10000, endpoint=False)[:, None]
    boundary = np.concatenate(
        [a + s * (b - a) for a, b in zip(v, np.roll(v, -1, axis=0), strict=True)]
    )
    for p in rng.uniform(-0.6, 0.8, size=(200, 2)):
        clamped = poly.clamp(p)
        if poly.margin(p) >= 0:
            np.testing.assert_array_equal(clamped, p)
            continue
        assert abs(poly.margin(clamped)) < 1e-12  # on the boundary
        brute = np.min(np.linalg.norm(boundary - p, axis=1))
        assert np.linalg.norm(clamped - p) <= brute + 1e-12
        assert np.linalg.norm(clamped - p) >= brute - 1e-4  # boundary spacing ~ 1e-4 m


def test_convex_hull_drops_interior_and_collinear_points():
    pts = [[0, 0], [1, 0], [2, 0], [2, 1], [0, 1], [1, 0.5]]
    hull = convex_hull(pts)
    assert {tuple(p) for p in hull} == {(0, 0), (2, 0), (2, 1), (0, 1)}


def test_bad_polygons_raise():
    with pytest.raises(InvalidParameterError, match="counter-clockwise"):
        SupportPolygon(np.array([[0, 0], [0, 1], [1, 1], [1, 0]], dtype=float))  # clockwise
    with pytest.raises(InvalidParameterError, match="vertices"):
        SupportPolygon(np.zeros((2, 2)))
    with pytest.raises(InvalidParameterError, match="collinear"):
        convex_hull([[0, 0], [1, 1], [2, 2]])
    with pytest.raises(InvalidParameterError, match="length"):
        foot_rectangle(np.eye(4), length=0.0, width=0.1)


class _OldPolygon:
    """The numpy implementation of margin/contains/clamp before the scalar fast path
    (commit 2d13715), kept as the reference the fast one must reproduce."""

    def __init__(self, v: np.ndarray) -> None:
        self.v = v
        edges = np.roll(v, -1, axis=0) - v
        normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
        self.normals = normals / np.linalg.norm(normals, axis=1, keepdims=True)
        self.offsets = np.einsum("ij,ij->i", self.normals, v)

    def margin(self, p: np.ndarray) -> float:
        return float(np.min(self.normals @ p - self.offsets))

    def contains(self, p: np.ndarray, tolerance: float = 1e-9) -> bool:
        return self.margin(p) >= -tolerance

    def clamp(self, p: np.ndarray) -> np.ndarray:
        if self.margin(p) >= 0.0:
            return p.copy()
        a = self.v
        ab = np.roll(a, -1, axis=0) - a
        s = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
        candidates = a + s[:, None] * ab
        return np.asarray(candidates[np.argmin(np.linalg.norm(candidates - p, axis=1))])


@pytest.mark.parametrize(
    "feet",
    [
        [_T(0.0, 0.0, 0.4)],  # one turned sole (4 vertices)
        [_T(0.0, 0.1, 0.3), _T(0.25, -0.12, -0.2)],  # staggered, turned (up to 8)
        [_T(0.0, 0.1), _T(0.0, -0.1)],  # side by side
    ],
)
def test_fast_margin_contains_clamp_equal_the_numpy_implementation(feet):
    rng = np.random.default_rng(1)
    poly = SupportPolygon.of_feet(feet, 0.22, 0.13)
    old = _OldPolygon(poly.vertices)
    points = np.concatenate(
        [
            rng.uniform(-0.6, 0.8, size=(3000, 2)),  # mostly outside, near every edge/vertex
            rng.uniform(-0.05, 0.05, size=(1000, 2)) + poly.centroid,  # inside
            poly.vertices + rng.normal(scale=1e-10, size=poly.vertices.shape),  # at vertices
        ]
    )
    for p in points:
        assert poly.margin(p) == pytest.approx(old.margin(p), abs=1e-15)
        np.testing.assert_allclose(poly.clamp(p), old.clamp(p), rtol=0.0, atol=1e-15)
        for tol in (0.0, 1e-9, 0.01):
            # (a point within round-off of an edge may fall either side)
            if abs(old.margin(p) + tol) > 1e-15:
                assert poly.contains(p, tol) == old.contains(p, tol)
        assert poly.distance_outside(p) == pytest.approx(
            float(np.linalg.norm(old.clamp(p) - p)), abs=1e-15
        )
    np.testing.assert_allclose(poly.margins(points), [old.margin(p) for p in points], atol=1e-15)


def test_clamp_returns_a_new_array_and_refuses_a_3d_point():
    poly = SupportPolygon.of_feet([_T(0, 0)], length=0.2, width=0.1)
    p = np.array([0.01, 0.0])
    out = poly.clamp(p)
    out[0] = 5.0
    assert p[0] == 0.01
    with pytest.raises(InvalidParameterError, match=r"shape \(2,\)"):
        poly.margin([0.0, 0.0, 0.0])
