"""Self-contained meshcat replay of a walk: one HTML file, no server needed to view it."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from udewalk._validation import finite, finite_array, non_negative, positive
from udewalk.errors import InvalidParameterError, ShapeError
from udewalk.io import write_text_atomic
from udewalk.planning.base import SupportPhase
from udewalk.planning.support_polygon import foot_rectangle
from udewalk.plants.push import Push
from udewalk.viewers._transforms import (
    check_times,
    frame_indices,
    make_quaternions_continuous,
    threejs_decompose,
    visibility_keys,
)
from udewalk.viewers.base import Viewer

DEFAULT_FPS = 25.0  # [1/s]
# Float32Array in meshcat's msgpack (its ``threejs_type``); tracks ship as typed arrays.
_FLOAT32_EXT = 0x17


@dataclass(frozen=True)
class PushMarker:
    """A push as the replay draws it: an arrow at the pushed point while it acts.

    Give either ``frame`` (a frame of the model, e.g. the URDF link pushed; the point is
    ``point_in_frame`` in it) or ``p_world_point``, the point's world position on the
    replay's sample times.

    Attributes:
        start: Start time [s].
        duration: Duration [s].
        force_in_world: Force [N], world frame, shape (3,).
        frame: Name of the model frame the push acts on.
        point_in_frame: Point of application in ``frame`` [m], shape (3,).
        p_world_point: World position of the point [m], shape (3, T), or None.
    """

    start: float
    duration: float
    force_in_world: NDArray[np.float64]
    frame: str | None = None
    point_in_frame: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    p_world_point: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", non_negative("start", self.start))
        object.__setattr__(self, "duration", positive("duration", self.duration))
        object.__setattr__(
            self, "force_in_world", finite_array("force_in_world", self.force_in_world, (3,))
        )
        object.__setattr__(
            self, "point_in_frame", finite_array("point_in_frame", self.point_in_frame, (3,))
        )
        if (self.frame is None) == (self.p_world_point is None):
            raise InvalidParameterError(
                "frame", self.frame, "give exactly one of frame and p_world_point"
            )
        if self.p_world_point is not None:
            p = np.asarray(self.p_world_point, dtype=float)
            if p.ndim != 2 or p.shape[0] != 3 or not np.all(np.isfinite(p)):
                raise InvalidParameterError(
                    "p_world_point", f"array of shape {p.shape}", "must be finite, shape (3, T)"
                )
            object.__setattr__(self, "p_world_point", p)

    @classmethod
    def from_push(cls, push: Push, frame: str | None = None) -> PushMarker:
        """The marker of a plant :class:`~udewalk.plants.push.Push`.

        Args:
            push: The push.
            frame: Model frame to draw it at; defaults to ``push.body`` (pass the
                robot's trunk link name when ``push.body`` is the alias ``"trunk"``).
        """
        return cls(
            start=push.start,
            duration=push.duration,
            force_in_world=push.force_in_world,
            frame=push.body if frame is None else frame,
            point_in_frame=push.point_in_body,
        )


@dataclass(frozen=True)
class ReplayPhase:
    """A support phase as the replay shows it: a label and the support polygon.

    Attributes:
        start: Start time [s].
        end: End time [s].
        label: What the overlay prints while it lasts (e.g. ``"single support: left"``).
        polygon: Counter-clockwise support polygon ``(x, y)`` [m] in the world, shape
            (M, 2), drawn on the ground while the phase lasts; None draws nothing.
    """

    start: float
    end: float
    label: str
    polygon: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", finite("start", self.start))
        object.__setattr__(self, "end", finite("end", self.end))
        if self.end < self.start:
            raise InvalidParameterError("end", self.end, f"must be >= start ({self.start})")
        if self.polygon is not None:
            v = np.asarray(self.polygon, dtype=float)
            if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3 or not np.all(np.isfinite(v)):
                raise InvalidParameterError(
                    "polygon", f"array of shape {v.shape}", "must be finite, shape (M>=3, 2)"
                )
            object.__setattr__(self, "polygon", v)

    @classmethod
    def from_support_phase(cls, phase: SupportPhase) -> ReplayPhase:
        """The replay phase of a planned :class:`~udewalk.planning.base.SupportPhase`."""
        label = "double support" if phase.stance == "double" else f"single support: {phase.stance}"
        return cls(phase.t_start, phase.t_end, label, np.asarray(phase.polygon.vertices))


@dataclass(frozen=True)
class ReplayStep:
    """A footstep moved by a recovery step, as the replay draws it: filled, with an
    orange edge, from the time it was adjusted; the overlay prints ``label`` from then.

    Attributes:
        t: When the step was adjusted [s].
        side: ``"left"`` or ``"right"``.
        T_world_sole: The adjusted sole frame, (4, 4).
        label: The overlay's line (e.g. how far from the plan it moved).
    """

    t: float
    side: str
    T_world_sole: NDArray[np.float64]
    label: str = "recovery step"

    def __post_init__(self) -> None:
        object.__setattr__(self, "t", finite("t", self.t))
        if self.side not in ("left", "right"):
            raise InvalidParameterError("side", self.side, "must be left or right")
        object.__setattr__(
            self, "T_world_sole", finite_array("T_world_sole", self.T_world_sole, (4, 4))
        )


@dataclass(frozen=True)
class ReplayFile:
    """What :func:`write_replay_html` wrote.

    Attributes:
        path: The HTML file.
        size_bytes: Its size [bytes].
        n_frames: Number of animation frames kept from the trajectory.
        fps: Target frame rate [1/s].
        duration: Length of the animation [s].
    """

    path: Path
    size_bytes: int
    n_frames: int
    fps: float
    duration: float


def write_replay_html(
    path: str | Path,
    model: pin.Model,
    visual_model: pin.GeometryModel,
    times: NDArray[np.float64],
    qs: NDArray[np.float64],
    *,
    footsteps: Sequence[NDArray[np.float64]] = (),
    foot_length: float = 0.22,
    foot_width: float = 0.13,
    com: NDArray[np.float64] | None = None,
    com_ref: NDArray[np.float64] | None = None,
    pushes: Sequence[PushMarker | Push] = (),
    fps: float = DEFAULT_FPS,
    push_arrow_length_per_newton: float = 0.005,
    show_com: bool = True,
    title: str = "udewalk replay",
    footstep_sides: Sequence[str] = (),
    zmp: NDArray[np.float64] | None = None,
    capture_point: NDArray[np.float64] | None = None,
    phases: Sequence[ReplayPhase | SupportPhase] = (),
    ground_height: float = 0.0,
    adjusted_footsteps: Sequence[ReplayStep] = (),
    footsteps_left: Mapping[int, float] | None = None,
) -> ReplayFile:
    """Write a walk as one self-contained meshcat animation (``replay.html``).

    The page holds meshcat's viewer script, the robot's meshes and the animation, so it
    opens offline in any browser, with no server. No meshcat server is started to
    write it either. The trajectory is subsampled to about ``fps`` frames per second
    (Talos: ~3.3 MB of gzipped meshes and viewer script, plus ~20 kB per second at
    25 fps: a 14 s walk makes 3.6 MB, a 31 s walk 3.9 MB).

    The page waits until its meshes are built, then plays and loops; it has its own
    play/pause button, time slider and speed menu, and an overlay with the time, the
    support phase, the push acting (magnitude and components) and a legend of the
    markers: CoM (orange), its reference (cyan), ZMP (green), capture point (purple)
    on the ground, the support polygon (dark grey line), footsteps (blue left, red
    right) and push arrows (crimson).

    Args:
        path: Output file.
        model: Robot model (free-flyer root, Pinocchio layout of ``q``).
        visual_model: Its visual geometry model.
        times: Sample times [s], strictly increasing, shape (T,).
        qs: Configurations, shape (nq, T).
        footsteps: Sole transforms ``T_world_foot`` (4, 4) drawn as thin flat boxes.
        foot_length: Footstep box length [m] (the default is Talos' sole).
        foot_width: Footstep box width [m].
        com: CoM positions [m], shape (3, T); computed from ``qs`` when None.
        com_ref: Reference CoM [m], shape (3, T), drawn as a second line.
        pushes: Pushes drawn as arrows while they act (a plant ``Push`` is drawn at
            the model frame named by its ``body``).
        fps: Target frame rate of the animation [1/s].
        push_arrow_length_per_newton: Arrow length per newton of force [m/N].
        show_com: Draw the CoM line and sphere.
        title: Page title.
        footstep_sides: ``"left"``/``"right"`` per footstep (drawn blue/red); empty:
            one colour for all.
        zmp: ZMP ``(x, y)`` [m] in the world, shape (2, T), drawn on the ground.
        capture_point: Capture point ``c + dc/dt / omega`` ``(x, y)`` [m] in the world,
            shape (2, T), drawn on the ground.
        phases: Support phases (label in the overlay, polygon on the ground while they
            last); a planned ``SupportPhase`` is converted.
        ground_height: Height of the ground the ZMP, capture point and polygons are
            drawn on [m].
        adjusted_footsteps: Footsteps moved by recovery steps, each shown (filled,
            orange edge) from its adjustment time, its overlay line from then on.
        footsteps_left: ``{index in footsteps: t [s]}``: a planned footstep the walk
            left at ``t`` (a recovery step replaced it) becomes an outline then.

    Returns:
        The file written, its size and the number of frames.
    """
    from udewalk.viewers._offline import OfflineWindow, static_html
    from udewalk.viewers._scene import (
        ADJUSTED_COLOR,
        CAPTURE_POINT_COLOR,
        COM_COLOR,
        COM_REF_COLOR,
        FOOTSTEP_COLOR,
        FOOTSTEP_COLORS,
        LEFT_OUTLINE_COLOR,
        PUSH_COLOR,
        SUPPORT_COLOR,
        ZMP_COLOR,
        RobotVisuals,
        add_arrow,
        add_footstep_box,
        add_footsteps,
        add_loop,
        add_polyline,
        add_sphere,
        css_color,
        import_meshcat,
    )

    meshcat = import_meshcat()
    t = check_times(times)
    qs = _check_samples("qs", qs, model.nq, t.size)
    com = None if com is None else _check_samples("com", com, 3, t.size)
    com_ref = None if com_ref is None else _check_samples("com_ref", com_ref, 3, t.size)
    foot_length = positive("foot_length", foot_length)
    foot_width = positive("foot_width", foot_width)
    push_arrow_length_per_newton = positive(
        "push_arrow_length_per_newton", push_arrow_length_per_newton
    )
    markers = [p if isinstance(p, PushMarker) else PushMarker.from_push(p) for p in pushes]
    for k, marker in enumerate(markers):
        _check_marker(f"pushes[{k}]", marker, model, t.size)
    zmp = None if zmp is None else _check_samples("zmp", zmp, 2, t.size)
    capture_point = (
        None if capture_point is None else _check_samples("capture_point", capture_point, 2, t.size)
    )
    replay_phases = [
        p if isinstance(p, ReplayPhase) else ReplayPhase.from_support_phase(p) for p in phases
    ]
    z_ground = finite("ground_height", ground_height) + 0.003  # above the footsteps

    idx = frame_indices(t, fps)
    t_frames = t[idx] - t[0]  # animation time [s], (F,)
    window = OfflineWindow()
    vis = meshcat.Visualizer(window=window)
    robot = RobotVisuals(vis, model, visual_model)
    animation = _Animation(fps)

    node_T = np.empty((len(robot.node_paths), idx.size, 4, 4))  # (geometries, F, 4, 4)
    for f, i in enumerate(idx):
        node_T[:, f] = robot.node_transforms(qs[:, i])
    for node_path, Ts in zip(robot.node_paths, node_T, strict=True):
        animation.add_pose_tracks(node_path, t_frames, Ts)

    if footsteps:
        add_footsteps(vis, footsteps, foot_length, foot_width, footstep_sides)
    legend: list[tuple[str, int]] = []
    if show_com:
        if com is None:
            com = np.zeros((3, t.size))
            data = model.createData()
            for i in idx:
                com[:, i] = pin.centerOfMass(model, data, qs[:, i], False)
        p_com = com[:, idx]
        add_polyline(vis, "com/trajectory", p_com, COM_COLOR)
        add_sphere(vis, "com/current", 0.03, COM_COLOR)
        animation.add_position_track(vis["com/current"].path.lower(), t_frames, p_com)
        legend.append(("CoM", COM_COLOR))
        if com_ref is not None:
            add_polyline(vis, "com_ref/trajectory", com_ref[:, idx], COM_REF_COLOR)
            legend.append(("CoM reference", COM_REF_COLOR))
    for name, points, color, label in (
        ("zmp", zmp, ZMP_COLOR, "ZMP"),
        ("capture_point", capture_point, CAPTURE_POINT_COLOR, "capture point"),
    ):
        if points is not None:
            add_sphere(vis, f"{name}/current", 0.025, color)
            on_ground = np.vstack([points[:, idx], np.full(idx.size, z_ground)])
            animation.add_position_track(vis[f"{name}/current"].path.lower(), t_frames, on_ground)
            legend.append((label, color))
    t_last = float(t_frames[-1])
    for k, phase in enumerate(replay_phases):
        if phase.polygon is None or phase.start - t[0] >= t_last:
            continue
        node = f"support/{k}"
        add_loop(vis, node, phase.polygon, z_ground, SUPPORT_COLOR)
        start, end = phase.start - t[0], phase.end - t[0]
        if end >= t_last:  # lasts to the run's end: shown on the last frame, which the page holds
            end = t_last + 1.0
        keys = visibility_keys(start, end - start, 0.0, t_last)
        animation.add_visibility_track(vis[node].path.lower(), keys)
    if any(p.polygon is not None for p in replay_phases):
        legend.append(("support polygon", SUPPORT_COLOR))
    if footstep_sides:
        legend.extend([("left footsteps", FOOTSTEP_COLORS["left"])])
        legend.extend([("right footsteps", FOOTSTEP_COLORS["right"])])
    left = dict(footsteps_left or {})
    for k, t_left in sorted(left.items()):
        if not 0 <= k < len(footsteps):
            raise InvalidParameterError("footsteps_left", k, f"needs 0 <= k < {len(footsteps)}")
        start = finite(f"footsteps_left[{k}]", t_left) - t[0]
        box, outline = vis[f"footsteps/{k}"].path.lower(), f"footsteps_left/{k}"
        corners = foot_rectangle(footsteps[k], foot_length, foot_width)
        color = FOOTSTEP_COLORS.get(_side(footstep_sides, k), FOOTSTEP_COLOR)
        add_loop(vis, outline, corners, z_ground, color)
        animation.add_visibility_track(box, visibility_keys(0.0, start, 0.0, t_last))
        animation.add_visibility_track(
            vis[outline].path.lower(), visibility_keys(start, t_last + 1.0 - start, 0.0, t_last)
        )
    if left:
        legend.append(("planned footsteps not walked (outlines)", LEFT_OUTLINE_COLOR))
    for k, step in enumerate(adjusted_footsteps):
        node = f"adjusted_footsteps/{k}"
        add_footstep_box(
            vis, f"{node}/sole", step.T_world_sole, foot_length, foot_width, step.side, 0.9
        )
        corners = foot_rectangle(step.T_world_sole, foot_length, foot_width)
        add_loop(vis, f"{node}/edge", corners, z_ground, ADJUSTED_COLOR)
        start = step.t - t[0]
        keys = visibility_keys(start, t_last + 1.0 - start, 0.0, t_last)
        animation.add_visibility_track(vis[node].path.lower(), keys)
    if adjusted_footsteps:
        legend.append(("adjusted footsteps (recovery)", ADJUSTED_COLOR))

    data = model.createData()
    for k, marker in enumerate(markers):
        if not np.any(marker.force_in_world):
            continue
        node = f"pushes/{k}"
        add_arrow(vis, node, marker.force_in_world, push_arrow_length_per_newton)
        node_path = vis[node].path.lower()
        animation.add_position_track(
            node_path, t_frames, _push_points(marker, model, data, qs, idx)
        )
        keys = visibility_keys(
            marker.start - t[0],
            marker.duration,
            0.0,
            float(t_frames[-1]),
            min_duration=1.0 / fps,
        )
        animation.add_visibility_track(node_path, keys)
    if any(np.any(m.force_in_world) for m in markers):
        legend.append(("push", PUSH_COLOR))

    window.record(animation.lower())
    ends = [s.t - t[0] for s in adjusted_footsteps[1:]] + [t_last + 1.0]
    overlay = {
        "duration": t_last,
        "phases": [[p.start - t[0], p.end - t[0], p.label] for p in replay_phases],
        "pushes": [
            [m.start - t[0], m.start - t[0] + max(m.duration, 1.0 / fps), _push_label(m)]
            for m in markers
            if np.any(m.force_in_world)
        ],
        "legend": [[label, css_color(color)] for label, color in legend],
        "steps": [  # each recovery step's line lasts until the next one's
            [s.t - t[0], ends[k], s.label] for k, s in enumerate(adjusted_footsteps)
        ],
    }
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    camera = _camera(com[:, idx] if com is not None else qs[:3, idx])
    page = static_html(window.commands(), title=title, camera=camera, overlay=overlay)
    write_text_atomic(out, page)
    return ReplayFile(out, out.stat().st_size, int(idx.size), float(fps), float(t_frames[-1]))


def _side(sides: Sequence[str], k: int) -> str:
    return sides[k] if sides else ""


def _push_label(marker: PushMarker) -> str:
    f = marker.force_in_world
    components = ", ".join(f"{x:.0f}" for x in f)
    return f"push {np.linalg.norm(f):.0f} N ({components}) for {marker.duration:.2f} s"


def _check_samples(name: str, x: Any, rows: int, n: int) -> NDArray[np.float64]:
    arr = np.asarray(x, dtype=float)
    if arr.shape != (rows, n):
        raise ShapeError(name, (rows, n), arr.shape)
    if not np.all(np.isfinite(arr)):
        raise InvalidParameterError(name, "array with NaN or inf", "must be finite")
    return arr


def _check_marker(name: str, marker: PushMarker, model: pin.Model, n: int) -> None:
    if marker.frame is not None and not model.existFrame(marker.frame):
        raise InvalidParameterError(
            name,
            marker.frame,
            "is not a frame of the model; name a link, or give p_world_point",
        )
    if marker.p_world_point is not None and marker.p_world_point.shape != (3, n):
        raise ShapeError(f"{name}.p_world_point", (3, n), marker.p_world_point.shape)


def _push_points(
    marker: PushMarker,
    model: pin.Model,
    data: pin.Data,
    qs: NDArray[np.float64],
    idx: NDArray[np.int64],
) -> NDArray[np.float64]:
    """World position [m] of the pushed point at the kept frames, shape (3, F)."""
    if marker.p_world_point is not None:
        return marker.p_world_point[:, idx]
    assert marker.frame is not None  # _check_marker: exactly one is given
    frame_id = model.getFrameId(marker.frame)
    points = np.empty((3, idx.size))
    for f, i in enumerate(idx):
        pin.framesForwardKinematics(model, data, qs[:, i])
        points[:, f] = data.oMf[frame_id].act(marker.point_in_frame)
    return points


def _camera(
    p_world_track: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Camera ``(target, position)`` [m]: the start of the run, seen from front left.

    The page's camera then follows the CoM (its "follow" box).
    """
    target = p_world_track[:, 0].copy()
    return target, target + np.array([2.2, 1.0, 0.3])


class _Animation:
    """A meshcat ``set_animation`` command whose tracks are float32 typed arrays.

    meshcat's ``Animation`` stores one ``{"time", "value"}`` dict of float64 per key;
    three.js' ``KeyframeTrack.parse`` also takes flat ``times``/``values`` arrays, which
    are ~4x smaller. Key times are in frames of ``fps``, as in meshcat's clips.
    """

    def __init__(self, fps: float) -> None:
        self.fps = fps
        self._tracks: dict[str, list[dict[str, Any]]] = {}

    def _add(self, path: str, track: dict[str, Any]) -> None:
        self._tracks.setdefault(path, []).append(track)

    def _float32(self, x: NDArray[np.float64]) -> Any:
        import umsgpack

        return umsgpack.Ext(_FLOAT32_EXT, np.ascontiguousarray(x, dtype=np.float32).tobytes())

    def _keyed(self, name: str, jstype: str, times: NDArray[np.float64], values: Any) -> dict:
        return {
            "name": f".{name}",
            "type": jstype,
            "times": self._float32(np.asarray(times) * self.fps),
            "values": values,
        }

    def add_pose_tracks(
        self, path: str, times: NDArray[np.float64], Ts: NDArray[np.float64]
    ) -> None:
        """Position, quaternion and scale of a node from its transforms (F, 4, 4)."""
        parts = [threejs_decompose(T) for T in Ts]
        positions = np.array([d.position for d in parts])
        quaternions = make_quaternions_continuous(np.array([d.quaternion_xyzw for d in parts]))
        self._add(path, self._keyed("position", "vector3", times, self._float32(positions)))
        self._add(path, self._keyed("quaternion", "quaternion", times, self._float32(quaternions)))
        # The scale is constant (the mesh scale, x negated when mirrored): two keys.
        ends = np.array([times[0], times[-1]])
        scales = np.array([parts[0].scale, parts[-1].scale])
        self._add(path, self._keyed("scale", "vector3", ends, self._float32(scales)))

    def add_position_track(
        self, path: str, times: NDArray[np.float64], points: NDArray[np.float64]
    ) -> None:
        """Position [m] of a node, ``points`` of shape (3, F)."""
        self._add(path, self._keyed("position", "vector3", times, self._float32(points.T)))

    def add_visibility_track(self, path: str, keys: list[tuple[float, bool]]) -> None:
        """Step track of the node's ``visible`` flag from ``(time, visible)`` keys."""
        times = np.array([k[0] for k in keys])
        self._add(path, self._keyed("visible", "boolean", times, [k[1] for k in keys]))

    def lower(self) -> dict[str, Any]:
        return {
            "type": "set_animation",
            "path": "",
            "animations": [
                {"path": path, "clip": {"fps": self.fps, "name": "default", "tracks": tracks}}
                for path, tracks in self._tracks.items()
            ],
            # The page's player seeks the clips on its own clock (it loops and waits
            # for the meshes); meshcat's own playback stays off.
            "options": {"play": False, "repetitions": 1},
        }


class ReplayRecorder(Viewer):
    """Records a run tick by tick, then writes it with :func:`write_replay_html`.

    Only samples at least ``1 / fps`` apart are kept, so a 1 kHz loop stays cheap.
    """

    def __init__(
        self, model: pin.Model, visual_model: pin.GeometryModel, *, fps: float = DEFAULT_FPS
    ) -> None:
        self.model = model
        self.visual_model = visual_model
        self.fps = positive("fps", fps)
        self._t: list[float] = []
        self._q: list[NDArray[np.float64]] = []
        self._com: list[NDArray[np.float64] | None] = []
        self._com_ref: list[NDArray[np.float64] | None] = []

    @property
    def n_samples(self) -> int:
        """Number of samples kept so far."""
        return len(self._t)

    def show(
        self,
        t: float,
        q: NDArray[np.float64],
        *,
        p_world_com: NDArray[np.float64] | None = None,
        p_world_com_ref: NDArray[np.float64] | None = None,
    ) -> None:
        """Record the robot at time ``t`` [s] unless the last kept sample is too recent."""
        if self._t and t < self._t[-1] + 1.0 / self.fps - 1e-9:
            return
        q = finite_array("q", q, (self.model.nq,))
        self._t.append(float(t))
        self._q.append(q.copy())
        self._com.append(
            None if p_world_com is None else finite_array("p_world_com", p_world_com, (3,))
        )
        self._com_ref.append(
            None
            if p_world_com_ref is None
            else finite_array("p_world_com_ref", p_world_com_ref, (3,))
        )

    def write(self, path: str | Path, **kwargs: Any) -> ReplayFile:
        """Write the recorded run; ``kwargs`` go to :func:`write_replay_html`.

        The CoM (and its reference) are drawn from the recorded values when every
        sample has one; otherwise the CoM is computed from ``q``.
        """
        if not self._t:
            raise InvalidParameterError("recorder", "no samples", "call show() before write()")
        com = np.array(self._com).T if all(c is not None for c in self._com) else None
        com_ref = np.array(self._com_ref).T if all(c is not None for c in self._com_ref) else None
        return write_replay_html(
            path,
            self.model,
            self.visual_model,
            np.array(self._t),
            np.array(self._q).T,
            com=com,
            com_ref=com_ref,
            fps=self.fps,
            **kwargs,
        )
