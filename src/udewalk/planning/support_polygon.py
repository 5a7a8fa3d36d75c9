"""Convex support polygons of the feet in the ground plane.

The left and right soles may have different rectangles (a spec's per-foot
``[foot.left]``/``[foot.right]``): :meth:`SupportPolygon.of_feet` takes one
length, width and offset for every sole or one per sole.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk._validation import finite_array, positive
from udewalk.errors import InvalidParameterError


def foot_rectangle(
    T_world_sole: ArrayLike, length: float, width: float, offset: ArrayLike = (0.0, 0.0)
) -> NDArray[np.float64]:
    """Ground-plane corners of a rectangular sole, counter-clockwise.

    Args:
        T_world_sole: Sole frame (x forward, z up) [m], shape (4, 4).
        length: Sole length along the sole's x axis [m].
        width: Sole width along the sole's y axis [m].
        offset: Centre of the rectangle in the sole frame [m], shape (2,).

    Returns:
        The corners ``(x, y)`` in world [m], shape (4, 2).
    """
    T = finite_array("T_world_sole", T_world_sole, (4, 4))
    half_l = positive("length", length) / 2.0
    half_w = positive("width", width) / 2.0
    o = finite_array("offset", offset, (2,))
    corners_in_sole = (
        np.array([[-half_l, -half_w], [half_l, -half_w], [half_l, half_w], [-half_l, half_w]]) + o
    )
    return corners_in_sole @ T[:2, :2].T + T[:2, 3]


class Rectangle(Protocol):
    """A sole rectangle in its sole frame (e.g. :class:`udewalk.robots.FootRectangle`)."""

    @property
    def length(self) -> float:
        """Extent along the sole's x [m]."""

    @property
    def width(self) -> float:
        """Extent along the sole's y [m]."""

    @property
    def offset(self) -> tuple[float, float]:
        """Centre in the sole frame [m]."""


def _per_sole(name: str, value: ArrayLike, n: int, shape: tuple[int, ...]) -> list[ArrayLike]:
    """``value`` for each of ``n`` soles: one value for all, or a sequence of ``n``."""
    array = np.asarray(value, dtype=float)
    if array.shape == shape:
        return [value] * n
    if array.shape == (n, *shape):
        return list(array)
    raise InvalidParameterError(
        name, value, f"needs shape {shape} (every sole) or {(n, *shape)} (one per sole)"
    )


def _cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def convex_hull(points: ArrayLike) -> NDArray[np.float64]:
    """Counter-clockwise convex hull of 2D points (Andrew's monotone chain).

    Collinear points on the hull are dropped.

    Args:
        points: Points [m], shape (N, 2) with N >= 3.

    Returns:
        Hull vertices [m], shape (M, 2), counter-clockwise.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3:
        raise InvalidParameterError(
            "points", f"array of shape {pts.shape}", "needs shape (N>=3, 2)"
        )
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    # On Python floats: the same products and differences as on numpy's scalars,
    # without their per-operation overhead.
    sorted_pts: list[tuple[float, float]] = [(x, y) for x, y in pts[order].tolist()]
    lower: list[tuple[float, float]] = []
    for p in sorted_pts:
        while len(lower) >= 2 and _cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in sorted_pts[::-1]:
        while len(upper) >= 2 and _cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    hull = np.array(lower[:-1] + upper[:-1], dtype=float).reshape(-1, 2)
    if len(hull) < 3:
        raise InvalidParameterError("points", pts.tolist(), "are collinear: no polygon")
    return hull


class SoleRectangles:
    """Support polygons of a robot's soles, each with a fixed rectangle.

    :meth:`of` is :meth:`SupportPolygon.of_feet` of the soles given (the same
    vertices, bit for bit) with the rectangles checked once, here, instead of at
    every call: for a loop that builds the polygon of the soles in contact every
    tick (the balance watch).

    Args:
        lengths: Sole length of each sole [m].
        widths: Sole width of each sole [m].
        offsets: Centre of each rectangle in its sole frame [m], shape (2,) each.
    """

    def __init__(
        self, lengths: Sequence[float], widths: Sequence[float], offsets: Sequence[ArrayLike]
    ) -> None:
        if not len(lengths) == len(widths) == len(offsets) > 0:
            raise InvalidParameterError(
                "lengths", len(lengths), "needs one length, width and offset per sole"
            )
        # foot_rectangle's corners in the sole frame, computed as it computes them.
        self._corners: list[NDArray[np.float64]] = []
        for length, width, offset in zip(lengths, widths, offsets, strict=True):
            half_l = positive("length", float(np.asarray(length))) / 2.0
            half_w = positive("width", float(np.asarray(width))) / 2.0
            o = finite_array("offset", offset, (2,))
            self._corners.append(
                np.array(
                    [[-half_l, -half_w], [half_l, -half_w], [half_l, half_w], [-half_l, half_w]]
                )
                + o
            )

    def of(
        self, T_world_soles: Sequence[NDArray[np.float64]], soles: Sequence[int]
    ) -> SupportPolygon:
        """The convex hull of the soles ``soles`` (indices) at ``T_world_soles`` (one
        finite (4, 4) frame per index, in that order)."""
        corners = np.concatenate(
            [
                self._corners[k] @ T[:2, :2].T + T[:2, 3]
                for k, T in zip(soles, T_world_soles, strict=True)
            ],
            axis=0,
        )
        if not np.isfinite(corners).all():
            raise InvalidParameterError("T_world_soles", corners.tolist(), "must be finite")
        return SupportPolygon._of_hull(convex_hull(corners))


@dataclass(frozen=True, eq=False)
class SupportPolygon:
    """A convex polygon in the ground plane (the region the ZMP may occupy).

    Attributes:
        vertices: Counter-clockwise vertices ``(x, y)`` [m], shape (M, 2), M >= 3.
    """

    vertices: NDArray[np.float64]
    # Inward unit normals n_i (M, 2) and offsets b_i (M,): inside iff n_i . p >= b_i.
    _normals: NDArray[np.float64] = field(init=False, repr=False)
    _offsets: NDArray[np.float64] = field(init=False, repr=False)
    # The same per edge as Python floats, for one point at a time (numpy's per-call
    # overhead is most of the work for a handful of edges): (n_x, n_y, b_i) and
    # (a_x, a_y, ab_x, ab_y, |ab|^2) with a the edge's start, ab the edge.
    _half_planes: tuple[tuple[float, float, float], ...] = field(init=False, repr=False)
    _edges: tuple[tuple[float, float, float, float, float], ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
            raise InvalidParameterError(
                "vertices", f"array of shape {v.shape}", "needs shape (M>=3, 2)"
            )
        if not np.all(np.isfinite(v)):
            raise InvalidParameterError("vertices", v.tolist(), "must be finite")
        edges = np.roll(v, -1, axis=0) - v
        turns = (
            edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1]
            - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
        )
        if np.any(turns <= 0.0):
            raise InvalidParameterError(
                "vertices", v.tolist(), "must be a strictly convex counter-clockwise polygon"
            )
        self._derive(v, edges)

    @classmethod
    def _of_hull(cls, hull: NDArray[np.float64]) -> SupportPolygon:
        """The polygon of :func:`convex_hull`'s vertices (counter-clockwise, strictly
        convex and collinear points dropped by construction: the checks of
        ``__post_init__`` are skipped, the derived arrays are the same)."""
        polygon = object.__new__(cls)
        polygon._derive(hull, np.roll(hull, -1, axis=0) - hull)
        return polygon

    def _derive(self, v: NDArray[np.float64], edges: NDArray[np.float64]) -> None:
        """Set the vertices ``v`` (M, 2) and what derives from them (``edges``: v[i+1] - v[i])."""
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        object.__setattr__(self, "_normals", normals)
        offsets = np.einsum("ij,ij->i", normals, v)
        object.__setattr__(self, "_offsets", offsets)
        object.__setattr__(
            self,
            "_half_planes",
            tuple(
                (nx, ny, b) for (nx, ny), b in zip(normals.tolist(), offsets.tolist(), strict=True)
            ),
        )
        object.__setattr__(
            self,
            "_edges",
            tuple(
                (ax, ay, ex, ey, ex * ex + ey * ey)
                for (ax, ay), (ex, ey) in zip(v.tolist(), edges.tolist(), strict=True)
            ),
        )

    @classmethod
    def of_feet(
        cls,
        T_world_soles: Sequence[ArrayLike],
        length: float | Sequence[float],
        width: float | Sequence[float],
        offset: ArrayLike = (0.0, 0.0),
    ) -> SupportPolygon:
        """The convex hull of one or more rectangular soles.

        Args:
            T_world_soles: Sole frames, each shape (4, 4).
            length: Sole length [m]: one for every sole, or one per sole.
            width: Sole width [m]: one for every sole, or one per sole.
            offset: Centre of the rectangle in each sole frame [m]: shape (2,)
                for every sole, or (n, 2) one per sole.
        """
        n = len(T_world_soles)
        if n == 0:
            raise InvalidParameterError("T_world_soles", [], "needs at least one sole")
        lengths = _per_sole("length", length, n, ())
        widths = _per_sole("width", width, n, ())
        offsets = _per_sole("offset", offset, n, (2,))
        corners = np.concatenate(
            [
                foot_rectangle(T, float(np.asarray(l_i)), float(np.asarray(w_i)), o_i)
                for T, l_i, w_i, o_i in zip(T_world_soles, lengths, widths, offsets, strict=True)
            ],
            axis=0,
        )
        # finite corners of rectangles of positive size: a strictly convex hull
        return cls._of_hull(convex_hull(corners))

    @classmethod
    def of_soles(
        cls, T_world_soles: Sequence[ArrayLike], rectangles: Sequence[Rectangle]
    ) -> SupportPolygon:
        """The convex hull of soles, each with its own rectangle.

        Args:
            T_world_soles: Sole frames, each shape (4, 4).
            rectangles: The rectangle of each sole, same order (anything with
                ``length``, ``width``, ``offset``, e.g.
                :meth:`udewalk.robots.FootSpec.rectangle`).
        """
        if len(rectangles) != len(T_world_soles):
            raise InvalidParameterError(
                "rectangles", len(rectangles), f"needs one per sole ({len(T_world_soles)})"
            )
        return cls.of_feet(
            T_world_soles,
            [r.length for r in rectangles],
            [r.width for r in rectangles],
            [tuple(r.offset) for r in rectangles] if rectangles else (0.0, 0.0),
        )

    def margin(self, point: ArrayLike) -> float:
        """Signed distance [m] from ``point`` to the boundary: > 0 inside, < 0 outside.

        Outside, this is minus the distance to the polygon only near an edge; near a
        vertex it is the largest violated half-plane distance (a lower bound of the
        true distance). Use :meth:`distance_outside` for the Euclidean distance.
        """
        x, y = _xy(point)
        return min(nx * x + ny * y - b for nx, ny, b in self._half_planes)

    def margins(self, points: ArrayLike) -> NDArray[np.float64]:
        """:meth:`margin` of each point [m], points of shape (T, 2) -> (T,)."""
        p = np.asarray(points, dtype=float)
        return np.min(p @ self._normals.T - self._offsets, axis=1)

    def contains(self, point: ArrayLike, tolerance: float = 1e-9) -> bool:
        """Whether ``point`` [m] is inside, allowing ``tolerance`` [m] outside."""
        x, y = _xy(point)
        bound = -tolerance
        return all(nx * x + ny * y - b >= bound for nx, ny, b in self._half_planes)

    def clamp(self, point: ArrayLike) -> NDArray[np.float64]:
        """The point of the polygon nearest to ``point`` [m] (itself when inside).

        Outside, the nearest of the edges' nearest points (each the projection
        on its edge clipped to the edge's ends); a few float operations per edge.
        """
        x, y = _xy(point)
        if all(nx * x + ny * y - b >= 0.0 for nx, ny, b in self._half_planes):
            return np.array([x, y])
        best, best_x, best_y = math.inf, x, y
        for ax, ay, ex, ey, e2 in self._edges:
            s = ((x - ax) * ex + (y - ay) * ey) / e2
            s = 0.0 if s < 0.0 else 1.0 if s > 1.0 else s
            cx, cy = ax + s * ex, ay + s * ey
            d = math.sqrt((cx - x) * (cx - x) + (cy - y) * (cy - y))
            if d < best:
                best, best_x, best_y = d, cx, cy
        return np.array([best_x, best_y])

    def distance_outside(self, point: ArrayLike) -> float:
        """Euclidean distance [m] from ``point`` to the polygon (0 inside)."""
        x, y = _xy(point)
        cx, cy = self.clamp((x, y)).tolist()
        return math.hypot(cx - x, cy - y)

    @property
    def centroid(self) -> NDArray[np.float64]:
        """Area centroid [m], shape (2,)."""
        v = self.vertices
        w = np.roll(v, -1, axis=0)
        cross = v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1]
        area = cross.sum() / 2.0
        return np.asarray(((v + w) * cross[:, None]).sum(axis=0) / (6.0 * area))


def _xy(point: ArrayLike) -> tuple[float, float]:
    """A 2D point as two Python floats (shape (2,) or it raises)."""
    p = np.asarray(point, dtype=float)
    if p.shape != (2,):
        raise InvalidParameterError("point", point, f"needs shape (2,), got {p.shape}")
    x, y = p.tolist()
    return x, y
