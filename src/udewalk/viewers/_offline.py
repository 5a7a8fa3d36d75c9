"""A meshcat window that keeps the scene in memory and writes it as static HTML.

meshcat 0.3.2 builds ``Visualizer.static_html()`` in its zmq server process: the server
keeps a tree of the last command per path and inlines them, msgpack-encoded, into a
page with the viewer's ``main.min.js``. :class:`OfflineWindow` does the same in this
process, so a replay is written without starting a server (no subprocess, no port). It
has the two methods meshcat's ``Visualizer`` and Pinocchio's ``MeshcatVisualizer``
call on a window: ``send(command)`` and ``get_scene()``.
"""

from __future__ import annotations

import base64
import gzip
import hashlib
import json
from collections.abc import Iterable
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

# Mesh files (STL bytes) of at least this size are stored once in the page, gzipped
# (STL halves), and shared by every node that uses them: Talos' right limbs reuse the
# left limbs' files. The page inflates them with the browsers' DecompressionStream.
_MIN_SHARED_BLOB_BYTES = 1024
_BLOB_KEY = "__udewalk_blob__"
# meshcat packs STL files as a msgpack extension the viewer decodes to a Uint8Array.
_UINT8_EXT = 0x12


@dataclass
class _Node:
    """Last state of one scene path, as meshcat's server ``SceneTree`` keeps it."""

    object: dict[str, Any] | None = None
    transform: dict[str, Any] | None = None
    properties: list[dict[str, Any]] = field(default_factory=list)
    children: dict[str, _Node] = field(default_factory=dict)

    def find(self, path: list[str]) -> _Node:
        node = self
        for name in path:
            node = node.children.setdefault(name, _Node())
        return node

    def walk(self) -> list[_Node]:
        nodes = [self]
        for child in self.children.values():
            nodes.extend(child.walk())
        return nodes


def _split(path: str) -> list[str]:
    return [p for p in path.split("/") if p]


class OfflineWindow:
    """Collects meshcat commands in a scene tree instead of sending them to a server."""

    web_url = ""

    def __init__(self) -> None:
        self._root = _Node()
        self._animation: dict[str, Any] | None = None

    def send(self, command: Any) -> None:
        """Record a meshcat command object (anything with ``lower() -> dict``)."""
        self.record(command.lower())

    def record(self, data: dict[str, Any]) -> None:
        """Record a lowered command; the same rules as meshcat's server tree."""
        kind = data["type"]
        path = _split(data.get("path", ""))
        if kind == "set_object":
            node = self._root.find(path)
            node.object = data
            node.properties = []
        elif kind == "set_transform":
            self._root.find(path).transform = data
        elif kind == "set_property":
            self._root.find(path).properties.append(data)
        elif kind == "set_animation":
            self._animation = data
        elif kind == "delete":
            if not path:
                self._root = _Node()
            else:
                self._root.find(path[:-1]).children.pop(path[-1], None)
        else:
            raise ValueError(f"meshcat command {kind!r} cannot be stored in a static scene")

    def has_path(self, path: str) -> bool:
        """Whether ``path`` (e.g. ``"/meshcat/robot/visuals"``) exists in the scene."""
        node = self._root
        for name in _split(path):
            if name not in node.children:
                return False
            node = node.children[name]
        return True

    def commands(self) -> list[dict[str, Any]]:
        """The lowered commands that rebuild the scene, in meshcat's server order."""
        out: list[dict[str, Any]] = []
        for node in self._root.walk():
            if node.object is not None:
                out.append(node.object)
            out.extend(node.properties)
            if node.transform is not None:
                out.append(node.transform)
        if self._animation is not None:
            out.append(self._animation)
        return out

    def get_scene(self) -> str:
        """The scene as one self-contained HTML page (meshcat's ``static_html``)."""
        return static_html(self.commands())


def static_html(
    commands: list[dict[str, Any]],
    title: str = "udewalk replay",
    camera: tuple[Iterable[float], Iterable[float]] | None = None,
) -> str:
    """Inline ``commands`` and meshcat's viewer script into one HTML page.

    The page needs no server and no network: the viewer script, meshes and animation
    are all in the file. Large byte strings (mesh files) are stored once, gzipped, and
    shared. The page's ``viewer`` global is the ``MeshCat.Viewer``;
    ``udewalk_loaded`` is a promise resolved once the scene is built;
    ``udewalk_set_camera(target, position)`` (world frame, z up [m]) aims the camera.

    Args:
        commands: Lowered meshcat commands, applied in order.
        title: Page title.
        camera: ``(target, position)`` of the camera in the world [m]; None keeps
            meshcat's default (orbiting the origin from (3, 0, 1)).
    """
    import umsgpack

    blobs: list[str] = []
    blob_index: dict[bytes, int] = {}

    def share_blobs(x: Any) -> Any:
        raw = x.data if isinstance(x, umsgpack.Ext) and x.type == _UINT8_EXT else x
        if isinstance(raw, bytes) and len(raw) >= _MIN_SHARED_BLOB_BYTES:
            digest = hashlib.sha256(raw).digest()
            if digest not in blob_index:
                blob_index[digest] = len(blobs)
                packed_blob = gzip.compress(raw, compresslevel=6, mtime=0)
                blobs.append(base64.b64encode(packed_blob).decode("ascii"))
            return {_BLOB_KEY: blob_index[digest]}
        if isinstance(x, dict):
            return {k: share_blobs(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return [share_blobs(v) for v in x]
        return x

    packed = [base64.b64encode(umsgpack.packb(share_blobs(c))).decode("ascii") for c in commands]
    viewer_js = (
        resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_text(encoding="utf-8")
    )
    return _PAGE.format(
        title=title,
        viewer_js=viewer_js,
        blobs=json.dumps(blobs),
        commands=json.dumps(packed),
        blob_key=json.dumps(_BLOB_KEY),
        camera="null" if camera is None else json.dumps([list(map(float, v)) for v in camera]),
    )


def commands_from_html(text: str) -> list[dict[str, Any]]:
    """Decode the meshcat commands of a page written by :func:`static_html`.

    Shared mesh blobs are put back in place (as ``bytes``), so this reads a replay back
    for checks and debugging.
    """
    import umsgpack

    blobs = [
        gzip.decompress(base64.b64decode(b)) for b in json.loads(_json_block(text, "udewalk-blobs"))
    ]

    def resolve(x: Any) -> Any:
        if isinstance(x, dict):
            if set(x) == {_BLOB_KEY}:
                return blobs[x[_BLOB_KEY]]
            return {k: resolve(v) for k, v in x.items()}
        if isinstance(x, list):
            return [resolve(v) for v in x]
        return x

    packed = json.loads(_json_block(text, "udewalk-commands"))
    return [resolve(umsgpack.unpackb(base64.b64decode(c))) for c in packed]


def _json_block(text: str, element_id: str) -> str:
    opening = f'<script type="application/json" id="{element_id}">'
    start = text.index(opening) + len(opening)
    return text[start : text.index("</script>", start)]


# The data sit in JSON script elements (base64 has no "<", so no "</script>" inside).
# Commands are applied in order once the meshes are inflated: meshcat's own static page
# fetch()es one data URL per command, which resolve in no guaranteed order.
_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<script type="application/json" id="udewalk-blobs">{blobs}</script>
<script type="application/json" id="udewalk-commands">{commands}</script>
<script>
{viewer_js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
// meshcat 0.3.2 rotates its three.js scene to z-up and the camera's parent back, so the
// camera position and OrbitControls' target are both in three.js' y-up world: (x, z, -y).
function udewalk_set_camera(target, position) {{
  viewer.camera.position.set(position[0], position[2], -position[1]);
  viewer.controls.target.set(target[0], target[2], -target[1]);
  viewer.controls.update();
  viewer.set_dirty();
}}
var udewalk_loaded = (function () {{
  function bytes(b64) {{
    var s = atob(b64), a = new Uint8Array(s.length);
    for (var i = 0; i < s.length; i++) a[i] = s.charCodeAt(i);
    return a;
  }}
  function inflate(b64) {{
    var stream = new Blob([bytes(b64)]).stream().pipeThrough(new DecompressionStream("gzip"));
    return new Response(stream).arrayBuffer().then(function (b) {{ return new Uint8Array(b); }});
  }}
  function data(id) {{ return JSON.parse(document.getElementById(id).textContent); }}
  var BLOB_KEY = {blob_key};
  return Promise.all(data("udewalk-blobs").map(inflate)).then(function (blobs) {{
    function resolve(x) {{
      if (x === null || typeof x !== "object" || ArrayBuffer.isView(x)) return x;
      if (Array.isArray(x)) {{ for (var i = 0; i < x.length; i++) x[i] = resolve(x[i]); return x; }}
      if (BLOB_KEY in x) return blobs[x[BLOB_KEY]];
      for (var k in x) x[k] = resolve(x[k]);
      return x;
    }}
    var handle = viewer.handle_command.bind(viewer);
    viewer.handle_command = function (cmd) {{ handle(resolve(cmd)); }};
    data("udewalk-commands").forEach(function (c) {{ viewer.handle_command_bytearray(bytes(c)); }});
    viewer.handle_command = handle;
    var camera = {camera};
    if (camera !== null) udewalk_set_camera(camera[0], camera[1]);
  }}).catch(function (e) {{ console.error("udewalk replay: " + e); throw e; }});
}})();
</script>
</body>
</html>
"""
