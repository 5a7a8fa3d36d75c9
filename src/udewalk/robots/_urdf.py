"""Generated URDF copies: PlaCo's frames added, meshes made absolute, a MuJoCo variant.

Both copies get the inertia repairs of :func:`repair_inertias` (the rules are in
its docstring); the MuJoCo copy has no visuals and its Collada meshes converted to
STL in the cache (:mod:`udewalk.robots._meshes`). What was repaired or converted
is listed in :attr:`GeneratedUrdfs.repairs` (``udewalk robot check`` prints it).

The copies go to a cache folder keyed by a hash of everything they are made from
(the spec, the source URDF's bytes, the package folders and this module's format
version), so a changed input never reuses a stale file. Files are written to a
temporary name and renamed, so concurrent processes never read half a file.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from udewalk.errors import RobotSpecError
from udewalk.robots.spec import FRAME_NAMES, BoxCollision, FootCollision, FrameSpec, RobotSpec

#: Bump when the generated files change for the same inputs.
_FORMAT_VERSION = "3"

#: Name of MuJoCo's free joint in :func:`mujoco_urdf` (a URDF ``floating`` joint).
MUJOCO_FREE_JOINT = "floating_base"
#: Name of the dummy link MuJoCo merges into its world body.
MUJOCO_WORLD_LINK = "udewalk_world"


@dataclass(frozen=True)
class GeneratedUrdfs:
    """Paths of the generated URDF files.

    Attributes:
        urdf_path: For Pinocchio and PlaCo: frames ``left_foot``, ``right_foot`` and
            ``trunk`` added, mesh paths absolute.
        mujoco_urdf_path: For MuJoCo: the same plus a floating root joint and the
            spec's foot collision shapes.

        repairs: One line per change made to the source: an inertia repaired, a
            mesh converted (what, where, the rule).
    """

    urdf_path: Path
    mujoco_urdf_path: Path
    repairs: tuple[str, ...] = ()


#: Density [kg/m^3] of the sphere whose inertia replaces a zero inertia (water's).
REPAIR_DENSITY = 1000.0
#: Mass [kg] given to a moving link that has none (MuJoCo refuses massless moving bodies).
REPAIR_MASSLESS_MASS = 1e-3
#: A principal moment below this fraction of the largest is raised to it.
REPAIR_MIN_RATIO = 1e-3


def cache_root() -> Path:
    """``$UDEWALK_CACHE``, else ``$XDG_CACHE_HOME/udewalk``, else ``~/.cache/udewalk``."""
    env = os.environ.get("UDEWALK_CACHE")
    if env:
        return Path(env).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg).expanduser() if xdg else Path.home() / ".cache") / "udewalk"


def generate(spec: RobotSpec, source_urdf: Path, package_dirs: list[str]) -> GeneratedUrdfs:
    """Write (or reuse) the generated URDFs of ``spec`` in the cache folder.

    Raises:
        RobotSpecError: The source URDF cannot be read or parsed, a frame's parent
            link or a mesh is missing, or the cache folder is not writable.
    """
    try:
        source_bytes = source_urdf.read_bytes()
    except OSError as exc:
        raise RobotSpecError(f"urdf: cannot read {source_urdf}: {exc}") from None
    digest = hashlib.sha256()
    for part in (_FORMAT_VERSION, repr(spec), str(source_urdf), *package_dirs):
        digest.update(part.encode())
        digest.update(b"\0")
    digest.update(source_bytes)
    folder = cache_root() / f"{spec.name}-{digest.hexdigest()[:16]}"
    paths = GeneratedUrdfs(folder / f"{spec.name}.urdf", folder / f"{spec.name}_mujoco.urdf")
    if _cache_intact(paths):
        return GeneratedUrdfs(paths.urdf_path, paths.mujoco_urdf_path, _read_repairs(folder))

    robot = _parse(source_bytes, source_urdf)
    _absolute_meshes(robot, source_urdf.parent, package_dirs)
    repairs = repair_inertias(robot, source_urdf)
    _add_frames(robot, spec, source_urdf)
    main_text = _to_text(robot)
    _make_mujoco(robot, spec, source_urdf)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        repairs += _mujoco_meshes(robot, folder / "meshes")
        mujoco_text = _to_text(robot)
        _write_atomic(paths.urdf_path, main_text)
        _write_atomic(paths.mujoco_urdf_path, mujoco_text)
        if repairs:  # read back when the cache is reused
            _write_atomic(folder / "repairs.txt", "".join(f"{line}\n" for line in repairs))
        # Written last: a cached file whose digest differs (truncated, edited) is remade.
        _write_atomic(_manifest(paths), _manifest_text(paths, (main_text, mujoco_text)))
    except OSError as exc:
        raise RobotSpecError(
            f"cannot write generated URDFs to {folder} (set UDEWALK_CACHE to a writable "
            f"folder): {exc}"
        ) from None
    return GeneratedUrdfs(paths.urdf_path, paths.mujoco_urdf_path, tuple(repairs))


def _read_repairs(folder: Path) -> tuple[str, ...]:
    try:
        return tuple(folder.joinpath("repairs.txt").read_text(encoding="utf-8").splitlines())
    except OSError:
        return ()


def repair_inertias(robot: ET.Element, source: Path) -> list[str]:
    """Make every link inertia one MuJoCo accepts, in place; one line per repair.

    Rules, in the inertia's principal axes (moments ``a <= b <= c`` [kg m^2]) of a
    link with mass ``m > 0``:

    - all zero, on a link that moves on its own (the root, or the child of a joint
      that is not fixed): the inertia of a solid sphere of water density
      (:data:`REPAIR_DENSITY`), ``2/5 m r^2`` with ``r = (3 m / (4 pi rho))^(1/3)``
      (on a link fixed to another, a zero inertia is a point mass both Pinocchio and
      MuJoCo lump into that link's body: left as it is, its rounding residue, e.g. an
      ``ixz = 2.4e-35`` MuJoCo refuses, set to exactly 0);
    - a moment below :data:`REPAIR_MIN_RATIO` of ``c`` is raised to it;
    - the triangle inequality ``a + b >= c`` violated: ``a`` and ``b`` are raised
      by the same amount until ``a + b = c`` (plus 1e-6 c: MuJoCo checks it after its
      own eigen-decomposition).

    A link that moves (the child of a joint that is not fixed) with no mass in its
    rigid body (itself and the links fixed to it), which MuJoCo refuses ("mass and
    inertia of moving bodies must be larger than mjMINVAL"; the example-robot-data
    human chains its 3-DoF joints through such links), gets
    :data:`REPAIR_MASSLESS_MASS` at its origin with the sphere inertia above.

    A negative moment is not repaired: the model check refuses it
    (:func:`udewalk.robots._model_checks.urdf_masses`). Values that are not
    numbers are left for that check too.
    """
    repairs = []
    fixed = {
        child.get("link")
        for joint in robot.iter("joint")
        if joint.get("type") == "fixed" and (child := joint.find("child")) is not None
    }
    repairs += _give_massless_moving_links_mass(robot, source)
    for link in robot.iter("link"):
        inertial = link.find("inertial")
        element = None if inertial is None else inertial.find("inertia")
        mass_element = None if inertial is None else inertial.find("mass")
        if element is None or mass_element is None:
            continue
        try:
            m = float(mass_element.get("value", "nan"))
            v = {k: float(element.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        except ValueError:
            continue
        inertia = np.array(
            [
                [v["ixx"], v["ixy"], v["ixz"]],
                [v["ixy"], v["iyy"], v["iyz"]],
                [v["ixz"], v["iyz"], v["izz"]],
            ]
        )
        if not (np.isfinite(m) and m > 0.0 and np.all(np.isfinite(inertia))):
            continue
        moments, axes = np.linalg.eigh(inertia)
        scale = float(np.abs(inertia).max())
        zero = scale <= 1e-12 * m  # [kg m^2]: below a 1 um radius of gyration
        if not zero and (min(v["ixx"], v["iyy"], v["izz"]) < 0.0 or moments[0] < -1e-9 * scale):
            continue  # refused by the model check
        name = link.get("name")
        where = f"{source.name}: link {name!r}"
        if zero and name in fixed:
            if scale > 0.0:  # MuJoCo refuses the rounding residue (iCub: ixz = 2.4e-35)
                for key in v:
                    element.set(key, "0")
                repairs.append(
                    f"repaired: {where}: zero inertia with rounding residue "
                    f"(largest entry {scale:.3g} kg m^2): set to exactly 0"
                )
            continue
        if zero:
            r = (3.0 * m / (4.0 * np.pi * REPAIR_DENSITY)) ** (1.0 / 3.0)
            new = np.full(3, 0.4 * m * r * r)
            axes = np.eye(3)
            rule = (
                f"zero inertia with mass {m:g} kg: set to a water-density sphere's (r = {r:.4g} m)"
            )
        else:
            new = np.maximum(moments, REPAIR_MIN_RATIO * moments[2])
            # MuJoCo checks a + b >= c after its own eigen-decomposition: 1e-6 to spare.
            if new[0] + new[1] < (1.0 - 1e-9) * new[2]:
                new[:2] += 0.5 * ((1.0 + 1e-6) * new[2] - new[0] - new[1])
            if np.allclose(new, moments, rtol=1e-12, atol=0.0):
                continue
            rule = (
                f"principal moments {_moments(moments)} kg m^2 (triangle inequality a + b >= c "
                f"or a moment below {REPAIR_MIN_RATIO:g} c): raised to {_moments(new)}"
            )
        repaired = axes @ np.diag(new) @ axes.T
        for key, (i, j) in {
            "ixx": (0, 0),
            "ixy": (0, 1),
            "ixz": (0, 2),
            "iyy": (1, 1),
            "iyz": (1, 2),
            "izz": (2, 2),
        }.items():
            element.set(key, _num(float(repaired[i, j])))
        repairs.append(f"repaired: {where}: {rule}")
    return repairs


def _link_mass(link: ET.Element) -> float:
    element = link.find("inertial/mass")
    try:
        mass = float(element.get("value", "0")) if element is not None else 0.0
    except ValueError:
        return math.nan
    return mass


def _give_massless_moving_links_mass(robot: ET.Element, source: Path) -> list[str]:
    links = _links(robot)
    fixed_children: dict[str, list[str]] = {}
    moving = set()
    for joint in robot.iter("joint"):
        parent, child = joint.find("parent"), joint.find("child")
        if parent is None or child is None:
            continue
        if joint.get("type") == "fixed":
            fixed_children.setdefault(parent.get("link", ""), []).append(child.get("link", ""))
        else:
            moving.add(child.get("link", ""))

    def body_mass(name: str) -> float:
        own = _link_mass(links[name]) if name in links else 0.0
        return own + sum(body_mass(c) for c in fixed_children.get(name, ()))

    repairs = []
    m = REPAIR_MASSLESS_MASS
    r = (3.0 * m / (4.0 * np.pi * REPAIR_DENSITY)) ** (1.0 / 3.0)
    for name in sorted(moving):
        if name not in links or body_mass(name) != 0.0:
            continue
        link = links[name]
        for old in link.findall("inertial"):
            link.remove(old)
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
        ET.SubElement(inertial, "mass", value=_num(m))
        moment = _num(0.4 * m * r * r)
        ET.SubElement(
            inertial, "inertia", ixx=moment, ixy="0", ixz="0", iyy=moment, iyz="0", izz=moment
        )
        repairs.append(
            f"repaired: {source.name}: link {name!r}: moves but has no mass (MuJoCo refuses "
            f"it): given {m:g} kg, a water-density sphere's inertia"
        )
    return repairs


def _moments(x: NDArray[np.float64]) -> str:
    return "(" + ", ".join(f"{float(v):.6g}" for v in x) + ")"


def _mujoco_meshes(robot: ET.Element, cache: Path) -> list[str]:
    """Collision meshes MuJoCo cannot decode converted to STL, in place; one line each."""
    from udewalk.robots._meshes import MUJOCO_MESH_SUFFIXES, convert_for_mujoco

    lines = []
    converted: dict[str, str] = {}
    for mesh in robot.iter("mesh"):
        filename = mesh.get("filename", "")
        if Path(filename).suffix.lower() in MUJOCO_MESH_SUFFIXES:
            continue
        if filename not in converted:
            done = convert_for_mujoco(Path(filename), cache)
            converted[filename] = str(done.path)
            lines.append(
                f"converted: mesh {Path(filename).name} ({Path(filename).suffix}, up axis "
                f"{done.up_axis}, which MuJoCo cannot read) to STL {done.path}, z up"
            )
        mesh.set("filename", converted[filename])
    return lines


def _manifest(paths: GeneratedUrdfs) -> Path:
    return paths.urdf_path.parent / "sha256sums"


def _manifest_text(paths: GeneratedUrdfs, texts: tuple[str, str]) -> str:
    files = (paths.urdf_path, paths.mujoco_urdf_path)
    return "".join(
        f"{hashlib.sha256(text.encode()).hexdigest()}  {path.name}\n"
        for path, text in zip(files, texts, strict=True)
    )


def _cache_intact(paths: GeneratedUrdfs) -> bool:
    """Both generated files exist and match the digests written with them."""
    try:
        expected = _manifest(paths).read_text(encoding="utf-8")
        texts = (
            paths.urdf_path.read_text(encoding="utf-8"),
            paths.mujoco_urdf_path.read_text(encoding="utf-8"),
        )
    except (OSError, UnicodeDecodeError):
        return False
    meshes = ET.fromstring(texts[1].encode()).iter("mesh")
    if not all(Path(m.get("filename", "")).is_file() for m in meshes):
        return False
    return expected == _manifest_text(paths, texts)


def _parse(text: bytes, path: Path) -> ET.Element:
    try:
        robot = ET.fromstring(text)
    except ET.ParseError as exc:
        raise RobotSpecError(f"urdf: {path} is not valid XML: {exc}") from None
    if robot.tag != "robot":
        raise RobotSpecError(f"urdf: {path} has root element <{robot.tag}>, expected <robot>")
    return robot


def _absolute_meshes(robot: ET.Element, urdf_dir: Path, package_dirs: list[str]) -> None:
    """Rewrite every mesh filename to an absolute path (MuJoCo ignores ``package://``)."""
    for mesh in robot.iter("mesh"):
        uri = mesh.get("filename")
        if uri is None:
            continue
        mesh.set("filename", str(_resolve_mesh(uri, urdf_dir, package_dirs)))


def _resolve_mesh(uri: str, urdf_dir: Path, package_dirs: list[str]) -> Path:
    if uri.startswith("package://"):
        relative = uri[len("package://") :].lstrip("/")  # Talos full: package:///...
        candidates = [Path(d) / relative for d in package_dirs]
    elif uri.startswith("file://"):
        candidates = [Path(uri[len("file://") :])]
    else:
        candidates = [urdf_dir / uri]
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    tried = ", ".join(str(c) for c in candidates) or "no package folder"
    raise RobotSpecError(f"urdf: mesh {uri!r} not found (tried {tried})")


def _links(robot: ET.Element) -> dict[str, ET.Element]:
    return {link.get("name", ""): link for link in robot.findall("link")}


def generated_link_name(link: str) -> str:
    """Name of a URDF link in the generated copies: ``<name>_urdf`` for a link named like
    one of the spec's frames (``left_foot``, ``right_foot``, ``trunk``; the example-robot-
    data human has such feet), whose names the added frames take; else unchanged."""
    return f"{link}_urdf" if link in FRAME_NAMES else link


def _rename_reserved_links(robot: ET.Element) -> None:
    for link in robot.findall("link"):
        link.set("name", generated_link_name(link.get("name", "")))
    for joint in robot.findall("joint"):
        for end in ("parent", "child"):
            element = joint.find(end)
            if element is not None:
                element.set("link", generated_link_name(element.get("link", "")))


#: Root link added above a root whose z axis is not the trunk's (a y-up URDF).
UPRIGHT_ROOT_LINK = "udewalk_upright_root"


def _upright_root(robot: ET.Element, spec: RobotSpec) -> None:
    """Give the free flyer an upright body when the trunk frame tilts on the root link.

    The base (free-flyer body) tilt is what the plants' fall criteria and the
    balance watch measure; on a y-up URDF (the example-robot-data human) the root's
    z axis is horizontal when the robot stands. A massless root turned like the
    trunk (its roll and pitch; yaw is harmless) is added above it with a fixed joint.
    """
    children = {j.find("child").get("link") for j in robot.findall("joint")}  # type: ignore[union-attr]
    roots = [name for name in _links(robot) if name not in children]
    R = _rpy_matrix(spec.trunk.rpy)
    if len(roots) != 1 or spec.trunk.parent != roots[0] or R[2, 2] > 1.0 - 1e-9:
        return
    ET.SubElement(robot, "link", name=UPRIGHT_ROOT_LINK)
    joint = ET.SubElement(robot, "joint", name=f"{UPRIGHT_ROOT_LINK}_joint", type="fixed")
    ET.SubElement(joint, "parent", link=UPRIGHT_ROOT_LINK)
    ET.SubElement(joint, "child", link=generated_link_name(roots[0]))
    R_new_root = R.T  # the new root has the trunk's axes: root in it is R^T
    roll = math.atan2(R_new_root[2, 1], R_new_root[2, 2])
    pitch = math.asin(max(-1.0, min(1.0, -R_new_root[2, 0])))
    yaw = math.atan2(R_new_root[1, 0], R_new_root[0, 0])
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy=_vec((roll, pitch, yaw)))


def _add_frames(robot: ET.Element, spec: RobotSpec, path: Path) -> None:
    _rename_reserved_links(robot)
    _upright_root(robot, spec)
    links = _links(robot)
    for name, frame in spec.frames.items():
        parent = generated_link_name(frame.parent)
        if parent not in links:
            known = ", ".join(sorted(links)[:12]) + (", ..." if len(links) > 12 else "")
            raise RobotSpecError(
                f"frames.{name}.parent: link {frame.parent!r} not in {path} (links: {known})"
            )
        ET.SubElement(robot, "link", name=name)
        joint = ET.SubElement(robot, "joint", name=f"{name}_frame_joint", type="fixed")
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=name)
        ET.SubElement(joint, "origin", xyz=_vec(frame.xyz), rpy=_vec(frame.rpy))


def _make_mujoco(robot: ET.Element, spec: RobotSpec, path: Path) -> None:
    """Turn the frames-added URDF into MuJoCo's variant, in place."""
    children = {j.find("child").get("link") for j in robot.findall("joint")}  # type: ignore[union-attr]
    roots = [name for name in _links(robot) if name not in children]
    if len(roots) != 1:
        raise RobotSpecError(f"urdf: {path} has {len(roots)} root links {roots}, expected one")
    # MuJoCo welds the URDF's root link to the world: give it a free joint instead.
    ET.SubElement(robot, "link", name=MUJOCO_WORLD_LINK)
    joint = ET.SubElement(robot, "joint", name=MUJOCO_FREE_JOINT, type="floating")
    ET.SubElement(joint, "parent", link=MUJOCO_WORLD_LINK)
    ET.SubElement(joint, "child", link=roots[0])
    ET.SubElement(joint, "origin", xyz="0 0 0", rpy="0 0 0")
    # Absolute mesh paths as written; visuals are not simulated.
    for link in robot.iter("link"):  # visuals are not simulated (and may be .dae)
        for visual in link.findall("visual"):
            link.remove(visual)
    mujoco = ET.Element("mujoco")
    # inertiafromgeom="false": a link without <inertial> has no mass in Pinocchio, and
    # must not get one from its collision geometry in MuJoCo (Romeo: +0.97 kg).
    ET.SubElement(
        mujoco,
        "compiler",
        strippath="false",
        discardvisual="true",
        fusestatic="true",
        inertiafromgeom="false",
    )
    robot.insert(0, mujoco)

    links = _links(robot)
    for side, frame in (("left", spec.left_foot), ("right", spec.right_foot)):
        link = links[generated_link_name(frame.parent)]
        for collision in link.findall("collision"):
            link.remove(collision)
        _add_foot_collision(link, frame, spec.foot.collision_of(side))


def foot_geom_names(spec: RobotSpec) -> dict[str, tuple[str, ...]]:
    """Names of the foot collision geoms of :func:`generate`'s MuJoCo URDF, by side."""
    names: dict[str, tuple[str, ...]] = {}
    for side, frame in (("left", spec.left_foot), ("right", spec.right_foot)):
        shape = spec.foot.collision_of(side)
        if isinstance(shape, BoxCollision):
            names[side] = (f"{generated_link_name(frame.parent)}_sole_box",)
        else:
            names[side] = tuple(
                f"{generated_link_name(frame.parent)}_sole_sphere_{i}"
                for i in range(len(shape.centers))
            )
    return names


def _add_foot_collision(link: ET.Element, sole: FrameSpec, shape: FootCollision) -> None:
    p_link_sole = np.asarray(sole.xyz)
    R_link_sole = _rpy_matrix(sole.rpy)
    if isinstance(shape, BoxCollision):
        p = p_link_sole + R_link_sole @ np.asarray(shape.offset)
        collision = ET.SubElement(link, "collision", name=f"{link.get('name')}_sole_box")
        ET.SubElement(collision, "origin", xyz=_vec(p), rpy=_vec(sole.rpy))
        geometry = ET.SubElement(collision, "geometry")
        ET.SubElement(geometry, "box", size=_vec(shape.size))
        return
    for i, center in enumerate(shape.centers):
        p = p_link_sole + R_link_sole @ np.asarray(center)
        collision = ET.SubElement(link, "collision", name=f"{link.get('name')}_sole_sphere_{i}")
        ET.SubElement(collision, "origin", xyz=_vec(p), rpy="0 0 0")
        geometry = ET.SubElement(collision, "geometry")
        ET.SubElement(geometry, "sphere", radius=_num(shape.radius))


def _rpy_matrix(rpy: tuple[float, float, float]) -> NDArray[np.float64]:
    """URDF's fixed-axis roll-pitch-yaw: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _num(x: float) -> str:
    return repr(float(x))


def _vec(v: tuple[float, ...] | NDArray[np.float64]) -> str:
    return " ".join(_num(x) for x in v)


def _to_text(robot: ET.Element) -> str:
    ET.indent(robot)
    return ET.tostring(robot, encoding="unicode", xml_declaration=True) + "\n"


def _write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; the cache may be shared
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
