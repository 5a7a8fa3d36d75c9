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
import html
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
    overlay: dict[str, Any] | None = None,
) -> str:
    """Inline ``commands`` and meshcat's viewer script into one HTML page.

    The page needs no server and no network: the viewer script, meshes and animation
    are all in the file, gzipped (the viewer script and the animation's float tracks
    shrink to about a third): every command is stored gzipped, and large byte strings
    (mesh files) once, gzipped, shared by the nodes that use them. The browser inflates
    them with its ``DecompressionStream``.

    The page's globals: ``viewer`` (the ``MeshCat.Viewer``, once the script is
    inflated); ``udewalk_loaded``, a promise resolved once the scene is built;
    ``udewalk_set_camera(target, position)`` (world frame, z up [m]) aims the camera;
    ``udewalk_player`` plays the animation (``play()``, ``pause()``, ``seek(t)``,
    ``time``, ``playing``, ``started``, ``loops``, ``duration``, ``meshes_at_start``).
    The player starts only once the scene's mesh count has been stable for a few
    frames, then loops with a short hold on the last frame; the page has its own
    play/pause button, time slider, speed menu and a "follow" box (on: the camera
    moves with the CoM marker ``/meshcat/com/current``), and the ``overlay`` text.

    Args:
        commands: Lowered meshcat commands, applied in order.
        title: Page title.
        camera: ``(target, position)`` of the camera in the world [m]; None keeps
            meshcat's default (orbiting the origin from (3, 0, 1)).
        overlay: What the page's overlay shows, in animation time [s]:
            ``duration``; ``phases``, a list of ``[t_start, t_end, label]``;
            ``pushes``, a list of ``[t_start, t_end, label]``; ``legend``, a list of
            ``[label, css colour]``. None: only the time.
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
                blobs.append(_gzip64(raw))
            return {_BLOB_KEY: blob_index[digest]}
        if isinstance(x, dict):
            return {k: share_blobs(v) for k, v in x.items()}
        if isinstance(x, list | tuple):
            return [share_blobs(v) for v in x]
        return x

    packed = [_gzip64(umsgpack.packb(share_blobs(c))) for c in commands]
    viewer_js = resources.files("meshcat").joinpath("viewer/dist/main.min.js").read_bytes()
    overlay = {} if overlay is None else overlay
    return _PAGE.format(
        title=html.escape(title),
        viewer_js=json.dumps(_gzip64(viewer_js)),
        blobs=json.dumps(blobs),
        commands=json.dumps(packed),
        overlay=json.dumps(overlay, allow_nan=False).replace("<", "\\u003c"),
        blob_key=json.dumps(_BLOB_KEY),
        camera="null" if camera is None else json.dumps([list(map(float, v)) for v in camera]),
    )


def _gzip64(raw: bytes) -> str:
    return base64.b64encode(gzip.compress(raw, compresslevel=9, mtime=0)).decode("ascii")


def _gunzip64(text: str) -> bytes:
    return gzip.decompress(base64.b64decode(text))


def commands_from_html(text: str) -> list[dict[str, Any]]:
    """Decode the meshcat commands of a page written by :func:`static_html`.

    Shared mesh blobs are put back in place (as ``bytes``), so this reads a replay back
    for checks and debugging.
    """
    import umsgpack

    blobs = [_gunzip64(b) for b in json.loads(_json_block(text, "udewalk-blobs"))]

    def resolve(x: Any) -> Any:
        if isinstance(x, dict):
            if set(x) == {_BLOB_KEY}:
                return blobs[x[_BLOB_KEY]]
            return {k: resolve(v) for k, v in x.items()}
        if isinstance(x, list):
            return [resolve(v) for v in x]
        return x

    packed = json.loads(_json_block(text, "udewalk-commands"))
    return [resolve(umsgpack.unpackb(_gunzip64(c))) for c in packed]


def overlay_from_html(text: str) -> dict[str, Any]:
    """The overlay data of a page written by :func:`static_html`."""
    return dict(json.loads(_json_block(text, "udewalk-overlay-data")))


def _json_block(text: str, element_id: str) -> str:
    opening = f'<script type="application/json" id="{element_id}">'
    start = text.index(opening) + len(opening)
    return text[start : text.index("</script>", start)]


# The data sit in JSON script elements (base64 has no "<", the overlay's "<" is escaped,
# so no "</script>" inside). Commands are applied in order once everything is inflated:
# meshcat's own static page fetch()es one data URL per command, which resolve in no
# guaranteed order. The player drives meshcat's animator by seek() on its own clock
# (meshcat's "play" is never called), so it starts when the meshes are there and loops.
_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ margin: 0; font: 13px/1.35 sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#udewalk-overlay {{ position: fixed; left: 8px; top: 8px; padding: 6px 9px;
  background: rgba(255, 255, 255, 0.82); border-radius: 4px; pointer-events: none; }}
#udewalk-time {{ font-weight: bold; font-variant-numeric: tabular-nums; }}
#udewalk-push {{ color: #dc143c; font-weight: bold; }}
#udewalk-step {{ color: #c85a00; font-weight: bold; }}
.udewalk-key {{ display: inline-block; width: 10px; height: 10px; margin-right: 5px;
  border-radius: 2px; vertical-align: -1px; }}
#udewalk-controls {{ position: fixed; left: 0; right: 0; bottom: 0; display: flex;
  gap: 8px; align-items: center; padding: 6px 10px; background: rgba(255, 255, 255, 0.85); }}
#udewalk-slider {{ flex: 1; }}
#udewalk-play {{ min-width: 4.5em; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<div id="udewalk-overlay">
<div id="udewalk-time">loading the meshes ...</div>
<div id="udewalk-phase"></div>
<div id="udewalk-push"></div>
<div id="udewalk-step"></div>
<div id="udewalk-legend"></div>
</div>
<div id="udewalk-controls">
<button id="udewalk-play" type="button" disabled>Pause</button>
<input id="udewalk-slider" type="range" min="0" max="1" step="0.01" value="0" disabled>
<label title="the camera moves with the CoM"><input id="udewalk-follow" type="checkbox" checked>
follow</label>
<label>speed <select id="udewalk-speed">
<option value="0.25">0.25x</option><option value="0.5">0.5x</option>
<option value="1" selected>1x</option><option value="2">2x</option></select></label>
</div>
<script type="application/json" id="udewalk-viewer">{viewer_js}</script>
<script type="application/json" id="udewalk-blobs">{blobs}</script>
<script type="application/json" id="udewalk-commands">{commands}</script>
<script type="application/json" id="udewalk-overlay-data">{overlay}</script>
<script>
var viewer = null;
function udewalk_data(id) {{ return JSON.parse(document.getElementById(id).textContent); }}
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
  var BLOB_KEY = {blob_key};
  return inflate(udewalk_data("udewalk-viewer")).then(function (js) {{
    (0, eval)(new TextDecoder().decode(js));  // defines the global MeshCat
    viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
    return Promise.all([
      Promise.all(udewalk_data("udewalk-blobs").map(inflate)),
      Promise.all(udewalk_data("udewalk-commands").map(inflate)),
    ]);
  }}).then(function (inflated) {{
    var blobs = inflated[0];
    function resolve(x) {{
      if (x === null || typeof x !== "object" || ArrayBuffer.isView(x)) return x;
      if (Array.isArray(x)) {{ for (var i = 0; i < x.length; i++) x[i] = resolve(x[i]); return x; }}
      if (BLOB_KEY in x) return blobs[x[BLOB_KEY]];
      for (var k in x) x[k] = resolve(x[k]);
      return x;
    }}
    var handle = viewer.handle_command.bind(viewer);
    viewer.handle_command = function (cmd) {{ handle(resolve(cmd)); }};
    inflated[1].forEach(function (c) {{ viewer.handle_command_bytearray(c); }});
    viewer.handle_command = handle;
    var camera = {camera};
    if (camera !== null) udewalk_set_camera(camera[0], camera[1]);
  }}).catch(function (e) {{ console.error("udewalk replay: " + e); throw e; }});
}})();
var udewalk_player = (function () {{
  var HOLD = 1.0;  // [s] the last frame holds this long before the loop restarts
  var STABLE_FRAMES = 10;  // the mesh count must not change for this many frames
  var overlay = udewalk_data("udewalk-overlay-data");
  var P = {{ time: 0, playing: false, started: false, loops: 0, speed: 1,
    duration: overlay.duration || 0 }};
  var clock = 0, last = null, mesh_count = -1, same = 0;
  var el = function (id) {{ return document.getElementById(id); }};
  var button = el("udewalk-play"), slider = el("udewalk-slider"), follow = el("udewalk-follow");
  var followed = null;  // [x, y, z] of the CoM marker (world, z up) the camera last moved with
  function follow_com() {{
    var node = viewer.scene_tree.find(["meshcat", "com", "current"]).object;
    var p = [node.position.x, node.position.y, node.position.z];
    if (follow.checked && followed !== null) {{
      // three.js' y-up world holds the world's (x, y, z) as (x, z, -y)
      var d = [p[0] - followed[0], p[2] - followed[2], -(p[1] - followed[1])];
      viewer.camera.position.x += d[0]; viewer.camera.position.y += d[1];
      viewer.camera.position.z += d[2];
      viewer.controls.target.x += d[0]; viewer.controls.target.y += d[1];
      viewer.controls.target.z += d[2];
      viewer.controls.update();
    }}
    followed = p;
  }}
  function fmt(t) {{ return t.toFixed(2); }}
  function label_at(list, t) {{
    for (var i = 0; list && i < list.length; i++)
      if (list[i][0] <= t && t < list[i][1]) return list[i][2];
    return "";
  }}
  function show(t) {{
    el("udewalk-time").textContent = "t = " + fmt(t) + " / " + fmt(P.duration) + " s";
    el("udewalk-phase").textContent = label_at(overlay.phases, t);
    el("udewalk-push").textContent = label_at(overlay.pushes, t);
    el("udewalk-step").textContent = label_at(overlay.steps, t);
    slider.value = t;
  }}
  P.seek = function (t) {{
    t = Math.max(0, Math.min(P.duration, t));
    clock = t;
    P.time = t;
    viewer.animator.seek(t);
    follow_com();
    show(t);
  }};
  P.play = function () {{ P.playing = true; button.textContent = "Pause"; }};
  P.pause = function () {{ P.playing = false; button.textContent = "Play"; }};
  function meshes() {{
    var n = 0;
    viewer.scene.traverse(function (o) {{ if (o.isMesh) n++; }});
    return n;
  }}
  function start() {{
    var anim = viewer.animator;
    anim.play();  // activates the clip actions so that seek() poses them ...
    anim.pause();  // ... while meshcat's own clock stays stopped
    P.duration = Math.max(P.duration, anim.duration);
    slider.max = P.duration;
    slider.disabled = false;
    button.disabled = false;
    P.started = true;
    P.meshes_at_start = mesh_count;
    P.seek(0);
    P.play();
  }}
  function frame(now) {{
    if (!P.started) {{
      if (viewer !== null && viewer.animator && viewer.animator.actions.length > 0) {{
        var n = meshes();
        same = (n === mesh_count && n > 0) ? same + 1 : 0;
        mesh_count = n;
        if (same >= STABLE_FRAMES) start();
      }}
    }} else if (P.playing && last !== null) {{
      clock += P.speed * Math.min(now - last, 250) / 1000;
      if (clock > P.duration + HOLD) {{ clock = 0; P.loops++; }}
      var t = Math.min(clock, P.duration);
      P.time = t;
      viewer.animator.seek(t);
      follow_com();
      show(t);
    }}
    last = now;
    requestAnimationFrame(frame);
  }}
  var legend = el("udewalk-legend");
  (overlay.legend || []).forEach(function (item) {{
    var row = document.createElement("div"), key = document.createElement("span");
    key.className = "udewalk-key";
    key.style.background = item[1];
    row.appendChild(key);
    row.appendChild(document.createTextNode(item[0]));
    legend.appendChild(row);
  }});
  button.addEventListener("click", function () {{ if (P.playing) P.pause(); else P.play(); }});
  slider.addEventListener("input", function () {{ P.seek(parseFloat(slider.value)); }});
  el("udewalk-speed").addEventListener("change", function (e) {{
    P.speed = parseFloat(e.target.value);
  }});
  document.addEventListener("keydown", function (e) {{
    if (e.code === "Space" && P.started && e.target.tagName !== "SELECT") {{
      e.preventDefault();
      if (P.playing) P.pause(); else P.play();
    }}
  }});
  udewalk_loaded.then(function () {{ requestAnimationFrame(frame); }});
  return P;
}})();
</script>
</body>
</html>
"""
