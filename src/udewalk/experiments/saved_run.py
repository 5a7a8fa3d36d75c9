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
) -> Path:
    """Write ``replay.html`` of a walk from its recorded arrays.

    Args:
        path: Output file.
        robot: The loaded robot (``model``, ``visual_model``, ``foot_length``...).
        data: Recorded arrays (``t``, ``q``, ``com``, ``com_ref``, ``com_wholebody``, ``zmp``).
        geometry: The walk's supports and footsteps.
        pushes: Plant pushes, drawn as arrows.
        title: Page title.
    """
    from udewalk.viewers import PushMarker, ReplayPhase, write_replay_html

    t = data["t"]
    com = data["com_wholebody"] if np.all(np.isfinite(data["com_wholebody"])) else data["com"]
    length, width = 0.22, 0.13  # [m] drawn when the plan has no footsteps
    if geometry.footsteps:
        first = geometry.footsteps[0]
        in_sole = (first.corners - first.T_world_sole[:2, 3]) @ first.T_world_sole[:2, :2]
        length, width = (float(x) for x in np.ptp(in_sole, axis=0))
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
            ReplayPhase(p.t_start, min(p.t_end, float(t[-1])), labels[p.stance], p.vertices)
            for p in geometry.phases
            if p.t_start <= t[-1]
        ],
        title=title,
    )
    return replay.path


def write_run_views(
    out: Path,
    robot: Any,
    data: dict[str, Any],
    reference: Any,
    pushes: Sequence[Any],
    *,
    title: str,
    replay_title: str,
    plots: bool = True,
    replay: bool = True,
    stepping: Any = None,
) -> dict[str, Path]:
    """The plots and ``replay.html`` of a walk or a push, by name (none under two ticks).

    Args:
        out: Output folder.
        robot: The loaded robot (joint names, meshes of the replay).
        data: The recorded arrays with the run's constants (``trajectory.npz``'s keys).
        reference: The planned ``WalkReference``.
        pushes: Plant pushes (shaded in the plots, arrows in the replay).
        title: Title prefix of the plots.
        replay_title: Title of the replay page.
        plots: Write the PNG plots (:func:`~udewalk.experiments.walk_plots.write_run_figures`).
        replay: Write ``replay.html``.
        stepping: A :class:`~udewalk.experiments.walk_plots.SteppingFigure` for
            ``stepping.png``, or None.
    """
    files: dict[str, Path] = {}
    if len(data["t"]) < 2:
        return files
    if plots:
        from udewalk.experiments.walk_plots import write_run_figures

        files.update(
            write_run_figures(
                out, data, reference, pushes, title, robot.joint_names, stepping=stepping
            )
        )
    if replay:
        geometry = WalkGeometry.from_reference(reference)
        files["replay"] = write_run_replay(
            out / "replay.html", robot, data, geometry, pushes, replay_title
        )
    return files


def write_run_folder(
    folder: Any,
    summary: dict[str, Any],
    arrays: dict[str, Any],
    write_views: Callable[[], dict[str, Path]],
) -> dict[str, Path]:
    """A finished run's files, in the order that survives a stop; the files, by role.

    ``trajectory.npz`` and the final ``summary.json`` first, with SIGINT/SIGTERM
    deferred (:meth:`~udewalk.io.RunFolder.finalizing`); then ``write_views()``
    (plots, replay: :func:`write_run_views`), after which the summary is written
    again. ``summary["files"]`` lists what was written, also when a signal cuts
    the views.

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
