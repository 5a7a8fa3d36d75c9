"""A starter robot spec from a URDF alone (``udewalk robot init URDF``).

Every field is a guess from the URDF, and the TOML text says next to each how it
was made:

- **Soles**: links named like ``*sole*`` (else ``*foot*``), one on each side of
  the root link at the zero posture; else the lowest link of each leg. The sole
  frame sits at the centre of the support rectangle on the lowest point of the
  foot's collision geometry (its visual geometry when it has none), z up and x
  forward.
- **Forward** is the x axis of a link named ``*sole*``/``*foot*`` (projected on
  the horizontal plane), else the root link's x; left is the side of +y.
- **Foot rectangle**: the footprint of each foot's geometry within
  :data:`SOLE_BAND` of its lowest point (a mesh, a box, a cylinder); for contact
  spheres, the widest rectangle with the spheres' x extent inside their convex
  hull. One ``[foot]`` rectangle (the smaller of each side) when the two feet
  agree within :data:`FOOT_SAME_TOLERANCE`, else ``[foot.left]`` and
  ``[foot.right]``, each foot's own, with its own collision box.
- **Limits**: read from the URDF and listed; a velocity limit outside
  :data:`~udewalk.robots.spec_check.TYPICAL_VELOCITY_LIMITS` is marked and warned of.
- **Trunk**: the URDF's root link (the free-flyer body), turned to face forward.
- **Posture**: the legs solved by inverse kinematics (Pinocchio, damped least
  squares) so that both soles lie flat and level, mirrored about the trunk, the
  trunk upright, the base midway between the feet and the CoM above their
  midpoint along x, at the chosen height
  (default :data:`DEFAULT_HEIGHT_RATIO` of the straight-leg height); the other
  joints stay at their default (0 moved inside the limits).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from udewalk.errors import RobotSpecError
from udewalk.robots._data import _example_robot_data_dirs
from udewalk.robots._meshes import mesh_vertices
from udewalk.robots._urdf import _resolve_mesh, _rpy_matrix
from udewalk.robots.robot import DEFAULT_ANGLE_MARGIN
from udewalk.robots.spec_check import TYPICAL_VELOCITY_LIMITS, velocity_limit_findings

#: CoM height of the starter posture over the straight-leg CoM height: about the
#: shipped specs' own (Talos 0.946, G1 0.958, small_humanoid 0.973).
DEFAULT_HEIGHT_RATIO = 0.96
#: Thickness [m] of the slice of foot geometry above its lowest point that makes the sole.
SOLE_BAND = 0.005
#: Longest step of the starter spec: this fraction of the CoM height, at most 0.3 m
#: (cautious: the shipped specs have 0.28 to 0.45).
STEP_LENGTH_RATIO = 0.3
#: A joint outside the legs starts at 0 moved this fraction of its range inside its
#: limits: iCub's elbows and shoulder rolls have a limit at (or 0.1 rad from) 0, and
#: its MuJoCo walk falls with the arms held there and completes with them 10 % in.
LIMIT_MARGIN_RATIO = 0.1
#: Largest difference [m] of the two feet's lengths or widths for one ``[foot]``
#: rectangle to serve both (the loader's sole position tolerance, 1 mm).
FOOT_SAME_TOLERANCE = 1e-3
#: Initial knee bend [rad] the IK starts from (straight legs are singular).
_KNEE_START = 0.5
#: Joint-limit margin [rad] the IK keeps.
_LIMIT_MARGIN = 0.02


@dataclass(frozen=True)
class SoleGuess:
    """One foot as :func:`starter_spec` found it.

    Attributes:
        side: ``"left"`` or ``"right"``.
        link: Parent link of the sole frame.
        how: How the link was chosen (for the TOML comment).
        geometry: Where the footprint came from (for the comment).
        xyz: Sole frame position in ``link`` [m].
        rpy: Sole frame orientation in ``link`` [rad].
        length: Rectangle length along the sole's x [m].
        width: Rectangle width along the sole's y [m].
        spheres: Contact sphere centres in the sole frame [m] and their radius, or None.
    """

    side: str
    link: str
    how: str
    geometry: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    length: float
    width: float
    spheres: tuple[tuple[tuple[float, float, float], ...], float] | None = None


@dataclass(frozen=True)
class StarterSpec:
    """A starter spec: its TOML text and the values it holds.

    Attributes:
        text: The spec file's text, every guess commented.
        name: The robot's name.
        left, right: The two feet.
        trunk_link: The trunk frame's parent link.
        trunk_rpy: The trunk frame's orientation in it [rad].
        posture: Joint angles of the starter posture [rad].
        com_height: CoM height above the soles at that posture [m].
        ik_residual: Norm of the IK's task error at the solution.
        missing_limits: ``"joint: effort"``-like names of limits the URDF lacks.
        warnings: What the user should look at before walking (unusual velocity
            limits, feet that differ), one line each.
    """

    text: str
    name: str
    left: SoleGuess
    right: SoleGuess
    trunk_link: str
    trunk_rpy: tuple[float, float, float]
    posture: dict[str, float]
    com_height: float
    ik_residual: float
    missing_limits: tuple[str, ...]
    warnings: tuple[str, ...] = ()

    @property
    def per_foot(self) -> bool:
        """Whether the spec has a rectangle per foot (the feet differ)."""
        return not _same_feet(self.left, self.right)


def starter_spec(
    urdf: Path | str,
    *,
    name: str | None = None,
    com_height: float | None = None,
    spec_dir: Path | None = None,
) -> StarterSpec:
    """Guess a robot spec from a URDF.

    Args:
        urdf: The URDF file.
        name: The robot's name (default: the URDF's ``<robot name>``).
        com_height: CoM height of the posture [m] (default
            :data:`DEFAULT_HEIGHT_RATIO` of the straight-leg height).
        spec_dir: Folder the spec will be written to (a ``urdf.file`` path is
            written relative to it); default the current folder.

    Raises:
        RobotSpecError: The URDF cannot be read, no two feet are found, or the
            IK finds no posture (each naming what was tried).
    """
    urdf = Path(urdf).resolve()
    try:
        root = ET.parse(urdf).getroot()
    except (OSError, ET.ParseError) as exc:
        raise RobotSpecError(f"cannot read URDF {urdf}: {exc}") from None
    source_line, package_dirs = _source(urdf, (spec_dir or Path.cwd()).resolve())
    try:
        model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as exc:
        raise RobotSpecError(f"Pinocchio cannot load {urdf}: {exc}") from None
    data = model.createData()
    q_zero = pin.neutral(model)
    pin.framesForwardKinematics(model, data, q_zero)
    links = {link.get("name", ""): link for link in root.findall("link")}
    root_link = _root_link(root)

    z_up = _up(model, data)
    feet = _find_feet(model, data, z_up, links)
    x_fwd = _forward(model, data, feet, z_up)
    y_left = np.cross(z_up, x_fwd)
    R_base_fwd = np.column_stack([x_fwd, y_left, z_up])
    soles = []
    for link, how in feet.values():
        p_base_link = data.oMf[model.getFrameId(link)].translation
        side = "left" if float(p_base_link @ y_left) > 0 else "right"
        soles.append(
            _sole(side, link, how, model, data, links, R_base_fwd, urdf.parent, package_dirs)
        )
    left, right = sorted(soles, key=lambda s: s.side)

    posture, height, residual = _posture(model, left, right, R_base_fwd, com_height)
    limits = _limits_table(model)
    missing = tuple(line for line, ok in limits if not ok)
    robot_name = name or root.get("name") or urdf.stem
    trunk_rpy = _clean_rpy(pin.rpy.matrixToRpy(R_base_fwd))
    text = _toml(
        robot_name,
        source_line,
        urdf,
        left,
        right,
        root_link,
        trunk_rpy,
        posture,
        height,
        com_height,
        [line for line, _ in limits],
    )
    return StarterSpec(
        text=text,
        name=robot_name,
        left=left,
        right=right,
        trunk_link=root_link,
        trunk_rpy=trunk_rpy,
        posture=posture,
        com_height=height,
        ik_residual=residual,
        missing_limits=missing,
        warnings=_warnings(model, left, right),
    )


def _same_feet(left: SoleGuess, right: SoleGuess) -> bool:
    return (
        abs(left.length - right.length) <= FOOT_SAME_TOLERANCE
        and abs(left.width - right.width) <= FOOT_SAME_TOLERANCE
        and (left.spheres is None) == (right.spheres is None)
    )


def _warnings(model: pin.Model, left: SoleGuess, right: SoleGuess) -> tuple[str, ...]:
    names = list(model.names)[2:]
    velocity = [model.velocityLimit[j.idx_v] for j in list(model.joints)[2:]]
    lines = [f"{f.what} -> fix: {f.fix}" for f in velocity_limit_findings(names, velocity)]
    if not _same_feet(left, right):
        lines.append(
            f"the feet differ (left {left.length:.4f} x {left.width:.4f} m, right "
            f"{right.length:.4f} x {right.width:.4f} m): each has its own rectangle; PlaCo's "
            f"walk planner and the whole-body QP's contacts take the smaller of each side, "
            f"{min(left.length, right.length):.4f} x {min(left.width, right.width):.4f} m"
        )
    return tuple(lines)


# --- where the URDF is --------------------------------------------------------------


def _source(urdf: Path, spec_dir: Path) -> tuple[str, list[str]]:
    """The ``[urdf]`` line and the package folders the loader will use."""
    for robots in _example_robot_data_dirs():
        if urdf.is_relative_to(robots):
            relative = urdf.relative_to(robots).as_posix()
            return f'example_robot_data = "{relative}"', [str(robots.parent.parent)]
    try:
        shown = urdf.relative_to(spec_dir).as_posix()
    except ValueError:
        shown = str(urdf)
    return f'file = "{shown}"', [str(urdf.parent)]


def _root_link(root: ET.Element) -> str:
    children = {j.find("child").get("link") for j in root.findall("joint")}  # type: ignore[union-attr]
    roots = [
        link.get("name", "") for link in root.findall("link") if link.get("name") not in children
    ]
    if len(roots) != 1:
        raise RobotSpecError(f"urdf: {len(roots)} root links {roots}, expected one")
    return roots[0]


# --- the feet -----------------------------------------------------------------------


def _body_frames(model: pin.Model) -> list[int]:
    return [i for i, f in enumerate(model.frames) if f.type == pin.FrameType.BODY]


def _named_feet(model: pin.Model, word: str) -> list[int]:
    return [
        i
        for i in _body_frames(model)
        if word in (name := model.frames[i].name.lower()) and "dh" not in name
    ]


def _up(model: pin.Model, data: pin.Data) -> NDArray[np.float64]:
    """Up in the base frame at the zero posture: the base axis nearest to CoM minus feet.

    The feet are the links named like ``*sole*``/``*foot*``, else the link farthest
    from the CoM (a leg is the longest limb). Most URDFs are z-up; some (the
    example-robot-data human) are y-up.
    """
    c = pin.centerOfMass(model, data, pin.neutral(model))
    feet = _named_feet(model, "sole") or _named_feet(model, "foot")
    if feet:
        low = np.mean([data.oMf[i].translation for i in feet], axis=0)
    else:
        low = max(
            (data.oMf[i].translation for i in _body_frames(model)),
            key=lambda p: np.linalg.norm(p - c),
        )
    v = c - low
    axes = np.vstack([np.eye(3), -np.eye(3)])
    best = axes[int(np.argmax(axes @ v))]
    if np.linalg.norm(v) < 1e-6 or float(best @ v) < 0.8 * np.linalg.norm(v):
        return np.array([0.0, 0.0, 1.0])
    return np.array(best, dtype=float)


def _find_feet(
    model: pin.Model, data: pin.Data, up: NDArray[np.float64], links: dict[str, ET.Element]
) -> dict[str, tuple[str, str]]:
    """``{side: (link, how it was chosen)}``; the sides are named for real by the caller.

    A named link counts only when its rigid body has geometry (the example-robot-data
    human's ``right_foot_virtual`` is a frame above the ankle joint).
    """
    shaped = {
        model.frames[i].parentJoint
        for i in _body_frames(model)
        if (link := links.get(model.frames[i].name)) is not None
        and (link.find("collision") is not None or link.find("visual") is not None)
    }
    for word in ("sole", "foot"):
        named = [i for i in _named_feet(model, word) if model.frames[i].parentJoint in shaped]
        pair = _one_per_side(named, data, up)
        if pair is not None:
            return {
                side: (model.frames[i].name, f'the link named like "*{word}*" on this side')
                for side, i in pair.items()
            }
    moving = [i for i in _body_frames(model) if model.frames[i].parentJoint > 1]
    pair = _one_per_side(moving, data, up, lowest=True)
    if pair is None:
        raise RobotSpecError(
            "robot init: found no two feet: no links named like *sole* or *foot* on both "
            "sides of the root, and no leg below it on each side"
        )
    return {side: (model.frames[i].name, "the lowest link of this leg") for side, i in pair.items()}


def _one_per_side(
    frames: list[int], data: pin.Data, up: NDArray[np.float64], lowest: bool = False
) -> dict[str, int] | None:
    """One frame on each side of the root (the lowest when several), or None.

    The sides are split along the horizontal base axis that puts the two chosen
    frames farthest from the middle plane (y for most URDFs).
    """
    best: tuple[float, dict[str, int]] | None = None
    for axis in (a for a in np.eye(3) if abs(float(a @ up)) < 0.5):
        sides: dict[str, list[int]] = {"a": [], "b": []}
        for i in frames:
            y = float(data.oMf[i].translation @ axis)
            if abs(y) > 1e-4:
                sides["a" if y > 0 else "b"].append(i)
        if not sides["a"] or not sides["b"]:
            continue
        if lowest or len(sides["a"]) > 1 or len(sides["b"]) > 1:
            # Several: the lowest of each side (a sole link below a foot link).
            pair = {
                s: min(v, key=lambda i: float(data.oMf[i].translation @ up))
                for s, v in sides.items()
            }
        else:
            pair = {s: v[0] for s, v in sides.items()}
        score = min(abs(float(data.oMf[i].translation @ axis)) for i in pair.values())
        if best is None or score > best[0]:
            best = (score, pair)
    return None if best is None else best[1]


def _forward(
    model: pin.Model, data: pin.Data, feet: dict[str, tuple[str, str]], up: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Forward in the base frame: a named sole's x, else the base's x, made horizontal."""
    link, how = next(iter(feet.values()))
    candidates = [np.array([1.0, 0.0, 0.0])]
    if "named" in how:
        candidates.insert(0, data.oMf[model.getFrameId(link)].rotation[:, 0].copy())
    for x in candidates:
        x = x - float(x @ up) * up
        if np.linalg.norm(x) > 0.9:
            x /= np.linalg.norm(x)
            for axis in np.vstack([np.eye(3), -np.eye(3)]):
                if np.linalg.norm(x - axis) < 1e-3:
                    return np.array(axis, dtype=float)
            return x
    return np.cross(
        np.array([0.0, 1.0, 0.0]) if abs(up[1]) < 0.5 else np.array([0.0, 0.0, 1.0]), up
    )


@dataclass
class _Geometry:
    points: list[NDArray[np.float64]]  # in the link frame, each (n, 3)
    sphere_centers: list[NDArray[np.float64]]
    sphere_radius: float
    what: list[str]


def _link_geometry(
    link: ET.Element, kind: str, urdf_dir: Path, package_dirs: list[str]
) -> _Geometry:
    geo = _Geometry([], [], 0.0, [])
    for element in link.findall(kind):
        origin = element.find("origin")
        xyz = np.array(
            [
                float(v)
                for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()
            ]
        )
        rpy = tuple(
            float(v)
            for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()
        )
        R = _rpy_matrix(rpy)  # type: ignore[arg-type]
        geometry = element.find("geometry")
        shape = geometry[0] if geometry is not None and len(geometry) else None
        if shape is None:
            continue
        if shape.tag == "box":
            size = np.array([float(v) for v in shape.get("size", "0 0 0").split()])
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
            local = 0.5 * corners * size
        elif shape.tag == "cylinder":
            r, length = float(shape.get("radius", 0)), float(shape.get("length", 0))
            a = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
            ring = np.column_stack([r * np.cos(a), r * np.sin(a), np.zeros_like(a)])
            local = np.vstack([ring + [0, 0, -length / 2], ring + [0, 0, length / 2]])
        elif shape.tag == "sphere":
            geo.sphere_centers.append(xyz)
            geo.sphere_radius = max(geo.sphere_radius, float(shape.get("radius", 0)))
            geo.what.append("sphere")
            continue
        elif shape.tag == "mesh":
            path = _resolve_mesh(shape.get("filename", ""), urdf_dir, package_dirs)
            scale = np.array([float(v) for v in shape.get("scale", "1 1 1").split()])
            local = mesh_vertices(path, honour_up_axis=True) * scale
            geo.what.append(f"mesh {path.name}")
        else:
            continue
        if shape.tag != "mesh":
            geo.what.append(shape.tag)
        geo.points.append(local @ R.T + xyz)
    return geo


def _sole(
    side: str,
    link: str,
    how: str,
    model: pin.Model,
    data: pin.Data,
    links: dict[str, ET.Element],
    R_base_fwd: NDArray[np.float64],
    urdf_dir: Path,
    package_dirs: list[str],
) -> SoleGuess:
    """The sole frame and rectangle of one foot, from the geometry of its rigid body."""
    fid = model.getFrameId(link)
    joint = model.frames[fid].parentJoint
    T_joint_link = model.frames[fid].placement
    R_link_sole = data.oMf[fid].rotation.T @ R_base_fwd  # sole axes: forward, left, up
    found = None
    for kind in ("collision", "visual"):
        points, centers, radius, what = [], [], 0.0, []
        for i in _body_frames(model):
            frame = model.frames[i]
            if frame.parentJoint != joint or frame.name not in links:
                continue
            geo = _link_geometry(links[frame.name], kind, urdf_dir, package_dirs)
            T_link_other = T_joint_link.inverse() * frame.placement
            for p in geo.points:
                points.append(p @ T_link_other.rotation.T + T_link_other.translation)
            for c in geo.sphere_centers:
                centers.append(T_link_other.rotation @ c + T_link_other.translation)
            radius = max(radius, geo.sphere_radius)
            what += [f"{w} of {frame.name}" for w in geo.what]
        if points or centers:
            found = (kind, points, centers, radius, what)
            break
    if found is None:
        raise RobotSpecError(
            f"robot init: the {side} foot {link!r} has no collision or visual geometry, so "
            f"its sole cannot be measured; give frames.{side}_foot and [foot] by hand"
        )
    kind, points, centers, radius, what = found
    spheres = None
    if centers and not points:
        c = np.array(centers) @ R_link_sole  # in sole axes, link origin
        bottom = c[:, 2] - radius
        z0 = float(bottom.min())
        x_lo, x_hi = float(c[:, 0].min()), float(c[:, 0].max())
        y_mid = 0.5 * float(c[:, 1].min() + c[:, 1].max())
        half_w = float(np.min(np.abs(c[:, 1] - y_mid)))
        centre = np.array([0.5 * (x_lo + x_hi), y_mid, z0])
        length, width = x_hi - x_lo, 2.0 * half_w
        rel = c - centre
        spheres = (tuple((_r(row[0]), _r(row[1]), _r(row[2])) for row in rel), radius)
        geometry = f"{len(centers)} collision spheres (r = {radius:g} m): x extent, the narrower y"
    else:
        p = np.vstack(points) @ R_link_sole
        z0 = float(p[:, 2].min())
        band = p[p[:, 2] <= z0 + SOLE_BAND]
        lo, hi = band[:, :2].min(axis=0), band[:, :2].max(axis=0)
        centre = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), z0])
        length, width = float(hi[0] - lo[0]), float(hi[1] - lo[1])
        names = ", ".join(sorted(set(what)))
        geometry = f"{kind} geometry ({names}) within {SOLE_BAND * 1000:g} mm of its lowest point"
    if min(length, width) < 0.01:
        raise RobotSpecError(
            f"robot init: the {side} foot {link!r}'s {kind} geometry gives a "
            f"{length:.4f} x {width:.4f} m sole; give [foot] by hand"
        )
    xyz = R_link_sole @ centre
    return SoleGuess(
        side=side,
        link=link,
        how=how,
        geometry=geometry,
        xyz=tuple(_r(v) for v in xyz),  # type: ignore[arg-type]
        rpy=_clean_rpy(pin.rpy.matrixToRpy(R_link_sole)),
        length=_r(length, 4),
        width=_r(width, 4),
        spheres=spheres,
    )


def _r(x: float, digits: int = 6) -> float:
    return float(round(float(x), digits)) + 0.0


def _clean_rpy(rpy: NDArray[np.float64]) -> tuple[float, float, float]:
    """Angles within 1e-6 rad of a multiple of pi/2 snapped to it, others to 1e-6 rad."""
    out = []
    for a in rpy:
        k = round(a / (math.pi / 2))
        out.append(k * math.pi / 2 if abs(a - k * math.pi / 2) < 1e-6 else round(float(a), 6))
    return (out[0] + 0.0, out[1] + 0.0, out[2] + 0.0)


# --- the posture ----------------------------------------------------------------------


def _posture(
    model: pin.Model,
    left: SoleGuess,
    right: SoleGuess,
    R_base_fwd: NDArray[np.float64],
    com_height: float | None,
) -> tuple[dict[str, float], float, float]:
    """Leg joints by damped least squares; returns posture, CoM height, residual."""
    model = pin.Model(model)
    sole_ids = {}
    for sole in (left, right):
        parent = model.getFrameId(sole.link)
        frame = model.frames[parent]
        placement = frame.placement * pin.SE3(_rpy_matrix(sole.rpy), np.array(sole.xyz))
        sole_ids[sole.side] = model.addFrame(
            pin.Frame(
                f"udewalk_{sole.side}_sole",
                frame.parentJoint,
                parent,
                placement,
                pin.FrameType.OP_FRAME,
            )
        )
    data = model.createData()
    names = list(model.names)[2:]
    joints = list(model.joints)[2:]
    lower = model.lowerPositionLimit[7:]
    upper = model.upperPositionLimit[7:]
    legs = _leg_dofs(model, sole_ids)
    q_ref = pin.neutral(model)
    for k in range(len(names)):
        if k not in legs:  # straight legs (the URDF's zero) for the straight-leg height
            q_ref[7 + k] = _starter_angle(lower[k], upper[k])
    # Place the base so the soles' midpoint is at the origin, facing x.
    R_world_base = R_base_fwd.T
    q_ref[3:7] = pin.Quaternion(R_world_base).coeffs()
    pin.framesForwardKinematics(model, data, q_ref)
    p_l = data.oMf[sole_ids["left"]].translation
    p_r = data.oMf[sole_ids["right"]].translation
    q_ref[:3] -= 0.5 * (p_l + p_r)
    pin.framesForwardKinematics(model, data, q_ref)
    p_l = data.oMf[sole_ids["left"]].translation.copy()
    p_r = data.oMf[sole_ids["right"]].translation.copy()
    straight = float(pin.centerOfMass(model, data, q_ref)[2] - 0.5 * (p_l[2] + p_r[2]))
    target = com_height if com_height is not None else DEFAULT_HEIGHT_RATIO * straight
    if not 0.3 * straight < target < straight:
        raise RobotSpecError(
            f"robot init: com_height {target:.4f} m must be below the straight-leg CoM height "
            f"{straight:.4f} m and above 30 % of it"
        )
    half = 0.5 * abs(p_l[1] - p_r[1])
    T_left = pin.SE3(np.eye(3), np.array([0.0, half, 0.0]))
    T_right = pin.SE3(np.eye(3), np.array([0.0, -half, 0.0]))

    q = q_ref.copy()
    q[7:] = np.clip(q[7:], lower + _LIMIT_MARGIN, upper - _LIMIT_MARGIN)
    _bend_knees(model, data, q, sole_ids, R_world_base)
    residual = math.inf
    for _ in range(300):
        pin.computeJointJacobians(model, data, q)
        pin.framesForwardKinematics(model, data, q)
        errors, rows = [], []
        for side, T_target in (("left", T_left), ("right", T_right)):
            fid = sole_ids[side]
            errors.append(pin.log6(T_target.inverse() * data.oMf[fid]).vector)
            rows.append(pin.getFrameJacobian(model, data, fid, pin.LOCAL))
        R_base = data.oMi[1].rotation
        errors.append(pin.log3(R_world_base.T @ R_base))
        rows.append(pin.getJointJacobian(model, data, 1, pin.LOCAL)[3:])
        # CoM x and z; the base's y, not the CoM's: the loader wants the feet mirrored
        # about the base, and a robot's mass is rarely symmetric to the millimetre.
        c = pin.centerOfMass(model, data, q)
        J_com = pin.jacobianCenterOfMass(model, data, q)
        J_base = pin.getJointJacobian(model, data, 1, pin.LOCAL_WORLD_ALIGNED)
        errors.append(np.array([c[0], data.oMi[1].translation[1], c[2] - target]))
        rows.append(np.vstack([J_com[0], J_base[1], J_com[2]]))
        e = np.concatenate(errors)
        J = np.vstack(rows)
        residual = float(np.linalg.norm(e))
        if residual < 1e-10:
            break
        damping = 1e-6 + min(residual, 1.0) * 1e-3
        JJt = J @ J.T + damping * np.eye(len(e))
        dq = -J.T @ np.linalg.solve(JJt, e)
        # Joints outside the legs drift back to their default in the null space.
        posture_dq = np.zeros(model.nv)
        posture_dq[6:] = (q_ref[7:] - q[7:]) * 0.5
        posture_dq[[6 + k for k in legs]] = 0.0
        N = np.eye(model.nv) - J.T @ np.linalg.solve(JJt, J)
        q = pin.integrate(model, q, dq + N @ posture_dq)
        q[7:] = np.clip(q[7:], lower + _LIMIT_MARGIN, upper - _LIMIT_MARGIN)
    if residual > 1e-8:
        raise RobotSpecError(
            f"robot init: the IK found no posture with flat soles at com_height {target:.4f} m "
            f"(task error {residual:.2e}); try another --com-height"
        )
    posture = {
        name: _r(q[7 + k]) for k, (name, joint) in enumerate(zip(names, joints, strict=True))
    }
    q_round = q.copy()
    q_round[7:] = [posture[n] for n in names]
    pin.framesForwardKinematics(model, data, q_round)
    z_soles = 0.5 * (
        data.oMf[sole_ids["left"]].translation[2] + data.oMf[sole_ids["right"]].translation[2]
    )
    height = float(pin.centerOfMass(model, data, q_round)[2] - z_soles)
    return posture, height, residual


def _starter_angle(lower: float, upper: float) -> float:
    """0 moved :data:`LIMIT_MARGIN_RATIO` of the range inside the limits [rad]."""
    margin = max(DEFAULT_ANGLE_MARGIN, LIMIT_MARGIN_RATIO * (upper - lower))
    if upper - lower <= 2 * margin:
        return 0.5 * (lower + upper)
    return min(max(0.0, lower + margin), upper - margin)


def _leg_dofs(model: pin.Model, sole_ids: dict[str, int]) -> list[int]:
    """Indices (in ``q[7:]``) of the joints between the root and either sole."""
    dofs = []
    for fid in sole_ids.values():
        j = model.frames[fid].parentJoint
        while j > 1:
            dofs.append(model.joints[j].idx_v - 6)
            j = model.parents[j]
    return dofs


def _bend_knees(
    model: pin.Model,
    data: pin.Data,
    q: NDArray[np.float64],
    sole_ids: dict[str, int],
    R_world_base: NDArray[np.float64],
) -> None:
    """Start each knee (the middle pitch joint of its leg) bent, toward its flexion."""
    pin.computeJointJacobians(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    for fid in sole_ids.values():
        chain = []
        j = model.frames[fid].parentJoint
        while j > 1:
            chain.append(j)
            j = model.parents[j]
        pitch = []
        for j in chain:
            axis = pin.getJointJacobian(model, data, j, pin.WORLD)[3:, model.joints[j].idx_v]
            if abs(axis[1]) > 0.9:
                pitch.append((data.oMi[j].translation[2], j, axis))
        if len(pitch) < 2:
            continue
        pitch.sort(key=lambda t: t[0])
        _z, knee, axis = pitch[len(pitch) // 2] if len(pitch) >= 3 else pitch[-1]
        k = model.joints[knee].idx_q
        lo, hi = model.lowerPositionLimit[k], model.upperPositionLimit[k]
        r = data.oMf[fid].translation - data.oMi[knee].translation
        sign = 1.0 if np.cross(axis, r)[0] < 0 else -1.0  # the sole moves back: flexion
        if lo > -0.05:
            sign = 1.0
        elif hi < 0.05:
            sign = -1.0
        q[k] = float(np.clip(sign * _KNEE_START, lo + _LIMIT_MARGIN, hi - _LIMIT_MARGIN))


def _limits_table(model: pin.Model) -> list[tuple[str, bool]]:
    rows = []
    for name, joint in list(zip(model.names, model.joints, strict=True))[2:]:
        iq, iv = joint.idx_q, joint.idx_v
        lo, hi = model.lowerPositionLimit[iq], model.upperPositionLimit[iq]
        effort, velocity = model.effortLimit[iv], model.velocityLimit[iv]
        ok = effort > 0 and velocity > 0 and hi > lo
        flags = []
        if not effort > 0:
            flags.append("effort")
        if not velocity > 0:
            flags.append("velocity")
        if not hi > lo:
            flags.append("position")
        note = f"  MISSING {' and '.join(flags)} limit" if flags else ""
        low, high = TYPICAL_VELOCITY_LIMITS
        if 0.0 < velocity < low or velocity > high:
            note += f"  UNUSUAL velocity limit (humanoid actuators: {low:g}-{high:g} rad/s)"
        rows.append(
            (
                f"{name}: [{lo:.4g}, {hi:.4g}] rad, {effort:g} N m, {velocity:g} rad/s{note}",
                ok,
            )
        )
    return rows


# --- the text ---------------------------------------------------------------------------


def _collision_lines(table: str, sole: SoleGuess, length: float, width: float) -> list[str]:
    """The ``[foot...collision]`` table: the URDF's spheres, else a box on the footprint."""

    def vec(v: tuple[float, ...]) -> str:
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"

    if sole.spheres is not None:
        centers, radius = sole.spheres
        return [
            "# The URDF's own contact spheres, in the sole frame.",
            f"[{table}]",
            'shape = "spheres"',
            f"radius = {radius!r}",
            "centers = [",
            *[f"    {vec(c)}," for c in centers],
            "]",
            "",
        ]
    return [
        "# A box on the footprint, 2 cm thick, its bottom face on the sole: four corner",
        "# contacts in MuJoCo instead of the foot's mesh.",
        f"[{table}]",
        'shape = "box"',
        f"size = [{length!r}, {width!r}, 0.02]",
        "offset = [0.0, 0.0, 0.01]",
        "",
    ]


def _toml(
    name: str,
    source_line: str,
    urdf: Path,
    left: SoleGuess,
    right: SoleGuess,
    root_link: str,
    trunk_rpy: tuple[float, float, float],
    posture: dict[str, float],
    height: float,
    com_height: float | None,
    limits: list[str],
) -> str:
    def vec(v: tuple[float, ...]) -> str:
        return "[" + ", ".join(repr(float(x)) for x in v) + "]"

    length, width = min(left.length, right.length), min(left.width, right.width)
    same = _same_feet(left, right)

    lines = [
        f"# Starter spec made by `udewalk robot init` from {urdf.name}; every value is a",
        "# guess from the URDF, the comment beside it says how. Check it with",
        "# `udewalk robot check THIS_FILE`.",
        f'name = "{name}"',
        f'description = "{name} (starter spec from {urdf.name})"',
        "",
        "[urdf]",
        source_line,
        "",
    ]
    for sole in (left, right):
        lines += [
            f"# {sole.side} sole: {sole.how}; the frame is the centre of the footprint",
            f"# of its {sole.geometry}; z up, x forward.",
            f"[frames.{sole.side}_foot]",
            f'parent = "{sole.link}"',
            f"xyz = {vec(sole.xyz)}",
            f"rpy = {vec(sole.rpy)}",
            "",
        ]
    lines += [
        "# The URDF's root link (the free-flyer body), turned to face the soles' forward.",
        "[frames.trunk]",
        f'parent = "{root_link}"',
        "xyz = [0.0, 0.0, 0.0]",
        f"rpy = {vec(trunk_rpy)}",
        "",
    ]
    if same:
        lines += [
            "# The feet's footprints, centred on the sole frames (no offset): left "
            f"{left.length:.4f} x {left.width:.4f} m,",
            f"# right {right.length:.4f} x {right.width:.4f} m; one rectangle serves both feet "
            f"(they agree within {FOOT_SAME_TOLERANCE * 1e3:g} mm), the smaller of each side.",
            "[foot]",
            f"length = {length!r}  # [m] along the sole's x",
            f"width = {width!r}  # [m] along the sole's y",
            "",
            *_collision_lines("foot.collision", left, length, width),
        ]
    else:
        lines += [
            "# The feet differ by more than "
            f"{FOOT_SAME_TOLERANCE * 1e3:g} mm: each has its own footprint, centred on its",
            "# sole frame (no offset), and its own collision. The support polygons, balance",
            "# metrics, CoP checks and capture-point bounds use each foot's own; PlaCo's walk",
            "# planner and the whole-body QP's contacts take one rectangle for both feet,",
            f"# the smaller of each side: {length:.4f} x {width:.4f} m (`robot check` says so).",
        ]
        for sole in (left, right):
            lines += [
                f"[foot.{sole.side}]",
                f"length = {sole.length!r}  # [m] along the sole's x",
                f"width = {sole.width!r}  # [m] along the sole's y",
                "",
                *_collision_lines(f"foot.{sole.side}.collision", sole, sole.length, sole.width),
            ]
    how_height = (
        f"the --com-height asked for ({com_height:g} m)"
        if com_height is not None
        else f"{DEFAULT_HEIGHT_RATIO:g} of the straight-leg height"
    )
    step = min(0.3, STEP_LENGTH_RATIO * height)
    lines += [
        "# No gait line: the walk's defaults (udewalk.experiments.walk_tuning).",
        "[walking]",
        f"com_height = {height:.4f}  # [m] measured at the posture below ({how_height})",
        f"max_step_length = {step:.2f}  # [m] {STEP_LENGTH_RATIO:g} of the CoM height, at most 0.3",
        "",
        "# Found by inverse kinematics (Pinocchio): soles flat and level under the upright",
        "# trunk, mirrored about it, the CoM above their midpoint along x at com_height;",
        "# knees started bent",
        f"# toward flexion. The joints outside the legs at 0, or {LIMIT_MARGIN_RATIO:g} of their"
        " range inside a limit.",
        "[initial_posture]",
        *[f"{joint} = {angle!r}" for joint, angle in posture.items()],
        "",
        "# Joint limits read from the URDF (position, effort, velocity):",
        *[f"#   {line}" for line in limits],
        "",
    ]
    return "\n".join(lines)
