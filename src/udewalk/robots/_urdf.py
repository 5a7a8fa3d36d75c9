"""Generated URDF copies: PlaCo's frames added, meshes made absolute, a MuJoCo variant.

The copies go to a cache folder keyed by a hash of everything they are made from
(the spec, the source URDF's bytes, the package folders and this module's format
version), so a changed input never reuses a stale file. Files are written to a
temporary name and renamed, so concurrent processes never read half a file.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from udewalk.errors import RobotSpecError
from udewalk.robots.spec import BoxCollision, FrameSpec, RobotSpec

#: Bump when the generated files change for the same inputs.
_FORMAT_VERSION = "1"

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
    """

    urdf_path: Path
    mujoco_urdf_path: Path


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
        return paths

    robot = _parse(source_bytes, source_urdf)
    _absolute_meshes(robot, source_urdf.parent, package_dirs)
    _add_frames(robot, spec, source_urdf)
    main_text = _to_text(robot)
    _make_mujoco(robot, spec, source_urdf)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        mujoco_text = _to_text(robot)
        _write_atomic(paths.urdf_path, main_text)
        _write_atomic(paths.mujoco_urdf_path, mujoco_text)
        # Written last: a cached file whose digest differs (truncated, edited) is remade.
        _write_atomic(_manifest(paths), _manifest_text(paths, (main_text, mujoco_text)))
    except OSError as exc:
        raise RobotSpecError(
            f"cannot write generated URDFs to {folder} (set UDEWALK_CACHE to a writable "
            f"folder): {exc}"
        ) from None
    return paths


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
        relative = uri[len("package://") :]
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


def _add_frames(robot: ET.Element, spec: RobotSpec, path: Path) -> None:
    links = _links(robot)
    for name, frame in spec.frames.items():
        if frame.parent not in links:
            known = ", ".join(sorted(links)[:12]) + (", ..." if len(links) > 12 else "")
            raise RobotSpecError(
                f"frames.{name}.parent: link {frame.parent!r} not in {path} (links: {known})"
            )
        if name in links:
            raise RobotSpecError(
                f"frames.{name}: {path} already has a link named {name!r}; the spec's frames "
                "are added under these names"
            )
        ET.SubElement(robot, "link", name=name)
        joint = ET.SubElement(robot, "joint", name=f"{name}_frame_joint", type="fixed")
        ET.SubElement(joint, "parent", link=frame.parent)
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
    mujoco = ET.Element("mujoco")
    ET.SubElement(mujoco, "compiler", strippath="false", discardvisual="true", fusestatic="true")
    robot.insert(0, mujoco)

    links = _links(robot)
    for frame in (spec.left_foot, spec.right_foot):
        link = links[frame.parent]
        for collision in link.findall("collision"):
            link.remove(collision)
        _add_foot_collision(link, frame, spec)


def foot_geom_names(spec: RobotSpec) -> dict[str, tuple[str, ...]]:
    """Names of the foot collision geoms of :func:`generate`'s MuJoCo URDF, by side."""
    names: dict[str, tuple[str, ...]] = {}
    for side, frame in (("left", spec.left_foot), ("right", spec.right_foot)):
        shape = spec.foot.collision
        if isinstance(shape, BoxCollision):
            names[side] = (f"{frame.parent}_sole_box",)
        else:
            names[side] = tuple(
                f"{frame.parent}_sole_sphere_{i}" for i in range(len(shape.centers))
            )
    return names


def _add_foot_collision(link: ET.Element, sole: FrameSpec, spec: RobotSpec) -> None:
    p_link_sole = np.asarray(sole.xyz)
    R_link_sole = _rpy_matrix(sole.rpy)
    shape = spec.foot.collision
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
