"""Scene content shared by the replay and the live viewer: robot meshes and markers.

Every function takes a ``meshcat.Visualizer``, whose window is either meshcat's own
(a live server) or :class:`~udewalk.viewers._offline.OfflineWindow` (a static file).
Only modules of this subpackage that run behind a replay or ``--meshcat`` import this.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from udewalk.errors import InvalidParameterError, MissingOptionalDependencyError
from udewalk.viewers._transforms import rotation_from_y_to

ROBOT_NODE = "robot"
FOOTSTEP_THICKNESS = 0.004  # [m]
# Colours: left and right feet as in the plots (matplotlib's tab:blue and tab:red).
FOOTSTEP_COLORS = {"left": 0x1F77B4, "right": 0xD62728}
FOOTSTEP_COLOR = 0x2E8B57  # a footstep of unknown side
COM_COLOR = 0xFF8C00
COM_REF_COLOR = 0x17BECF
ZMP_COLOR = 0x2CA02C
CAPTURE_POINT_COLOR = 0x9467BD
SUPPORT_COLOR = 0x333333
ADJUSTED_COLOR = 0xFF7F0E  # the edge of a footstep a recovery step moved (tab:orange)
LEFT_OUTLINE_COLOR = 0xAAAAAA  # the legend's key of planned footsteps the walk left
PUSH_COLOR = 0xDC143C


def css_color(color: int) -> str:
    """``0xRRGGBB`` as a CSS colour, ``"#rrggbb"``."""
    return f"#{color:06x}"


def import_meshcat() -> Any:
    """Import meshcat, or raise the package's error naming the missing dependency."""
    try:
        import meshcat
        import meshcat.geometry
    except ImportError as e:
        raise MissingOptionalDependencyError("meshcat", "the meshcat viewers") from e
    return meshcat


class RobotVisuals:
    """The robot's visual meshes under ``/meshcat/robot/visuals`` and their poses.

    Loading goes through Pinocchio's ``MeshcatVisualizer`` (STL/DAE/OBJ files and
    primitives, URDF colours); the hidden collision group it creates is deleted.
    """

    def __init__(self, vis: Any, model: pin.Model, visual_model: pin.GeometryModel) -> None:
        from pinocchio.visualize import MeshcatVisualizer

        if not isinstance(model, pin.Model):
            raise InvalidParameterError("model", type(model).__name__, "must be a pin.Model")
        if not isinstance(visual_model, pin.GeometryModel):
            raise InvalidParameterError(
                "visual_model", type(visual_model).__name__, "must be a pin.GeometryModel"
            )
        self.model = model
        self.visual_model = visual_model
        self.data = model.createData()
        self.visual_data = visual_model.createData()
        self._pin_viz = MeshcatVisualizer(model, None, visual_model)
        self._pin_viz.initViewer(viewer=vis)
        self._pin_viz.loadViewerModel(rootNodeName=ROBOT_NODE)
        vis[f"{ROBOT_NODE}/collisions"].delete()
        vis[f"{ROBOT_NODE}/frames"].delete()
        self.node_paths: list[str] = [
            vis[self._pin_viz.getViewerNodeName(g, pin.GeometryType.VISUAL)].path.lower()
            for g in visual_model.geometryObjects
        ]
        self._scales = [np.append(g.meshScale, 1.0) for g in visual_model.geometryObjects]

    def check_q(self, q: NDArray[np.float64], name: str = "q") -> None:
        """Raise unless ``q`` is a finite configuration of the model, shape (nq,)."""
        if q.shape != (self.model.nq,) or not np.all(np.isfinite(q)):
            raise InvalidParameterError(
                name, f"array of shape {q.shape}", f"must be finite, shape ({self.model.nq},)"
            )

    def node_transforms(self, q: NDArray[np.float64]) -> list[NDArray[np.float64]]:
        """World transform (4, 4) of every visual node at ``q``, mesh scale included.

        This is what Pinocchio's ``MeshcatVisualizer.updatePlacements`` sends:
        ``oMg @ diag(meshScale, 1)`` (so a mirrored mesh has a negative determinant).
        """
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.visual_model, self.visual_data)
        return [
            self.visual_data.oMg[i].homogeneous * s  # scales the columns
            for i, s in enumerate(self._scales)
        ]

    def display(self, q: NDArray[np.float64]) -> None:
        """Send the robot's pose at ``q`` (live viewer: full matrices, no animation)."""
        self._pin_viz.display(q)


def lambert(color: int, opacity: float = 1.0, on_top: bool = False) -> Any:
    """A Lambert material; ``on_top`` draws it through the robot's meshes.

    three.js draws transparent objects after opaque ones, so a transparent material
    without depth test shows through the body (the CoM sits inside the pelvis).
    """
    meshcat = import_meshcat()
    if on_top:
        return meshcat.geometry.MeshLambertMaterial(
            color=color, opacity=min(opacity, 0.9), transparent=True, depthTest=False
        )
    return meshcat.geometry.MeshLambertMaterial(
        color=color, opacity=opacity, transparent=opacity < 1.0
    )


def add_footsteps(
    vis: Any,
    T_world_feet: Sequence[NDArray[np.float64]],
    foot_length: float,
    foot_width: float,
    sides: Sequence[str] = (),
) -> None:
    """Thin flat boxes ``footsteps/<k>``, top face 1 mm above each sole frame.

    Args:
        vis: Visualizer to draw into.
        T_world_feet: Sole transforms (4, 4), x forward, z up.
        foot_length: Box length along the sole's x [m].
        foot_width: Box width along the sole's y [m].
        sides: ``"left"`` or ``"right"`` per footstep (blue, red); empty: one colour.
    """
    if sides and len(sides) != len(T_world_feet):
        raise InvalidParameterError(
            "footstep_sides", len(sides), f"needs one side per footstep ({len(T_world_feet)})"
        )
    for k, side in enumerate(sides):
        if side not in FOOTSTEP_COLORS:
            raise InvalidParameterError(f"footstep_sides[{k}]", side, "must be left or right")
    for k, T_world_foot in enumerate(T_world_feet):
        T = np.asarray(T_world_foot, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise InvalidParameterError(
                f"footsteps[{k}]", f"array of shape {T.shape}", "must be a finite (4, 4) transform"
            )
        add_footstep_box(
            vis, f"footsteps/{k}", T, foot_length, foot_width, sides[k] if sides else ""
        )


def add_footstep_box(
    vis: Any,
    path: str,
    T_world_foot: NDArray[np.float64],
    foot_length: float,
    foot_width: float,
    side: str = "",
    opacity: float = 0.6,
) -> None:
    """One footstep box at ``path`` (its frame ``T_world_foot``, so its own yaw), top
    face 1 mm above the sole; blue left, red right, green of unknown side."""
    meshcat = import_meshcat()
    box = meshcat.geometry.Box([foot_length, foot_width, FOOTSTEP_THICKNESS])
    T_foot_box = np.eye(4)
    T_foot_box[2, 3] = 0.001 - FOOTSTEP_THICKNESS / 2
    color = FOOTSTEP_COLORS.get(side, FOOTSTEP_COLOR)
    node = vis[path]
    node.set_object(box, lambert(color, opacity=opacity))
    node.set_transform(np.asarray(T_world_foot, dtype=float) @ T_foot_box)


def add_polyline(vis: Any, path: str, points: NDArray[np.float64], color: int) -> None:
    """A line through ``points`` [m], shape (3, N), at ``path``, drawn through meshes."""
    meshcat = import_meshcat()
    mg = meshcat.geometry
    geometry = mg.PointsGeometry(np.asarray(points, dtype=np.float32))
    material = mg.LineBasicMaterial(color=color, transparent=True, opacity=0.9, depthTest=False)
    vis[path].set_object(mg.Line(geometry, material))


def add_loop(vis: Any, path: str, vertices: NDArray[np.float64], z: float, color: int) -> None:
    """A closed line through polygon ``vertices`` (M, 2) [m] at height ``z`` [m]."""
    v = np.asarray(vertices, dtype=float)
    closed = np.vstack([v, v[:1]])
    points = np.vstack([closed.T, np.full(len(closed), z)])
    add_polyline(vis, path, points, color)


def add_sphere(vis: Any, path: str, radius: float, color: int) -> None:
    """A sphere of ``radius`` [m] at ``path``, drawn through meshes (place it with a transform)."""
    meshcat = import_meshcat()
    vis[path].set_object(meshcat.geometry.Sphere(radius), lambert(color, on_top=True))


def add_arrow(
    vis: Any,
    path: str,
    force_in_world: NDArray[np.float64],
    length_per_newton: float,
) -> None:
    """An arrow (cylinder + cone) whose tip is the node origin, pointing along the force.

    The arrow is ``|force| * length_per_newton`` long and drawn behind the point it
    pushes; the node's transform holds the orientation, so a replay only animates its
    position and visibility.
    """
    meshcat = import_meshcat()
    mg = meshcat.geometry
    f = np.asarray(force_in_world, dtype=float)
    length = float(np.linalg.norm(f)) * length_per_newton
    head = min(0.08, 0.4 * length)
    shaft = length - head
    material = lambert(PUSH_COLOR, on_top=True)
    # three.js cylinders are centred on the origin with their axis along +y.
    T_shaft = np.eye(4)
    T_shaft[1, 3] = -head - shaft / 2
    T_head = np.eye(4)
    T_head[1, 3] = -head / 2
    vis[f"{path}/shaft"].set_object(mg.Cylinder(shaft, radius=0.012), material)
    vis[f"{path}/shaft"].set_transform(T_shaft)
    vis[f"{path}/head"].set_object(mg.Cylinder(head, radiusTop=0.0, radiusBottom=0.03), material)
    vis[f"{path}/head"].set_transform(T_head)
    T = np.eye(4)
    T[:3, :3] = rotation_from_y_to(f)
    vis[path].set_transform(T)
