"""A saved run: the ``trajectory.npz`` schema, loading it back, and signals derived from it.

``udewalk walk --out DIR`` writes ``DIR/summary.json`` (strict JSON, the run's settings
and metrics) and ``DIR/trajectory.npz`` (NumPy arrays, ``numpy.load``). ``udewalk plot
DIR`` and ``udewalk replay DIR`` rebuild the plots and ``replay.html`` from them.

Conventions of ``trajectory.npz``: SI units (m, s, N, N m, rad); positions, forces and
velocities in the world frame (x forward at the start, z up, the ground at z = 0)
unless the key says otherwise; one row per control tick (``n`` ticks, ``dt`` apart,
``summary.json``'s ``dt_s``), row ``k`` holds the state measured at the start of tick
``k`` and what the controller and the plant did over it; the balance signals are the
plant's ground truth after the tick. NaN marks a value that does not exist on that
tick or plant (e.g. a CoP without contact).

Per tick (first axis ``n``):

=======================  ===========  =====================================================
key                      shape        meaning
=======================  ===========  =====================================================
``t``                    (n,)         time [s]
``q``                    (n, nq)      configuration, Pinocchio layout: base position [m],
                                      base quaternion (x, y, z, w), then joints [rad] in
                                      ``joint_names`` order; (n, 0) on the LIPM-only runs
``com``                  (n, 3)       CoM the controller measured [m]
``com_ref``              (n, 3)       reference CoM of the walk pattern [m]
``com_wholebody``        (n, 3)       CoM the whole-body layer reached [m]
``zmp``                  (n, 2)       ZMP applied to the plant [m]
``zmp_cmd``              (n, 2)       ZMP the CoM controller commanded [m]
``zmp_ref``              (n, 2)       planned ZMP [m]
``zmp_contact``          (n, 2)       ZMP of the measured contact forces [m] (NaN: none)
``support``              (n,)         planned support, int8 (``support_codes``)
``feet_in_contact``      (n, 2)       bool, left and right foot touching the ground
``T_world_soles``        (n, 2, 4, 4) left and right sole frames, plant ground truth [m]
``d``                    (n, 2)       true disturbance, push force / mass [m/s^2]
``d_hat``                (n, 2)       UDE estimate of ``d`` [m/s^2] (0 for SFC)
``a_commanded``          (n, 2)       commanded horizontal CoM acceleration [m/s^2]
``a_achieved``           (n, 2)       achieved horizontal CoM acceleration [m/s^2]
``clamped``              (n,)         bool, the commanded ZMP was clamped to the support
``wholebody_com_error``  (n,)         whole-body CoM minus reference, norm [m]
``wholebody_solve_time`` (n,)         whole-body QP solve time [s]
``push_force``           (n, 3)       external push force [N]
``ctrl_time``            (n,)         controller wall time per tick [s]
``plant_time``           (n,)         plant wall time per tick [s]
``base_height``          (n,)         base (floating joint) height [m]
``base_tilt``            (n,)         angle between base z axis and world z [rad]
``com_speed``            (n,)         horizontal CoM speed [m/s]
``dcm_margin``           (n,)         capture point to the support polygon's edge [m],
                                      > 0 inside (NaN before the balance watch starts)
``non_foot_contact``     (n,)         bool, a body other than a sole touches the ground
``min_leg_distance``     (n,)         smallest left-right leg geometry distance [m]
``tau``                  (n, nu)      joint torques [N m] (MuJoCo plant only)
``contact_force``        (n, 2, 3)    contact force per foot (left, right) [N]
``cop_in_sole``          (n, 2, 2)    centre of pressure per foot in its sole frame [m]
``touching``             (n, 2)       bool, as ``feet_in_contact`` (MuJoCo plant)
=======================  ===========  =====================================================

Constants: ``footsteps`` (N, 4, 4) sole transforms ``T_world_sole`` of the plan (the two
initial soles first, the flying foot first; z up, x forward); ``footstep_sides`` (N,)
``"left"``/``"right"``; ``footstep_corners`` (N, 4, 2) each sole rectangle's corners
(x, y) [m], counter-clockwise; ``phases`` (P, 3) rows ``(t_start [s], t_end [s], support
code)``; ``phase_polygons`` (P, M, 2) each phase's support polygon (x, y) [m],
counter-clockwise, rows of NaN after its last vertex; ``support_codes`` strings
``"<code>=<name>"`` (0 double, 1 left, 2 right stance); ``joint_names`` (nu,) actuated
joints in ``q``/``tau`` order; ``joint_position_limits`` (2, nu) lower and upper joint
limits [rad] (whole-body runs); on MuJoCo also ``tau_limit`` (nu,) [N m], ``friction``
(mu), ``sole_bounds`` (2, 2) rows x and y, each (min, max) [m] in the sole frame (the
rectangle inside both feet), ``sole_bounds_per_foot`` (2, 2, 2) the same for each foot
in ``feet`` order (feet whose rectangles differ), and ``feet`` (``"left"``, ``"right"``).

Steps: ``--steps N`` plans N swing phases; the last brings the feet side by side,
so N steps advance the robot by ``(N - 1) * step_length``.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from udewalk.errors import InvalidParameterError

GRAVITY = 9.81  # [m/s^2]


@dataclass(frozen=True)
class SavedRun:
    """A run folder read back.

    Attributes:
        path: The folder.
        summary: ``summary.json``.
        data: The arrays of ``trajectory.npz`` (keys as in the module docstring).
    """

    path: Path
    summary: dict[str, Any]
    data: dict[str, NDArray[Any]]

    def footsteps(self) -> tuple[WalkGeometry, tuple[AdjustedFootstep, ...]]:
        """The run's planned geometry and its recovery steps against it (the plots and
        the replay draw both)."""
        geometry = WalkGeometry.from_arrays(self.data)
        return geometry, adjusted_footsteps(self.summary.get("stepping"), geometry)


def load_run(path: str | Path) -> SavedRun:
    """Read ``summary.json`` and ``trajectory.npz`` of a run folder.

    Raises:
        InvalidParameterError: The folder has no readable summary or trajectory.
    """
    folder = Path(path)
    summary_path, trajectory_path = folder / "summary.json", folder / "trajectory.npz"
    for p in (summary_path, trajectory_path):
        if not p.is_file():
            raise InvalidParameterError("run", str(folder), f"has no {p.name} (not a run folder?)")
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
        with np.load(trajectory_path, allow_pickle=False) as npz:
            data = {k: npz[k] for k in npz.files}
    except (ValueError, OSError) as e:
        raise InvalidParameterError("run", str(folder), f"cannot be read: {e}") from e
    if "t" not in data or not isinstance(summary, dict):
        raise InvalidParameterError("run", str(folder), "trajectory.npz has no 't'")
    return SavedRun(folder, summary, data)


def capture_point(
    t: ArrayLike,
    p_world_com: ArrayLike,
    *,
    ground_height: float = 0.0,
    gravity: float = GRAVITY,
) -> NDArray[np.float64]:
    """Instantaneous capture point of a sampled CoM motion, shape (n, 2) [m].

    .. math:: \\xi = c + \\dot c / \\omega, \\quad \\omega = \\sqrt{g / (c_z - z_0)}

    with the CoM velocity from central differences of the samples (one-sided at the
    ends) and ``omega`` from each sample's height above the ground ``z_0``.

    Args:
        t: Sample times [s], strictly increasing, shape (n,), n >= 2.
        p_world_com: CoM positions [m], shape (n, 3).
        ground_height: Ground height ``z_0`` [m].
        gravity: [m/s^2].
    """
    times = np.asarray(t, dtype=float)
    c = np.asarray(p_world_com, dtype=float)
    if times.ndim != 1 or times.size < 2 or c.shape != (times.size, 3):
        raise InvalidParameterError(
            "p_world_com", f"shape {c.shape} with t of shape {times.shape}", "needs (n>=2, 3)"
        )
    height = c[:, 2] - ground_height
    if np.any(height <= 0.0):
        raise InvalidParameterError("p_world_com", "CoM at or below the ground", "needs z > z_0")
    v = np.gradient(c[:, :2], times, axis=0)
    omega = np.sqrt(gravity / height)
    return np.asarray(c[:, :2] + v / omega[:, None])


def footstep_sides(T_world_soles: ArrayLike) -> list[str]:
    """Side of each planned footstep from the plan's order (flying foot first, then
    alternating) and the initial soles' lateral offset.

    The left initial sole is the one further along the other's y axis.
    """
    T = np.asarray(T_world_soles, dtype=float)
    if T.ndim != 3 or T.shape[1:] != (4, 4) or len(T) < 2:
        raise InvalidParameterError("T_world_soles", f"shape {T.shape}", "needs (N>=2, 4, 4)")
    y_first_in_second = T[1, :3, :3].T @ (T[0, :3, 3] - T[1, :3, 3])
    first = "left" if y_first_in_second[1] > 0.0 else "right"
    other = "right" if first == "left" else "left"
    return [first if k % 2 == 0 else other for k in range(len(T))]


@dataclass(frozen=True)
class GeometryPhase:
    """A support phase as plots and the replay draw it.

    Attributes:
        t_start: Start time [s].
        t_end: End time [s].
        stance: ``"double"``, ``"left"`` or ``"right"``.
        vertices: Counter-clockwise support polygon [m], shape (M, 2).
    """

    t_start: float
    t_end: float
    stance: str
    vertices: NDArray[np.float64]

    @property
    def is_double(self) -> bool:
        """Whether both feet are on the ground."""
        return self.stance == "double"


@dataclass(frozen=True)
class GeometryFootstep:
    """A planned footstep: its side, sole frame (4, 4) and sole rectangle (4, 2) [m]."""

    side: str
    T_world_sole: NDArray[np.float64]
    corners: NDArray[np.float64]

    @property
    def p_world_sole(self) -> NDArray[np.float64]:
        """Sole centre [m], shape (3,)."""
        return np.asarray(self.T_world_sole[:3, 3])


_CODE_STANCES = {0: "double", 1: "left", 2: "right"}


@dataclass(frozen=True)
class WalkGeometry:
    """The planned supports and footsteps of a walk, from its plan or a saved run.

    Attributes:
        phases: Support phases in time order.
        footsteps: Footsteps in plan order.
    """

    phases: tuple[GeometryPhase, ...]
    footsteps: tuple[GeometryFootstep, ...]

    @classmethod
    def from_reference(cls, reference: Any) -> WalkGeometry:
        """From a planned ``WalkReference`` (its phases and footstep plan)."""
        phases = tuple(
            GeometryPhase(p.t_start, p.t_end, p.stance, np.asarray(p.polygon.vertices))
            for p in reference.phases
        )
        footsteps = tuple(
            GeometryFootstep(
                f.side,
                np.asarray(f.T_world_sole),
                np.asarray(reference.footstep_polygon(f).vertices),
            )
            for f in reference.footstep_plan.footsteps
        )
        return cls(phases, footsteps)

    def arrays(self) -> dict[str, NDArray[Any]]:
        """The ``trajectory.npz`` constants that rebuild it (see the module docstring)."""
        m = max((len(p.vertices) for p in self.phases), default=3)
        polygons = np.full((len(self.phases), m, 2), np.nan)
        for k, p in enumerate(self.phases):
            polygons[k, : len(p.vertices)] = p.vertices
        return {
            "footsteps": np.array([f.T_world_sole for f in self.footsteps]),
            "footstep_sides": np.array([f.side for f in self.footsteps]),
            "footstep_corners": np.array([f.corners for f in self.footsteps]),
            "phase_polygons": polygons,
        }

    @classmethod
    def from_arrays(cls, data: dict[str, NDArray[Any]]) -> WalkGeometry:
        """From the arrays of a saved run (``phases``, ``phase_polygons``, ``footstep_*``)."""
        missing = [
            k
            for k in ("phases", "phase_polygons", "footsteps", "footstep_corners")
            if k not in data
        ]
        if missing:
            raise InvalidParameterError(
                "trajectory.npz", f"no {', '.join(missing)}", "was saved by an older udewalk"
            )
        phases = []
        for (t0, t1, code), polygon in zip(data["phases"], data["phase_polygons"], strict=True):
            vertices = polygon[np.all(np.isfinite(polygon), axis=1)]
            phases.append(GeometryPhase(float(t0), float(t1), _CODE_STANCES[int(code)], vertices))
        T = data["footsteps"]
        sides = (
            [str(s) for s in data["footstep_sides"]]
            if "footstep_sides" in data
            else footstep_sides(T)
        )
        footsteps = tuple(
            GeometryFootstep(side, T_k, corners)
            for side, T_k, corners in zip(sides, T, data["footstep_corners"], strict=True)
        )
        return cls(tuple(phases), footsteps)


#: A step's nominal footstep is the plan's footstep of its side within this of it [m].
NOMINAL_MATCH_DISTANCE = 0.02


@dataclass(frozen=True)
class AdjustedFootstep:
    """A recovery step as the plots and the replay draw it: the footstep it replaced
    and the footstep it was moved to.

    Attributes:
        t: When the step was adjusted [s].
        side: ``"left"`` or ``"right"``.
        kind: The step's kind in the summary (``"walking"``, ``"standing"``, ...).
        T_world_nominal: The footstep it replaced (the plan's, or where the foot
            stood), (4, 4).
        T_world_adjusted: The landing last planned, (4, 4).
        corners_nominal: The nominal sole rectangle (x, y) [m], (4, 2).
        corners_adjusted: The adjusted sole rectangle (x, y) [m], (4, 2).
        replaced: Index of the nominal footstep in the plan's footsteps, or None.
        landed: Measured landing (x, y) [m], or None (it did not touch down).
    """

    t: float
    side: str
    kind: str
    T_world_nominal: NDArray[np.float64]
    T_world_adjusted: NDArray[np.float64]
    corners_nominal: NDArray[np.float64]
    corners_adjusted: NDArray[np.float64]
    replaced: int | None
    landed: NDArray[np.float64] | None

    @property
    def shift_m(self) -> float:
        """Distance from the nominal to the adjusted sole centre [m]."""
        return float(np.linalg.norm(self.T_world_adjusted[:2, 3] - self.T_world_nominal[:2, 3]))


def _yaw_transform(xy: Any, yaw: float, z: float) -> NDArray[np.float64]:
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = np.asarray(xy, dtype=float)[:2]
    T[2, 3] = z
    return T


def adjusted_footsteps(
    stepping: dict[str, Any] | None, geometry: WalkGeometry
) -> tuple[AdjustedFootstep, ...]:
    """The recovery steps of a summary's ``stepping`` block, drawable: each with the
    plan's footstep it replaced (its side's within ``NOMINAL_MATCH_DISTANCE`` of the
    step's ``nominal``) and its adjusted sole, the nominal rectangle carried to the
    adjusted pose (yaw: the step's ``yaw``, else the nominal footstep's).
    """
    from udewalk.planning.support_polygon import foot_rectangle

    steps = (stepping or {}).get("steps") or []
    out = []
    for step in steps:
        side = str(step["swing"])
        nominal_xy = np.asarray(step["nominal"], dtype=float)
        replaced, best = None, NOMINAL_MATCH_DISTANCE
        for k, footstep in enumerate(geometry.footsteps):
            distance = float(np.linalg.norm(footstep.p_world_sole[:2] - nominal_xy))
            if footstep.side == side and distance <= best:
                replaced, best = k, distance
        if replaced is not None:
            match = geometry.footsteps[replaced]
            T_nominal, corners = np.array(match.T_world_sole), np.array(match.corners)
        else:
            length, width = _sole_size(geometry)
            T_nominal = _yaw_transform(nominal_xy, float(step.get("yaw") or 0.0), 0.0)
            corners = foot_rectangle(T_nominal, length, width)
        yaw = step.get("yaw")
        if yaw is None:
            yaw = float(np.arctan2(T_nominal[1, 0], T_nominal[0, 0]))
        T_adjusted = _yaw_transform(step["planned"], float(yaw), float(T_nominal[2, 3]))
        in_sole = (corners - T_nominal[:2, 3]) @ T_nominal[:2, :2]  # rows: R^T (c - p)
        adjusted = in_sole @ T_adjusted[:2, :2].T + T_adjusted[:2, 3]
        landed = step.get("landed")
        out.append(
            AdjustedFootstep(
                t=float(step["t"]),
                side=side,
                kind=str(step.get("kind", "")),
                T_world_nominal=T_nominal,
                T_world_adjusted=T_adjusted,
                corners_nominal=corners,
                corners_adjusted=adjusted,
                replaced=replaced,
                landed=None if landed is None else np.asarray(landed, dtype=float),
            )
        )
    return tuple(out)


def abandoned_footsteps(adjusted: Sequence[AdjustedFootstep], n_footsteps: int) -> dict[int, float]:
    """Plan footsteps the walk left after a recovery step, and when [s]: the one a
    step replaced and every later step of the plan (the walk stands after a recovery;
    the two initial soles, indices 0 and 1, are left only when replaced)."""
    out: dict[int, float] = {}
    for step in adjusted:
        if step.replaced is None:
            continue
        for k in [step.replaced, *range(max(step.replaced + 1, 2), n_footsteps)]:
            out[k] = min(out.get(k, step.t), step.t)
    return out


def _sole_size(geometry: WalkGeometry) -> tuple[float, float]:
    """Length and width [m] of the plan's first sole rectangle (Talos' without one)."""
    if not geometry.footsteps:
        return 0.22, 0.13
    first = geometry.footsteps[0]
    in_sole = (first.corners - first.T_world_sole[:2, 3]) @ first.T_world_sole[:2, :2]
    length, width = (float(x) for x in np.ptp(in_sole, axis=0))
    return length, width


def trajectory_arrays(
    data: dict[str, Any], reference: Any, joint_names: Sequence[str]
) -> dict[str, Any]:
    """What ``trajectory.npz`` holds: the recorded arrays and the plan's constants.

    Args:
        data: The recorded arrays (with the plant constants the run added).
        reference: The planned ``WalkReference`` (its phases and footsteps).
        joint_names: The actuated joints, order of ``q[7:]`` (empty: no joints).
    """
    from udewalk.planning.base import STANCE_CODES

    arrays = dict(data)
    arrays.update(WalkGeometry.from_reference(reference).arrays())  # footsteps, polygons
    arrays["phases"] = np.array(
        [[p.t_start, p.t_end, STANCE_CODES[p.stance]] for p in reference.phases]
    )
    arrays["joint_names"] = np.array(tuple(joint_names))
    arrays["support_codes"] = np.array([f"{v}={k}" for k, v in STANCE_CODES.items()])
    return arrays


def push_records(pushes: Sequence[Any]) -> list[dict[str, Any]]:
    """A summary's ``pushes``: ``t`` [s], ``duration`` [s], ``force_in_world`` [N], ``body``."""
    return [
        {
            "t": p.start,
            "duration": p.duration,
            "force_in_world": np.asarray(p.force_in_world).tolist(),
            "body": p.body,
        }
        for p in pushes
    ]


def pushes_from_summary(summary: dict[str, Any]) -> list[Any]:
    """The run's pushes (plant ``Push`` objects) from ``summary.json``'s ``pushes``
    (the inverse of :func:`push_records`)."""
    from udewalk.plants.push import Push

    return [
        Push(
            np.asarray(p["force_in_world"], dtype=float),
            float(p["t"]),
            float(p["duration"]),
            body=str(p.get("body", "trunk")),
        )
        for p in summary.get("pushes") or ()
    ]


def write_run_replay(
    path: Path,
    robot: Any,
    data: dict[str, NDArray[Any]],
    geometry: WalkGeometry,
    pushes: Any,
    title: str,
    *,
    adjusted: Sequence[AdjustedFootstep] = (),
) -> Path:
    """Write ``replay.html`` of a walk from its recorded arrays.

    Args:
        path: Output file.
        robot: The loaded robot (``model``, ``visual_model``, ``foot_length``...).
        data: Recorded arrays (``t``, ``q``, ``com``, ``com_ref``, ``com_wholebody``, ``zmp``).
        geometry: The walk's supports and footsteps.
        pushes: Plant pushes, drawn as arrows.
        title: Page title.
        adjusted: Recovery steps (:func:`adjusted_footsteps`): each drawn from its
            adjustment on, the plan's footsteps it left then an outline.
    """
    from udewalk.viewers import PushMarker, ReplayPhase, ReplayStep, write_replay_html

    t = data["t"]
    com = data["com_wholebody"] if np.all(np.isfinite(data["com_wholebody"])) else data["com"]
    length, width = _sole_size(geometry)
    t_from = adjusted[0].t if adjusted else float("inf")  # supports of the run from here
    labels = {
        "double": "double support",
        "left": "single support: left",
        "right": "single support: right",
    }
    replay = write_replay_html(
        path,
        robot.model,
        robot.visual_model,
        t,
        data["q"].T,
        footsteps=[f.T_world_sole for f in geometry.footsteps],
        footstep_sides=[f.side for f in geometry.footsteps],
        foot_length=length,
        foot_width=width,
        com=com.T,
        com_ref=data["com_ref"].T,
        pushes=[PushMarker.from_push(p) for p in pushes],
        zmp=data["zmp"].T,
        capture_point=capture_point(t, data["com"]).T,
        phases=[  # a standing plan's last phase has no end: it ends with the run
            ReplayPhase(
                p.t_start,
                min(p.t_end, float(t[-1])),
                labels[p.stance] + (" (recovery)" if adjusted and p.t_start >= t_from else ""),
                p.vertices,
            )
            for p in followed_geometry(geometry, data, adjusted).phases
            if p.t_start <= t[-1]
        ],
        title=title,
        adjusted_footsteps=[
            ReplayStep(
                step.t,
                step.side,
                step.T_world_adjusted,
                f"recovery step {i + 1} ({step.kind}, {step.side} foot): "
                f"{100 * step.shift_m:.1f} cm from the plan",
            )
            for i, step in enumerate(adjusted)
        ],
        footsteps_left=abandoned_footsteps(adjusted, len(geometry.footsteps)),
    )
    return replay.path


def followed_geometry(
    geometry: WalkGeometry, data: dict[str, NDArray[Any]], adjusted: Sequence[AdjustedFootstep]
) -> WalkGeometry:
    """The supports a run followed: the plan's until its first recovery step, then
    (the plan no longer holds) the phases of its per-tick ``support`` codes, each
    polygon the hull of the soles in support at the phase's middle tick (measured
    ``T_world_soles``, each side's rectangle as in the plan). Without recovery
    steps: ``geometry``.
    """
    from udewalk.planning.support_polygon import convex_hull

    t = np.asarray(data["t"], dtype=float)
    if not adjusted or "support" not in data or len(t) == 0:
        return geometry
    t_from = adjusted[0].t
    phases = [
        GeometryPhase(p.t_start, min(p.t_end, t_from), p.stance, p.vertices)
        for p in geometry.phases
        if p.t_start < t_from
    ]
    codes = np.asarray(data["support"])
    start = int(np.searchsorted(t, t_from))
    changes = np.flatnonzero(codes[start + 1 :] != codes[start:-1]) + start + 1
    bounds = [start, *changes.tolist(), len(t)]
    in_sole = _sole_rectangles(geometry)
    for i0, i1 in zip(bounds[:-1], bounds[1:], strict=True):
        if i0 >= i1:
            continue
        stance = _CODE_STANCES.get(int(codes[i0]), "double")
        feet = {"double": (0, 1), "left": (0,), "right": (1,)}[stance]
        T = data["T_world_soles"][(i0 + i1 - 1) // 2]
        corners = np.vstack([in_sole[k] @ T[k][:2, :2].T + T[k][:2, 3] for k in feet])
        t_end = float(t[i1]) if i1 < len(t) else float(t[-1])
        phases.append(GeometryPhase(float(t[i0]), t_end, stance, convex_hull(corners)))
    return WalkGeometry(tuple(phases), geometry.footsteps)


def _sole_rectangles(geometry: WalkGeometry) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Left and right sole rectangles (4, 2) [m] in the sole frame: the plan's first
    footstep of each side (a centred rectangle of the plan's size without one)."""
    length, width = _sole_size(geometry)
    centred = np.array([[1, -1], [1, 1], [-1, 1], [-1, -1]]) * [length / 2, width / 2]
    out = []
    for side in ("left", "right"):
        first = next((f for f in geometry.footsteps if f.side == side), None)
        if first is None:
            out.append(centred)
        else:
            T = first.T_world_sole
            out.append((first.corners - T[:2, 3]) @ T[:2, :2])
    return out[0], out[1]


def write_run_folder(
    folder: Any,
    summary: dict[str, Any],
    arrays: dict[str, Any],
    write_views: Callable[[], dict[str, Path]],
) -> dict[str, Path]:
    """A finished run's files, in the order that survives a stop; the files, by role.

    ``trajectory.npz`` and the final ``summary.json`` first, with SIGINT/SIGTERM
    deferred (:meth:`~udewalk.io.RunFolder.finalizing`); then ``write_views()``
    (plots, replay: :func:`~udewalk.experiments.run_views.write_run_views`), after
    which the summary is written again. ``summary["files"]`` lists what was
    written, also when a signal cuts the views.

    Args:
        folder: The run's :class:`~udewalk.io.RunFolder` (inside its ``running``).
        summary: The final summary (updated with ``files``).
        arrays: What ``trajectory.npz`` holds (:func:`trajectory_arrays`).
        write_views: Writes the plots and the replay, returns them by name.
    """
    with folder.finalizing():  # signals wait: the trajectory and summary are complete
        files: dict[str, Path] = {
            "summary": folder.summary_path,
            "trajectory": folder.write_npz("trajectory.npz", arrays),
        }
        summary["files"] = {k: str(v) for k, v in files.items()}
        folder.finish(summary)
    try:
        files.update(write_views())
    finally:  # the summary lists what was written, also when a signal cut the views
        summary["files"] = {k: str(v) for k, v in files.items()}
        folder.finish(summary)
    return files
