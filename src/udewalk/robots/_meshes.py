"""Mesh files for simulators: Collada (``.dae``) read with trimesh, written as STL.

MuJoCo reads STL, OBJ and MSH only ("no decoder found for mesh file" on a ``.dae``).
A Collada file states its up axis (``<up_axis>Y_UP</up_axis>``, default ``Y_UP``
when absent in the spec, ``Z_UP`` in most robot files); the URDF's frames are
z-up, so a ``Y_UP`` document is rotated +90 deg about x (its y becomes z) and an
``X_UP`` one -90 deg about y (its x becomes z) before it is written. URDFs are
authored for it: example-robot-data's iCub foot lies flat, long along x and
centred under the ankle only with the rotation (without it the foot is turned
sideways), and ``udewalk robot check`` reports the up axis of every converted file.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from udewalk.errors import MissingOptionalDependencyError, RobotSpecError

#: Suffixes MuJoCo's mesh decoder accepts (lower case).
MUJOCO_MESH_SUFFIXES = (".stl", ".obj", ".msh")

_UP_AXIS = re.compile(rb"<up_axis>\s*([XYZ])_UP\s*</up_axis>")

#: Rotation taking a document's up axis to z (x, y, z of the file in URDF axes).
_TO_Z_UP = {
    "Z": np.eye(3),
    "Y": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]]),  # +90 deg about x
    "X": np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]]),  # -90 deg about y
}


@dataclass(frozen=True)
class ConvertedMesh:
    """A mesh file written for MuJoCo.

    Attributes:
        source: The original file.
        path: The STL file in the cache.
        up_axis: The source's up axis (``"X"``, ``"Y"`` or ``"Z"``).
        vertices: Number of vertices written.
    """

    source: Path
    path: Path
    up_axis: str
    vertices: int


def collada_up_axis(path: Path) -> str:
    """Up axis a Collada file declares (``"Y"`` when it declares none, as the spec says)."""
    try:
        head = path.read_bytes()[:20000]
    except OSError as exc:
        raise RobotSpecError(f"urdf: cannot read mesh {path}: {exc}") from None
    match = _UP_AXIS.search(head)
    return match.group(1).decode() if match else "Y"


def mesh_vertices(path: Path, honour_up_axis: bool = False) -> NDArray[np.float64]:
    """Vertices of a mesh file in its own frame [m], shape (n, 3).

    Args:
        path: An STL, OBJ, DAE, ... file trimesh reads.
        honour_up_axis: Rotate a Collada file's vertices so its up axis is z.

    Raises:
        MissingOptionalDependencyError: trimesh (or pycollada for ``.dae``) is missing.
        RobotSpecError: The file cannot be read as a mesh.
    """
    vertices, _faces = _load(path)
    if honour_up_axis and path.suffix.lower() == ".dae":
        vertices = vertices @ _TO_Z_UP[collada_up_axis(path)].T
    return vertices


def convert_for_mujoco(source: Path, cache: Path) -> ConvertedMesh:
    """Write ``source`` as a binary STL in ``cache`` (reused when already there).

    The name carries a hash of the source's bytes, so an edited mesh is rewritten.

    Raises:
        MissingOptionalDependencyError: trimesh (or pycollada) is missing.
        RobotSpecError: The file cannot be read or the cache cannot be written.
    """
    try:
        digest = hashlib.sha256(source.read_bytes()).hexdigest()[:12]
    except OSError as exc:
        raise RobotSpecError(f"urdf: cannot read mesh {source}: {exc}") from None
    up = collada_up_axis(source) if source.suffix.lower() == ".dae" else "Z"
    target = cache / f"{source.stem}-{digest}.stl"
    vertices, faces = _load(source)
    if not target.is_file():
        import trimesh

        mesh = trimesh.Trimesh(vertices=vertices @ _TO_Z_UP[up].T, faces=faces, process=False)
        cache.mkdir(parents=True, exist_ok=True)
        tmp = target.with_suffix(f".{digest}.tmp")
        try:
            tmp.write_bytes(bytes(mesh.export(file_type="stl")))  # type: ignore[arg-type]
            tmp.replace(target)
        except OSError as exc:
            tmp.unlink(missing_ok=True)
            raise RobotSpecError(
                f"cannot write converted mesh {target} (set UDEWALK_CACHE): {exc}"
            ) from None
    return ConvertedMesh(source=source, path=target, up_axis=up, vertices=len(vertices))


def _load(path: Path) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    try:
        import trimesh
    except ImportError:
        raise MissingOptionalDependencyError("trimesh", "reading mesh files") from None
    try:
        mesh = trimesh.load(str(path), force="mesh", process=False)
    except ImportError as exc:  # trimesh defers its optional readers' imports
        raise MissingOptionalDependencyError("pycollada", f"reading {path.suffix} meshes") from exc
    except Exception as exc:  # noqa: BLE001 - trimesh raises anything a reader raises
        raise RobotSpecError(f"urdf: cannot read mesh {path}: {exc}") from None
    vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float)
    faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.int64)
    if vertices.ndim != 2 or len(vertices) == 0 or len(faces) == 0:
        raise RobotSpecError(f"urdf: mesh {path} has no triangles")
    return vertices, faces
